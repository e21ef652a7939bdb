"""The accelerometer aiding, the friction adaptation and the confidence, against the simulator.

Every figure here is the independent simulator's truth against the estimates of the daemon's
replay path (``evaluate.run_scenario``), the observer not told about the road. The car's
configuration is the simulated car's (calibrated law, the evaluation's tuning); the overlays are
the ones docs/results.md uses (docs/results/config/accelerometer.yaml, friction.yaml).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

from torque_observer.config import parse_config, read_yaml
from torque_observer.evaluate import compute_metrics, run_scenario
from torque_observer.merge import merge
from torque_observer.model import G

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[1]
CAR = REPO / "config" / "simulated-car.yaml"
OVERLAYS = REPO / "docs" / "results" / "config"


@cache
def run(scenario: str, *overlays: str):
    tree = read_yaml(CAR)
    for name in overlays:
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    r = run_scenario(scenario, parse_config(tree, str(CAR)))
    return r, compute_metrics(r)


def pct(m) -> list[float]:
    return [w.torque_pct for w in m.wheels]


@pytest.mark.parametrize("scenario", ["uphill-stop", "downhill-stop"])
def test_the_accelerometer_gives_the_grade_the_wheels_cannot(scenario):
    """8 % up or down: without the accelerometer the unseen grade force lands in the torques
    (17-19 % of peak); with it the grade is estimated while the wheels give a speed reference
    and held through the stop."""
    _, plain = run(scenario)
    _, aided = run(scenario, "accelerometer")
    assert max(pct(plain)) > 8.0  # the case is a real one
    assert max(pct(aided)) < 5.0 and max(pct(aided)) < 0.3 * max(pct(plain))


def test_speed_holds_through_the_icy_lock_with_the_accelerometer():
    """The wheels lock for 1.5 s on ice: without ax the speed is lost (2.7 m/s off); the
    accelerometer carries it through (issue target 0.3 m/s)."""
    _, plain = run("icy-road")
    _, aided = run("icy-road", "accelerometer")
    assert plain.speed_max > 1.0
    assert aided.speed_max <= 0.3


def test_nominal_braking_is_no_worse_with_the_accelerometer():
    _, plain = run("nominal-braking")
    _, aided = run("nominal-braking", "accelerometer")
    for a, b in zip(pct(aided), pct(plain), strict=True):
        assert a <= b + 0.05


def test_nominal_braking_misses_its_target_by_the_tone_wheel_alone():
    """Issue 12's nominal target (<= 0.5 % of peak every wheel, speed <= 0.03 m/s) with the
    accelerometer: the calibrated law and the aiding meet it when the wheel speeds are exact
    (the DBC's 0.03 rad/s steps only); the 48-tooth wheel's pitch error, edge timing and lag
    are what put the front at ~0.8 % and the speed at 0.06 m/s (docs/design.md s.6)."""
    tree = merge(read_yaml(CAR), read_yaml(OVERLAYS / "accelerometer.yaml"))
    cfg = parse_config(tree, str(CAR))
    ideal = compute_metrics(run_scenario(
        "nominal-braking", cfg, overrides={"sensors": {"wheel_speed": {"enabled": False}}}))
    _, real = run("nominal-braking", "accelerometer")
    assert max(pct(ideal)) <= 0.5 and ideal.speed_max <= 0.03, (pct(ideal), ideal.speed_max)
    # the same observer with the tone wheel: the front's error more than doubles
    assert max(pct(real)[:2]) > 2.0 * max(pct(ideal)[:2]) and real.speed_max > ideal.speed_max


def test_worn_front_tyres_are_learnt_in_traction_and_kept_for_the_stop():
    """Worn front tyres (70 % friction, truth only): the driven axle's scale is learnt from the
    speed loop's bias while the rear rolls free, and carries the stop that follows."""
    _, plain = run("worn-front-drive")
    _, adapted = run("worn-front-drive", "friction")
    assert max(pct(plain)) > 8.0
    assert max(pct(adapted)) <= 3.0
    assert adapted.friction_end[0] == pytest.approx(0.7, rel=0.1)
    assert adapted.friction_end[1] == 1.0  # the undriven rear is never observable alone


def test_the_mismatch_flag_rises_within_a_second_of_traction_on_worn_tyres():
    """No accelerometer, no adaptation: the bias the loop needs says the law is off; on the
    same drive with the right law the flag stays down."""
    r, _ = run("worn-front-drive")
    traction = 1.55  # the scenario's first throttle step
    flagged = r.t[r.mismatch & r.valid & (r.t >= traction)]
    assert flagged.size and flagged[0] - traction < 1.0
    _, right = run("nominal-braking")
    assert right.mismatch_pct < 5.0


@pytest.mark.parametrize("scenario", ["nominal-braking", "brake-release", "worn-front-drive"])
def test_the_uncertainty_is_honest(scenario):
    """The true error exceeds 2 sigma in at most 5 % of the scored samples, and sigma is not
    over-stated beyond 3x the RMS error where the law is right (front axle)."""
    _, m = run(scenario, "friction")
    assert max(m.beyond_2sigma) <= 5.0, m.beyond_2sigma
    assert m.sigma_ratio[0] <= 3.0, m.sigma_ratio


def test_the_witness_holds_its_evidence_through_a_stop_on_worn_tyres():
    """Worn front tyres, braking only: the brake split is an unknown input, so which axle is
    off is not observable, but at the brake's onset the accelerometer shows the law's forces
    missing the total. Held until the next reference, that evidence keeps sigma over the error
    for the whole stop, while the integrated speed's drift would hide it after a second."""
    _, m = run("worn-front-tires", "accelerometer")
    assert max(pct(m)) > 8.0  # the law is badly off here
    assert max(m.beyond_2sigma) <= 5.0, m.beyond_2sigma
    assert m.mismatch_pct > 50.0
    _, right = run("nominal-braking", "accelerometer")
    assert right.mismatch_pct < 5.0 and max(right.sigma_ratio) <= 3.0


def _caps(scenario: str, *overlays: str):
    """The observer's friction ceiling at every sample of ``scenario`` (the replay's own
    samples fed to an observer of the same configuration), with the sample times, and the
    truth."""
    from torque_observer.inject import generate
    from torque_observer.observer import Observer
    from torque_observer.replay import run_replay
    from torque_observer.sim import load_scenario

    tree = read_yaml(CAR)
    for name in overlays:
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    cfg = parse_config(tree, str(CAR))
    traffic = generate(load_scenario(scenario))
    samples: list = []
    run_replay(cfg, traffic.messages, lambda _: None, on_sample=samples.append)
    obs = Observer(cfg)
    t, cap = [], []
    for s in samples:
        obs.update(s.t, s.omega, s.load, s.brake, s.ax)
        aid = obs.state.aid
        t.append(s.t)
        cap.append(float("inf") if aid is None else aid.cap)
    return np.array(t), np.array(cap), traffic.truth


def test_an_icy_lock_puts_the_truths_friction_peak_on_the_law():
    """All four wheels lock at a light deceleration the dry law says cannot lock one: the
    ceiling it learns is the road's sliding friction in the truth (|sum Fx| / sum Fz while the
    wheels slide), the torques through the lock get better and the speed stays within 0.3 m/s.
    """
    t, cap, truth = _caps("icy-road", "accelerometer", "friction")
    tt = truth["time"]
    wheels = ("FL", "FR", "RL", "RR")
    fx = sum(np.asarray(truth[f"force_{w}"], dtype=float) for w in wheels)
    fz = sum(np.asarray(truth[f"load_{w}"], dtype=float) for w in wheels)
    sliding = (tt > 5.5) & (tt < 6.5)  # the scenario's pedal step locks every wheel
    mu_true = float(np.mean(np.abs(fx[sliding]) / fz[sliding]))
    assert np.isinf(cap[t < 5.0]).all()  # light braking before the lock says nothing
    learnt = cap[(t > 5.5) & (t < 6.5)]
    assert np.isfinite(learnt).all()
    assert float(np.median(learnt)) == pytest.approx(mu_true, rel=0.25)
    _, before = run("icy-road", "accelerometer", "friction", "no-lock")
    _, after = run("icy-road", "accelerometer", "friction")
    for a, b in zip(pct(after), pct(before), strict=True):
        assert a < 0.8 * b
    assert after.speed_max <= 0.3


@pytest.mark.parametrize("scenario", ["nominal-braking", "wet-mixed-drive"])
def test_no_ceiling_where_no_wheel_locks(scenario):
    """Where no wheel slides, the ceiling is never set and the estimates are those without it."""
    _, cap, _ = _caps(scenario, "accelerometer", "friction")
    assert np.isinf(cap).all()
    _, without = run(scenario, "accelerometer", "friction", "no-lock")
    _, with_lock = run(scenario, "accelerometer", "friction")
    assert pct(with_lock) == pct(without)


def _grades(scenario: str, *overlays: str):
    """The grade term the chassis row takes (``Estimate.grade``) at every sample of
    ``scenario`` and the truth's ``g sin(grade)`` there: the scenario's grade profile over the
    distance the simulated car travelled."""
    from torque_observer.inject import generate
    from torque_observer.observer import Observer
    from torque_observer.replay import run_replay
    from torque_observer.sim import load_scenario

    tree = read_yaml(CAR)
    for name in overlays:
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    cfg = parse_config(tree, str(CAR))
    sc = load_scenario(scenario)
    traffic = generate(sc)
    samples: list = []
    run_replay(cfg, traffic.messages, lambda _: None, on_sample=samples.append)
    obs = Observer(cfg)
    t = np.array([s.t for s in samples])
    est = np.array([obs.update(s.t, s.omega, s.load, s.brake, s.ax).grade for s in samples])
    tt = np.asarray(traffic.truth["time"])
    vx = np.asarray(traffic.truth["vx"])
    x = np.concatenate(([0.0], np.cumsum(0.5 * (vx[1:] + vx[:-1]) * np.diff(tt))))
    prof = np.asarray(sc.vehicle.grade)
    rise = np.interp(np.interp(t, tt, x), prof[:, 0], prof[:, 1])
    return t, est, G * np.sin(np.arctan(rise)), np.interp(t, tt, x)


def test_a_rise_after_a_flat_start_is_grade():
    """The wet mixed drive starts on the flat and climbs 3 % from 60 m on (uncalibrated
    offset, 0.03-0.05 m/s^2 in this seed): the start's sum is offset, the rise's change of it
    grade, less the 0.05 m/s^2 ``grade_band``. (Taking the sum beyond the offset's 0.3 m/s^2
    band, as the filter did before it had the offset as a state, gave 0.03 of the rise's
    0.29.)"""
    t, est, truth, x = _grades("wet-mixed-drive", "accelerometer")
    flat = (t > 1.0) & (x < 60.0)
    assert flat.sum() > 50 and np.abs(est[flat]).max() < 0.05
    top = (x > 140.0) & (x < 200.0) & (t < 11.5)  # on the 3 %, before the last stop
    assert top.sum() > 50
    err = np.abs(est[top] - truth[top])
    # (the traction phase at 9-10.5 s moves the sum by up to 0.1 more: the pitch's transient)
    assert np.median(err) < 0.1 and np.percentile(err, 90) < 0.15, np.percentile(err, [50, 90])
