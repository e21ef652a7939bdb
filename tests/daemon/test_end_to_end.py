"""The injector's nominal braking through the daemon, live on a virtual bus and replayed.

Figures: :mod:`torque_observer.metrics` (the definitions evaluate, the demo and docs/results.md
use): speed error over the scored (valid, non-degraded) ticks; torque mean absolute error per
wheel over the established ticks (outside the torque transients), as a share of that wheel's peak.

Three paths are compared: *ideal* (the observer fed directly with the sensors' unquantised
samples at their exact sample times: what the observer/simulator pair can do), *replay* (the
injector's frames through the daemon's Core on the log clock) and *live* (real-time injector
thread and the daemon's Runtime on one virtual bus, timestamps from the bus). The daemon must add
little to the ideal figure (:data:`ADDED`); the issue's 1 % absolute target depends on the
observer and its tyre law: it is asserted with the simulated car's calibrated configuration, and
expected to fail with the seed's dry-asphalt Burckhardt law against the simulator's Magic Formula
tyres.
"""

from __future__ import annotations

import can
import numpy as np
import pytest

from torque_observer import Observer
from torque_observer.cli import main
from torque_observer.codec import Published, decode_estimates, resolve
from torque_observer.live import run_live, tick_rows
from torque_observer.metrics import Accuracy, accuracy
from torque_observer.replay import run_replay
from torque_observer.runtime import Core

from .helpers import config, on_time

pytestmark = pytest.mark.slow
WHEELS = ("FL", "FR", "RL", "RR")


@pytest.fixture(scope="module")
def traffic():
    from torque_observer.inject import generate
    from torque_observer.sim import load_scenario

    return generate(load_scenario("nominal-braking"))


@pytest.fixture(scope="module")
def ideal(cfg, traffic):
    s = traffic.samples
    ws, wl, bs = s["WheelSpeeds"], s["WheelLoads"], s["BrakeStatus"]
    obs = Observer(cfg)
    ticks = []
    for k, t in enumerate(ws["sample_time"]):
        j = max(0, int(np.searchsorted(wl["sample_time"], t, side="right")) - 1)
        b = max(0, int(np.searchsorted(bs["sample_time"], t, side="right")) - 1)
        e = obs.update(t, [ws[f"WheelSpeed_{w}"][k] for w in WHEELS],
                       [wl[f"WheelLoad_{w}"][j] for w in WHEELS],
                       bool(bs["BrakePedalActive"][b] > 0.5))
        ticks.append((float(t), Published(t, True, e.degraded, e.reset, e.speed, e.torque,
                                          e.force)))
    return accuracy(tick_rows(ticks), traffic.truth)


def replay_figures(cfg, db, traffic):
    """The traffic through the daemon's replay path; errors of the decoded estimate frames."""
    out: list[can.Message] = []
    run_replay(cfg, traffic.messages, out.append)
    return accuracy(decode_estimates(db, out), traffic.truth)


def live_figures(cfg, traffic, channel):
    """The traffic in real time through the daemon on a virtual bus: the run and its errors."""
    run = run_live(cfg, traffic, channel=channel)
    return run, accuracy(tick_rows(run.ticks), traffic.truth)


@pytest.fixture(scope="module")
def replayed(cfg, db, traffic):
    return replay_figures(cfg, db, traffic)


@pytest.fixture(scope="module")
def live(cfg, traffic):
    return live_figures(cfg, traffic, "to-test-e2e-live")


def report(name: str, e: Accuracy) -> str:
    return f"{name}: speed {e.speed_mae:.3f} m/s, " + ", ".join(
        f"{w} {wa.torque_pct:.2f} %" for w, wa in zip(WHEELS, e.wheels, strict=True)) + (
        f", coverage {e.coverage:.3f}")


def test_live_speed_within_0_1_m_s(cfg, live, replayed, traffic):
    run, e = live
    on_time(run, cfg, traffic, report("live", e))
    assert e.coverage > replayed.coverage - 0.05, report("live", e)
    assert e.speed_mae < 0.1, report("live", e)


#: What the daemon may add to the ideal observer's torque error, in % of the wheel's peak. Live
#: runs get 2: their timestamps are the virtual bus's send times from a Python injector thread,
#: late by ~1.5 ms on average (jittery) when this 2-core machine is loaded.
ADDED = {"replay": 1.0, "live": 2.0}


@pytest.mark.parametrize("path", ["live", "replay"])
def test_daemon_adds_little_to_the_observers_own_error(path, cfg, traffic, live, replayed,
                                                       ideal):
    e = live[1] if path == "live" else replayed
    if path == "live":
        on_time(live[0], cfg, traffic, report(path, e))
    for w, wa, wi in zip(WHEELS, e.wheels, ideal.wheels, strict=True):
        assert wa.torque_pct <= wi.torque_pct + ADDED[path], (
            w + ": " + report(path, e) + " vs " + report("ideal", ideal))
    assert abs(e.speed_mae - ideal.speed_mae) < 0.03


def test_replay_gives_the_live_figures(cfg, traffic, live, replayed):
    run, e = live
    on_time(run, cfg, traffic, report("live", e))
    for wl, wr in zip(e.wheels, replayed.wheels, strict=True):
        assert abs(wl.torque_pct - wr.torque_pct) < ADDED["live"], report("live", e)
    assert abs(e.speed_mae - replayed.speed_mae) < 0.03


def test_replay_of_the_injectors_log_file_same_figures_byte_identical(tmp_path, db, traffic,
                                                                      replayed):
    from torque_observer.inject import write_log

    src = tmp_path / "nominal.log"
    write_log(traffic, src)
    outs = []
    for i in range(2):
        out = tmp_path / f"est{i}.log"
        assert main(["replay", str(src), "-o", str(out), "--no-progress"]) == 0
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
    rows = decode_estimates(db, list(can.LogReader(str(tmp_path / "est0.log"))))
    e = accuracy(rows, traffic.truth)
    assert e.speed_mae == pytest.approx(replayed.speed_mae, abs=0.02)
    for w, wa, wr in zip(WHEELS, e.wheels, replayed.wheels, strict=True):
        assert wa.torque_pct == pytest.approx(wr.torque_pct, abs=0.02), w


@pytest.fixture(scope="module")
def calibrated():
    """config/simulated-car.yaml: the default car with the tyre law calibrated on *another*
    scenario (brake-release, the seed's own workflow) and the evaluation tuning (theta 100,
    output smoother)."""
    from torque_observer.config import DEFAULT_CONFIG, load_config

    return load_config(DEFAULT_CONFIG.parent / "simulated-car.yaml")


@pytest.fixture(scope="module")
def replayed_calibrated(calibrated, db, traffic):
    return replay_figures(calibrated, db, traffic)


@pytest.fixture(scope="module")
def live_calibrated(calibrated, traffic):
    return live_figures(calibrated, traffic, "to-test-e2e-live-calibrated")


@pytest.mark.parametrize("path", ["replay", "live"])
def test_issue_target_torque_within_1_percent_of_peak_and_speed_0_1(
        path, calibrated, traffic, replayed_calibrated, live_calibrated):
    """The issue's figures with the calibrated car: every wheel's torque MAE once braking is
    established <= 1 % of its peak, speed MAE <= 0.1 m/s, decoded from the output frames."""
    e = live_calibrated[1] if path == "live" else replayed_calibrated
    if path == "live":
        on_time(live_calibrated[0], calibrated, traffic, report(path, e))
    assert e.worst_torque_pct <= 1.0, report(path, e)
    assert e.speed_mae <= 0.1 and e.speed_max <= 0.1, report(path, e)


@pytest.mark.xfail(reason="observer/simulator pair: the default Burckhardt dry-asphalt law vs the "
                   "simulator's Magic Formula tyres biases the torques by several % of peak, in "
                   "the ideal path too; calibration (above) removes it; see docs/daemon.md",
                   strict=True)
def test_uncalibrated_default_torque_within_1_percent_of_peak(replayed):
    """Strict: the replay is deterministic, so a pass means the known bias is gone (then this
    test becomes a plain one)."""
    assert replayed.worst_torque_pct <= 1.0, report("replay", replayed)


def test_demo_ends_by_itself_and_prints_estimates_beside_truth(capsys):
    assert main(["demo", "--speed", "5", "--every", "1"]) == 0
    out = capsys.readouterr().out
    lines = [ln for ln in out.splitlines() if ln.strip()[:1].isdigit()]
    assert len(lines) >= 7
    assert "summary" in out and "speed error" in out and "torque RR" in out


def test_print_figures(live, replayed, ideal, replayed_calibrated, live_calibrated):
    """``pytest -s -k print_figures tests/daemon`` shows the figures docs/daemon.md quotes."""
    run, e = live
    for name, fig in (("ideal", ideal), ("replay", replayed), ("live", e),
                      ("calibrated replay", replayed_calibrated),
                      ("calibrated live", live_calibrated[1])):
        print("\n" + report(name, fig) + f", speed max {fig.speed_max:.3f} m/s")
    print(f"live: {len(run.ticks)} ticks, {run.overruns} overruns, injector late frames "
          f"{run.injector.late}, mean send error {run.injector.mean_error * 1e3:.3f} ms")
    assert e.n_established > 100


def test_injector_frames_pass_input_e2e_checks(db, traffic):
    """The injector's WheelLoads/BrakeStatus CRCs and counters agree with the daemon's check."""
    cfg = config(inputs={"wheel_loads": {"e2e": True}, "brake": {"e2e": True}})
    core = Core(cfg, resolve(cfg))
    for m in traffic.messages:
        core.on_frame(m, m.timestamp)
    assert core.loads.accepted > 700 and core.brake is not None and core.brake.accepted > 350
    assert core.stats.e2e_errors == 0



def test_a_late_injector_thread_does_not_shift_the_live_scores(calibrated, traffic,
                                                               monkeypatch):
    """The injector thread starting 30 ms late (a loaded machine) must not move the scenario
    clock against the frames: the schedule is run_live's, so its first frames go out late and
    are counted, and the scores stay those of an on-time run. Timed from the thread's own start,
    every frame would be 30 ms behind the scenario clock: ~0.2 m/s of speed in the stop."""
    import time

    import torque_observer.inject as inject

    real = inject.send_realtime

    def late(*args, **kwargs):
        time.sleep(0.03)
        return real(*args, **kwargs)

    monkeypatch.setattr(inject, "send_realtime", late)
    run, e = live_figures(calibrated, traffic, "to-test-e2e-late-start")
    assert run.injector.late >= 5  # the first 30 ms of frames, sent at once
    assert e.speed_mae < 0.03, report("live, injector 30 ms late", e)
