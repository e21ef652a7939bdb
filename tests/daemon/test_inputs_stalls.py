"""Delivery stalls through Core: the observer gets the clean run's samples at the clean times."""

from __future__ import annotations

import itertools
import math

import can
import pytest

from torque_observer.codec import resolve
from torque_observer.runtime import Core

from .helpers import braking_frames, config


def fed(frames, cfg):
    """The observer's samples when ``frames`` arrive at their stamps, ticking as replay does
    (the Core's ``on_sample`` sees each sample the observer is fed, as it is fed)."""
    core = Core(cfg, resolve(cfg))
    samples = []
    core.on_sample = lambda s: samples.append((float(s.t), tuple(s.omega), tuple(s.load)))
    tick = 0.001
    for m in frames:
        while tick <= m.timestamp:
            core.tick(tick)
            tick += 0.01
        core.on_frame(m, m.timestamp)
    core.tick(tick)
    return samples, core


def stalled(frames, start, stall, every):
    out, prev = [], -math.inf
    for m in frames:
        t = m.timestamp
        k = math.floor((t - start) / every)
        if k >= 0 and t - start - k * every < stall:
            t = start + k * every + stall
        t = max(t, prev + 1e-6)
        prev = t
        out.append(can.Message(timestamp=t, arbitration_id=m.arbitration_id, data=m.data,
                               is_extended_id=False))
    return out


@pytest.mark.parametrize(("stall", "every"), [(0.02, 0.1), (0.05, 0.2), (0.1, 0.3)])
def test_a_stalled_reader_feeds_the_clean_samples(inputs, stall, every):
    cfg = config()
    frames = list(braking_frames(inputs, duration=2.0))
    clean, _ = fed(frames, cfg)
    late, core = fed(stalled(frames, 0.255, stall, every), cfg)
    assert len(late) == len(clean)
    for (t0, w0, f0), (t1, w1, f1) in zip(clean, late, strict=True):
        assert t1 == pytest.approx(t0, abs=1e-9) and w1 == w0 and f1 == f0
    assert core.grid is not None and core.grid.anchors == 0 and core.grid.backlog > 0


def test_without_dejitter_a_burst_is_fed_at_its_stamps(inputs):
    cfg = config(dejitter=False)
    frames = list(braking_frames(inputs, duration=1.0))
    late, _ = fed(stalled(frames, 0.255, 0.1, 0.3), cfg)
    times = [t for t, _, _ in late]
    assert min(b - a for a, b in itertools.pairwise(times)) < 1e-4  # bunched
