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


#: [s] the machine's wake-up lateness (a probe thread's mean overshoot of a 1 ms sleep) above
#: which a run says nothing about the pacing: the scheduler, not the sender, decides then
PROBE_LATENESS = 0.5e-3
#: runs of the traffic: a busy moment of a shared machine spoils one run, not the next
ATTEMPTS = 3


class WakeProbe:
    """A thread that sleeps 1 ms again and again and records how late it wakes: how promptly
    this machine, at this moment, lets a sleeping thread of this process run again."""

    def __init__(self) -> None:
        self.late: list[float] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            t0 = time.perf_counter()
            time.sleep(1e-3)
            self.late.append(time.perf_counter() - t0 - 1e-3)

    def __enter__(self) -> WakeProbe:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)

    @property
    def mean(self) -> float:
        return float(np.mean(self.late)) if self.late else float("inf")


def paced_run(tx, rx, traffic):  # type: ignore[no-untyped-def]
    """One run: the send statistics, the receiver's (arrival time, ID, data), the probe."""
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
    with WakeProbe() as probe:
        stats = send_realtime(tx, traffic)
    done.set()
    th.join(timeout=2.0)
    return stats, arrivals, probe


def test_frames_arrive_on_schedule(short_traffic, buses) -> None:  # type: ignore[no-untyped-def]
    """The frames leave and arrive on their schedule, judged on a run where the machine woke a
    sleeping thread promptly (the precondition, measured beside the run); a loaded moment is
    run again, and a machine that never was prompt fails as a precondition, not as pacing."""
    tx, rx = buses
    probes = []
    for _ in range(ATTEMPTS):
        stats, arrivals, probe = paced_run(tx, rx, short_traffic)
        probes.append(probe.mean)
        if probe.mean <= PROBE_LATENESS:
            break
    else:
        pytest.fail("precondition not met (machine too loaded; not a pacing result): a 1 ms "
                    f"sleep woke {', '.join(f'{p * 1e3:.2f}' for p in probes)} ms late on "
                    f"average in {ATTEMPTS} runs (at most {PROBE_LATENESS * 1e3:g} ms); the "
                    f"sender was {stats.mean_error * 1e3:.2f} ms late in the last")
    print(f"precondition: a 1 ms sleep woke {probes[-1] * 1e3:.3f} ms late on average "
          f"(run {len(probes)}); sender {stats.mean_error * 1e3:.3f} ms late on average")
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
