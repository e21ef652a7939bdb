"""PeriodicGrid: the wheel-speed sample times of a periodic sender, without the bus jitter."""

from __future__ import annotations

import numpy as np

from torque_observer.inputs import PeriodicGrid


def test_jitter_is_taken_out_and_drift_followed():
    rng = np.random.default_rng(1)
    period = 0.01 * (1 + 50e-6)  # the sender's clock runs 50 ppm slow
    true = 3.0 + period * np.arange(3000)
    stamps = true + 0.002 + rng.normal(0.0, 0.0008, true.size)  # latency + 0.8 ms jitter
    grid = PeriodicGrid(0.01)
    out = np.array([grid(t) for t in stamps])
    spacing_err = np.diff(out[500:]) - period
    raw_err = np.diff(stamps[500:]) - period
    assert np.abs(spacing_err).max() < 0.1 * np.abs(raw_err).max()
    assert np.abs(spacing_err).std() < 0.05e-3  # 50 us, from 1.1 ms raw
    # the constant latency stays (it biases nothing), the phase does not wander
    assert abs(np.mean(out[500:] - true[500:]) - 0.002) < 0.2e-3
    assert grid.anchors == 0


def test_dropped_frames_skip_grid_points():
    grid = PeriodicGrid(0.01)
    ts = [0.0, 0.01, 0.02, 0.05, 0.06]  # 0.03 and 0.04 lost
    out = [grid(t) for t in ts]
    assert np.allclose(out, ts, atol=1e-9) and grid.anchors == 0


def test_a_sender_off_its_grid_re_anchors():
    grid = PeriodicGrid(0.01)
    for t in (0.0, 0.01, 0.02):
        grid(t)
    assert grid(0.0251) == 0.0251  # half a period off: not the same grid
    assert grid.anchors == 1
    assert grid(1.0) == 1.0  # a long silence
    assert grid.anchors == 2
    assert abs(grid(1.01) - 1.01) < 1e-12
