"""The accelerometer aiding, the friction adaptation and the confidence, against the simulator.

Every figure here is the independent simulator's truth against the estimates of the daemon's
replay path (``evaluate.run_scenario``), the observer not told about the road. The car's
configuration is the simulated car's (calibrated law, the evaluation's tuning); the overlays are
the ones docs/results.md uses (docs/results/config/accelerometer.yaml, friction.yaml).
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from scenario_runs import CAR, OVERLAYS, car, pct, run
from torque_observer.config import parse_config, read_yaml
from torque_observer.evaluate import compute_metrics, run_scenario
from torque_observer.merge import merge
from torque_observer.model import G

pytestmark = pytest.mark.slow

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


def _lag_car(scale: tuple[float, float] = (1.0, 1.0)):
    """The car with the law calibrated with the wheel-speed timing, the accelerometer and that
    timing (docs/results.md, "The wheel speeds' lag"); each axle's law (c1, c3) times
    ``scale``."""
    tree = read_yaml(CAR)
    for name in ("calibrated-lag", "accelerometer", "wheel-speed-lag"):
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    for axle, k in zip(("front", "rear"), scale, strict=True):
        law = tree["tire"][axle]
        law["c1"], law["c3"] = float(law["c1"]) * k, float(law["c3"]) * k
    return parse_config(tree, str(CAR))


def _law_over_truth(r, cfg) -> tuple[float, float]:
    """The law's force over the truth's at the true speed and wheel speeds, per axle, in
    sustained braking (1.6-3.5 s)."""
    from torque_observer.model import friction, rolling_radius

    m = cfg.observer_params().vehicle
    tt, vx = r.truth["time"], r.truth["vx"]
    k = (tt >= 1.6) & (tt < 3.5)
    law, true = np.zeros((int(k.sum()), 4)), np.zeros((int(k.sum()), 4))
    for i, w in enumerate(("FL", "FR", "RL", "RR")):
        fz = r.truth[f"load_{w}"][k]
        rr = np.array([rolling_radius(m.r0, f, m.kz, m.rr_factor) for f in fz])
        slip = (r.truth[f"omega_{w}"][k] * rr - vx[k]) / vx[k]
        law[:, i] = [friction(x, m.c1[i], m.c2[i], m.c3[i]) * f
                     for x, f in zip(slip, fz, strict=True)]
        true[:, i] = r.truth[f"force_{w}"][k]
    return (float(np.mean(law[:, :2].sum(1) / true[:, :2].sum(1))),
            float(np.mean(law[:, 2:].sum(1) / true[:, 2:].sum(1))))


def test_nominal_braking_front_error_is_the_readings_not_the_laws_scale():
    """What keeps the front above issue 12's 0.5 % with the timing (0.76 0.80 %) is not a bias
    calibration could take: with each phase's mean error taken away (free rolling, onset,
    sustained, 13-7 m/s, below 7 m/s) the front's MAE would still be 0.70 0.77 %, and the law's
    own scale error at the true speed (~1 % low on the front), taken out of each axle's law,
    leaves the front's MAE where it was (the chassis row's speed had absorbed it).
    docs/results.md, "Nominal braking: the front's error is the readings', not the law's"."""
    from torque_observer.metrics import established_mask, truth_torque

    cfg = _lag_car()
    r = run_scenario("nominal-braking", cfg)
    e = r.torque - r.ref_torque
    peak = np.abs(truth_torque(r.truth)).max(axis=0)
    est = established_mask(r.t, r.valid, r.degraded, r.truth)
    rest = np.zeros(4)  # the absolute error about each phase's mean, summed
    for a, b in ((0.0, 1.0), (1.0, 1.6), (1.6, 3.5), (3.5, 4.5), (4.5, 99.0)):
        m = est & (r.t >= a) & (r.t < b)
        if m.any():
            rest += np.abs(e[m] - e[m].mean(axis=0)).sum(axis=0)
    mae = np.abs(e[est]).sum(axis=0)
    assert np.all(100.0 * mae[:2] / est.sum() / peak[:2] > 0.6)  # the case is a real one
    assert np.all(rest[:2] > 0.85 * mae[:2]), rest / mae
    front, rear = _law_over_truth(r, cfg)
    assert front < 0.995  # the law's scale error is there
    scaled = compute_metrics(run_scenario("nominal-braking", _lag_car((1 / front, 1 / rear))))
    before = pct(compute_metrics(r))
    for w in (0, 1):
        assert abs(pct(scaled)[w] - before[w]) < 0.05, (pct(scaled), before)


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


def _observe(scenario, *overlays: str, fault=None):
    """The replay's own samples of ``scenario`` (a name or a :class:`Scenario`) fed to an
    observer of the same configuration, ``fault(t, ax)`` [s, m/s^2] replacing each
    accelerometer reading when given: the sample times, the estimates, the friction ceiling at
    every sample, and the truth."""
    from torque_observer.inject import generate
    from torque_observer.observer import Observer
    from torque_observer.replay import replay_samples
    from torque_observer.sim import load_scenario

    cfg = car(*overlays)
    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    traffic = generate(sc)
    samples = replay_samples(cfg, traffic.messages)
    obs = Observer(cfg)
    t, est, cap = [], [], []
    for s in samples:
        ax = s.ax if fault is None else fault(s.t, s.ax)
        est.append(obs.update(s.t, s.omega, s.load, s.brake, ax))
        aid = obs.state.aid
        t.append(s.t)
        cap.append(float("inf") if aid is None else aid.cap)
    return np.array(t), est, np.array(cap), traffic.truth


def _caps(scenario: str, *overlays: str):
    """The observer's friction ceiling at every sample of ``scenario``, the sample times, and
    the truth (:func:`_observe`)."""
    t, _, cap, truth = _observe(scenario, *overlays)
    return t, cap, truth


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
    from torque_observer.replay import replay_samples
    from torque_observer.sim import load_scenario

    cfg = car(*overlays)
    sc = load_scenario(scenario)
    traffic = generate(sc)
    samples = replay_samples(cfg, traffic.messages)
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
    grade, confirmed as one once it has lasted (the ``grade_band`` released). (Taking the sum
    beyond the offset's 0.3 m/s^2 band, as the filter did before it had the offset as a
    state, gave 0.03 of the rise's 0.29.)"""
    t, est, truth, x = _grades("wet-mixed-drive", "accelerometer")
    flat = (t > 1.0) & (x < 60.0)
    assert flat.sum() > 50 and np.abs(est[flat]).max() < 0.05
    top = (x > 140.0) & (x < 200.0) & (t < 11.5)  # on the 3 %, before the last stop
    assert top.sum() > 50
    err = np.abs(est[top] - truth[top])
    # (the traction phase at 9-10.5 s moves the sum by up to 0.1 more: the pitch's transient)
    assert np.median(err) < 0.1 and np.percentile(err, 90) < 0.15, np.percentile(err, [50, 90])


def test_the_wet_mixed_drive_meets_its_target_with_the_accelerometer():
    """Issue 12's target: the wet mixed drive with the dry law within 2 % of peak on every
    wheel (the observer not told about the road). Where the error was (docs/results.md, "The
    wet mixed drive in time"): the 3 % rise taken less the band in the free rolling, and the
    rise held through the last stop while the road's ramp ends. The confirmed grade takes the
    first, the held grade less its walk the second; against the truth's grade on the 3 %
    before the last stop the chassis row's reads within 0.08 (median; 0.09 before)."""
    _, m = run("wet-mixed-drive", "accelerometer", "no-lock")
    assert max(pct(m)) <= 2.0, pct(m)
    t, est, truth, x = _grades("wet-mixed-drive", "accelerometer")
    top = (x > 140.0) & (x < 200.0) & (t < 11.5)
    assert np.median(np.abs(est[top] - truth[top])) < 0.08
    stop = t > 12.5  # the last stop, from 0.8 s in: the ramp down ends under the car
    late = stop & (t < 15.0)
    assert np.median(est[late] - truth[late]) < 0.05


#: A stop on dry asphalt at 25 m/s with a pedal step that locks the front wheels (no ABS is
#: modelled): the rears stay below their peak; released after 1.35 s.
DRY_LOCK = {
    "description": "dry asphalt, 25 m/s, a pedal step that locks the fronts, release",
    "duration": 4.0, "seed": 3, "initial_speed": 25.0, "surface": "dry_asphalt",
    "driver": {"type": "script",
               "pedal": [[0, 0], [1.0, 0], [1.15, 330], [2.5, 330], [2.6, 0], [4.0, 0]]},
}


@pytest.mark.parametrize("fault", ["dead", "stuck"])
def test_a_faulty_accelerometer_does_not_set_a_ceiling_in_a_dry_lock(fault):
    """The ceiling's risk: an accelerometer that reads plausibly but wrongly (0, or stuck at its
    cruise value, from before the pedal) during a real lock on a dry road says the force is far
    below the law's, which on ice proves a low friction peak. The loads say otherwise (the
    front axle takes ~17 % more of the load), so no ceiling is learnt, and the front torques in
    the lock stay within the sigma the observer states (against the truth)."""
    from torque_observer.sim import parse_scenario

    sc = parse_scenario(DRY_LOCK, "dry-lock")
    t0 = 0.9
    stuck: list[float] = []

    def bad(t: float, ax: float) -> float:
        if t < t0:
            return ax
        if fault == "dead":
            return 0.0
        if not stuck:
            stuck.append(ax)
        return stuck[0]

    tt, est, cap, truth = _observe(sc, "accelerometer", fault=bad)
    tr = truth["time"]
    k = np.searchsorted(tr, tt).clip(0, len(tr) - 1)
    vx = np.asarray(truth["vx"], dtype=float)[k]
    # the case is real: the fronts slide (truth's slip beyond 15 %), at a true deceleration far
    # beyond what the faulty sensor says
    rr = 0.3  # an approximate rolling radius suffices for "beyond 15 %"
    slip = (np.asarray(truth["omega_FL"], dtype=float)[k] * rr - vx) / vx
    lock = (tt > 1.4) & (tt < 2.5)
    assert (slip[lock] < -0.15).all()
    assert np.asarray(truth["dvx_dt"], dtype=float)[k][lock].max() < -6.0
    assert np.isinf(cap).all()
    true_t = np.column_stack([np.asarray(truth[f"torque_{w}"], dtype=float)[k]
                              for w in ("FL", "FR")])
    torque = np.array([e.torque[:2] for e in est])
    sigma = np.array([e.sigma[0] for e in est])
    used = lock & np.array([not e.degraded for e in est])
    assert used.sum() > 50
    err = np.abs(torque - true_t)[used]
    beyond = float(np.mean(err > 2.0 * sigma[used][:, None]))
    assert beyond <= 0.05, beyond
    assert all(e.mismatch for e, u in zip(est, used, strict=True) if u)


def test_the_dry_lock_with_a_sound_accelerometer_keeps_its_torques():
    """The same dry lock with the accelerometer sound: whatever the ceiling does, the front
    torques in the lock are within 15 % of the truth's (the law over-reads a dry lock, 1.85
    against ~0.8: a ceiling there is the sliding friction, not ice's)."""
    from torque_observer.sim import parse_scenario

    tt, est, _, truth = _observe(parse_scenario(DRY_LOCK, "dry-lock"), "accelerometer")
    tr = truth["time"]
    k = np.searchsorted(tr, tt).clip(0, len(tr) - 1)
    lock = (tt > 1.6) & (tt < 2.5)
    true_fl = np.asarray(truth["torque_FL"], dtype=float)[k][lock]
    est_fl = np.array([e.torque[0] for e in est])[lock]
    assert float(np.median(np.abs(est_fl - true_fl) / np.abs(true_fl))) < 0.15


def test_after_an_icy_release_the_fronts_read_the_truths_zero_torque():
    """A wheel past the ceiling says nothing of the speed; with every wheel past it the chassis
    row takes the accelerometer's speed. Without that its speed came out of the lock 0.22 m/s
    low (lost in the lock's first 50 ms, before the ceiling), and once the fronts had spun up
    after the release they read +74 N m for 0.4 s, the truth ~0 (brake released)."""
    tt, est, _, truth = _observe("icy-road", "accelerometer")
    tr = truth["time"]
    k = np.searchsorted(tr, tt).clip(0, len(tr) - 1)
    spun_up = (tt > 7.1) & (tt < 7.6)  # the fronts roll again, the rears still spin up
    true_t = np.column_stack([np.asarray(truth[f"torque_{w}"], dtype=float)[k]
                              for w in ("FL", "FR")])
    assert np.abs(true_t[spun_up]).max() < 5.0
    torque = np.array([e.torque[:2] for e in est])
    assert float(np.abs(torque - true_t)[spun_up].mean()) < 35.0


#: The accelerometer's faults the plausibility check must catch (docs/design.md s.7, "The
#: accelerometer's plausibility"): ``f(ax, ax0)`` [m/s^2] the faulty reading of a sound one
#: ``ax``, ``ax0`` the sound reading at the fault's onset.
FAULTS = {
    "dead": lambda ax, ax0: 0.0,
    "stuck": lambda ax, ax0: ax0,
    "offset": lambda ax, ax0: ax + 1.5,  # a step 5x the uncalibrated offset's bound
    "in-g": lambda ax, ax0: ax / G,  # read in g, taken as m/s^2
    "reversed": lambda ax, ax0: -ax,
}
#: Each fault's case: the scenario, the fault's onset [s], and by when [s] the check must have
#: found it (the witness it needs: the loads in the braking after the onset, or the free-rolling
#: reference; wheels behind the faulty filter's speed count only after ``aided.SPIN_TIME`` of
#: references, as they may be spinning up).
FAULT_CASES = {
    # DRY_LOCK_ON: pedal from 3.5 s, released at 5.1 s; references again from 5.2 s
    ("dry-lock", "dead"): 4.0, ("dry-lock", "stuck"): 4.0, ("dry-lock", "in-g"): 4.0,
    ("dry-lock", "reversed"): 4.0, ("dry-lock", "offset"): 7.1,
    # brake-release from 4.3 s, in traction (the rear rolls free; references since 2.65 s):
    # throttle released at 5.05 s (the load moves forward), brake 6.05-7.55
    ("brake-release", "dead"): 5.5, ("brake-release", "stuck"): 5.5,
    ("brake-release", "in-g"): 5.5, ("brake-release", "reversed"): 5.5,
    ("brake-release", "offset"): 4.7,
}
ONSET = {"dry-lock": 3.4, "brake-release": 4.3}
#: How long [s] after the fault is found the estimates may still carry it: found by the
#: reference, the chassis row restarts from the free wheels' speed and settles.
SETTLE = 0.5
#: DRY_LOCK with 2.5 s more coasting before the pedal (the filter's sum of grade and offset
#: settles and is kept first) and coasting on to the end (the references after the release
#: last past ``aided.SPIN_TIME``).
DRY_LOCK_ON = {**DRY_LOCK, "duration": 8.5, "driver": {"type": "script", "pedal": [
    [0, 0]] + [[t + 2.5, f] for t, f in DRY_LOCK["driver"]["pedal"][1:]] + [[8.5, 0]]}}


@cache
def _faulty(case: str, fault: str | None):
    """:func:`_observe` of ``case`` with the accelerometer overlay, the fault from its onset
    (``None``: without the accelerometer at all)."""
    from torque_observer.sim import parse_scenario

    sc = parse_scenario(DRY_LOCK_ON, "dry-lock") if case == "dry-lock" else case
    if fault is None:
        return _observe(sc, "accelerometer", fault=lambda t, ax: None)
    first: list[float] = []

    def bad(t: float, ax: float | None) -> float | None:
        if t < ONSET[case] or ax is None:
            return ax
        if not first:
            first.append(ax)
        return FAULTS[fault](ax, first[0])

    return _observe(sc, "accelerometer", fault=bad)


def _scored(tt, est, truth, since: float):
    """Per wheel the torque MAE [N m] over the estimates not degraded from ``since`` [s], and
    the speed error's maximum [m/s] there, against the truth."""
    tr = truth["time"]
    k = np.searchsorted(tr, tt).clip(0, len(tr) - 1)
    true_t = np.column_stack([np.asarray(truth[f"torque_{w}"], dtype=float)[k]
                              for w in ("FL", "FR", "RL", "RR")])
    used = (tt >= since) & np.array([not e.degraded for e in est])
    torque = np.array([e.torque for e in est])
    speed = np.array([e.speed for e in est])
    vx = np.asarray(truth["vx"], dtype=float)[k]
    return (np.abs(torque - true_t)[used].mean(axis=0),
            float(np.abs(speed - vx)[tt >= since].max()))


@pytest.mark.parametrize(("case", "fault"), sorted(FAULT_CASES))
def test_a_faulty_accelerometer_is_found_and_dropped(case, fault):
    """Each fault is found by the stated time (the loads in the braking after it, or the
    free-rolling reference), flagged (AccelAided off, ModelMismatch on) and held for the rest of
    the run; from ``SETTLE`` after it on the estimates are those of the same traffic without
    the accelerometer, against the truth: every wheel's torque MAE within 20 % + 5 N m of it
    (the state the fallback starts from is not the one without it: in the dry lock the chassis
    row's speed is lost either way, differently), the speed error's maximum within 0.05 m/s.
    (Before the plausibility check every fault kept the accelerometer: AccelAided stayed on.)
    """
    tt, est, _, truth = _faulty(case, fault)
    by = FAULT_CASES[(case, fault)]
    found = np.array([not e.aided for e in est])
    found[0] = False  # (an initialisation: never aided)
    assert not found[tt < ONSET[case]].any()
    assert found[tt >= by].all(), tt[found][:1]
    assert all(e.mismatch for e, f in zip(est, found, strict=True) if f)
    t0, plain, _, _ = _faulty(case, None)
    assert (t0 == tt).all()
    since = float(tt[found][0]) + SETTLE
    mae, vmax = _scored(tt, est, truth, since)
    mae0, vmax0 = _scored(t0, plain, truth, since)
    assert (mae <= 1.2 * mae0 + 5.0).all(), (mae, mae0)
    assert vmax <= vmax0 + 0.05, (vmax, vmax0)


@pytest.mark.parametrize("scenario", [
    "nominal-braking", "brake-release", "uphill-stop", "downhill-stop", "wet-mixed-drive",
    "wet-road", "full-acceleration", "worn-front-drive", "worn-front-radius", "icy-road",
    "worn-front-tires", "low-speed-stop"])
def test_a_sound_accelerometer_is_never_dropped(scenario):
    """The check on the 12 scenarios with sound sensors: the accelerometer takes part in every
    estimate (the loads' pitch-mode transients at the brake's onset, the stop, a release and the
    gear shifts stay within the margin)."""
    _, est, _, _ = _observe(scenario, "accelerometer", "friction")
    assert all(e.aided for e in est[1:])


def _braking_evidence(scenario: str, onset: float):
    """In the first second of the braking from ``onset`` [s] (0.2-1.2 s after it), with the
    accelerometer and the friction scale: the observer's scales (front, rear), the truth's axle
    forces over the calibrated law's (scale 1) at the true speed and the measured wheel speeds
    and loads (front, rear), and how far that law with the observer's scales misses the
    truth's total with the rear as it is and with the rear moved with the front [-]."""
    from torque_observer.inject import generate
    from torque_observer.model import burckhardt
    from torque_observer.observer import Observer
    from torque_observer.replay import replay_samples
    from torque_observer.sim import load_scenario

    cfg = car("accelerometer", "friction")
    traffic = generate(load_scenario(scenario))
    samples = replay_samples(cfg, traffic.messages)
    obs = Observer(cfg)
    scales = []
    for s in samples:
        obs.update(s.t, s.omega, s.load, s.brake, s.ax)
        scales.append(obs.state.scale)
    t = np.array([s.t for s in samples])
    w = (t > onset + 0.2) & (t < onset + 1.2)
    tt, truth = traffic.truth["time"], traffic.truth
    vx = np.interp(t[w], tt, truth["vx"])
    m, tire = cfg.vehicle, cfg.tire
    law = np.zeros(2)
    force = np.zeros(2)
    for i, wheel in enumerate(("FL", "FR", "RL", "RR")):
        c = tire.front if i < 2 else tire.rear
        fz = np.array([s.load[i] for s in samples])[w]
        wr = np.array([s.omega[i] for s in samples])[w] * (
            m.free_radius - m.rolling_radius_factor * fz / m.vertical_stiffness)
        mu = [burckhardt((a - v) / v, c.c1, c.c2, c.c3)[0] for a, v in zip(wr, vx, strict=True)]
        law[i // 2] += float(np.mean(np.asarray(mu) * fz))
        force[i // 2] += float(np.mean(np.interp(t[w], tt, truth[f"force_{wheel}"])))
    kf, kr = np.mean(np.array(scales)[w], axis=0)
    total = force.sum()
    as_is = (kf * law[0] + kr * law[1]) / total - 1.0
    with_front = kf * (law[0] + law[1]) / total - 1.0
    return (kf, kr), force / law, as_is, with_front


def test_the_braking_total_cannot_tell_a_wet_road_from_worn_front_tyres():
    """Why the undriven rear's scale is not adapted without the brake balance (docs/design.md
    s.7): on the wet road the rear's friction against the dry law is the front's, on worn
    front tyres it is the law's own, yet a perfect braking total (the truth's) at the true
    speed fits the rear at 1 better than the rear moved with the front on both, because the
    front's scale learnt in traction sits below its braking value. The same evidence, opposite
    answers: a rule on it cannot get both right (the car's brake split can)."""
    wet = _braking_evidence("wet-mixed-drive", 6.05)
    worn = _braking_evidence("worn-front-drive", 8.55)
    # the truth: one road scale on both wet axles; the worn car's rear on the law
    wf, wr_ = wet[1]
    assert abs(wf / wr_ - 1.0) < 0.03 and wr_ < 0.92, wet[1]
    assert worn[1][1] == pytest.approx(1.0, abs=0.03) and worn[1][0] < 0.72, worn[1]
    # the observer: the front learnt lower than the wet braking's road scale, the rear held
    assert wet[0][1] == 1.0 and worn[0][1] == 1.0
    assert wet[0][0] < wf - 0.03, (wet[0], wet[1])
    # the total prefers the rear at 1 in both cases
    for case in (wet, worn):
        assert abs(case[2]) < abs(case[3]), case
