"""The daemon on a kernel vcan0, through the CLI contracts only.

One daemon serves the whole module, in file order (a daemon start is ~15 s of imports under
TCG): the injector's nominal braking, then bad frames, then link down/up, and last ``ip link
del vcan0``, which ends the daemon. Everything on the bus is recorded by ``candump -L``.
"""

from __future__ import annotations

import csv
import re
import signal
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from .conftest import Session
from .vcanlib import CHANNEL, Feeder, Frame, ip, record_figures, torque_observer_cmd

pytestmark = pytest.mark.vcan

#: issue 4's accuracy figures
TORQUE_MAE_OF_PEAK = 0.01
SPEED_MAE = 0.1  #: [m/s] mean absolute speed error over the valid samples


def decode(db, frames: list[Frame], name: str) -> list[tuple[float, dict]]:
    msg = db.get_message_by_name(name)
    return [(f.t, msg.decode(f.data, decode_choices=False)) for f in frames
            if f.can_id == msg.frame_id and not f.extended]


def latest(db, frames: list[Frame], name: str, **match: int) -> dict:
    rows = [d for _, d in decode(db, frames, name)
            if all(d.get(k) == v for k, v in match.items())]
    assert rows, f"no {name} {match} frame recorded"
    return rows[-1]


# --------------------------------------------------------------------------- accuracy

SCENARIO = "nominal-braking"


def load_truth(path: Path) -> dict[str, np.ndarray]:
    """The injector's truth table (``--truth``): a header row, one column per quantity, SI."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows, f"{path} is empty"
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


@dataclass
class Braking:
    """One real-time injection of the scenario on vcan0, and the same traffic replayed."""

    vcan: Any  #: evaluate.Metrics of the recorded frames, at the frames' times (consumer view)
    vcan_at_sample: Any  #: the same, each estimate at the time of its newest wheel-speed sample
    replay: Any  #: evaluate.Metrics of the daemon's replay path, same traffic
    speed_mae: float  #: [m/s] mean |speed error| over the valid samples, consumer view
    speed_mae_at_sample: float  #: [m/s] the same at sample time
    speed_mae_replay: float  #: [m/s] the same for the replay
    figures: dict[str, Any]


def figures_of(m: Any) -> dict[str, Any]:
    return {
        "torque_mae_pct_of_peak": [round(w.torque_pct, 3) for w in m.wheels],
        "torque_mae_Nm": [round(w.torque_mae, 1) for w in m.wheels],
        "peak_torque_Nm": [round(w.peak_torque, 1) for w in m.wheels],
        "speed_max_err_mps": round(m.speed_max, 4), "speed_rms_err_mps": round(m.speed_rms, 4),
        "n_valid": m.n_valid, "n_established": m.n_established,
    }


@pytest.fixture(scope="module")
def braking(session: Session, db: Any) -> Braking:
    """The injector's ``nominal-braking`` in real time through the daemon, recorded by candump.

    The metrics are the shared ones (:mod:`torque_observer.metrics`, through
    :func:`torque_observer.evaluate.compute_metrics`: valid, not degraded, outside the torque
    transients; the truth interpolated at each VehicleSpeedEstimate frame's time). The
    recorded kernel times are moved onto the injector's clock by the first input frame, whose
    scheduled time the (deterministic) traffic gives.
    """
    import can

    from torque_observer import evaluate
    from torque_observer.codec import decode_estimates
    from torque_observer.config import DEFAULT_CONFIG, load_config
    from torque_observer.inject import generate
    from torque_observer.sim import load_scenario

    truth_path = session.workdir / "truth.csv"
    t0 = time.time()
    res = subprocess.run(
        [*torque_observer_cmd(), "inject", "--scenario", SCENARIO, "-i", "socketcan",
         "-c", CHANNEL, "--truth", str(truth_path)],
        capture_output=True, text=True, timeout=300, cwd=session.workdir, check=False,
    )
    assert res.returncode == 0, f"inject exited {res.returncode}:\n{res.stdout}{res.stderr}"
    time.sleep(0.3)  # the last ticks' frames
    assert session.daemon.alive(), session.daemon.log()
    t1 = time.time()

    traffic = generate(load_scenario(SCENARIO))
    input_ids = {m.arbitration_id for m in traffic.messages}
    frames = session.candump.frames(since=t0)
    first_in = next(f for f in frames if f.can_id in input_ids)
    offset = first_in.t - traffic.messages[0].timestamp
    msgs = [can.Message(timestamp=f.t - offset, arbitration_id=f.can_id, data=f.data,
                        is_extended_id=f.extended) for f in frames]
    rows = decode_estimates(db, msgs)
    undriven = {"fwd": (False, False, True, True), "rwd": (True, True, False, False)}.get(
        traffic.scenario.vehicle.powertrain.drivetrain, (False, False, False, False))
    cfg = load_config(DEFAULT_CONFIG.parent / "simulated-car.yaml")  # the daemon's (conftest)
    truth = load_truth(truth_path)
    run_vcan = evaluate.align("vcan0", SCENARIO, rows, truth, undriven, cfg)
    vcan = evaluate.compute_metrics(run_vcan)
    # the k-th recorded WheelSpeeds frame carries the k-th sent sample: this view (recorded
    # beside) judges each estimate at its newest input sample, which tells a late loop from a
    # wrong estimate when the preconditions fail
    speeds = traffic.samples["WheelSpeeds"]
    st = np.asarray(speeds["sample_time"])[np.asarray(speeds["sent"], dtype=bool)]
    speeds_id = db.get_message_by_name("WheelSpeeds").frame_id
    t_in = np.array([m.timestamp for m in msgs if m.arbitration_id == speeds_id])
    n = min(len(t_in), len(st))
    at_sample = []
    for r in rows:
        k = int(np.searchsorted(t_in[:n], r["time"], side="right")) - 1
        if k >= 0:
            at_sample.append({**r, "time": float(st[k])})
    run_at_sample = evaluate.align("vcan0@sample", SCENARIO, at_sample, truth, undriven, cfg)
    vcan_at_sample = evaluate.compute_metrics(run_at_sample)
    run_replay = evaluate.run_scenario(SCENARIO, cfg, traffic=traffic)
    replay = evaluate.compute_metrics(run_replay)

    # the shared definition (torque_observer.metrics): NaN without scored samples, which fails
    # every comparison below
    maes = [m.accuracy.speed_mae for m in (vcan, vcan_at_sample, replay)]

    speed_id = db.get_message_by_name("VehicleSpeedEstimate").frame_id
    during = [f.t for f in frames if f.can_id == speed_id
              and first_in.t <= f.t <= first_in.t + traffic.duration]
    figures = {
        "vcan0": figures_of(vcan), "vcan0_at_sample_time": figures_of(vcan_at_sample),
        "replay": figures_of(replay),
        "speed_mae_mps": {"vcan0": round(maes[0], 4), "vcan0_at_sample_time": round(maes[1], 4),
                          "replay": round(maes[2], 4)},
        "wheel_speed_frames": {"sent": len(st), "recorded": len(t_in)},
        "speed_frames_per_s": round(len(during) / traffic.duration, 1),
        "inject": res.stdout.strip().splitlines()[-1:],
        "daemon_ready_s": round(session.ready_after, 1), "run_s": round(t1 - t0, 1),
    }
    record_figures(f"{SCENARIO} on vcan0", figures)
    return Braking(vcan, vcan_at_sample, replay, *maes, figures)


#: what the accuracy figures presuppose: the sender on time, the daemon at its rate
LATE_MEAN_MS = 1.0  #: [ms] the injector's mean send error against its schedule
LATE_P99_MS = 5.0  #: [ms] ... and its 99th percentile
RATE_SHARE = 0.95  #: estimate frames per second, as a share of observer.rate_hz (100 Hz)


def realtime_problems(b: Braking) -> list[str]:
    """Why the run was not real time (empty if it was): the precondition of every figure."""
    problems = []
    m = re.search(r"send error mean ([0-9.]+) ms, p99 ([0-9.]+) ms", " ".join(b.figures["inject"]))
    if m is None:
        problems.append(f"no send statistics from the injector: {b.figures['inject']}")
    else:
        mean, p99 = float(m.group(1)), float(m.group(2))
        if mean > LATE_MEAN_MS or p99 > LATE_P99_MS:
            problems.append(f"the injector was late: mean {mean} ms (<= {LATE_MEAN_MS}), "
                            f"p99 {p99} ms (<= {LATE_P99_MS})")
    fps = b.figures["speed_frames_per_s"]
    if fps < RATE_SHARE * 100.0:
        problems.append(f"the daemon published {fps} estimate frames/s, not 100")
    return problems


def require_realtime(b: Braking) -> None:
    problems = realtime_problems(b)
    if problems:
        pytest.fail("PRECONDITION not met, so this is not an accuracy result: "
                    + "; ".join(problems) + f" ({b.figures})", pytrace=False)


def test_realtime_preconditions_sender_on_time_daemon_at_rate(braking: Braking) -> None:
    """The run the figures below come from was real time: the injector kept its schedule and
    the daemon published at its rate. Reported on its own, so that a starved machine reads as
    what it is and never as an observer error (the accuracy tests then name it too)."""
    assert not realtime_problems(braking), "; ".join(realtime_problems(braking))


def test_speed_within_0_1_m_s(braking: Braking) -> None:
    """Issue 4's speed figure, from the frames a consumer on the real bus receives."""
    require_realtime(braking)
    assert braking.speed_mae <= SPEED_MAE, (
        f"speed MAE {braking.speed_mae:.3f} m/s > {SPEED_MAE} m/s: {braking.figures}")


def test_issue_target_torque_within_1_percent_of_peak(braking: Braking) -> None:
    """Issue 4's torque figure on the real kernel path, with the simulated car's calibrated
    configuration, from the frames a consumer on the bus receives, at their kernel times."""
    require_realtime(braking)
    worst = braking.vcan.worst_torque_pct
    assert worst <= 100 * TORQUE_MAE_OF_PEAK, (
        f"torque MAE {worst:.2f} % of peak > {100 * TORQUE_MAE_OF_PEAK:g} %: {braking.figures}")


#: [percentage points of peak torque] the live kernel path may add to the replay's error; the
#: same allowance as the virtual-bus live test (tests/daemon/test_end_to_end.py, ADDED["live"])
ADDED_PCT = 2.0


def test_realtime_on_vcan_adds_little_to_the_replay(braking: Braking) -> None:
    """The kernel path (real time, real sockets, the live loop) adds little error of its own:
    the recorded estimates are about as close to the truth as the replay of the same traffic.

    Both in the consumer's view: the estimate frames at their kernel times.
    """
    require_realtime(braking)
    v, r = braking.vcan, braking.replay
    assert v.n_established >= 0.9 * r.n_established, braking.figures
    for w, (vw, rw) in zip(("FL", "FR", "RL", "RR"), zip(v.wheels, r.wheels, strict=True),
                           strict=True):
        assert vw.torque_pct <= rw.torque_pct + ADDED_PCT, f"{w}: {braking.figures}"
    assert abs(braking.speed_mae - braking.speed_mae_replay) < 0.03, braking.figures


# --------------------------------------------------------------------------- faults


COUNTERS = ("DlcErrorCount", "RangeErrorCount", "ErrorFrameCount", "UnknownIdCount",
            "E2EErrorCount")


def counters(db, frames: list[Frame]) -> dict[str, int]:
    page = latest(db, frames, "ObserverStatus", StatusPage=1)
    return {k: int(page[k]) for k in COUNTERS}


def cansend(frame: str, times: int = 1) -> None:
    for _ in range(times):
        subprocess.run(["cansend", CHANNEL, frame], check=True, timeout=10)


def test_bad_and_foreign_frames_are_counted_not_fatal(session: Session, db) -> None:
    expected = {"DlcErrorCount": 5, "E2EErrorCount": 5, "ErrorFrameCount": 3}
    feeder = Feeder()
    try:
        time.sleep(1.0)
        # the burst goes out with the feeder paused: under TCG a starved daemon's socket buffer
        # could otherwise overflow and the kernel drop frames before they are counted
        feeder.pause()
        time.sleep(0.3)
        before = counters(db, session.candump.frames())
        t_bad = time.time()
        cansend("100#0102", 5)                      # WheelSpeeds with DLC 2: wrong length
        cansend("100#00F0FFFFFFFFFFFF", 5)          # WheelSpeeds all "not available", no CRC
        cansend("20000004#0000000000000000", 3)     # error frames (CAN_ERR_FLAG | CAN_ERR_CRTL)
        cansend("123#DEADBEEF", 3)                  # foreign IDs, standard and extended
        cansend("1ABCDEF0#0011223344556677", 3)
        deadline = time.monotonic() + 10.0          # status pages come every 100 ms
        while True:
            time.sleep(0.5)
            after = counters(db, session.candump.frames(since=t_bad))
            delta = {k: (after[k] - before[k]) % 256 for k in COUNTERS}
            if all(delta[k] >= v for k, v in expected.items()) or time.monotonic() > deadline:
                break
        feeder.resume()
        time.sleep(1.5)
        assert session.daemon.alive(), session.daemon.log()
        frames = session.candump.frames(since=t_bad)
    finally:
        feeder.stop()
    recent = [d for t, d in decode(db, frames, "VehicleSpeedEstimate")]
    record_figures("bad frames on vcan0", {"counter_deltas": delta, "feeder_sent": feeder.sent})
    for k, v in expected.items():
        assert delta[k] == v, f"{k}: {delta[k]} counted, {v} sent ({delta})"
    # foreign IDs never reach the daemon (kernel receive filters): they are neither counted nor
    # harmful; the inputs that follow are taken again
    assert recent and all(d["SpeedValid"] for d in recent[-10:]), "estimates not valid at the end"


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


# --------------------------------------------------------------------------- flood

#: The flood beside the injector's nominal braking: cangen processes, each ``-g GAP -c BURST``
#: (BURST frames every GAP ms, the guest's clock), for the injector's real-time part: 20 k
#: frames/s, of which the kernel's receive filters keep the foreign 18 k from the daemon and
#: 2 k reach it on an input ID (each costs the daemon a receive, a decode and a CRC: ~35-65 us
#: on the loaded host, several times that in the guest, whose one CPU also runs the injector,
#: candump and cangen)
FLOOD_GAP_MS = 1.0
FLOOD_BURSTS = {"foreign standard": 9, "foreign extended": 9, "input": 2}
#: [s] the flood's length: the nominal-braking scenario's real-time part
FLOOD_S = 7.0
#: [kB] how much the daemon's RSS may grow during the flood. A receive queue or a log that
#: grew with the flood would hold every frame: 70 000 input frames of at least ~300 bytes
#: each as python-can Messages, >= 20 MB; the daemon's own working set moves by a few pages
RSS_GROWTH_KB = 2048
#: ObserverStatus page 3's 16-bit counters (codec.COUNTERS16: the CounterId value table)
COUNTER_IDS = {"unknown_ids": 1, "dlc_errors": 2, "range_errors": 3, "e2e_errors": 4,
               "rx_overflows": 27, "e2e_sequence": 28}


def reported_after(db, frames: list[Frame], index: int, t: float) -> bool:
    """Has page 3 carried counter ``index`` at or after ``t``?"""
    return any(ft >= t and d["StatusPage"] == 3 and index in (d["CounterIdA"], d["CounterIdB"])
               for ft, d in decode(db, frames, "ObserverStatus"))


def counter16(db, frames: list[Frame], index: int) -> int:
    """The latest value of page 3's 16-bit counter ``index`` in ``frames``."""
    value = None
    for _, d in decode(db, frames, "ObserverStatus"):
        if d["StatusPage"] != 3:
            continue
        for side in ("A", "B"):
            if d[f"CounterId{side}"] == index:
                value = int(d[f"CounterValue{side}"])
    assert value is not None, f"no ObserverStatus page 3 with counter {index} recorded"
    return value


def rss_kb(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise AssertionError(f"no VmRSS in /proc/{pid}/status")


def tx_packets() -> int:
    """Frames sent on vcan0 so far (every sender's, the daemon's too)."""
    return int(Path(f"/sys/class/net/{CHANNEL}/statistics/tx_packets").read_text())


def flood_payload() -> str:
    """A WheelSpeeds frame as the sender's (its ID, length, counter, plausible speeds) with its
    E2E CRC inverted: valid-looking, and certainly not the sender's (a CRC failure each)."""
    from torque_observer.codec import InputEncoder

    data = bytearray(InputEncoder().wheel_speeds([60.0, 60.0, 60.0, 60.0]).data)
    data[0] ^= 0xFF
    return data.hex().upper()


def test_flood_keeps_the_rate_with_flat_memory_and_every_frame_counted(
    session: Session, db,
) -> None:
    """Issue 11: foreign IDs and valid-looking input frames flood vcan0 beside the injector's
    nominal braking; the daemon keeps its rate, its memory stays flat, and every flood frame is
    accounted for: foreign ones never reach it (kernel filters: UnknownIdCount unchanged),
    input-ID ones are each one E2E error (ObserverStatus page 3's 16-bit counter)."""
    from .vcanlib import Candump

    workdir = session.workdir
    rec = Candump(workdir / "flood.log", filters="101:7FF,202:7FF,203:7FF")
    pid = session.daemon.proc.pid
    counts = {k: round(FLOOD_S * 1000.0 / FLOOD_GAP_MS) * b for k, b in FLOOD_BURSTS.items()}
    args = {"foreign standard": ["-I", "123", "-L", "8", "-D", "r"],
            "foreign extended": ["-e", "-I", "1ABCDEF0", "-L", "8", "-D", "r"],
            "input": ["-I", "100", "-L", "8", "-D", flood_payload()]}
    inj = subprocess.Popen(
        [*torque_observer_cmd(), "inject", "--scenario", SCENARIO, "-i", "socketcan",
         "-c", CHANNEL], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        cwd=workdir)
    floods: dict[str, subprocess.Popen] = {}
    took: dict[str, float] = {}
    rss: list[tuple[float, int]] = []
    try:
        def injecting() -> bool:  # a WheelLoads frame recorded (cheap: no parsing)
            return f" {CHANNEL} 101#" in rec.path.read_text()

        deadline = time.monotonic() + 300.0  # the injector simulates first (40-70 s in TCG)
        while not injecting() and time.monotonic() < deadline and inj.poll() is None:
            time.sleep(0.5)
        assert injecting(), f"the injector never sent:\n{inj.communicate()[0]}"
        time.sleep(0.5)  # the daemon valid on the injector's frames
        # the counters' baseline is their latest page-3 report before the flood, which comes
        # every 1.5 s: it must postdate the injector's start, whose first frame may be
        # refused once (a new sender starting on the counter the last one stood on is a
        # repeated counter: one E2E error per input), not the flood's
        settled = time.time()
        deadline = time.monotonic() + 10.0
        while not all(reported_after(db, since, i, settled)
                      for since in [rec.frames(settled)] for i in COUNTER_IDS.values()):
            assert time.monotonic() < deadline, "no ObserverStatus page 3 after the start"
            time.sleep(0.2)
        # the session's recorder would spend the guest's one CPU on 20 k lines/s: paused (its
        # socket drops what it cannot queue), resumed after; nothing after this test reads it
        session.candump.proc.send_signal(signal.SIGSTOP)
        rss.append((time.time(), rss_kb(pid)))
        tx0 = tx_packets()
        t_flood = time.time()
        started = time.monotonic()
        for name, extra in args.items():
            floods[name] = subprocess.Popen(
                ["cangen", CHANNEL, "-g", f"{FLOOD_GAP_MS:g}", "-c", str(FLOOD_BURSTS[name]),
                 "-n", str(counts[name]), "-p", "10", *extra],
                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        while any(p.poll() is None for p in floods.values()):
            rss.append((time.time(), rss_kb(pid)))
            for name, p in floods.items():
                if p.poll() is not None and name not in took:
                    took[name] = time.monotonic() - started
            time.sleep(0.1)
        for name in floods:
            took.setdefault(name, time.monotonic() - started)
        t_end = time.time()
        on_bus = tx_packets() - tx0
        out, _ = inj.communicate(timeout=120)
        assert inj.returncode == 0, f"inject exited {inj.returncode}:\n{out}"
        time.sleep(2.0)  # page 3 carries all its counters in 1.5 s
        rss.append((time.time(), rss_kb(pid)))
        assert session.daemon.alive(), session.daemon.log()
    finally:
        session.candump.proc.send_signal(signal.SIGCONT)
        for p in [*floods.values(), inj]:
            if p.poll() is None:
                p.kill()
                p.wait()
        rec.stop()
    frames = rec.frames()
    for name, p in floods.items():
        assert p.returncode == 0, f"cangen {name} exited {p.returncode}: {p.stderr.read()}"
    before = [f for f in frames if f.t < t_flood]
    deltas = {k: (counter16(db, frames, i) - counter16(db, before, i)) % 65536
              for k, i in COUNTER_IDS.items()}
    speed_id = db.get_message_by_name("VehicleSpeedEstimate").frame_id
    during = [f for f in frames if f.can_id == speed_id and t_flood <= f.t <= t_end]
    valid = [d for t, d in decode(db, during, "VehicleSpeedEstimate")]
    base = rss[0][1]
    figures = {
        "sent": counts, "cangen_s": {k: round(v, 2) for k, v in took.items()},
        "rate_fps": {k: round(counts[k] / took[k]) for k in counts},
        "total_fps": round(sum(counts.values()) / max(took.values())),
        "estimate_frames_per_s": round(len(during) / (t_end - t_flood), 1),
        "valid_share": round(sum(d["SpeedValid"] for d in valid) / max(1, len(valid)), 3),
        "counter_deltas": deltas, "vcan0_tx_packets": on_bus,
        "rss_kb": {"before": base, "max": max(r for _, r in rss), "after": rss[-1][1]},
        "inject": out.strip().splitlines()[-1:],
    }
    record_figures("flood on vcan0", figures)
    assert figures["estimate_frames_per_s"] >= RATE_SHARE * 100.0, figures
    assert max(r for _, r in rss) - base <= RSS_GROWTH_KB, figures
    assert on_bus >= sum(counts.values()), figures  # the flood was on the bus
    # exact accounting presupposes that the kernel delivered every frame to the daemon: one it
    # dropped from the full receive queue is a WheelSpeeds frame missing (the next real one
    # jumps its alive counter) or a flood frame never seen; counted by the daemon itself
    if deltas["rx_overflows"]:
        pytest.fail(f"PRECONDITION not met, so this is not a counting result: the kernel "
                    f"dropped {deltas['rx_overflows']} frames from the daemon's full receive "
                    f"queue ({figures})", pytrace=False)
    # the flood's frames fail the CRC (their counter is never judged: the CRC comes first);
    # the injector's own frames may only ever fail their alive counter
    crc = deltas["e2e_errors"] - deltas["e2e_sequence"]
    assert crc == counts["input"], figures
    assert deltas["e2e_sequence"] == 0, (
        f"the injector's own frames broke their alive counter {deltas['e2e_sequence']} times "
        f"during the flood ({figures})")
    assert deltas["unknown_ids"] == deltas["dlc_errors"] == deltas["range_errors"] == 0, figures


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
