"""The car's brake balance as the split between the axles (``observer.brake_balance``).

The figures are the independent simulator's truth against the estimates of the daemon's replay
path (``evaluate.run_scenario``), the observer not told about the road; the car's configuration
is the simulated car's, the overlays docs/results.md uses (docs/results/config/).
"""

from __future__ import annotations

import math

import pytest

from scenario_runs import CAR, OVERLAYS, config_errors, pct, run
from torque_observer.config import load_config, parse_config, read_yaml, to_dict
from torque_observer.merge import merge
from torque_observer.observer import Observer
from torque_observer.sim.params import BrakeParams


def test_the_overlay_is_the_simulators_balance():
    """The overlay's share is the simulator's gains' (the same line pressure at every wheel)."""
    b = BrakeParams()
    cfg = load_config(CAR, [OVERLAYS / "brake-balance.yaml"]).observer.brake_balance
    assert cfg is not None
    assert cfg.front_share == pytest.approx(b.front_gain / (b.front_gain + b.rear_gain), abs=1e-4)


@pytest.mark.slow
def test_worn_front_tyres_braking_only_are_split_by_the_balance():
    """Worn front tyres (70 % friction) in a stop with no traction before it: the law's split
    puts 27 % of peak on the rears; with the brake balance known every wheel is within 3 %
    (issue 12's worn-tyre target). The balance moves the scales' ratio, the accelerometer's
    witness their common level: the front's falls towards the tyres' friction."""
    _, before = run("worn-front-tires", "accelerometer")
    r, after = run("worn-front-tires", "accelerometer", "brake-balance")
    assert max(pct(before)) > 20.0  # the case is a real one
    assert max(pct(after)) <= 3.0, pct(after)
    front, rear = r.friction[-1]
    assert front < 0.8 and front / rear < 0.8


@pytest.mark.slow
def test_the_witness_learns_the_level_of_the_two_scales():
    """Worn front tyres braking only, the issue's configuration with the accelerometer, the
    friction scale and the calibrated balance: in braking only the scales' ratio is the
    balance's; their common level, and with it the speed, is the accelerometer's witness's in
    the stop's first second (docs/design.md s.7). Without it the scales ended at 0.88 and 1.50
    (the rear at its bound) and the speed 0.37 m/s off; now the front is within 10 % of the
    simulator's friction, the rear within 20 % of its, every wheel within 3 % of peak and the
    speed within 0.25 m/s. Where the law is right (nominal braking) the level stays within 3 %
    of 1."""
    from torque_observer.sim import load_scenario

    truth = load_scenario("worn-front-tires").vehicle.friction_scale
    _, m = run("worn-front-tires", "accelerometer", "friction", "brake-balance-calibrated")
    front, rear = m.friction_end
    assert front == pytest.approx(truth[0], rel=0.1), (m.friction_end, truth)
    assert rear == pytest.approx(truth[1], rel=0.2), (m.friction_end, truth)
    assert max(pct(m)) <= 3.0, pct(m)
    assert m.speed_max <= 0.25, m.speed_max
    assert max(m.beyond_2sigma) <= 5.0 and max(m.sigma_ratio) <= 3.0
    _, n = run("nominal-braking", "accelerometer", "friction", "brake-balance-calibrated")
    for k in n.friction_end:
        assert k == pytest.approx(1.0, abs=0.03), n.friction_end


@pytest.mark.slow
def test_nominal_braking_keeps_its_scales_with_the_right_balance():
    """Where the law is right the right balance moves little: the scales stay within 5 % of 1
    and no wheel's error grows by more than 0.25 point (the rears' 0.1-0.2: the adaptation's
    noise, docs/results.md "The brake balance")."""
    r, after = run("nominal-braking", "accelerometer", "brake-balance")
    _, before = run("nominal-braking", "accelerometer")
    for k in r.friction[-1]:
        assert abs(k - 1.0) < 0.05
    for a, b in zip(pct(after), pct(before), strict=True):
        assert a <= b + 0.25


@pytest.mark.slow
def test_the_uncertainty_stays_honest_with_the_balance():
    """The witness's term gives way to the split's miss and the balance's sigma while the
    balance holds: the error stays within 2 sigma (<= 5 % beyond) and sigma within 3x of the
    RMS error on the worn tyres it mends and the icy road."""
    for scenario in ("worn-front-tires", "icy-road"):
        _, m = run(scenario, "accelerometer", "friction", "brake-balance")
        assert max(m.beyond_2sigma) <= 5.0, (scenario, m.beyond_2sigma)
        assert max(m.sigma_ratio) <= 3.0, (scenario, m.sigma_ratio)


@pytest.mark.slow
def test_a_wrong_balance_raises_the_mismatch_flag_where_the_law_is_right():
    """A balance 0.05 off moves both scales on nominal braking, where the law is right; the
    torques go wrong, and ModelMismatch says the law and the car disagree."""
    _, right = run("nominal-braking", "accelerometer", "brake-balance")
    _, wrong = run("nominal-braking", "accelerometer", "brake-balance-wrong")
    assert max(pct(wrong)) > 5.0  # what the wrong prior costs
    assert right.mismatch_pct < 10.0 < 50.0 < wrong.mismatch_pct


def test_the_scales_hold_without_a_brake_signal():
    """The balance needs the brake on: without a brake status nothing adapts."""
    obs = Observer(load_config(CAR, [OVERLAYS / "brake-balance.yaml"]))
    r = 0.31
    for k in range(300):
        t = 0.01 * k
        v = 25.0 - 6.0 * t
        est = obs.update(t, [v / r * 0.97] * 2 + [v / r * 0.98] * 2, [4500.0] * 2 + [2500.0] * 2)
    assert est.scale == (1.0, 1.0)
    assert obs.state is not None and obs.state.split == math.inf


def test_bad_balances_name_their_key():
    base = read_yaml(CAR)
    bad = {"front_share": 1.2, "sigma": -0.1, "max_decel": "high", "time": 0, "ratio": 2}
    errors = config_errors(merge(base, {"observer": {"brake_balance": bad}}))
    for key in ("front_share", "sigma", "max_decel", "time", "ratio"):
        assert any(e.startswith(f"observer.brake_balance.{key}:") for e in errors), errors
    errors = config_errors(merge(base, {"observer": {"brake_balance": {"sigma": 0.01}}}))
    assert errors == ["observer.brake_balance.front_share: is required"]
    errors = config_errors(merge(base, {"observer": {"brake_balance": 0.7}}))
    assert errors == ["observer.brake_balance: must be a mapping, got float"]


def test_the_balance_is_off_by_default_and_printed_when_set():
    assert load_config(CAR).observer.brake_balance is None
    assert to_dict(load_config(CAR).observer)["brake_balance"] is None
    tree = to_dict(load_config(CAR, [OVERLAYS / "brake-balance.yaml"]))
    assert tree["observer"]["brake_balance"] == {
        "front_share": 0.7014, "sigma": 0.01, "max_decel": 10.0, "time": 0.2}
    # what check-config prints loads again to the same configuration
    again = parse_config(tree, "printed")
    assert again.observer.brake_balance == load_config(
        CAR, [OVERLAYS / "brake-balance.yaml"]).observer.brake_balance


def test_compiled_and_pure_give_the_same_estimates_with_the_balance():
    """The balance's step, compiled (mypyc) and as plain Python: the same estimates to the bit,
    on a stop whose fronts slip more than the balance says (so the scales move)."""
    from torque_observer.compiled import load_pure

    pure = load_pure("observer.core")
    cfg = load_config(CAR, [OVERLAYS / "brake-balance.yaml"])
    a, b = Observer(cfg), pure.Observer(cfg)
    v = 25.0
    for k in range(250):
        brake = k >= 50  # rolling free first: the speed from the rear wheels
        v -= 0.05 if brake else 0.0
        w = v / 0.305
        omega = (0.95 * w, 0.95 * w, 0.985 * w, 0.985 * w) if brake else (w, w, w, w)
        load = (4900.0, 4900.0, 1950.0, 1950.0)
        t = 0.01 * k + (0.002 if k % 7 == 0 else 0.0)
        ea, eb = a.update(t, omega, load, brake), b.update(t, omega, load, brake)
        assert repr(ea) == repr(eb), k
    assert ea.scale != (1.0, 1.0)


#: The issue's configuration without the accelerometer: the calibrated law and tuning, and the
#: balance ``calibrate --brake-balance`` measured (docs/results.md "The brake balance without
#: the accelerometer").
NO_AX = ("calibrated", "tuning", "brake-balance-calibrated")


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["worn-front-tires", "worn-front-drive"])
def test_without_the_accelerometer_the_balance_reports_the_truths_scales(scenario):
    """Without the accelerometer the common level of the two scales is not observable in
    braking; the balance used to let it follow the speed's drift, and worn front tyres read a
    rear of 1.50 (its bound) on sound rear tyres. The undriven rear now keeps its calibrated
    1 and the front takes the ratio: both within 10 % of the simulator's friction."""
    from torque_observer.sim import load_scenario

    truth = load_scenario(scenario).vehicle.friction_scale
    _, m = run(scenario, *NO_AX)
    est = m.friction_end
    assert est[0] == pytest.approx(truth[0], rel=0.1), (est, truth)
    assert est[1] == pytest.approx(truth[1], rel=0.1), (est, truth)
    assert max(pct(m)) <= 3.0, pct(m)


@pytest.mark.slow
def test_without_the_accelerometer_the_known_split_takes_the_drivens_law_off_the_rear():
    """worn-front-drive without the accelerometer, the balance known: the driven law's scale
    error the slope puts on the undriven rear is the split's, which the balance holds; the
    rear's sigma over-stated its error 5x, now within 3x, and still <= 5 % beyond 2 sigma."""
    _, m = run("worn-front-drive", *NO_AX)
    assert max(m.beyond_2sigma) <= 5.0, m.beyond_2sigma
    assert 1.0 / 3.0 <= m.sigma_ratio[1] <= 3.0, m.sigma_ratio


@pytest.mark.parametrize("off", [0.25, -0.25])
def test_the_level_before_the_loads_reads_the_sensor_with_the_chassis_rows_offset(off):
    """With the car's level load share, before the loads have measured the offset, the level of
    the two scales (:func:`.observer.balance.level`) reads the measured total with the offset
    the chassis row takes (:func:`.observer.aided.row_offset`, the start's split of the sum),
    as the row and the friction ceiling do. The truth: a level road, a braking at the law's own
    forces at the calibrated scales, the sensor's offset ``off`` within its bound, the sum the
    filter learnt from the references that offset; the witness then says the scales are right,
    and they stay at 1 over 50 samples. With the filter's own offset within its bound (here 0.2
    of the sum, the covariances' share) the level missed the offset's other 0.8, 0.19 m/s^2 of a
    4.6 m/s^2 braking (4.2 %, beyond the witness's own error of 3.3 % at 40 m/s), and the
    scales fell or rose by 0.8 %."""
    from torque_observer.model import G
    from torque_observer.observer.aided import AidState, _law, row_offset
    from torque_observer.observer.balance import level

    p = load_config(CAR, [OVERLAYS / "accelerometer.yaml", OVERLAYS / "friction.yaml",
                          OVERLAYS / "brake-balance-calibrated.yaml",
                          OVERLAYS / "static-load-calibrated.yaml"]).observer_params()
    m, ap = p.vehicle, p.aid
    assert ap.loads
    v = 40.0
    fz = (4300.0, 4300.0, 2600.0, 2600.0)
    wr = (v * 0.97, v * 0.97, v * 0.985, v * 0.985)  # braking, within max_slip
    total = _law(m, v, wr, fz, (1.0, 1.0), math.inf)[0]
    assert total < -0.3 * m.mass * G
    c = 1.0 / (1.0 + m.pitch_gain)
    ax = (total - m.drag_k * v * v) / m.mass / c + ap.offset + off  # the truth's tyres + offset
    s_off = off * c  # the filter's sum: the offset (a level road)
    gam, o = 0.8 * s_off, 0.2 * s_off  # split by the covariances, the loads not yet in
    a = AidState(v, gam, 0.01, 0.0, 1e-4, 0.0, v_kin=v, off=o, held=0.5,
                 share_ref=0.6, loaded=False, taken=row_offset(ap, False, gam, o))
    scale = (1.0, 1.0)
    for _ in range(50):
        scale = level(p, a, ax, wr, wr, fz, scale, 0.01)
    assert scale == pytest.approx((1.0, 1.0), abs=0.002)
