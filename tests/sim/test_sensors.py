"""The tooth-wheel speed sensor at known speeds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from torque_observer.sim.scenario import WheelSpeedSensor
from torque_observer.sim.sensors import tooth_edges, wheel_speed_reading


def _reading(omega: float, spec: WheelSpeedSensor, seed: int = 0) -> np.ndarray:
    t = np.arange(0.0, 1.0, 0.001)
    edges = tooth_edges(t, omega * t, spec, np.random.default_rng(seed), omega)
    return wheel_speed_reading(edges, np.arange(0.1, 0.99, 0.01), spec)


@pytest.mark.parametrize("omega", [5.0, 20.0, 90.0, 250.0])
def test_constant_speed_perfect_wheel(omega: float) -> None:
    spec = WheelSpeedSensor(pitch_error=0.0, timer_resolution=1e-6)
    r = _reading(omega, spec)
    pitch = 2 * math.pi / spec.teeth
    # timer quantisation: one count over the measured span, at most
    span = max(pitch / omega, spec.window * 0.5)
    assert np.max(np.abs(r - omega)) <= omega * 2e-6 / span + 1e-9


def test_pitch_error_is_noise_of_the_right_size() -> None:
    spec = WheelSpeedSensor(pitch_error=0.002, timer_resolution=1e-7, window=0.0)
    r = _reading(50.0, spec)  # single edge periods: each reading one tooth
    rel = r / 50.0 - 1.0
    assert 0.001 < np.std(rel) < 0.004
    assert abs(np.mean(rel)) < 0.001


def test_below_min_speed_reads_zero() -> None:
    spec = WheelSpeedSensor(min_speed=1.5)
    assert np.all(_reading(1.0, spec) == 0.0)
    assert np.all(_reading(2.0, spec) > 1.9)


def test_deceleration_to_standstill_decays_to_zero() -> None:
    spec = WheelSpeedSensor()
    t = np.arange(0.0, 3.0, 0.001)
    omega = np.maximum(0.0, 20.0 - 20.0 * t)  # stops at t = 1 s
    angle = np.concatenate(([0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * 0.001)))
    edges = tooth_edges(t, angle, spec, np.random.default_rng(1), 20.0)
    st = np.arange(0.05, 2.99, 0.01)
    r = wheel_speed_reading(edges, st, spec)
    assert np.all(r[st > 1.2] == 0.0)
    fast = st < 0.8
    w = np.interp(st[fast], t, omega)
    # the mean over the last window or tooth period, ending at the last edge: it lags by up to
    # about two periods
    lag = np.maximum(2 * math.pi / spec.teeth / w, spec.window)
    assert np.all(np.abs(r[fast] - w) < 20.0 * 2 * lag + 0.05)
    assert np.all(r[fast] >= w - 0.05)  # decelerating: never below the present speed
    assert np.all(np.diff(r[(st > 0.5) & (st < 1.5)]) <= 0.2)  # no rebound
