"""Real-time pacing on python-can's in-process virtual bus (unique channel per test)."""

from __future__ import annotations

import threading
import time
import uuid

import can
import numpy as np
import pytest

from torque_observer.inject import generate, send_realtime
from torque_observer.sim import load_scenario


@pytest.fixture
def short_traffic():  # type: ignore[no-untyped-def]
    return generate(load_scenario("low-speed-stop", {"duration": 1.5}))


@pytest.fixture
def buses():  # type: ignore[no-untyped-def]
    channel = f"sim-rt-{uuid.uuid4().hex}"
    tx = can.Bus(interface="virtual", channel=channel)
    rx = can.Bus(interface="virtual", channel=channel)
    yield tx, rx
    tx.shutdown()
    rx.shutdown()


def test_frames_arrive_on_schedule(short_traffic, buses) -> None:  # type: ignore[no-untyped-def]
    tx, rx = buses
    arrivals: list[tuple[float, int, bytes]] = []
    done = threading.Event()

    def receive() -> None:
        while True:
            m = rx.recv(timeout=0.2)
            if m is None:
                if done.is_set():
                    return
                continue
            arrivals.append((time.perf_counter(), m.arbitration_id, bytes(m.data)))

    th = threading.Thread(target=receive, daemon=True)
    th.start()
    stats = send_realtime(tx, short_traffic)
    done.set()
    th.join(timeout=2.0)
    msgs = short_traffic.messages
    assert stats.sent == len(msgs) == len(arrivals)
    assert stats.errors == 0
    assert [a[2] for a in arrivals] == [bytes(m.data) for m in msgs]
    t_arr = np.array([a[0] for a in arrivals])
    t_sched = np.array([m.timestamp for m in msgs])
    offset = np.median(t_arr - t_sched)
    err = t_arr - t_sched - offset
    assert np.mean(np.abs(err)) < 1e-3
    assert stats.mean_error < 1e-3
    # per message, the arrival intervals average the DBC cycle time
    for fid, period in ((0x100, 0.010), (0x101, 0.010), (0x102, 0.020)):
        ta = t_arr[[a[1] == fid for a in arrivals]]
        assert np.mean(np.diff(ta)) == pytest.approx(period, abs=1e-3 * 0.1 + period * 0.02)
        ts = t_sched[[m.arbitration_id == fid for m in msgs]]
        assert np.mean(np.abs(np.diff(ta) - np.diff(ts))) < 1e-3


def test_speed_factor_and_stop(short_traffic, buses) -> None:  # type: ignore[no-untyped-def]
    tx, _ = buses
    t0 = time.perf_counter()
    stats = send_realtime(tx, short_traffic, speed=3.0)
    assert stats.sent == len(short_traffic.messages)
    assert 0.45 < time.perf_counter() - t0 < 1.0
    stop = threading.Event()
    threading.Timer(0.3, stop.set).start()
    t0 = time.perf_counter()
    stats = send_realtime(tx, short_traffic, stop=stop)
    assert stats.stopped
    assert time.perf_counter() - t0 < 0.5
    assert 0 < stats.sent < len(short_traffic.messages)
