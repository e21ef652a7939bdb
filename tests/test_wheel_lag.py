"""The wheel-speed readings' lag (``observer.wheel_speed_timing``; docs/design.md s.7) against
the simulator's tone-wheel sensor, its configuration, and what aligning the time bases does to
nominal braking's published speed."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from torque_observer.config import (
    DEFAULT_CONFIG,
    load_config,
    parse_config,
    read_yaml,
    to_dict,
)
from torque_observer.errors import ConfigError
from torque_observer.evaluate import compute_metrics, run_scenario
from torque_observer.merge import merge
from torque_observer.model import reading_lag
from torque_observer.sim.scenario import WheelSpeedSensor
from torque_observer.sim.sensors import tooth_edges, wheel_speed_reading

REPO = Path(__file__).resolve().parents[1]
CAR = REPO / "config" / "simulated-car.yaml"
OVERLAYS = REPO / "docs" / "results" / "config"


@pytest.mark.parametrize("omega0", [80.0, 40.0, 20.0, 12.0])
def test_the_lag_is_the_simulated_tone_wheels(omega0):
    """A wheel decelerating steadily (20 rad/s^2, ~6 m/s^2): the simulator's 48-tooth sensor
    with a 5 ms window reads, on average, the speed ``reading_lag`` before the sample: half the
    window at speed, one tooth period (10 ms at 12 rad/s) once that is longer."""
    spec = WheelSpeedSensor(pitch_error=0.0)
    decel = 20.0
    time = np.arange(0.0, 0.4, 1e-5)
    angle = omega0 * time - 0.5 * decel * time * time
    edges = tooth_edges(time, angle, spec, np.random.default_rng(1), omega0)
    st = np.arange(0.05, 0.35, 0.001)
    reading = wheel_speed_reading(edges, st, spec)
    # the reading is omega(t - lag) = omega0 - decel (t - lag)
    lag_sim = float(np.mean((reading - omega0 + decel * st) / decel))
    lag = float(np.mean([reading_lag(w, 0.0, spec.window, spec.teeth) for w in reading]))
    assert lag_sim == pytest.approx(lag, rel=0.1, abs=2e-4), (lag_sim, lag)


def test_no_timing_is_no_lag_and_the_parts_add():
    assert reading_lag(50.0, 0.0, 0.0, 0) == 0.0
    assert reading_lag(50.0, 0.001, 0.005, 0) == pytest.approx(0.0035)
    assert reading_lag(5.0, 0.001, 0.005, 48) == pytest.approx(0.001 + 2 * math.pi / 240)
    assert reading_lag(0.0, 0.0, 0.005, 48) == pytest.approx(0.05)  # standing: the bound


def tree_with(timing) -> dict:
    tree = read_yaml(DEFAULT_CONFIG)
    tree["observer"]["wheel_speed_timing"] = timing
    return tree


def test_the_timing_is_read_and_defaults_to_none():
    assert not load_config(DEFAULT_CONFIG).observer_params().wheel_timing.active
    p = parse_config(tree_with({"latency": 0.001, "window": 0.005, "teeth": 48}),
                     "t.yaml").observer_params().wheel_timing
    assert (p.latency, p.window, p.teeth) == (0.001, 0.005, 48) and p.active
    # check-config's print has the same shape and loads back to the same configuration
    cfg = parse_config(tree_with({"latency": 0.001, "window": 0.005, "teeth": 48}), "t.yaml")
    printed = to_dict(cfg)
    assert printed["observer"]["wheel_speed_timing"] == {"latency": 0.001, "window": 0.005,
                                                         "teeth": 48}
    assert parse_config(printed, "t.yaml").observer == cfg.observer


def test_bad_timing_values_name_their_key():
    with pytest.raises(ConfigError) as info:
        parse_config(tree_with({"latency": -0.001, "window": 0.5, "teeth": 47.5, "tooth": 1}),
                     "t.yaml")
    errs = dict(info.value.errors)
    k = "observer.wheel_speed_timing"
    assert "must be >= 0" in errs[f"{k}.latency"]
    assert "must be <= 0.1" in errs[f"{k}.window"]
    assert "whole number" in errs[f"{k}.teeth"]
    assert errs[f"{k}.tooth"] == "unknown key"
    with pytest.raises(ConfigError) as info:
        parse_config(tree_with([0.001]), "t.yaml")
    assert "must be a mapping" in dict(info.value.errors)[k]


@pytest.mark.slow
def test_nominal_braking_speed_meets_its_target_once_the_lag_is_aligned():
    """Nominal braking with the accelerometer and the law calibrated on readings paired with
    the reference of their time (calibrated-lag.yaml): the filter's speed is the wheels', ~4 ms
    old, 0.03-0.07 m/s behind in the stop; moved over the configured lag it meets issue 12's
    0.03 m/s over the whole scored stop."""
    tree = read_yaml(CAR)
    for name in ("calibrated-lag", "accelerometer"):
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    # the mismatch a configuration refuses (tire.calibrated_timing), made here on purpose to
    # measure what the timing does: the lag-fitted law with no timing set
    mismatched = {**tree, "tire": {k: v for k, v in tree["tire"].items()
                                   if k != "calibrated_timing"}}
    plain = compute_metrics(run_scenario("nominal-braking", parse_config(mismatched, str(CAR))))
    tree = merge(tree, read_yaml(OVERLAYS / "wheel-speed-lag.yaml"))
    aligned = compute_metrics(run_scenario("nominal-braking", parse_config(tree, str(CAR))))
    assert plain.speed_max > 0.045, plain.speed_max
    assert aligned.speed_max <= 0.03, aligned.speed_max


def test_the_published_speed_is_moved_over_the_lag_and_nothing_else():
    """Without the accelerometer the speed moves by the lag at the wheels' mean speed times the
    law's acceleration; the torques and the observer's own state do not move."""
    import dataclasses

    from torque_observer.observer import Observer
    from torque_observer.observer.params import WheelTiming

    p = load_config(DEFAULT_CONFIG).observer_params()
    timing = WheelTiming(latency=0.001, window=0.005, teeth=48)
    plain, lagged = Observer(p), Observer(dataclasses.replace(p, wheel_timing=timing))
    r = 0.30
    for k in range(200):
        t = 0.01 * k
        v = 20.0 - 6.0 * max(t - 0.5, 0.0)
        om = [v / r * (0.97 if t > 0.5 else 1.0)] * 4
        a, b = plain.update(t, om, [3500.0] * 4), lagged.update(t, om, [3500.0] * 4)
        assert b.torque == a.torque
        lag = reading_lag(sum(om) / 4, 0.001, 0.005, 48)
        assert b.speed == pytest.approx(a.speed + lag * a.accel, abs=1e-12)
    assert a.accel < -3.0  # braking: the published speed is moved down
