"""The observer against a finely integrated twin of its own model (seed eq. 7).

The twin integrates exactly the equations the observer assumes, so these tests measure the
numerics: discretisation, sample timing, rate invariance, the drivetrain logic. Accuracy against
the independent simulator is measured elsewhere (tests/daemon, tests/sim, evaluate).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from torque_observer import Observer, load_config
from torque_observer.config import DEFAULT_CONFIG, Config, ObserverConfig
from torque_observer.model import SURFACES, Burckhardt
from twin import TwinRun, ramp, run_observer, simulate

#: the default car with the seed's observer tuning (theta 700 below, low_speed 1.5, no smoother):
#: these tests check the seed's method, config/default.yaml carries the evaluation's tuning
_DEFAULT = load_config(DEFAULT_CONFIG)
BASE = dataclasses.replace(
    _DEFAULT, observer=dataclasses.replace(_DEFAULT.observer, low_speed=1.5, smoothing=0.0))


def cfg_with(drivetrain: str = "awd", theta: float = 700.0, **vehicle) -> Config:
    return dataclasses.replace(
        BASE,
        vehicle=dataclasses.replace(BASE.vehicle, drivetrain=drivetrain, **vehicle),
        observer=dataclasses.replace(BASE.observer, theta=theta),
    )


def subsample(run: TwinRun, every: int) -> TwinRun:
    s = slice(None, None, every)
    return TwinRun(run.t[s], run.omega[s], run.load[s], run.torque[s], run.force[s], run.vx[s])


def no_drive(t):
    return (0.0, 0.0, 0.0, 0.0)


def braking_loads(t):
    f = ramp(t, 0.5, 0.9, 0, 1)
    return (4120 + 888 * f, 4120 + 888 * f, 2747 - 888 * f, 2747 - 888 * f)


def steady_brake(t):
    f = ramp(t, 0.5, 0.8, 0, 1)
    return (1000 * f, 1000 * f, 250 * f, 250 * f)


def stepped_brake(t):
    # brake steps both ways: apply, release partly, re-apply harder, release
    f = 0.2 + 0.8 * ramp(t, 0.5, 0.55, 0, 1) - 0.5 * ramp(t, 1.5, 1.55, 0, 1)
    f += 0.6 * ramp(t, 2.5, 2.55, 0, 1) - 0.9 * ramp(t, 3.5, 3.55, 0, 1)
    return (900 * f, 900 * f, 300 * f, 300 * f)


def locking_brake(t):
    # FL brake far beyond what the tyre can transmit from t = 1 s: that wheel locks
    f = ramp(t, 0.3, 0.5, 0, 1)
    return (3500 * ramp(t, 1.0, 1.1, 0, 1) + 700 * f, 700 * f, 250 * f, 250 * f)


def accel_drive(t):
    f = ramp(t, 0.3, 0.6, 0, 1) * (1 - 0.9 * ramp(t, 2.0, 2.1, 0, 1))
    return (900 * f, 900 * f, 0.0, 0.0)


def accel_loads(t):
    f = ramp(t, 0.3, 0.7, 0, 1)
    return (4120 - 700 * f, 4120 - 700 * f, 2747 + 700 * f, 2747 + 700 * f)


@pytest.fixture(scope="module")
def braking_1k() -> TwinRun:
    return simulate(cfg_with(), 27.8, 4.0, no_drive, steady_brake, braking_loads, 1000.0)


@pytest.fixture(scope="module")
def steps_100() -> TwinRun:
    return simulate(cfg_with(), 27.8, 4.2, no_drive, stepped_brake, braking_loads, 100.0)


@pytest.fixture(scope="module")
def locking_100() -> TwinRun:
    return simulate(cfg_with(), 25.0, 2.5, no_drive, locking_brake, braking_loads, 100.0)


def settled(t: np.ndarray, events: list, settle: float = 0.1, start: float = 0.3):
    """Mask of samples outside each torque transient and ``settle`` s after it.

    An event is a time (a step) or a ``(begin, end)`` pair (a ramp).
    """
    m = t > start
    for ev in events:
        t0, t1 = ev if isinstance(ev, tuple) else (ev, ev)
        m &= ~((t >= t0) & (t < t1 + settle))
    return m


def wheel_peaks(run: TwinRun) -> np.ndarray:
    """Each wheel's peak |torque|; a wheel that carries (almost) none is judged on the car's."""
    own = np.abs(run.torque).max(axis=0)
    return np.where(own < 0.1 * own.max(), own.max(), own)


def assert_recovers(run: TwinRun, cfg: Config, mask, tol_pct=0.5, v_tol=0.05, brake=None):
    tq, _, sp, _ = run_observer(Observer(cfg), run, brake)
    peak = wheel_peaks(run)
    err = np.abs(tq - run.torque)[mask].max(axis=0)
    assert np.all(err <= tol_pct / 100 * peak), (err, peak)
    assert np.abs(sp - run.vx)[run.t > 0.2].max() <= v_tol
    return tq, sp


def test_steady_braking_recovers_torques_and_speed(braking_1k):
    run = subsample(braking_1k, 10)  # 100 Hz
    tq, _ = assert_recovers(run, cfg_with(), settled(run.t, [(0.5, 0.8)]))
    # and the errors are far below the limit, not just within it
    m = run.t > 1.0
    assert np.abs(tq - run.torque)[m].mean() < 0.5


def test_brake_steps_both_ways(steps_100):
    steps = [(0.5, 0.55), (1.5, 1.55), (2.5, 2.55), (3.5, 3.55)]
    assert_recovers(steps_100, cfg_with(), settled(steps_100.t, steps))


def test_locking_wheel(locking_100):
    run = locking_100
    assert run.omega[-1, 0] < 0.5  # the FL wheel did lock in the twin
    assert run.omega[-1, 1] > 30
    assert_recovers(run, cfg_with(), settled(run.t, [(0.3, 0.5), (1.0, 1.1)], settle=0.25))


def test_acceleration_awd_without_mismatch():
    run = simulate(cfg_with(), 5.0, 3.0, accel_drive, lambda t: (0,) * 4, accel_loads, 100.0)
    assert run.vx[-1] > 9.0
    assert_recovers(run, cfg_with(), settled(run.t, [(0.3, 0.6), (2.0, 2.1)], settle=0.35))


@pytest.mark.parametrize("rate", [50, 100, 200, 1000])
def test_each_rate_recovers(braking_1k, rate):
    run = subsample(braking_1k, 1000 // rate)
    # slower rates integrate the implicit speed with a longer step: the speed tolerance holds
    assert_recovers(run, cfg_with(), settled(run.t, [(0.5, 0.8)], settle=0.2))


def test_rate_invariance(braking_1k):
    """Estimates at 50, 100, 200 and 1000 Hz agree at common times (theta = 700 1/s)."""
    out = {}
    for rate in (50, 100, 200, 1000):
        run = subsample(braking_1k, 1000 // rate)
        tq, _, sp, _ = run_observer(Observer(cfg_with()), run)
        k = rate // 50
        out[rate] = (tq[::k], sp[::k])
    t = braking_1k.t[::20]
    m = t > 0.3
    peak = np.abs(braking_1k.torque).max()
    for rate in (50, 100, 200):
        assert np.abs(out[rate][0] - out[1000][0])[m].max() < 0.005 * peak
        assert np.abs(out[rate][1] - out[1000][1])[m].max() < 0.05


def held(run: TwinRun, delta: float = 1e-6) -> TwinRun:
    """The samples as a staircase: each value held over the interval it ends (what a tick that
    uses the latest sample over the period before it does), i.e. misaligned by half a sample."""
    t = np.repeat(run.t, 2)
    t[0::2] = np.concatenate([[run.t[0] - delta], run.t[:-1] + delta])
    rep = lambda a: np.repeat(a, 2, axis=0)  # noqa: E731
    return TwinRun(t, rep(run.omega), rep(run.load), rep(run.torque), rep(run.force), rep(run.vx))


def test_half_sample_misalignment_bias_is_gone(braking_1k):
    """Integrating consistently with the sample times removes the bias of a half-sample shift.

    The control (each sample held over the interval it ends) must show a bias of several
    percent, or this test proves nothing.
    """
    run = subsample(braking_1k, 10)  # 100 Hz
    m = (run.t > 1.2) & (run.t < 3.5)
    ref = np.abs(run.torque[m]).mean(axis=0)
    tq, _, _, _ = run_observer(Observer(cfg_with()), run)
    bias = np.abs((tq - run.torque)[m].mean(axis=0)) / ref
    assert np.all(bias < 0.001), bias
    stair = held(run)
    tq_h, _, _, _ = run_observer(Observer(cfg_with()), stair)
    mh = np.repeat(m, 2)
    bias_h = np.abs((tq_h - stair.torque)[mh].mean(axis=0)) / ref
    assert np.all(bias_h > 0.02), bias_h  # several percent on every wheel


@pytest.mark.parametrize("period", [0.001, 0.005, 0.01, 0.02, 0.05])
@pytest.mark.parametrize("theta", [50.0, 700.0, 2000.0])
def test_stable_for_any_period_and_theta(braking_1k, period, theta):
    every = round(period * 1000)
    run = subsample(braking_1k, every)
    tq, _, sp, _ = run_observer(Observer(cfg_with(theta=theta)), run)
    assert np.isfinite(tq).all() and np.isfinite(sp).all()
    m = run.t > max(0.3, 30.0 / theta) + 0.6
    peak = np.abs(run.torque).max()
    # bounded and accurate once settled; slow tunings lag ramps, so check the steady part
    steady = m & (run.t > 1.2)
    assert np.abs(tq - run.torque)[steady].max() < 0.01 * peak
    assert np.abs(sp - run.vx)[run.t > 0.3].max() < 0.15


MISMATCH = dataclasses.replace(
    BASE.tire, front=Burckhardt(1.2801 * 0.85, 23.99 * 1.3, 0.52)
)  # the truth's front tyres differ from what the observer believes


@pytest.fixture(scope="module")
def fwd_accel_mismatch() -> TwinRun:
    truth = dataclasses.replace(cfg_with("fwd"), tire=MISMATCH)
    return simulate(truth, 5.0, 4.0, accel_drive, lambda t: (0,) * 4, accel_loads, 100.0)


def test_fwd_acceleration_removes_phantom_rear_torque(fwd_accel_mismatch):
    """The seed's Fig. 12: 4 unknown torques on a front-driven car show a phantom rear torque;
    declaring the drivetrain removes it (here with a tyre-model mismatch on the driven axle)."""
    run = fwd_accel_mismatch
    m = settled(run.t, [(0.3, 0.6), (2.0, 2.1)], settle=0.5)
    tq_awd, _, _, _ = run_observer(Observer(cfg_with("awd")), run)
    tq_fwd, _, sp, _ = run_observer(Observer(cfg_with("fwd")), run)
    phantom_awd = np.abs(tq_awd[:, 2:])[m].max()
    phantom_fwd = np.abs(tq_fwd[:, 2:])[m].max()
    assert phantom_awd > 25  # the mismatch does show as phantom rear torque in awd
    assert phantom_fwd < 20  # the goal of the issue
    assert phantom_fwd < 0.5 * phantom_awd
    # and the driven wheels get the tyre mismatch corrected by the free-rolling reference
    front_awd = np.abs(tq_awd[:, :2] - run.torque[:, :2])[m].mean()
    front_fwd = np.abs(tq_fwd[:, :2] - run.torque[:, :2])[m].mean()
    assert front_fwd < 0.6 * front_awd
    assert np.abs(sp - run.vx)[run.t > 0.3].max() < 0.05


def test_fwd_with_brake_status_in_acceleration(fwd_accel_mismatch):
    run = fwd_accel_mismatch
    m = settled(run.t, [(0.3, 0.6), (2.0, 2.1)], settle=0.5)
    brake = np.zeros(len(run.t), dtype=bool)
    tq, _, _, _ = run_observer(Observer(cfg_with("fwd")), run, brake)
    assert np.abs(tq[:, 2:])[m].max() < 20


@pytest.mark.parametrize("with_status", [False, True])
def test_fwd_rear_brake_torques_estimated_as_well_as_awd(steps_100, with_status):
    run = steps_100
    m = settled(run.t, [(0.5, 0.55), (1.5, 1.55), (2.5, 2.55), (3.5, 3.55)])
    brake = np.ones(len(run.t), dtype=bool) if with_status else None
    tq_awd, _, _, _ = run_observer(Observer(cfg_with("awd")), run)
    tq_fwd, _, _, _ = run_observer(Observer(cfg_with("fwd")), run, brake)
    err_awd = np.abs(tq_awd - run.torque)[m].mean(axis=0)
    err_fwd = np.abs(tq_fwd - run.torque)[m].mean(axis=0)
    peak = wheel_peaks(run)
    assert np.all(err_fwd[2:] <= err_awd[2:] + 0.001 * peak[2:])
    assert np.all(np.abs(tq_fwd - run.torque)[m].max(axis=0) <= 0.005 * peak)


def test_undriven_wheel_torque_only_brakes():
    obs = Observer(cfg_with("fwd"))
    # a rear wheel accelerating on its own is impossible: it must not be reported as driving
    obs.update(0.0, [60, 60, 60, 60], [4000, 4000, 3000, 3000])
    for k in range(1, 50):
        est = obs.update(0.01 * k, [60, 60, 60 + 0.2 * k, 60], [4000, 4000, 3000, 3000])
        assert est.torque[2] <= 0.0


def test_standstill_hold_and_reversing_stay_finite_and_flag_degraded():
    cfg = cfg_with("fwd")
    obs = Observer(cfg)
    load = [4000, 4000, 3000, 3000]
    est = obs.update(0.0, [3.0] * 4, load)
    assert est.degraded and est.reset  # just initialised
    t, w = 0.0, 3.0
    seen = []
    for _ in range(600):  # decelerate to standstill, rest, then reverse slowly
        t += 0.01
        w = max(w - 0.1, 0.0) if t < 3.0 else max(w - 0.01, -2.0)
        est = obs.update(t, [w] * 4, load)
        seen.append(est)
        assert all(np.isfinite(est.torque)) and np.isfinite(est.speed)
        assert all(np.isfinite(est.force))
    rest = [e for e in seen if 1.0 < e.t < 3.0]
    assert all(e.degraded for e in rest)
    assert max(abs(e.speed) for e in rest) < 0.05
    assert max(abs(x) for e in rest for x in e.torque) < 50.0  # no chatter at rest
    assert seen[-1].speed < -0.3  # it follows the car backwards
    assert seen[-1].resets == 0


def test_init_from_first_measurement_and_reset():
    obs = Observer(cfg_with("fwd"))
    omega = [70.0, 70.0, 69.0, 69.0]
    est = obs.update(1.0, omega, [4000, 4000, 3000, 3000])
    rr = 0.31 - 0.28 * 3000 / 200e3
    assert est.speed == pytest.approx(69.0 * rr)  # from the undriven wheels
    assert est.reset and est.resets == 0
    assert obs.update(1.0, omega, [4000] * 4) is est  # not later: nothing changes
    obs.reset()
    assert obs.estimate is None
    est2 = obs.update(1.01, [10.0] * 4, [4000] * 4)
    assert est2.reset and est2.speed == pytest.approx(10.0 * (0.31 - 0.28 * 4000 / 200e3))


def test_long_gap_reinitialises_and_counts():
    obs = Observer(cfg_with())
    obs.update(0.0, [50.0] * 4, [4000] * 4)
    obs.update(0.01, [50.0] * 4, [4000] * 4)
    est = obs.update(2.0, [30.0] * 4, [4000] * 4)
    assert est.reset and est.resets == 1 and est.degraded


@pytest.mark.parametrize("field", ["vx", "w", "tau", "bias"])
def test_non_finite_state_is_caught_and_reset(field):
    # A poisoned state makes the step non-finite (the compiled module's step cannot be
    # monkeypatched: its internal calls are native, so the state itself is poisoned here).
    obs = Observer(cfg_with("fwd"))
    obs.update(0.0, [50.0] * 4, [4000] * 4)
    assert obs.state is not None
    nan = float("nan")
    s = obs.state
    if field == "bias":
        obs.state = s._replace(loop=s.loop._replace(bias=nan))
    else:
        obs.state = s._replace(**{field: nan if field == "vx" else (nan,) * 4})
    est = obs.update(0.01, [50.0] * 4, [4000] * 4)
    assert est.reset and est.resets == 1 and np.isfinite(est.speed)
    assert all(np.isfinite(est.torque)) and all(np.isfinite(est.force))


def test_bad_inputs_raise_clear_errors():
    obs = Observer(cfg_with())
    with pytest.raises(ValueError, match="omega needs 4"):
        obs.update(0.0, [1.0, 2.0, 3.0], [4000] * 4)
    with pytest.raises(ValueError, match="load must be finite"):
        obs.update(0.0, [1.0] * 4, [4000, float("nan"), 1, 1])
    with pytest.raises(ValueError, match="t must be finite"):
        obs.update(float("inf"), [1.0] * 4, [4000] * 4)


physical_inputs = st.lists(
    st.tuples(
        st.floats(1e-4, 0.2),  # time step [s]
        st.lists(st.floats(-300.0, 300.0), min_size=4, max_size=4),  # omega [rad/s]
        st.lists(st.floats(0.0, 20_000.0), min_size=4, max_size=4),  # load [N]
        st.sampled_from([None, True, False]),
    ),
    min_size=1,
    max_size=30,
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    physical_inputs,
    st.sampled_from(["awd", "fwd", "rwd"]),
    st.floats(50.0, 2000.0),
    st.sampled_from(list(SURFACES)),
)
def test_random_physical_inputs_never_give_non_finite_outputs(seq, drivetrain, theta, surface):
    law = SURFACES[surface]
    cfg = dataclasses.replace(
        cfg_with(drivetrain, theta), tire=dataclasses.replace(BASE.tire, front=law, rear=law)
    )
    obs = Observer(cfg)
    t = 0.0
    for dt, omega, load, brake in seq:
        t += dt
        est = obs.update(t, omega, load, brake)
        values = (*est.torque, *est.force, est.speed)
        assert all(math.isfinite(v) for v in values), (est, omega, load)



@pytest.mark.slow
@pytest.mark.parametrize("with_status", [False, True])
def test_fwd_full_acceleration_of_the_simulator_stays_locked(with_status):
    """Regression, against the independent simulator's sensors: the free-rolling feedback once
    diverged at the launch (speed error 80 m/s) when the brake status said "free" while the
    toothed-wheel sensors still read 0 or one tooth on some wheels."""
    from torque_observer.inject import generate
    from torque_observer.sim import load_scenario

    traffic = generate(load_scenario("full-acceleration", {"duration": 8.0}))
    ws, wl = traffic.samples["WheelSpeeds"], traffic.samples["WheelLoads"]
    wheels = ("FL", "FR", "RL", "RR")
    obs = Observer(cfg_with("fwd"))
    speed, rear = [], []
    for k, t in enumerate(ws["sample_time"]):
        j = max(0, int(np.searchsorted(wl["sample_time"], t, side="right")) - 1)
        est = obs.update(t, [ws[f"WheelSpeed_{w}"][k] for w in wheels],
                         [wl[f"WheelLoad_{w}"][j] for w in wheels],
                         False if with_status else None)
        speed.append(est.speed)
        rear.append(est.torque[2:])
    t = np.asarray(ws["sample_time"])
    vx = np.interp(t, traffic.truth["time"], traffic.truth["vx"])
    fast = vx > 5.0
    assert np.abs(np.asarray(speed) - vx)[fast].max() < 0.3
    assert np.abs(np.asarray(rear))[fast].mean() < 20.0


def launch_drive(t):
    f = ramp(t, 0.2, 0.4, 0, 1)
    return (1000 * f, 1000 * f, 0.0, 0.0)


@pytest.mark.parametrize("theta", [100.0, 700.0])
@pytest.mark.parametrize("with_status", [False, True])
def test_fwd_launch_from_standstill_with_a_sensor_that_reads_zero_when_slow(theta, with_status):
    """A launch with a tyre mismatch, through sensors that read 0 when slow, in the twin."""
    truth = dataclasses.replace(cfg_with("fwd"), tire=MISMATCH)
    run = simulate(truth, 0.0, 4.0, launch_drive, lambda t: (0,) * 4, accel_loads, 100.0)
    omega = np.where(np.abs(run.omega) < 1.5, 0.0, run.omega)  # sensors read 0 below 1.5 rad/s
    sensed = dataclasses.replace(run, omega=omega)
    brake = np.zeros(len(run.t), dtype=bool) if with_status else None
    tq, _, sp, _ = run_observer(Observer(cfg_with("fwd", theta)), sensed, brake)
    fast = run.vx > 3.0
    assert np.abs(sp - run.vx)[fast].max() < 0.3
    late = run.t > 2.5
    assert np.abs(tq[late, 2:]).max() < 20.0


def test_speed_is_carried_to_the_publishing_time(braking_1k):
    run = subsample(braking_1k, 10)
    obs = Observer(cfg_with())
    for k in range(len(run.t)):
        est = obs.update(run.t[k], run.omega[k], run.load[k])
        if run.t[k] >= 2.0:
            break
    true_accel = np.gradient(braking_1k.vx, braking_1k.t)[round(est.t * 1000)]
    assert est.accel == pytest.approx(true_accel, rel=0.01)
    later = np.interp(est.t + 0.007, braking_1k.t, braking_1k.vx)
    assert abs(est.speed_at(est.t + 0.007) - later) < 0.002
    assert est.speed_at(est.t - 1.0) == est.speed  # never backwards
    assert est.speed_at(est.t + 1.0, max_age=0.01) == pytest.approx(est.speed + 0.01 * est.accel)


def test_fwd_speed_lost_by_a_law_that_saturates_too_early_is_recovered():
    """A tyre law fitted on gentle braking only (mu <= 0.6) cannot give the launch's force: the
    model's speed falls behind the car. Free-rolling rear wheels catch that: beyond any free
    rolling slip the speed is re-anchored on them (and flagged degraded while torques settle),
    and within it the PI loop's driven-axle bias supplies the missing force."""
    truth = cfg_with("fwd")
    run = simulate(truth, 2.0, 4.0, launch_drive, lambda t: (0,) * 4, accel_loads, 100.0)
    weak = Burckhardt(0.6, 23.99, 0.0)
    cfg = dataclasses.replace(cfg_with("fwd"), tire=dataclasses.replace(BASE.tire, front=weak))
    obs = Observer(cfg)
    ests = [obs.update(run.t[k], run.omega[k], run.load[k]) for k in range(len(run.t))]
    speed = np.array([e.speed for e in ests])
    assert np.abs(speed - run.vx)[run.t > 1.0].max() < 0.2
    tq = np.array([e.torque for e in ests])
    late = run.t > 2.5
    # the bias put the missing force on the driven wheels: their torques are right again
    assert np.abs(tq[late, :2] - run.torque[late, :2]).mean() < 0.02 * np.abs(run.torque).max()
    assert np.abs(tq[late, 2:]).max() < 20.0
    # without the free-rolling reference (awd) the same law loses the speed for good
    lost = Observer(dataclasses.replace(cfg, vehicle=dataclasses.replace(cfg.vehicle,
                                                                         drivetrain="awd")))
    sp_awd = np.array([lost.update(run.t[k], run.omega[k], run.load[k]).speed
                       for k in range(len(run.t))])
    fwd_err = np.abs(speed - run.vx)[late].max()
    assert np.abs(sp_awd - run.vx)[late].max() > 3.0 * fwd_err


def test_speed_feedback_must_stay_inside_the_observer_bandwidth():
    import yaml

    from torque_observer.config import parse_config
    from torque_observer.errors import ConfigError

    tree = yaml.safe_load(DEFAULT_CONFIG.read_text())
    tree["observer"].update(theta=50.0, speed_feedback=12.0)
    with pytest.raises(ConfigError, match=r"observer.speed_feedback: must be <= .* = 10, got 12"):
        parse_config(tree)
    # and inside the sample rate (0.2 rad per sample): 40 rad/s at 100 Hz diverged
    tree["observer"].update(theta=700.0, speed_feedback=40.0, rate_hz=100.0)
    with pytest.raises(ConfigError, match=r"observer.speed_feedback: must be <= .* = 20, got 40"):
        parse_config(tree)
    tree["observer"].update(rate_hz=200.0)
    assert parse_config(tree).observer.speed_feedback == 40.0


def test_speed_loop_stays_stable_when_samples_come_slower_than_configured(fwd_accel_mismatch):
    """A 20 Hz bus with the 100 Hz configuration's loop gain (10 rad/s, 0.5 rad per sample):
    the loop's bandwidth is capped per sample (0.2 rad), so the speed stays locked."""
    run = subsample(fwd_accel_mismatch, 5)
    cfg = dataclasses.replace(cfg_with("fwd", 100.0), observer=dataclasses.replace(
        cfg_with("fwd", 100.0).observer, speed_feedback=10.0))
    tq, _, sp, _ = run_observer(Observer(cfg), run)
    assert np.abs(sp - run.vx)[run.t > 1.0].max() < 0.05
    assert np.all(np.isfinite(tq))


def test_a_speed_lost_beyond_the_free_rolling_slip_is_re_anchored_and_flagged():
    """However the model lost the speed (here: knocked 20 % off at 2 s), free-rolling rear wheels
    give it back at once, flagged degraded while the torques settle."""
    run = simulate(cfg_with("fwd"), 2.0, 4.0, launch_drive, lambda t: (0,) * 4, accel_loads, 100.0)
    obs = Observer(cfg_with("fwd"))
    ests = []
    for k in range(len(run.t)):
        if abs(run.t[k] - 2.0) < 1e-9:
            assert obs.state is not None
            obs.state = obs.state._replace(vx=0.8 * obs.state.vx)
        ests.append(obs.update(run.t[k], run.omega[k], run.load[k], False))
    speed = np.array([e.speed for e in ests])
    degraded = np.array([e.degraded for e in ests])
    after = run.t >= 2.0 + 0.02
    assert np.abs(speed - run.vx)[after].max() < 0.05  # re-anchored on the rear wheels
    assert degraded[(run.t > 2.0) & (run.t < 2.05)].all()
    assert not degraded[run.t > 2.2].any()
    tq = np.array([e.torque for e in ests])
    settled_ = run.t > 2.3
    assert np.abs(tq - run.torque)[settled_].max() < 0.01 * np.abs(run.torque).max()


# ------------------------------------------------------------------------- output smoother


def smoothed(cfg: Config, smoothing: float, band: float = 20.0, theta: float = 100.0) -> Config:
    return dataclasses.replace(cfg, observer=dataclasses.replace(
        cfg.observer, theta=theta, smoothing=smoothing, smoothing_band=band))


def test_smoother_off_by_default_and_bit_identical_when_off(steps_100):
    assert ObserverConfig().smoothing == 0.0  # a configuration without the key: off
    a = run_observer(Observer(cfg_with()), steps_100)
    b = run_observer(Observer(smoothed(cfg_with(), 0.0, theta=700.0)), steps_100)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)


def test_smoother_lowers_the_tone_wheel_noise_in_steady_braking(braking_1k):
    """Twin truth with a per-wheel periodic 'pitch-error' pattern plus white noise on the
    wheel speeds (as the simulator's 48-tooth wheel gives): the smoothed torques are closer to
    the twin's truth than the raw ones once braking is established, by a clear margin."""
    run = subsample(braking_1k, 10)
    rng = np.random.default_rng(3)
    angle = np.cumsum(run.omega, axis=0) * 0.01
    pattern = 0.05 * np.sin(angle * 7.0 + rng.uniform(0, 6.3, 4))
    pattern += rng.normal(0, 0.03, run.omega.shape)
    noisy = TwinRun(run.t, run.omega + pattern, run.load, run.torque, run.force, run.vx)
    mask = settled(run.t, [(0.5, 0.8)], settle=0.2)
    errs = []
    for sm in (0.0, 0.05):
        tq, _, _, deg = run_observer(Observer(smoothed(cfg_with(), sm)), noisy)
        m = mask & ~deg
        errs.append(np.abs(tq - run.torque)[m].mean(axis=0))
    raw, smooth = errs
    assert np.all(smooth < 0.8 * raw), (raw, smooth)


def test_smoother_never_lags_the_observer_by_more_than_its_band(steps_100):
    """Brake steps both ways: the smoothed torque stays within the band of the raw one (forces
    within band / R0), so a real step reaches the output at once, less at most the band."""
    band = 15.0
    raw = run_observer(Observer(smoothed(cfg_with(), 0.0)), steps_100)
    sm = run_observer(Observer(smoothed(cfg_with(), 0.2, band)), steps_100)
    assert np.abs(sm[0] - raw[0]).max() <= band + 1e-9
    assert np.abs(sm[1] - raw[1]).max() <= band / BASE.vehicle.free_radius + 1e-6
    assert np.abs(sm[0] - raw[0]).max() > 0.5 * band  # it does smooth (and hits the band)
    assert np.array_equal(sm[2], raw[2])  # the speed is not smoothed


def test_smoother_step_restarts_and_low_passes():
    from torque_observer.observer.core import initial_state
    from torque_observer.observer.smoother import Smoothed, smooth

    p = smoothed(cfg_with(), 0.1).observer_params()
    s0 = initial_state(p, 0.0, (80.0,) * 4, (4000.0,) * 4)
    iw = p.vehicle.inertia
    s = s0._replace(t=0.01, tau=tuple(110.0 / iw[i] for i in range(4)), force=(330.0,) * 4)
    prev = Smoothed(0.0, (100.0,) * 4, (300.0,) * 4)
    out = smooth(p, prev, s, False)
    a = 0.01 / 0.11
    assert out.torque == pytest.approx((100.0 + a * 10.0,) * 4)
    assert out.force == pytest.approx((300.0 + a * 30.0,) * 4)
    raw = ((110.0,) * 4, (330.0,) * 4)
    for restarted in (smooth(p, prev, s, True), smooth(p, None, s, False),
                      smooth(p, Smoothed(0.02, prev.torque, prev.force), s, False)):
        assert restarted.torque == pytest.approx(raw[0]) and restarted.force == raw[1]


def test_smoother_leaves_degraded_estimates_raw():
    """Below low_speed (degraded) the smoothed and the unsmoothed observers agree exactly."""
    rng = np.random.default_rng(5)
    a, b = Observer(smoothed(cfg_with(), 0.1)), Observer(smoothed(cfg_with(), 0.0))
    for k in range(200):
        om = tuple(3.0 + rng.normal(0, 0.2, 4))  # ~0.9 m/s: below low_speed
        ea, eb = a.update(0.01 * k, om, (4000.0,) * 4), b.update(0.01 * k, om, (4000.0,) * 4)
        assert ea.degraded and ea.torque == eb.torque and ea.force == eb.force


def test_smoothing_config_is_validated():
    from torque_observer.config import parse_config
    from torque_observer.errors import ConfigError

    with pytest.raises(ConfigError) as ei:
        parse_config({"observer": {"smoothing": -0.1, "smoothing_band": 0}}, "x.yaml")
    text = str(ei.value)
    assert "observer.smoothing" in text and "observer.smoothing_band" in text


# ------------------------------------------------------ speed loop: ramps, brake release, settle


def slow_drive(t):
    f = ramp(t, 0.3, 0.5, 0.2, 0.2) if t < 0.5 else ramp(t, 0.5, 3.5, 0.2, 1.0)
    return (1000 * f, 1000 * f, 0.0, 0.0)


def test_speed_loop_follows_a_ramping_tyre_mismatch_without_phantom():
    """Drive torque ramping over 3 s on tyres the observer's law gets wrong: the driven axle's
    force error ramps too. The third-order loop (bias and bias rate) follows a ramp with no
    steady speed error, so the rear (free-rolling) estimates stay near zero during the ramp.
    (The second-order loop of 7890f9d read 12.0 N m and 0.006 m/s here; this one 1.7 N m and
    0.0009 m/s.)"""
    truth = dataclasses.replace(cfg_with("fwd"), tire=MISMATCH)
    run = simulate(truth, 6.0, 4.0, slow_drive, lambda t: (0,) * 4, accel_loads, 100.0)
    tq, _, sp, _ = run_observer(Observer(cfg_with("fwd", 100.0)), run)
    ramping = (run.t > 1.5) & (run.t < 3.5)
    assert np.abs(tq[ramping, 2:]).max() < 5.0
    assert np.abs(sp - run.vx)[ramping].max() < 0.003


def test_speed_loop_waits_free_delay_after_a_brake_release():
    """A rear brake torque released with the brake status: for free_delay the residual torque
    (hydraulic lag) is not taken as a speed error; after it, the loop acts."""
    from torque_observer.observer.core import initial_state, step

    cfg = cfg_with("fwd", 100.0)
    p = cfg.observer_params()
    assert p.drivetrain.free_delay == cfg.observer.free_delay == 0.1
    om, fz = (80.0,) * 4, (4000.0, 4000.0, 3000.0, 3000.0)
    s = initial_state(p, 0.0, om, fz)
    s, free = step(p, s, 0.01, om, fz, brake=True)
    assert free == (False,) * 4 and s.loop.t_free == math.inf
    # a residual rear braking torque the observer still carries when the pedal is released
    s = s._replace(tau=(s.tau[0], s.tau[1], s.tau[2] - 100.0, s.tau[3] - 100.0),
                   loop=s.loop._replace(bias=0.0))
    vx_seen = []
    for k in range(2, 40):
        s, free = step(p, s, 0.01 * k, om, fz, brake=False)
        assert free == (False, False, True, True) and s.loop.t_free == pytest.approx(0.02)
        vx_seen.append((0.01 * k, s.loop.bias))
    before = [b for t, b in vx_seen if t - 0.02 < p.drivetrain.free_delay - 1e-9]
    after = [b for t, b in vx_seen if t - 0.02 >= p.drivetrain.free_delay + 0.02]
    assert all(b == 0.0 for b in before)
    assert after and all(abs(b) > 1.0 for b in after)


def test_degraded_for_settle_time_after_rising_above_low_speed():
    truth = cfg_with("fwd")
    run = simulate(truth, 0.5, 3.0, launch_drive, lambda t: (0,) * 4, accel_loads, 100.0)
    cfg = cfg_with("fwd", 100.0)
    obs = Observer(cfg)
    ests = [obs.update(run.t[k], run.omega[k], run.load[k]) for k in range(len(run.t))]
    speed = np.array([e.speed for e in ests])
    deg = np.array([e.degraded for e in ests])
    low = cfg.observer.low_speed
    cross = run.t[np.argmax(speed >= low)]
    settle = obs.params.settle_time
    assert settle == pytest.approx(max(10 / 100.0, 2 / cfg.observer.speed_feedback))
    assert deg[(run.t >= cross) & (run.t < cross + settle - 0.011)].all()
    assert not deg[run.t > cross + settle + 0.011].any()


def test_numpy_scalars_work_as_python_numbers():
    """The compiled module checks argument types at the call: numpy's float32 times and bool_
    brake flags (what indexing a numpy array gives) must give the same estimates as floats and
    bools."""
    cfg = cfg_with("fwd", 100.0)
    a, b = Observer(cfg), Observer(cfg)
    for k in range(200):
        t = k / 64.0  # exact in float32
        om = (80.0 - 0.1 * k, 80.0 - 0.1 * k, 81.0 - 0.1 * k, 81.0 - 0.1 * k)
        load = np.array([4500.0, 4500.0, 2500.0, 2500.0])
        ea = a.update(np.float32(t), np.asarray(om, dtype=np.float32), load, np.bool_(k > 100))
        eb = b.update(t, tuple(float(np.float32(x)) for x in om), tuple(load), k > 100)
        assert ea == eb


@pytest.mark.parametrize("theta, h", [(700.0, 0.01), (100.0, 0.0123), (700.0, 1e-7)])
def test_hold_is_the_exact_first_order_hold(theta, h):
    """The named hold coefficients against the system they discretise, integrated directly:
    ``z' = A z + v(t)`` with ``v`` linear between two samples (scipy's ``expm`` of the
    augmented matrix gives the exact first-order-hold step)."""
    from scipy.linalg import expm

    from torque_observer.observer.hold import advance, hold

    A = np.array([[-2 * theta, 1.0], [-theta * theta, 0.0]])
    # augmented state (z, v, v') with z' = A z + v, v'' = 0: its matrix exponential is exact
    M = np.zeros((6, 6))
    M[:2, :2], M[:2, 2:4], M[2:4, 4:6] = A, np.eye(2), np.eye(2)
    E = expm(M * h)
    w0, t0, om0, u0, om1, u1 = 80.0, -3.0, 79.5, -2.0, 79.0, -2.5
    v0 = np.array([2 * theta * om0 + u0, theta**2 * om0])
    v1 = np.array([2 * theta * om1 + u1, theta**2 * om1])
    want = E[:2] @ np.concatenate([[w0, t0], v0, (v1 - v0) / h])
    rows = hold(theta, h)
    got = (advance(rows.w, w0, t0, om0, u0, om1, u1), advance(rows.tau, w0, t0, om0, u0, om1, u1))
    assert got == pytest.approx(want, rel=1e-9, abs=1e-9 * theta**2)


def test_observer_takes_params_or_a_config():
    """``Observer(config)`` and ``Observer(config.observer_params())`` are the same observer."""
    cfg = cfg_with("fwd", 100.0)
    a, b = Observer(cfg), Observer(cfg.observer_params())
    for k in range(50):
        om = (80.0 - 0.2 * k, 80.0 - 0.2 * k, 81.0 - 0.2 * k, 81.0 - 0.2 * k)
        assert a.update(0.01 * k, om, (4500.0,) * 4) == b.update(0.01 * k, om, (4500.0,) * 4)
    with pytest.raises(AttributeError):
        Observer(object())  # type: ignore[arg-type]
