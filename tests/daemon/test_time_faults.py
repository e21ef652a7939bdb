"""Time, strictly: frames are judged by their own stamps; broken stamps are dropped and counted;
replay restarts on a step back or a jump and never ticks across it; the live loop survives."""

from __future__ import annotations

import itertools
import logging
import math
import time

import can
import pytest

from torque_observer.codec import resolve
from torque_observer.inputs import CycleMonitor, SampleClock
from torque_observer.replay import run_replay
from torque_observer.runtime import CRC_HINT, DRAIN_SHARE, RX_QUEUE, Core, Runtime, open_bus

from .helpers import braking_frames, config


def restamped(m: can.Message, t: float) -> can.Message:
    return can.Message(timestamp=t, arbitration_id=m.arbitration_id, is_extended_id=False,
                       dlc=m.dlc, data=m.data)


def replay(cfg, frames):
    out: list[can.Message] = []
    ticks = []
    res = run_replay(cfg, frames, out.append, on_tick=lambda c, p: ticks.append(p))
    return res, ticks


@pytest.fixture
def log(inputs):
    return list(braking_frames(inputs, duration=1.5))


def test_a_frame_that_waited_in_a_queue_is_as_old_as_its_stamp(cfg, inputs):
    """Live: with the wall clock's offset known, the stamp, not the dequeue, gives the age."""
    core = Core(cfg, resolve(cfg))
    wall = 1.7e9  # frames are stamped on the wall clock; arrival is on another
    offset = wall - 100.0  # the wall clock minus the arrival clock
    for m in braking_frames(inputs, duration=0.3):
        core.on_frame(restamped(m, wall + m.timestamp), 100.0 + m.timestamp, offset)
    assert core.inputs_fresh(100.3)
    # the reader stalls; the next frame, sent on time at 0.31 s, is read 2 s later
    late = restamped(inputs.wheel_speeds([30.0] * 4), wall + 0.31)
    core.on_frame(late, 102.31, offset)
    assert core.speeds.age(102.31) == pytest.approx(2.0, abs=1e-6)
    assert not core.inputs_fresh(102.31)
    assert core.stats.time_backward == core.stats.time_future == 0


@pytest.mark.parametrize("stamp, counter", [
    (math.nan, "time_invalid"), (math.inf, "time_invalid"), (-math.inf, "time_invalid"),
])
def test_non_finite_stamps_are_dropped_and_counted(cfg, inputs, stamp, counter):
    core = Core(cfg, resolve(cfg))
    core.on_frame(restamped(inputs.wheel_speeds([30.0] * 4), stamp), 1.0)
    core.on_frame(restamped(inputs.wheel_speeds([30.0] * 4), 5.0), stamp)  # arrival, too
    assert getattr(core.stats, counter) == 2 and core.speeds.accepted == 0


def test_far_future_and_backward_stamps_are_dropped_and_counted(cfg, inputs):
    core = Core(cfg, resolve(cfg))
    wall = 1000.0
    core.on_frame(restamped(inputs.wheel_loads([4000] * 4), wall + 10.0), 10.0, wall)
    core.on_frame(restamped(inputs.wheel_loads([4000] * 4), wall + 15.0), 10.01, wall)
    assert core.stats.time_future == 1
    core.on_frame(restamped(inputs.wheel_loads([4000] * 4), wall + 9.9), 10.02, wall)
    assert core.stats.time_backward == 1
    assert core.loads.accepted == 1


def test_zero_stamps_are_timed_by_arrival_counted_and_said_once(cfg, inputs, caplog):
    core = Core(cfg, resolve(cfg))
    with caplog.at_level(logging.WARNING, "torque_observer.runtime"):
        for k, m in enumerate(braking_frames(inputs, duration=0.2)):
            core.on_frame(restamped(m, 0.0), 50.0 + 0.001 * k, 1e9)
    assert core.stats.zero_stamps == k + 1
    assert sum("stamped 0.0" in r.message for r in caplog.records) == 1
    assert core.speeds.arrival == pytest.approx(50.0 + 0.001 * k, abs=0.003)


def test_two_captures_concatenated_restart_and_read_the_second_correctly(log):
    cfg = config()
    _, clean = replay(cfg, log)
    res, ticks = replay(cfg, log + [restamped(m, m.timestamp) for m in log])
    assert res.time_resets == 1
    cut = next(i for i in range(1, len(ticks)) if ticks[i].t < ticks[i - 1].t)
    second = ticks[cut:]
    assert abs(len(second) - len(clean)) <= 1 and second[0].t == log[0].timestamp
    # the second capture publishes what the first did, tick for tick (no speed 0 while braking)
    for a, b in zip(clean[20:-2], second[20:-2], strict=False):
        assert a.t == pytest.approx(b.t) and a.valid == b.valid
        assert a.speed == pytest.approx(b.speed, abs=1e-6)


def test_one_frame_stamped_far_ahead_is_dropped_not_followed(log):
    cfg = config()
    _, clean = replay(cfg, log)
    for stamp in (lambda t: t + 10.0, lambda t: 1e9, lambda t: math.inf, lambda t: math.nan):
        frames = list(log)
        i = len(frames) // 2
        frames[i] = restamped(frames[i], stamp(frames[i].timestamp))
        res, ticks = replay(cfg, frames)
        assert res.time_drops == 1 and res.time_resets == 0
        assert len(ticks) == len(clean)  # work bounded by the frames, nothing across a gap
        assert sum(p.valid for p in ticks) >= sum(p.valid for p in clean) - 10


def test_a_real_forward_jump_restarts_without_ticking_across_it(log):
    cfg = config()
    later = [restamped(m, m.timestamp + 3600.0) for m in log]
    res, ticks = replay(cfg, log + later)
    assert res.time_resets == 1
    assert len(ticks) <= 2 * (1.5 * cfg.observer.rate_hz) + 3
    assert all(b.t > a.t for a, b in itertools.pairwise(ticks))
    assert ticks[-5].valid  # the second capture reads valid again after the restart


def test_replay_ticks_start_at_the_first_input_frame(log):
    cfg = config()
    foreign = can.Message(timestamp=log[0].timestamp - 5.0, arbitration_id=0x7E0, data=bytes(8))
    res, ticks = replay(cfg, [foreign, *log])
    assert res.first == log[0].timestamp and ticks[0].t == log[0].timestamp


def test_sample_clock_maps_exactly_with_the_wall_offset():
    c = SampleClock()
    assert c(1000.5, 0.5, 1000.0) == 0.5
    assert c(1000.4, 27.5, 1000.0) == pytest.approx(0.4)  # 27 s in a queue: stays old
    with pytest.raises(Exception, match="after its arrival"):
        c(1002.0, 1.0, 1000.0)
    other = SampleClock()  # stamps on some other clock (an interface's own): anchored
    assert other(5.0, 30.0, 1.7e9) == 30.0 and other(5.01, 30.012, 1.7e9) == pytest.approx(30.01)
    assert other.foreign_stamps == 2


def test_cycle_monitor_flags_a_wrong_cycle_time_and_not_jitter():
    good, wrong = CycleMonitor(0.010), CycleMonitor(0.010)
    for k in range(400):
        good.update(k * 0.010 + 0.002 * (k % 3))
        wrong.update(k * 0.0125)
    assert not good.mismatch and wrong.mismatch
    assert wrong.measured == pytest.approx(0.0125, rel=0.01)


def test_a_wrong_cycle_time_sets_the_status_bit(inputs, caplog):
    cfg = config(inputs={"wheel_speeds": {"cycle_time": 0.0125}})
    core = Core(cfg, resolve(cfg))
    with caplog.at_level(logging.WARNING, "torque_observer.runtime"):
        for m in braking_frames(inputs, duration=3.0):
            core.on_frame(m, m.timestamp)
    assert core.stats.cycle_mismatch
    assert any("wheel_speeds.cycle_time" in r.message for r in caplog.records)


def test_every_crc_failing_hints_at_the_data_id_once(inputs, caplog):
    cfg = config(inputs={"wheel_loads": {"e2e": True, "e2e_data_id": 7}})
    core = Core(cfg, resolve(cfg))
    with caplog.at_level(logging.WARNING, "torque_observer.runtime"):
        for k in range(3 * CRC_HINT):
            core.on_frame(inputs.wheel_loads([4000] * 4, 0.01 * k), 0.01 * k)
    hints = [r.message for r in caplog.records if "data ID" in r.message]
    assert len(hints) == 1 and "e2e_data_id" in hints[0] and " 7 " in hints[0]


def test_a_bad_frame_never_raises_out_of_the_live_loop(cfg, inputs, channel):
    mapping = resolve(cfg)
    tx = open_bus("virtual", channel, preserve_timestamps=True)
    rx = open_bus("virtual", channel, mapping)
    try:
        core = Core(cfg, mapping)
        boom = [0]

        class Broken(dict):  # a bug in one frame's handling (the cycle monitors' look-up raises)
            def __getitem__(self, key):
                boom[0] += 1
                raise RuntimeError("bug")

        rt = Runtime(core, rx, send=False)
        for t in (math.nan, math.inf, 0.0, time.time() + 100.0):
            tx.send(restamped(inputs.wheel_speeds([30.0] * 4), t))
        assert rt.run(duration=0.1) == 0
        assert core.stats.time_invalid == 2 and core.stats.zero_stamps == 1
        assert core.stats.time_future == 1
        core.cycles = Broken(core.cycles)
        tx.send(inputs.wheel_speeds([30.0] * 4))
        assert rt.run(duration=0.1) == 0
        assert boom[0] == 1 and core.stats.frame_faults == 1
    finally:
        tx.shutdown()
        rx.shutdown()


def test_the_drain_is_bounded_by_time_and_the_virtual_queue_by_size(cfg, inputs, channel):
    mapping = resolve(cfg)
    tx = open_bus("virtual", channel)
    rx = open_bus("virtual", channel, mapping)
    try:
        assert rx.queue.maxsize == RX_QUEUE  # type: ignore[attr-defined]
        for _ in range(1000):
            tx.send(inputs.wheel_loads([4000] * 4))
        ns = [0]

        def clock() -> int:  # 0.2 ms per reading: a slow machine
            ns[0] += 200_000
            return ns[0]

        core = Core(cfg, mapping)
        rt = Runtime(core, rx, send=False, clock=clock)
        rt._drain(0.0)
        taken = core.loads.accepted + core.stats.e2e_errors
        assert 0 < taken < 1000 and rx.queue.qsize() == 1000 - taken  # type: ignore[attr-defined]
        assert taken * 0.2e-3 <= 2 * DRAIN_SHARE / cfg.observer.rate_hz
    finally:
        tx.shutdown()
        rx.shutdown()
