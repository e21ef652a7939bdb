"""The driven axle's rolling-radius adaptation, against the simulator's true radii.

The simulated car's front free radius is 2 % smaller than the configured one in the truth only
(``worn-front-radius``: a worn tread); the observer is ``config/simulated-car.yaml`` (the
calibrated law, the evaluation's tuning) with ``observer.radius_time`` set, no accelerometer.
Every figure is the observer's front/rear rolling-radius ratio against the simulator's
(:func:`torque_observer.evaluate.radius_ratio_error`), or its torques against the truth.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

from torque_observer.config import parse_config, read_yaml
from torque_observer.errors import ConfigError
from torque_observer.evaluate import compute_metrics, radius_ratio_error, run_scenario
from torque_observer.merge import merge

REPO = Path(__file__).resolve().parents[1]
CAR = REPO / "config" / "simulated-car.yaml"
RADIUS = REPO / "docs" / "results" / "config" / "radius.yaml"


def config(**observer: float):
    tree = merge(read_yaml(CAR), read_yaml(RADIUS))
    return parse_config(merge(tree, {"observer": observer}) if observer else tree, str(CAR))


@cache
def run(radius_time: float, front: float = 0.98, drivetrain: str = "fwd"):
    overrides = {"radius_scale": {"front": front}, "powertrain": {"drivetrain": drivetrain}}
    cfg = config(radius_time=radius_time)
    if drivetrain != "fwd":
        cfg = parse_config(merge(merge(read_yaml(CAR), read_yaml(RADIUS)), {
            "observer": {"radius_time": radius_time}, "vehicle": {"drivetrain": drivetrain}}))
    return run_scenario("worn-front-radius", cfg, overrides=overrides)


def first_valid(r) -> float:
    return float(r.t[np.flatnonzero(r.valid)[0]])


@pytest.mark.slow
def test_a_2_percent_radius_error_is_adapted_within_0_2_percent_in_10_s():
    """12 s of cruise (the wheels nearly free): the ratio starts ~2 % off the truth and is
    within 0.2 % of it 10 s later, and stays so through traction, coast and the stop."""
    r = run(2.0)
    err = radius_ratio_error(r)
    t0 = first_valid(r)
    assert abs(err[np.searchsorted(r.t, t0)]) > 0.015  # the case is a real one
    after = r.t >= t0 + 10.0
    assert np.all(np.abs(err[after]) <= 0.002)
    assert r.radius[-1, 1] == 1.0  # the undriven rear is the reference


@pytest.mark.slow
def test_the_adapted_radius_takes_the_torque_error_down():
    """The torques of the same drive, off -> on: the front's (driven, the radius that was
    wrong) and the rear's (braked in the stop) errors both fall."""
    off = compute_metrics(run(0.0))
    on = compute_metrics(run(2.0))
    for a, b in zip(on.wheels, off.wheels, strict=True):
        assert a.torque_pct < b.torque_pct
    assert max(w.torque_pct for w in off.wheels) > 2.0 * max(w.torque_pct for w in on.wheels)


@pytest.mark.slow
def test_the_radius_holds_in_traction_and_braking():
    """The observability condition fails when the driven axle pulls (12-14 s) or the brake is
    on (from 16 s): the scale does not move there, to the bit of the bus signal."""
    r = run(2.0)
    truth_drive = np.interp(r.t, r.truth["time"], r.truth["torque_FL"])
    pulling = truth_drive > 250.0  # N m: ~0.1 M g at the axle, past radius_force
    braking = r.brake
    for phase in (pulling, braking):
        idx = np.flatnonzero(phase)
        assert len(idx) > 50
        # from a sample into the phase (the condition reads the previous sample's forces and
        # the brake flag's edge) to its end
        seg = r.radius[idx[0] + 5 : idx[-1] + 1, 0]
        assert np.ptp(seg) == 0.0


@pytest.mark.slow
def test_the_radius_scale_is_bounded():
    """A 10 % error (a tyre of another size) is beyond radius_max (5 %): the scale stops at
    the bound and goes no further."""
    r = run(2.0, front=0.9)
    assert r.radius[-1, 0] == pytest.approx(0.95, abs=1e-5)
    assert np.nanmin(r.radius[:, 0]) >= 0.95 - 1e-5


@pytest.mark.slow
def test_awd_has_no_reference_axle_and_does_not_adapt():
    r = run(2.0, drivetrain="awd")
    assert np.all(r.radius[np.isfinite(r.radius[:, 0])] == 1.0)


def test_off_by_default_and_the_keys_pass_to_the_observer():
    d = parse_config(read_yaml(CAR), str(CAR)).observer_params().drivetrain
    assert d.radius_time == 0.0
    p = config(radius_time=3.0, radius_force=0.02, radius_max=0.03).observer_params().drivetrain
    assert (p.radius_time, p.radius_force, p.radius_max) == (3.0, 0.02, 0.03)


@pytest.mark.parametrize(("key", "value"), [
    ("radius_time", -1.0), ("radius_time", "slow"), ("radius_force", 0.0),
    ("radius_max", 0.5), ("radius_max", 0.0),
])
def test_bad_radius_keys_name_their_key_path(key, value):
    tree = merge(read_yaml(CAR), {"observer": {key: value}})
    with pytest.raises(ConfigError) as exc:
        parse_config(tree, "car.yaml")
    assert [p for p, _ in exc.value.errors] == [f"observer.{key}"]
    assert str(exc.value).startswith(f"car.yaml: observer.{key}: ")
