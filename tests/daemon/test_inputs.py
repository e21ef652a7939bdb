"""Sample clock, counter check and rate-limited logging: pure functions of their inputs."""

from __future__ import annotations

import itertools
import logging

import pytest

from torque_observer.e2e import CounterCheck, CounterStatus
from torque_observer.inputs import RateLimitedLog, SampleClock


def test_sample_clock_keeps_kernel_spacing_and_survives_steps():
    clock = SampleClock(tolerance=0.5)
    wall = 1.7e9  # CLOCK_REALTIME
    # kernel timestamps exactly 10 ms apart, arrival (monotonic) jittered up to 3 ms late
    times = [clock(wall + 0.01 * k, 100.0 + 0.01 * k + 0.003 * (k % 3)) for k in range(50)]
    assert [b - a for a, b in itertools.pairwise(times)] == pytest.approx([0.01] * 49, abs=1e-6)
    assert times[0] == pytest.approx(100.0) and clock.jumps == 0
    # NTP steps the wall clock back by 2 s: re-anchored at the arrival time, counted
    t = clock(wall + 0.5 - 2.0, 100.5)
    assert clock.jumps == 1 and t == pytest.approx(100.5)
    assert clock(wall + 0.51 - 2.0, 100.511) == pytest.approx(100.51)
    # and forward by an hour
    assert clock(wall + 3600.52, 100.52) == pytest.approx(100.52) and clock.jumps == 2


def test_sample_clock_passes_log_time_through_and_keeps_duplicates():
    clock = SampleClock()
    assert [clock(t, t) for t in (5.0, 5.01, 5.01, 5.02)] == [5.0, 5.01, 5.01, 5.02]
    assert clock.jumps == 0


@pytest.mark.parametrize(("seq", "expected"), [
    ([3, 4, 5], ["ok", "ok", "ok"]),
    ([14, 15, 0, 1], ["ok"] * 4),  # wraps mod 16
    ([3, 3], ["ok", "repeated"]),
    ([3, 5], ["ok", "ok"]),  # one lost frame, max_delta 2
    ([3, 6, 7], ["ok", "wrong sequence", "ok"]),  # resynchronised after one bad frame
])
def test_counter_check(seq, expected):
    c = CounterCheck(max_delta=2)
    assert [c.check(x).value for x in seq] == expected


def test_counter_resync_accepts_any_next():
    c = CounterCheck(1)
    c.check(3)
    c.resync()
    assert c.check(3) is CounterStatus.OK


def test_rate_limited_log_counts_suppressed(caplog):
    log = RateLimitedLog(logging.getLogger("to-test"), interval=10.0)
    with caplog.at_level(logging.WARNING, logger="to-test"):
        for k in range(25):
            log.warning("x", float(k), "bad frame %d", k)
    msgs = [r.getMessage() for r in caplog.records]
    assert msgs == ["bad frame 0", "bad frame 10 (9 more like this suppressed)",
                    "bad frame 20 (9 more like this suppressed)"]
