"""Is the torque uncertainty honest where it used to over-state the error? Against the simulator.

Issue 12's target: across the scenarios the true error exceeds 2 sigma in at most 5 % of the
scored samples, and RMS sigma is within a factor 3 of the RMS error (docs/design.md s.7,
"Confidence"; docs/results.md "Is the uncertainty honest?"). The runs are the `lock` run's: the
simulated car with the accelerometer and the driven axle's friction scale, through the daemon's
replay path (``evaluate.run_scenario``), the observer not told about the road. The three
scenarios are the ones where sigma over-stated the error: full acceleration's free-rolling
rear, worn front tyres' undriven rear after the front's scale moved, the wet road's front.
Without the accelerometer (the `base` run: ``config/simulated-car.yaml`` as it is) the cases
where sigma was short: an unseen 8 % grade, the driven axle's radius error (docs/design.md
s.7, "Without the accelerometer: the bias held, and what the loads cannot tell").
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

from scenario_runs import car
from torque_observer.config import parse_config, read_yaml
from torque_observer.evaluate import Metrics, compute_metrics, run_scenario
from torque_observer.merge import merge
from torque_observer.metrics import scored_mask
from torque_observer.model import WHEELS

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[1]
CAR = REPO / "config" / "simulated-car.yaml"
OVERLAYS = REPO / "docs" / "results" / "config"


@cache
def metrics(scenario: str, *overlays: str) -> Metrics:
    tree = read_yaml(CAR)
    for name in overlays:
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    return compute_metrics(run_scenario(scenario, parse_config(tree, str(CAR))))


@pytest.mark.parametrize("scenario", ["full-acceleration", "worn-front-drive", "wet-road"])
def test_sigma_is_within_3x_of_the_error_and_covers_it(scenario):
    """Per axle: at most 5 % of the wheel errors beyond 2 sigma, and RMS sigma between 1/3
    and 3 times the RMS error."""
    m = metrics(scenario, "accelerometer", "friction")
    assert max(m.beyond_2sigma) <= 5.0, m.beyond_2sigma
    assert all(1.0 / 3.0 <= r <= 3.0 for r in m.sigma_ratio), m.sigma_ratio


#: issue 12's runs that take the braking split from a term of its own (docs/results.md "Issue
#: 12's targets"): the accelerometer's witness (`lock`), the car's brake balance with it
#: (`balance`) and without it (`balance-noax`)
SEEN = {
    "lock": ("calibrated", "tuning", "accelerometer", "friction"),
    "balance": ("calibrated", "tuning", "accelerometer", "friction", "brake-balance-calibrated"),
    "balance-noax": ("calibrated", "tuning", "brake-balance-calibrated"),
}


@pytest.mark.parametrize(("scenario", "run"), [
    ("wet-road", "lock"), ("wet-road", "balance"), ("wet-road", "balance-noax"),
    ("nominal-braking", "balance-noax")])
def test_where_the_split_is_seen_sigma_is_within_2_7x_of_the_error(scenario, run):
    """Where sigma was 2.74-3.00 x its RMS error (a flat road, the law right or off on both
    axles alike): the noise term held a brake ramp's lag for its 0.5 s, the witness took a
    miss on one axle as that axle's own error where the kinematics leave the other's share of
    it, and without the accelerometer the grade term was a 3 % road on every wheel alike
    (docs/design.md s.7, "Sigma with a margin"). Per axle at most 5 % beyond 2 sigma, and RMS
    sigma within 2.7 x the RMS error."""
    m = metrics(scenario, *SEEN[run])
    assert max(m.beyond_2sigma) <= 5.0, m.beyond_2sigma
    assert all(1.0 / 3.0 <= r <= 2.7 for r in m.sigma_ratio), m.sigma_ratio


def test_with_the_accelerometer_a_grade_being_learnt_is_covered():
    """The 8 % downhill stop with the accelerometer (its offset uncalibrated), over four seeds:
    in the first 1.5 s the kinematics' sum of grade and offset is split at the offset's bound,
    the chassis row misses the rest, and the fronts read 35-50 N m off (15.8 % of the front's
    errors beyond 2 sigma there over six seeds before, 3.5 % after). The part of the sum the
    row does not take, all of it a grade as the 2-sigma case, covers them."""
    tree = read_yaml(CAR)
    for name in ("calibrated", "tuning", "accelerometer"):
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    cfg = parse_config(tree, str(CAR))
    beyond = []
    for seed in (7, 21, 31, 41):
        r = run_scenario("downhill-stop", cfg, overrides={"seed": seed})
        k = r.valid & (r.t <= 1.5)
        err = np.abs(r.torque - r.ref_torque)[k][:, :2]
        beyond.append(err > 2.0 * r.sigma[k][:, :1])
    share = 100.0 * float(np.mean(np.concatenate(beyond)))
    assert share <= 5.0, share


@pytest.mark.parametrize("seed", [7, 21])
def test_with_the_accelerometer_a_grade_split_at_the_offsets_bound_is_covered(seed):
    """The 8 % downhill stop with the accelerometer (uncalibrated) and the friction scale, the
    `lock` run, on seeds whose sensor offset is of the other sign to the grade (+0.19 and +0.14
    m/s^2): the kinematics' sum (-0.59, -0.63) is beyond the offset's bound, so the chassis row
    takes the excess as grade (-0.29, -0.35) against the truth's -0.79, and the fronts read
    ~85 N m off through the braking (22.4 and 5.8 % of the front's errors beyond 2 sigma
    before). The sum beyond the bound proves the road not flat; the offset is then anywhere
    within its bound, and so is the row's grade: at most 5 % beyond 2 sigma, and sigma within
    3 x the RMS error either way (docs/design.md s.7, "The offset's split, off the committed
    seeds")."""
    tree = read_yaml(CAR)
    for name in SEEN["lock"]:
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    cfg = parse_config(tree, str(CAR))
    m = compute_metrics(run_scenario("downhill-stop", cfg, overrides={"seed": seed}))
    assert max(m.beyond_2sigma) <= 5.0, m.beyond_2sigma
    assert all(1.0 / 3.0 <= r <= 3.0 for r in m.sigma_ratio), m.sigma_ratio


def test_at_low_speed_the_published_rates_noise_is_not_a_lag():
    """The low-speed stop with the accelerometer and the friction scale (the `lock` run) on seed
    31: its scored samples are a 4.1 m/s coast, ~1 tooth of the 48-tooth wheel per 10 ms sample,
    where the raw torque's noise (8 N m RMS on the fronts) is the published torque's step to
    step rate, ~sqrt(ms) / smoothing = 160 N m/s against a true 0: the lag term took it as a
    ramp (18 N m RMS of the front's 26 N m sigma, 3.06 x the RMS error before). The published
    rate less its noise: sigma within 3 x the RMS error, at most 5 % beyond 2 sigma
    (docs/design.md s.7, "The lag at low speed: the published rate's noise")."""
    tree = read_yaml(CAR)
    for name in SEEN["lock"]:
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    cfg = parse_config(tree, str(CAR))
    m = compute_metrics(run_scenario("low-speed-stop", cfg, overrides={"seed": 31}))
    assert max(m.beyond_2sigma) <= 5.0, m.beyond_2sigma
    assert all(1.0 / 3.0 <= r <= 3.0 for r in m.sigma_ratio), m.sigma_ratio


@pytest.mark.parametrize("seed", [None, 31])
def test_with_the_level_load_share_the_grade_is_what_the_loads_measured(seed):
    """The low-speed stop with the accelerometer, the friction scale and the car's level load
    share (the `lock` run with ``static-load.yaml``), on its own seed and seed 31: its scored
    samples are the first second's 4.1 m/s coast, where the loads measure the accelerometer's
    offset. The grade term took the filter's grade sigma plus a fixed share of the offset's
    bound, and half the measured offset as a grade the row might miss: 3.09 and 3.57 x the
    front's RMS error before. Once the loads have measured it, the filter's grade variance
    (its offset's not below the level share's own error); before, the sum's variance (the row
    takes the sum beyond the bound; the split is the untaken term's): sigma within 3 x the
    RMS error, at most 5 % beyond 2 sigma (docs/design.md s.7, "The grade the loads measured,
    and the loop's own lag")."""
    tree = read_yaml(CAR)
    for name in (*SEEN["lock"], "static-load"):
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    cfg = parse_config(tree, str(CAR))
    over = None if seed is None else {"seed": seed}
    m = compute_metrics(run_scenario("low-speed-stop", cfg, overrides=over))
    assert max(m.beyond_2sigma) <= 5.0, m.beyond_2sigma
    assert all(1.0 / 3.0 <= r <= 3.0 for r in m.sigma_ratio), m.sigma_ratio


def test_a_loop_still_settling_is_covered():
    """Worn front tyres with a wheel-speed radius error, the accelerometer, the friction scale
    and the level load share: in the start's first second the drivetrain loop's bias is still
    moving towards the worn fronts' force (its rate state -9 to -2 kN/s) and the fronts read
    45-77 N m off against a sigma of 24-37 (the grade term held some of it by chance). The
    loop's lag, its rate over its natural frequency per driven wheel, covers them: at most
    5 % of the front's errors beyond 2 sigma in the first 1.5 s (7.1 % before; docs/design.md
    s.7, "The grade the loads measured, and the loop's own lag")."""
    tree = read_yaml(CAR)
    for name in (*SEEN["lock"], "static-load"):
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    cfg = parse_config(tree, str(CAR))
    r = run_scenario("worn-front-radius", cfg)
    k = scored_mask(r.t, r.valid, r.degraded) & (r.t <= 1.5)
    err = np.abs(r.torque - r.ref_torque)[k][:, :2]
    share = 100.0 * float(np.mean(err > 2.0 * r.sigma[k][:, :1]))
    assert share <= 5.0, share


def test_without_the_accelerometer_the_rear_is_not_the_fronts_scale():
    """Without the accelerometer the front's learnt scale no longer makes the undriven rear's
    sigma: on worn front tyres the rear's law is right (sigma was 7x its error); on the wet mixed
    drive, where the rear is off as well, its errors stay within 2 sigma."""
    worn = metrics("worn-front-drive", "friction")
    assert worn.friction_end[0] < 0.8  # the front's scale moved
    assert worn.sigma_ratio[1] <= 3.0, worn.sigma_ratio
    wet = metrics("wet-mixed-drive", "friction")
    assert max(wet.beyond_2sigma) <= 5.0, wet.beyond_2sigma


@pytest.mark.parametrize("scenario", ["uphill-stop", "downhill-stop"])
def test_without_the_accelerometer_an_unseen_grade_is_covered(scenario):
    """Without the accelerometer an 8 % grade is unseen in the braking: the kinematics put its
    force on the braked axles (the fronts ~120 N m off). The loop's bias at the last speed
    reference measured it; held into the braking it keeps the fronts within 2 sigma (58-64 %
    beyond before) without over-stating them."""
    m = metrics(scenario)
    assert max(m.beyond_2sigma) <= 5.0, m.beyond_2sigma
    assert all(1.0 / 3.0 <= r <= 3.0 for r in m.sigma_ratio), m.sigma_ratio


def test_without_the_accelerometer_a_radius_error_is_covered():
    """The driven axle's 2 % radius error (radius adaptation off) is a bias of 0.25 g in the
    cruise; held (up to a 10 % grade's force) it covers the braking's errors, 15-18 % beyond
    2 sigma before."""
    m = metrics("worn-front-radius")
    assert max(m.beyond_2sigma) <= 5.0, m.beyond_2sigma


def test_without_the_accelerometer_a_worn_driven_axle_covers_the_rear():
    """Worn front tyres (70 % of the law's friction) with traction before the braking: in the
    braking the kinematics put the front law's excess partly on the rear (~105 N m per wheel
    off, 29.7 % beyond 2 sigma before). The loop's bias grew with the driven axle's force in
    traction (a scale error; a grade's bias does not), and that slope now sizes the rear's
    share; on the wet mixed drive, where a 3 % rise is the bias's other part and the rear is
    wet too, it does not over-state the rear."""
    worn = metrics("worn-front-drive")
    assert worn.beyond_2sigma[1] <= 5.0, worn.beyond_2sigma
    assert 1.0 / 3.0 <= worn.sigma_ratio[1] <= 3.0, worn.sigma_ratio
    wet = metrics("wet-mixed-drive")
    assert max(wet.beyond_2sigma) <= 5.0, wet.beyond_2sigma
    assert all(1.0 / 3.0 <= r <= 3.0 for r in wet.sigma_ratio), wet.sigma_ratio


def test_without_the_accelerometer_a_slow_brake_onset_is_covered():
    """At 4 m/s the undriven rear's estimate has hardly moved 0.1 s after the pedal while the
    truth ramps (6.5 % beyond 2 sigma before); the driven front's published rate shows the
    ramp. Nominal braking's fast onset is not over-stated by it."""
    slow = metrics("low-speed-stop")
    assert slow.beyond_2sigma[1] <= 5.0, slow.beyond_2sigma
    nominal = metrics("nominal-braking")
    assert nominal.sigma_ratio[1] <= 3.0, nominal.sigma_ratio


def test_without_the_accelerometer_full_traction_is_not_taken_for_a_grade():
    """Full acceleration, fwd: in first gear the loop's bias is 1.5 kN, ~18 % of the driven
    axle's law force, the law's error in traction (the front torques are right to ~20 N m).
    Sized as an unseen grade it made the front's sigma 4.4 times its RMS error. Weighed against
    the law's own error at that force only its grade's share stays; the 8 % stops' cruise,
    where the same bias is a grade at a few hundred N of force, stays covered (the test above)."""
    m = metrics("full-acceleration")
    assert max(m.beyond_2sigma) <= 5.0, m.beyond_2sigma
    assert all(1.0 / 3.0 <= r <= 3.0 for r in m.sigma_ratio), m.sigma_ratio


def test_the_grade_weight_follows_the_force():
    """The share of the loop's bias taken as an unseen grade: all of it at no force, a half
    where the law's prior error equals the grade's, little in full traction."""
    from torque_observer.observer.confidence import TRACTION_PRIOR, _grade_weight

    p = parse_config(read_yaml(CAR), str(CAR)).observer_params()
    grade = p.confidence.grade_error * p.vehicle.mass
    assert _grade_weight(p, 0.0) == 1.0
    assert _grade_weight(p, grade / TRACTION_PRIOR) == pytest.approx(0.5)
    assert _grade_weight(p, 8000.0) < 0.1


def test_the_slope_tells_a_scale_error_from_a_grade():
    """The bias regressed on the driven axle's force: a bias proportional to the force (a
    friction scale error) gives its factor, a constant one (a grade) none, and one operating
    point (the force not spread by the floor) none."""
    from torque_observer.observer.confidence import _fit, _slope

    def slope(pairs):
        fit = (0.0, 0.0, 0.0, 0.0, 0.0)
        for force, bias in pairs:
            fit = _fit(fit, 0.01, force, bias)
        return _slope(fit, 700.0)

    forces = [200.0 + 3000.0 * (i // 100 % 2) for i in range(600)]  # cruise, traction, ...
    assert slope([(f, -0.4 * f) for f in forces]) == pytest.approx(0.4, rel=1e-6)
    assert slope([(f, -1000.0) for f in forces]) == pytest.approx(0.0, abs=1e-9)
    assert slope([(3000.0 + i % 3, -1200.0) for i in range(600)]) == 0.0


@cache
def observe(scenario: str):
    """The car without the accelerometer through every replayed sample of ``scenario``: the
    sample times, each update's dF/dvx per wheel, its published torques and sigmas, each
    term's variance (:func:`~torque_observer.observer.confidence.confidence`'s ``parts``,
    recomputed from the running values before the update), and the truth."""
    from torque_observer.inject import generate
    from torque_observer.observer import Observer
    from torque_observer.observer.confidence import confidence
    from torque_observer.observer.smoother import raw_torques
    from torque_observer.replay import replay_samples
    from torque_observer.sim import load_scenario

    cfg = car()
    traffic = generate(load_scenario(scenario))
    samples = replay_samples(cfg, traffic.messages)
    obs = Observer(cfg)
    rows = []
    for x in samples:
        before = obs._conf
        est = obs.update(x.t, x.omega, x.load, x.brake, x.ax)
        if before is None or est.reset:
            continue
        parts: list[float] = []
        _, sigma, _ = confidence(obs.params, obs.state, before, raw_torques(obs.params, obs.state),
                                 est.torque, parts)
        rows.append((x.t, obs.state.dfdv, est.torque, est.sigma, sigma, parts))
    t = np.array([r[0] for r in rows])
    return (t, np.array([r[1] for r in rows]), np.array([r[2] for r in rows]),
            np.array([r[3] for r in rows]), np.array([r[4] for r in rows]),
            np.array([r[5] for r in rows]).reshape(len(rows), 2, -1), traffic.truth)


def test_the_terms_add_up_to_the_sigma():
    """The terms ``parts`` reports (docs/results/sigma_terms.py reads them) are the sigma's:
    recomputed from the running values they give the published sigma, and their sum its
    square, on every update of a stop."""
    _, _, _, sigma, again, parts, _ = observe("nominal-braking")
    assert np.array_equal(sigma, again)
    assert np.allclose(parts.sum(axis=2), sigma ** 2, rtol=1e-9)
    assert (parts[:, :, 2] > 0.0).any()  # (the grade term, once the reference is old)


@pytest.mark.parametrize("scenario", ["uphill-stop", "downhill-stop"])
def test_an_unseen_grade_spreads_over_the_wheels_as_their_slopes(scenario):
    """The kinematics put an unseen grade's force on the wheels as their dF/dvx (a common
    speed error moves each force by its slope), not a quarter each as the grade term assumes:
    in the 8 % stops' sustained braking each wheel's mean torque error, as a share of the four,
    is its share of the slopes to 0.02, and a rear's is under 0.15 (docs/design.md s.7,
    "What sigma is made of")."""
    t, dfdv, torque, _, _, _, truth = observe(scenario)
    k = (t >= 2.5) & (t < 3.5)
    true = np.column_stack([np.interp(t[k], truth["time"], truth[f"torque_{w}"])
                            for w in WHEELS])
    err = (torque[k] - true).mean(axis=0)
    share = err / err.sum()
    slope = (np.abs(dfdv[k]) / np.abs(dfdv[k]).sum(axis=1, keepdims=True)).mean(axis=0)
    assert np.abs(share - slope).max() <= 0.02, (share, slope)
    assert share[2:].max() < 0.15, share
