"""The daemon on a kernel vcan0, through the CLI contracts only.

One daemon serves the whole module, in file order (a daemon start is ~15 s of imports under
TCG): the injector's nominal braking, then bad frames, then link down/up, and last ``ip link
del vcan0``, which ends the daemon. Everything on the bus is recorded by ``candump -L``.
"""

from __future__ import annotations

import csv
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from .conftest import Session
from .vcanlib import CHANNEL, Feeder, Frame, ip, record_figures, torque_observer_cmd

pytestmark = pytest.mark.vcan

WHEELS = ("FL", "FR", "RL", "RR")
#: issue 4's accuracy figures
TORQUE_MAE_OF_PEAK = 0.01
SPEED_MAE = 0.1  # m/s


def decode(db, frames: list[Frame], name: str) -> list[tuple[float, dict]]:
    msg = db.get_message_by_name(name)
    return [(f.t, msg.decode(f.data, decode_choices=False)) for f in frames
            if f.can_id == msg.frame_id and not f.extended]


def latest(db, frames: list[Frame], name: str, **match: int) -> dict:
    rows = [d for _, d in decode(db, frames, name)
            if all(d.get(k) == v for k, v in match.items())]
    assert rows, f"no {name} {match} frame recorded"
    return rows[-1]


# --------------------------------------------------------------------------- truth


def load_truth(path: Path) -> dict[str, np.ndarray]:
    """The injector's truth table: a header row, one column per quantity, SI units."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows, f"{path} is empty"
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def column(truth: dict[str, np.ndarray], *candidates: str) -> np.ndarray:
    for c in candidates:
        if c in truth:
            return truth[c]
    raise AssertionError(f"truth has none of {candidates}; columns: {sorted(truth)}")


def accuracy(db, frames: list[Frame], truth: dict[str, np.ndarray]) -> dict[str, float]:
    """Estimates from the recorded frames against the truth.

    Time base: the truth's first row is the first WheelSpeeds frame the injector sent; each
    estimate frame is compared with the truth at the sample time of the newest WheelSpeeds frame
    recorded before it (the sample the daemon's tick had), so bus latency does not count as
    observer error.
    """
    speeds_id = db.get_message_by_name("WheelSpeeds").frame_id
    t_in = np.array([f.t for f in frames if f.can_id == speeds_id])
    assert len(t_in) > 100, f"only {len(t_in)} WheelSpeeds frames recorded"
    tt = column(truth, "t", "time", "time_s", "t_s")
    t_rel0 = t_in[0] - tt[0]

    def sample_time(t: float) -> float:
        i = int(np.searchsorted(t_in, t, side="right")) - 1
        return float(t_in[max(i, 0)] - t_rel0)

    out: dict[str, float] = {}
    # torques: per wheel, once braking is established (|T| >= 90 % of that wheel's peak first
    # reached, until it falls below 50 % again or the truth speed drops below 3 m/s)
    vx_truth = column(truth, "vx", "VehicleSpeed", "speed", "v")
    peak = 0.0
    errors = []
    for w in WHEELS:
        tq = column(truth, f"torque_{w}", f"T_{w}", f"Torque_{w}", f"torque_{w.lower()}")
        peak = max(peak, float(np.max(np.abs(tq))))
    axle = {"FL": 0, "FR": 0, "RL": 1, "RR": 1}
    torque_frames = decode(db, frames, "WheelTorqueEstimate")
    for w in WHEELS:
        tq = column(truth, f"torque_{w}", f"T_{w}", f"Torque_{w}", f"torque_{w.lower()}")
        wpeak = float(np.max(np.abs(tq)))
        above = np.abs(tq) >= 0.9 * wpeak
        if not above.any() or wpeak < 0.05 * peak:
            continue
        start = tt[np.argmax(above)]
        after = (tt >= start) & ((np.abs(tq) < 0.5 * wpeak) | (vx_truth < 3.0))
        end = tt[np.argmax(after)] if after.any() else tt[-1]
        e = []
        for t, d in torque_frames:
            if d["TorqueAxle"] != axle[w] or not d["TorqueValid"]:
                continue
            ts = sample_time(t)
            if start <= ts <= end:
                e.append(d[f"Torque_{w}"] - float(np.interp(ts, tt, tq)))
        assert e, f"no valid {w} torque estimates while braking ({start:.2f}..{end:.2f} s)"
        out[f"torque_mae_{w}_Nm"] = float(np.mean(np.abs(e)))
        out[f"torque_n_{w}"] = len(e)
        errors.extend(e)
    out["torque_peak_Nm"] = peak
    out["torque_mae_Nm"] = float(np.mean(np.abs(errors)))
    out["torque_mae_of_peak"] = out["torque_mae_Nm"] / peak
    sp = [(sample_time(t), d["VehicleSpeed"]) for t, d in decode(db, frames,
                                                                 "VehicleSpeedEstimate")
          if d["SpeedValid"] and not d["SpeedDegraded"]]
    assert sp, "no valid, non-degraded speed estimates recorded"
    es = [v - float(np.interp(ts, tt, vx_truth)) for ts, v in sp if tt[0] <= ts <= tt[-1]]
    out["speed_mae_mps"] = float(np.mean(np.abs(es)))
    out["speed_max_abs_mps"] = float(np.max(np.abs(es)))
    out["speed_n"] = len(es)
    return out


# --------------------------------------------------------------------------- the tests


def test_injected_braking_estimates_match_truth(session: Session, db) -> None:
    truth_path = session.workdir / "truth.csv"
    t0 = time.time()
    res = subprocess.run(
        [*torque_observer_cmd(), "inject", "--scenario", "nominal-braking", "-i", "socketcan",
         "-c", CHANNEL, "--truth", str(truth_path)],
        capture_output=True, text=True, timeout=300, cwd=session.workdir, check=False,
    )
    assert res.returncode == 0, f"inject exited {res.returncode}:\n{res.stdout}{res.stderr}"
    time.sleep(0.3)  # the last ticks' frames
    assert session.daemon.alive(), session.daemon.log()
    figures = accuracy(db, session.candump.frames(since=t0), load_truth(truth_path))
    figures["daemon_ready_s"] = round(session.ready_after, 1)
    record_figures("nominal-braking on vcan0", figures)
    assert figures["torque_mae_of_peak"] <= TORQUE_MAE_OF_PEAK, figures
    assert figures["speed_mae_mps"] <= SPEED_MAE, figures


COUNTERS = ("DlcErrorCount", "RangeErrorCount", "ErrorFrameCount", "UnknownIdCount",
            "E2EErrorCount")


def counters(db, frames: list[Frame]) -> dict[str, int]:
    page = latest(db, frames, "ObserverStatus", StatusPage=1)
    return {k: int(page[k]) for k in COUNTERS}


def cansend(frame: str, times: int = 1) -> None:
    for _ in range(times):
        subprocess.run(["cansend", CHANNEL, frame], check=True, timeout=10)


def test_bad_and_foreign_frames_are_counted_not_fatal(session: Session, db) -> None:
    feeder = Feeder()
    try:
        time.sleep(1.0)
        before = counters(db, session.candump.frames())
        t_bad = time.time()
        cansend("100#0102", 5)                      # WheelSpeeds with DLC 2: wrong length
        cansend("100#0080008000800080", 5)          # WheelSpeeds, all four "not available"
        cansend("20000004#0000000000000000", 3)     # error frames (CAN_ERR_FLAG | CAN_ERR_CRTL)
        cansend("123#DEADBEEF", 3)                  # foreign IDs, standard and extended
        cansend("1ABCDEF0#0011223344556677", 3)
        time.sleep(1.0)                             # two status periods
        assert session.daemon.alive(), session.daemon.log()
        frames = session.candump.frames()
        after = counters(db, frames)
    finally:
        feeder.stop()
    delta = {k: (after[k] - before[k]) % 256 for k in COUNTERS}
    recent = [d for t, d in decode(db, frames, "VehicleSpeedEstimate") if t > t_bad + 0.5]
    record_figures("bad frames on vcan0", {"counter_deltas": delta, "feeder_sent": feeder.sent})
    assert delta["DlcErrorCount"] >= 5, delta
    assert delta["RangeErrorCount"] >= 5, delta
    assert delta["ErrorFrameCount"] >= 3, delta
    assert recent and all(d["SpeedValid"] for d in recent), "estimates not valid after bad frames"


def test_link_down_then_up_keeps_running_and_recovers(session: Session, db) -> None:
    feeder = Feeder()
    try:
        time.sleep(1.0)
        ok = [d for t, d in decode(db, session.candump.frames(since=time.time() - 0.5),
                                   "VehicleSpeedEstimate")]
        assert ok and ok[-1]["SpeedValid"], "estimates not valid before the link went down"
        feeder.pause()
        ip("link", "set", CHANNEL, "down")
        t_down = time.time()
        time.sleep(1.0)
        assert session.daemon.alive(), f"daemon died on link down:\n{session.daemon.log()}"
        t_up = time.time()  # before the call: frames stamped after it may already be "up"
        ip("link", "set", CHANNEL, "up")
        time.sleep(0.7)     # inputs stale: the daemon must say so on the bus
        feeder.resume()
        t_resume = time.time()
        time.sleep(1.5)
        assert session.daemon.alive(), f"daemon died after link up:\n{session.daemon.log()}"
        frames = session.candump.frames(since=t_down)
    finally:
        feeder.stop()
    speed = decode(db, frames, "VehicleSpeedEstimate")
    during = [d for t, d in speed if t < t_up]
    stale = [d for t, d in speed if t_up < t < t_resume]
    back = [d for t, d in speed if t > t_resume + 0.5]
    status = [d for t, d in decode(db, frames, "ObserverStatus") if t > t_up]
    record_figures("link down/up on vcan0", {
        "frames_while_down": len(during), "frames_up_no_inputs": len(stale),
        "invalid_up_no_inputs": sum(not d["SpeedValid"] for d in stale),
        "valid_after_resume": sum(d["SpeedValid"] for d in back), "after_resume": len(back),
        "status_busup_0_seen": any(d["BusUp"] == 0 for d in status),
    })
    assert not during, "frames recorded while vcan0 was down"
    assert stale, "no estimate frames after the link came back"
    assert not any(d["SpeedValid"] for d in stale), "outputs valid without fresh inputs"
    assert back and all(d["SpeedValid"] for d in back), "estimates did not recover"
    assert any(d["BusUp"] == 0 for d in status), "ObserverStatus never reported BusUp=0"


def test_link_delete_exits_nonzero_with_a_clear_message(session: Session) -> None:
    assert session.daemon.alive()
    t0 = time.monotonic()
    ip("link", "del", CHANNEL)
    try:
        session.daemon.proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        pytest.fail(f"daemon still running 15 s after vcan0 was deleted:\n{session.daemon.log()}")
    took = time.monotonic() - t0
    log = session.daemon.log()
    rc = session.daemon.proc.returncode
    record_figures("link delete on vcan0", {"exit": rc, "exit_after_s": round(took, 2),
                                            "last_line": log.strip().splitlines()[-1:]})
    assert rc not in (0, None), f"exit status {rc} after the device vanished"
    assert CHANNEL in log, f"the message does not name {CHANNEL}:\n{log}"
