"""The loads' offset (observer.static_load): the wheel loads measure the tyres' total force
without the accelerometer's offset, so a grade present from the start is told from the offset
(docs/design.md s.7, "The loads' offset"). Against a known truth: a car held at a constant
speed on a grade, its loads moved by the textbook load transfer; and against the simulator's
8 % stops."""

from __future__ import annotations

import math

import numpy as np
import pytest

from scenario_runs import CAR, OVERLAYS, car, config_errors, pct, run
from torque_observer.config import load_config, parse_config, read_yaml, to_dict
from torque_observer.merge import merge
from torque_observer.model import G
from torque_observer.observer.aided import AidState, aided_step, grade_force, start
from torque_observer.observer.params import AidParams, VehicleParams

H = 0.01  # [s]
MASS = 1500.0  # [kg]
SHARE = 0.6  # the truth's level front share
RATIO = 0.21  # the truth's CG height over wheelbase
CAR_P = VehicleParams(
    mass=MASS, inertia=(1.0,) * 4, r0=0.3, kz=2e5, rr_factor=1.0, c1=(1.2,) * 4,
    c2=(25.0,) * 4, c3=(0.5,) * 4, v_floor=1.0, pitch_gain=0.03,
)


def g_sin(grade: float) -> float:
    return G * math.sin(math.atan(grade))


def drive(a: AidParams, grade: float, offset: float, duration: float,
          force: float = 0.0) -> list[AidState]:
    """Roll on a road of ``grade`` [rise over run] from the first sample, the tyres' total
    force ``force`` x the mass [m/s^2] (0: coasting, no drag), the sensor with ``offset``
    [m/s^2]: the speed changes at ``force - g sin(grade)`` from 1.9 m/s uphill, 0.5 downhill
    (below the force balance's min_speed: the kinematics and the loads alone), the specific
    force is ``force``, and the front axle's share of the loads moves by ``-RATIO force / g``
    from the level share (the truth's load transfer)."""
    gam = g_sin(grade)
    front = 0.5 * MASS * (G * SHARE - RATIO * force)
    rear = 0.5 * MASS * (G * (1.0 - SHARE) + RATIO * force)
    fz = (front, front, rear, rear)
    ax = (1.0 + CAR_P.pitch_gain) * force + offset
    v0 = 1.9 if gam - force > 0.0 else 0.5
    s = start(a, v0, 0.0)
    out = []
    for k in range(1, round(duration / H) + 1):
        v = v0 + (force - gam) * k * H
        s = aided_step(CAR_P, a, s, k * H, H, ax, ax, (v,) * 4, fz, (1.0, 1.0), v)
        out.append(s)
    return out


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_the_loads_tell_a_grade_from_the_start_from_the_offset(sign):
    """8 % from the first sample, the offset of the other sign. Without the loads the chassis
    row misses by the offset and the grade hypothesis' prior share of the sum (0.15 m/s^2 here;
    0.4 when the bound's extreme was taken as offset, tests/test_grade_offset.py). With the
    level share the loads give the offset, the references the sum: both within 0.03 of the
    truth after 1.8 s of rolling (the tyres' force 0.1 m/s^2 x the mass).
    """
    a = AidParams(static_share=SHARE, static_share_sigma=0.002, transfer=RATIO)
    off = -0.1 * sign
    s = drive(a, 0.08 * sign, off, 1.8, 0.1)[-1]
    assert s.loaded
    assert s.off * (1.0 + CAR_P.pitch_gain) == pytest.approx(off, abs=0.03)
    assert grade_force(a, s) == pytest.approx(g_sin(0.08 * sign), abs=0.03)
    # the same drive without the level share: the road taken flat at the start
    plain = drive(AidParams(), 0.08 * sign, off, 1.8, 0.1)[-1]
    assert abs(grade_force(AidParams(), plain) - g_sin(0.08 * sign)) > 0.1


def test_a_wrong_level_share_moves_the_offset_by_g_over_the_ratio():
    """The loads' offset is only as good as the level share: configured 0.002 above the
    truth's (its default sigma), the loads read a forward force of g 0.002 / RATIO =
    0.093 m/s^2 that is not there, the offset is taken that much lower and the grade that
    much higher."""
    a = AidParams(static_share=SHARE + 0.002, static_share_sigma=0.002, transfer=RATIO)
    s = drive(a, 0.08, 0.1, 1.8)[-1]
    shift = G * 0.002 / RATIO
    assert s.off * (1.0 + CAR_P.pitch_gain) == pytest.approx(0.1 - shift, abs=0.03)
    assert grade_force(a, s) == pytest.approx(g_sin(0.08) + shift, abs=0.03)


def test_no_level_share_changes_nothing():
    """Without ``static_load`` the filter is the one without the loads, to the bit."""
    a = AidParams()
    assert not a.loads
    s = drive(a, 0.08, 0.1, 1.0)[-1]
    assert not s.loaded and s.off_l == 0.0


def _grades(scenario: str, *overlays: str, seed: int | None = None):
    """The chassis row's grade (``Estimate.grade``) over ``scenario`` (its ``seed``, None: its
    own) and the truth's ``g sin(grade)`` (a constant grade), the samples' times."""
    from torque_observer.inject import generate
    from torque_observer.observer import Observer
    from torque_observer.replay import replay_samples
    from torque_observer.sim import load_scenario

    cfg = car(*overlays)
    sc = load_scenario(scenario, None if seed is None else {"seed": seed})
    samples = replay_samples(cfg, generate(sc).messages)
    obs = Observer(cfg)
    t = np.array([s.t for s in samples])
    est = np.array([obs.update(s.t, s.omega, s.load, s.brake, s.ax).grade for s in samples])
    prof = np.asarray(sc.vehicle.grade)
    return t, est, g_sin(float(prof[0, 1]))


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["uphill-stop", "downhill-stop"])
def test_the_8_percent_stops_take_the_grade_from_the_start(scenario):
    """The simulator's 8 % stops (offset 0.19 up, -0.18 down in these seeds): with the car's
    level share the grade the chassis row holds through the braking is the truth's within
    0.05 m/s^2 (0.005 up, 0.04 down); with the accelerometer alone the start's sum is split by
    the two hypotheses (:func:`.aided.offset_taken`) and the grade misses by 0.09-0.12 (the
    sensor's offset less the prior's share of the sum). The torques follow (docs/results.md,
    "The loads' offset"; the worst wheel 0.79 x the accelerometer alone's on the downhill, 0.39
    when the bound's extreme was taken as offset: "The offset's split without the level
    share")."""
    t, est, truth = _grades(scenario, "accelerometer", "static-load")
    stop = (t > 1.2) & (t < 4.0)
    assert stop.sum() > 100 and np.abs(est[stop] - truth).max() < 0.05
    t, plain, _ = _grades(scenario, "accelerometer")
    assert np.abs(plain[stop] - truth).min() > 0.08
    _, loads = run(scenario, "accelerometer", "static-load")
    _, alone = run(scenario, "accelerometer")
    assert max(pct(loads)) < 0.85 * max(pct(alone)), (pct(loads), pct(alone))


def test_bad_static_loads_name_their_key():
    base = read_yaml(CAR)
    bad = {"front_share": 0.9, "sigma": -0.1, "transfer": "high", "transfer_sigma": 1, "h": 2}
    errors = config_errors(merge(base, {"observer": {"static_load": bad}}))
    for key in ("front_share", "sigma", "transfer", "transfer_sigma", "h"):
        assert any(e.startswith(f"observer.static_load.{key}:") for e in errors), errors
    errors = config_errors(merge(base, {"observer": {"static_load": {"sigma": 0.01}}}))
    assert errors == ["observer.static_load.front_share: is required"]
    errors = config_errors(merge(base, {"observer": {"static_load": 0.6}}))
    assert errors == ["observer.static_load: must be a mapping, got float"]


def test_the_static_load_is_off_by_default_and_printed_when_set():
    assert load_config(CAR).observer.static_load is None
    cfg = load_config(CAR, [OVERLAYS / "static-load.yaml"])
    assert cfg.observer_params().aid.static_share == 0.6
    assert cfg.observer_params().aid.transfer == 0.2115
    tree = to_dict(cfg)
    assert tree["observer"]["static_load"] == {
        "front_share": 0.6, "sigma": 0.002, "transfer": 0.2115, "transfer_sigma": 0.02}
    assert parse_config(tree, "printed").observer.static_load == cfg.observer.static_load


@pytest.mark.slow
def test_compiled_and_pure_give_the_same_estimates_with_the_loads_offset():
    """The loads' offset step, compiled (mypyc) and as plain Python: the same estimates to the
    bit on the uphill stop (the loads measure the offset, the chassis row takes their grade)."""
    from torque_observer.compiled import load_pure
    from torque_observer.inject import generate
    from torque_observer.observer import Observer
    from torque_observer.replay import replay_samples
    from torque_observer.sim import load_scenario

    pure = load_pure("observer.core")
    cfg = car("accelerometer", "static-load")
    samples = replay_samples(cfg, generate(load_scenario("uphill-stop")).messages)
    a, b = Observer(cfg), pure.Observer(cfg)
    for s in samples:
        ea = a.update(s.t, s.omega, s.load, s.brake, s.ax)
        eb = b.update(s.t, s.omega, s.load, s.brake, s.ax)
        assert repr(tuple(ea)) == repr(tuple(eb)), s.t
    assert a.state is not None and a.state.aid is not None and a.state.aid.loaded


def test_grade_settling_holds_the_bias_only_while_a_taken_grade_is_learnt():
    """``grade_settling``: a grade beyond ``grade_band`` with the kinematics' sum still
    uncertain (1 sigma beyond twice the band) holds the loop's bias; a flat road's wander, or a
    grade the kinematics have settled, does not."""
    from torque_observer.observer.aided import grade_settling

    a = AidParams()
    fresh = start(a, 20.0, 0.0)  # the start: the sum's prior, 0.6 m/s^2
    assert grade_settling(a, fresh, 0.5) and grade_settling(a, fresh, -0.5)
    assert not grade_settling(a, fresh, 0.5 * a.grade_band)
    settled = drive(a, 0.08, 0.0, 2.0)[-1]
    assert math.sqrt(settled.k_ss) < 2.0 * a.grade_band
    assert not grade_settling(a, settled, 0.78)
    # with the level share: held until the loads have measured the offset, then not
    la = AidParams(static_share=SHARE, static_share_sigma=0.002, transfer=RATIO)
    run_ = drive(la, 0.08, 0.1, 1.8, 0.1)
    early = next(s for s in run_ if math.sqrt(s.k_ss) < 2.0 * la.grade_band)
    assert not early.loaded and grade_settling(la, early, 0.78)
    assert run_[-1].loaded and not grade_settling(la, run_[-1], 0.78)


@pytest.mark.slow
def test_without_the_level_share_a_start_against_the_offsets_sign_takes_the_grade():
    """Seed 7's downhill stop without the level share: the sensor's offset (+0.19 m/s^2) has
    the other sign to the grade (-0.79), so the start's sum is -0.59, beyond the offset's bound
    (0.3) but near it. Taking the bound's extreme as offset held -0.29 of grade through the
    braking, 0.50 short (before); the two hypotheses' split (:func:`.aided.offset_taken`) takes
    the offset's posterior mean on a grade, ~0, and the grade held is the truth's within the
    true offset and the prior's share: within 0.25 (docs/results.md, "The offset's split
    without the level share")."""
    t, est, truth = _grades("downhill-stop", "accelerometer", "friction", seed=7)
    stop = (t > 1.2) & (t < 4.0)
    assert stop.sum() > 100 and np.abs(est[stop] - truth).max() < 0.25


def _start(scenario: str, *overlays: str, seed: int | None = None, until: float = 1.0):
    """The first ``until`` seconds of ``scenario`` through the observer: per sample its time
    [s], the loop's bias [N] and its last reference's time [s], whether the estimate is valid,
    and the front wheels' torque error against the simulator's truth [N m]."""
    from torque_observer.inject import generate
    from torque_observer.observer import Observer
    from torque_observer.replay import replay_samples
    from torque_observer.sim import load_scenario

    cfg = car(*overlays)
    traffic = generate(load_scenario(scenario, None if seed is None else {"seed": seed}))
    tt = np.asarray(traffic.truth["time"], dtype=float)
    truth = [np.asarray(traffic.truth[f"torque_{w}"], dtype=float) for w in ("FL", "FR")]
    obs = Observer(cfg)
    out = []
    for s in replay_samples(cfg, traffic.messages):
        if s.t > until:
            break
        est = obs.update(s.t, s.omega, s.load, s.brake, s.ax)
        st = obs.state
        assert st is not None
        err = max(abs(est.torque[i] - float(np.interp(s.t, tt, truth[i]))) for i in (0, 1))
        out.append((s.t, st.loop.bias, st.loop.t_ref, not est.degraded, err))
    return out


def _first_reference(*overlays: str) -> tuple[float, float, float]:
    """The downhill stop's first sample where the loop takes a speed reference: its time [s],
    the loop's bias [N] before and after it."""
    run_ = _start("downhill-stop", *overlays, until=0.5)
    k = next(k for k, r in enumerate(run_) if r[2] == r[0])
    return run_[k][0], run_[k - 1][1], run_[k][1]


def test_the_first_reference_goes_into_the_speed_only_with_the_accelerometer():
    """The loop's first speed reference after a cold start on the 8 % downhill: its error is
    the chassis row's open-loop drift since the start (the grade not yet taken), not a force the
    law misses. With the accelerometer the bias and its rate take nothing of it (before: +204 N
    in one sample, the grade hold not yet on); without it the loop is the seed's, unchanged,
    and takes it (docs/design.md s.7, "The loop's bias while the grade is learnt")."""
    t, before, after = _first_reference("accelerometer")
    assert 0.1 <= t < 0.2 and before == 0.0 and after == 0.0
    t_plain, _, plain = _first_reference()
    assert t_plain == pytest.approx(t) and plain > 100.0


def test_a_cold_start_on_a_grade_within_the_offsets_bound_reads_the_fronts_right():
    """Seed 8's uphill stop with the level share: the offset (-0.17 m/s^2) leaves the start's
    sum (0.6) near the offset's bound, so for the first references the chassis row takes ~0 of
    the 0.78 m/s^2 grade and the grade hold does not see one; the loop's bias took -700 N
    there (before; -520 with the first reference alone), ~100 N m of phantom braking on each
    front wheel, held until the loads spoke at 0.6 s, while the estimate was valid from 0.21 s.
    While the kinematics' sum is still at its prior the bias holds: the fronts' error stays
    within 40 N m of the truth over the valid samples of the first 0.9 s (measured 30). The
    bias stays far from
    the grade's -700 N: once the hold releases it takes the law's own coasting error (the law
    60-90 N too strong there, docs/results.md "The coasting's force balance"), at most -141 N
    before 0.55 s."""
    run_ = _start("uphill-stop", "accelerometer", "static-load", seed=8, until=0.9)
    valid = [r for r in run_ if r[3]]
    assert len(valid) > 50 and valid[0][0] < 0.3
    assert max(r[4] for r in valid) < 40.0
    assert max(abs(r[1]) for r in valid if r[0] < 0.55) < 200.0


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["uphill-stop", "downhill-stop"])
def test_the_8_percent_stops_front_torques_near_their_flat_twins(scenario):
    """With the level share the front wheels' mean torque MAE on the 8 % stops is within 1.25 x
    the same stop's on a level road (measured 0.78 0.86 against 0.94 1.18 % up, 1.32 1.70
    against 1.28 1.39 down): the loop's bias no longer takes the start's grade while it
    arrives (docs/results.md, "The grade stops against their flat twins"); before, 1.49 1.51
    and 1.74 2.06, 1.42 x either way."""
    _, grade = run(scenario, "accelerometer", "static-load")
    _, flat = run(scenario, "accelerometer", "static-load", level=True)
    g, f = pct(grade), pct(flat)
    assert g[0] + g[1] < 1.25 * (f[0] + f[1]), (g, f)
