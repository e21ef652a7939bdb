"""The coasting's force balance (docs/design.md s.7, "The free wheels' rolling slip" and "The
force balance's offset"): the free wheels roll slower than the car by their rolling slip, and
with the car's level share the balance reads the accelerometer's offset while coasting, so
the aided filter's speed references and its force balance agree and the sum of grade and
offset the references give is the truth's. Against the simulator's truth."""

from __future__ import annotations

import numpy as np
import pytest

from scenario_runs import car
from torque_observer.observer.aided import grade_force
from torque_observer.observer.core import _radii
from torque_observer.observer.drivetrain import free_speed

WHEELS = ("FL", "FR", "RL", "RR")
REARS = (False, False, True, True)


def _truth(scenario: str, over: dict[str, object] | None = None):
    from torque_observer.inject import generate
    from torque_observer.sim import load_scenario

    traffic = generate(load_scenario(scenario, over))
    tr = traffic.truth
    tt = np.asarray(tr["time"], dtype=float)

    def at(key: str, t: float) -> float:
        return float(np.interp(t, tt, np.asarray(tr[key], dtype=float)))

    return traffic, tt, at


def test_the_free_wheels_speed_less_their_rolling_slip_is_the_cars():
    """On the simulator's downhill stop, coasting (0.3-1.0 s: every wheel free), the rear
    wheels' true surface speed ``omega Rr`` with the observer's radii lags the truth's speed
    by their rolling slip (rolling resistance and the wheels' spin-up: ~0.07 % of 20 m/s,
    plus the radius factor's 0.02 %); less the slip the law's zero-slip slope gives their
    free-rolling force, it is the car's to a third of that."""
    cfg = car("accelerometer", "static-load")
    p = cfg.observer_params()
    m = p.vehicle
    _, tt, at = _truth("downhill-stop")
    raw, corr = [], []
    for t in tt[(tt >= 0.3) & (tt <= 1.0)][::10]:
        om = tuple(at(f"omega_{w}", t) for w in WHEELS)
        fz = tuple(at(f"load_{w}", t) for w in WHEELS)
        rl, wr = _radii(m, (1.0, 1.0), om, list(fz))
        vref = 0.5 * (wr[2] + wr[3])
        v = free_speed(m, vref, om, tuple(wr), fz, tuple(rl), (1.0, 1.0), REARS,
                       p.drivetrain, at("dvx_dt", t))
        raw.append(vref - at("vx", t))
        corr.append(v - at("vx", t))
    assert np.mean(raw) < -0.012
    assert abs(np.mean(corr)) < abs(np.mean(raw)) / 3.0
    # no reference, no speed
    nan = float("nan")
    none = free_speed(m, nan, om, tuple(wr), fz, tuple(rl), (1.0, 1.0), REARS, p.drivetrain,
                      0.0)
    assert none != none


def _coast(scenario: str, over: dict[str, object] | None):
    """The filter's sum of grade and offset less the truth's ``ax / (1 + pitch_gain) -
    dvx/dt``, mean over the coasting's 0.6-1.0 s, and the grade the chassis row holds at the
    brake's onset less the truth's ``specific_force - dvx/dt`` [m/s^2]."""
    from torque_observer.observer import Observer
    from torque_observer.replay import replay_samples

    cfg = car("accelerometer", "static-load")
    traffic, _, at = _truth(scenario, over)
    obs = Observer(cfg)
    c = 1.0 / (1.0 + obs.params.vehicle.pitch_gain)
    errs, prev = [], None
    for s in replay_samples(cfg, traffic.messages):
        obs.update(s.t, s.omega, s.load, s.brake, s.ax)
        aid = obs.state.aid
        if aid is None:
            continue
        if s.brake and prev is not None:
            return float(np.mean(errs)), prev - (at("specific_force", s.t) - at("dvx_dt", s.t))
        if 0.6 <= s.t <= 1.0:
            errs.append(aid.gam + aid.off - (s.ax * c - at("dvx_dt", s.t)))
        prev = grade_force(obs.params.aid, aid)
    raise AssertionError("no brake onset")


@pytest.mark.slow
@pytest.mark.parametrize("scenario, over", [
    ("uphill-stop", None), ("downhill-stop", None), ("uphill-stop", {"grade": 0.0})])
def test_the_coasting_gives_the_sum_of_grade_and_offset(scenario, over):
    """The 8 % stops (seeds 7 and 8) and the uphill's flat twin with the level share: the
    filter's sum over the coasting before the brake is the truth's within 0.012 m/s^2 (it
    was 0.027-0.034 short on all three: the balance read the sensor without the offset until
    the loads spoke at ~0.6 s, then with it, and its speed, stiffer than the references',
    moved by 1400 x 0.19 / 14700 = 0.018 m/s, which the kinematics took as grade and offset);
    the downhill's grade held into the braking is within 0.025 (it was 0.045 short)."""
    err, onset = _coast(scenario, over)
    assert abs(err) < 0.012, err
    if scenario == "downhill-stop":
        assert abs(onset) < 0.025, onset
