"""The live loop on a scripted bus and fake clock: deadlines, overruns, bus faults, sd_notify."""

from __future__ import annotations

import errno
import os
import socket

import can
import pytest

from torque_observer.codec import ObserverState, resolve
from torque_observer.errors import BusError
from torque_observer.runtime import Core, Runtime
from torque_observer.sdnotify import Notifier

from .fakes import FakeBus, FakeClock, op_error
from .helpers import braking_frames


def traffic(inputs, start: float, duration: float, skip=lambda t: False):
    """(t, frame) on the fake clock from a synthetic stop beginning at ``start``."""
    return [(start + f.timestamp, f) for f in braking_frames(inputs, duration=duration)
            if not skip(start + f.timestamp)]


def make(cfg, clock, script, send_fault=None, notifier=None, on_tick=None):
    bus = FakeBus(clock, script, send_fault)
    ticks = []

    def record(core, t):
        ticks.append((t, core.last.valid, core.status(t).state))
        if on_tick is not None:
            on_tick(core, t)

    rt = Runtime(Core(cfg, resolve(cfg)), bus, channel="fake0", clock=clock,
                 notifier=notifier, on_tick=record)
    return rt, bus, ticks


def test_ticks_fall_on_absolute_deadlines_and_estimates_go_out(cfg, inputs):
    clock = FakeClock()
    t0 = clock.s
    rt, bus, ticks = make(cfg, clock, traffic(inputs, t0 + 0.003, 1.0))
    assert rt.run(duration=1.0) == 0
    times = [t for t, _, _ in ticks]
    assert len(times) == 100
    assert all(abs((t - t0) - 0.01 * k) < 1e-6 for k, t in enumerate(times))  # no drift
    assert rt.overruns == 0
    assert all(v for _, v, _ in ticks[5:])
    ids = [m.arbitration_id for _, m in bus.sent]
    assert ids.count(0x200) == 200 and ids.count(0x202) == 100 and ids.count(0x203) == 40


def test_slow_ticks_count_overruns_and_keep_the_phase(cfg, db, inputs):
    clock = FakeClock()
    t0 = clock.s
    slow = {20, 50}

    def stall(core, t):
        if core.ticks in slow:
            clock.ns += 35_000_000  # this tick took 35 ms

    rt, bus, ticks = make(cfg, clock, traffic(inputs, t0, 1.0), on_tick=stall)
    rt.run(duration=1.0)
    assert rt.overruns == 6  # each stall misses three 10 ms deadlines
    status = [db.decode_message(0x203, bytes(m.data)) for _, m in bus.sent
              if m.arbitration_id == 0x203]
    assert status[-4]["OverrunCount"] == 6  # page 0 of the last four
    times = [t - t0 for t, _, _ in ticks]
    assert all(abs(t / 0.01 - round(t / 0.01)) < 1e-4 for t in times)  # still on the grid
    assert len(times) == 100 - 6


def test_interface_down_keeps_running_invalid_then_recovers(cfg, db, inputs):
    clock = FakeClock()
    t0 = clock.s
    down, up = t0 + 0.5, t0 + 0.8
    script = traffic(inputs, t0, 1.5, skip=lambda t: down <= t < up)
    script.append((down, op_error(errno.ENETDOWN)))

    def send_fault(t, msg):
        return op_error(errno.ENETDOWN, "Failed to transmit") if down <= t < up else None

    rt, bus, ticks = make(cfg, clock, script, send_fault=send_fault)
    assert rt.run(duration=1.5) == 0
    during = [(v, s) for t, v, s in ticks if down + 0.001 < t < up]
    assert during and not any(v for v, _ in during)
    assert all(s == ObserverState.BUS_DOWN for _, s in during)
    after = [v for t, v, _ in ticks if t > up + 0.05]
    assert after and all(after)
    down_ticks = [k for k, (t, *_) in enumerate(ticks) if down <= t < up]
    status_ticks = [k for k in down_ticks if k % rt.core.status_every == 0]
    # per tick: 2 torque, 2 force, confidence, adaptation and speed frames; 4 status pages
    assert rt.core.stats.tx_drops == 7 * len(down_ticks) + 4 * len(status_ticks)
    assert not any(down <= t < up for t, _ in bus.sent)
    # the first status frames after the link came back say BusUp = 0; later ones BusUp = 1
    status = [db.decode_message(0x203, bytes(m.data)) for t, m in bus.sent
              if m.arbitration_id == 0x203 and t >= up]
    assert status[0]["BusUp"] == "Down" and status[-1]["BusUp"] == "Up"
    assert all(d["BusUp"] == "Up" for d in status[4:])  # the four pages of one period


@pytest.mark.parametrize("code", [errno.ENODEV, errno.ENXIO])
def test_device_gone_on_receive_is_fatal_with_a_clear_message(cfg, inputs, code):
    clock = FakeClock()
    script = [*traffic(inputs, clock.s, 0.5), (clock.s + 0.2, op_error(code))]
    rt, _, _ = make(cfg, clock, script)
    with pytest.raises(BusError, match=rf"fake0 is gone \({errno.errorcode[code]}"):
        rt.run(duration=1.0)


def test_device_gone_on_send_is_fatal(cfg, inputs):
    clock = FakeClock()
    t_gone = clock.s + 0.3

    def send_fault(t, msg):
        return op_error(errno.ENXIO, "Failed to transmit") if t >= t_gone else None

    rt, _, _ = make(cfg, clock, traffic(inputs, clock.s, 1.0), send_fault=send_fault)
    with pytest.raises(BusError, match="ENXIO"):
        rt.run(duration=1.0)


def test_enobufs_drops_and_counts_without_blocking(cfg, inputs):
    clock = FakeClock()
    t0 = clock.s
    state = {"n": 0}

    def send_fault(t, msg):
        state["n"] += 1
        if state["n"] % 3 == 0:
            return op_error(errno.ENOBUFS, "Failed to transmit")
        if state["n"] % 7 == 0:
            return can.CanOperationError("Transmit buffer full")
        return None

    rt, bus, ticks = make(cfg, clock, traffic(inputs, t0, 1.0), send_fault=send_fault)
    rt.run(duration=1.0)
    n = state["n"]
    expected = n // 3 + n // 7 - n // 21
    assert rt.core.stats.tx_drops == expected and len(bus.sent) == n - expected
    assert len(ticks) == 100 and rt.overruns == 0 and all(v for _, v, _ in ticks[5:])


def test_other_receive_errors_and_error_frames_never_stop_the_loop(cfg, inputs):
    clock = FakeClock()
    t0 = clock.s
    script = traffic(inputs, t0, 1.0)
    script += [(t0 + 0.3, op_error(errno.EIO)), (t0 + 0.35, can.CanError("vendor driver hiccup")),
               (t0 + 0.4, can.Message(is_error_frame=True, arbitration_id=0x20000040, dlc=8))]
    rt, _, ticks = make(cfg, clock, script)
    assert rt.run(duration=1.0) == 0
    assert rt.core.stats.error_frames == 1 and ticks[-1][1]


def test_sd_notify_ready_watchdog_and_status(cfg, inputs):
    name = f"to-test-notify-{os.getpid()}"
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind("\0" + name)
    try:
        notifier = Notifier({"NOTIFY_SOCKET": "@" + name, "WATCHDOG_USEC": "200000"})
        assert notifier.watchdog_interval == pytest.approx(0.1)
        got: list[str] = []
        sock.setblocking(False)

        def read(*_):
            while True:
                try:
                    got.append(sock.recv(4096).decode())
                except BlockingIOError:
                    return

        clock = FakeClock()
        rt, _, _ = make(cfg, clock, traffic(inputs, clock.s, 2.5), notifier=notifier,
                        on_tick=read)
        rt.run(duration=2.5)
        read()
        notifier.close()
        assert notifier.dropped == 0
    finally:
        sock.close()
    assert got[0].startswith("READY=1\nSTATUS=100 Hz")
    assert 24 <= sum(m == "WATCHDOG=1" for m in got) <= 26  # every 100 ms over 2.5 s
    status = [m for m in got if m.startswith("STATUS=")]
    assert len(status) == 2 and "running" in status[-1] and "speeds ok" in status[-1]


def test_watchdog_pid_mismatch_and_no_socket_are_quiet():
    n = Notifier({"NOTIFY_SOCKET": "@x", "WATCHDOG_USEC": "1000", "WATCHDOG_PID": "1"})
    assert n.watchdog_interval is None
    assert not Notifier({}).ready() and not Notifier({}).enabled
    assert not Notifier({"NOTIFY_SOCKET": "@to-test-nobody-listens"}).status("x")


def test_tick_grid_stays_on_its_phase_and_counts_missed_deadlines():
    from torque_observer.runtime import TickGrid

    grid = TickGrid(10)
    grid.start(1000)
    assert grid.due == 1000 and grid.skip_missed(999) == 0
    grid.advance()
    assert grid.due == 1010 and grid.skip_missed(1009) == 0
    assert grid.skip_missed(1035) == 3  # 1010, 1020 and 1030 missed: the next tick is at 1040
    assert grid.due == 1040
    grid.start(5.0)  # re-anchored (replay: a log that steps back), in float seconds
    grid.advance()
    assert grid.due == 5.0 + 10


def test_frames_the_kernel_dropped_are_counted_said_and_on_page_3(cfg, db, inputs, caplog):
    """SocketCAN's SO_RXQ_OVFL count (busio.FrameIO.dropped) reaches the status: the 16-bit
    counter RxOverflows on page 3, the STATUS= line, and one warning naming the queue."""
    from torque_observer.codec import COUNTERS16

    clock = FakeClock()
    t0 = clock.s

    def overflow(core, t):
        if core.ticks == 30:
            rt.io.dropped = 7  # what the next frame's control message would carry

    rt, bus, _ = make(cfg, clock, traffic(inputs, t0, 2.0), on_tick=overflow)
    with caplog.at_level("WARNING", logger="torque_observer"):
        rt.run(duration=2.0)
    assert rt.core.stats.rx_overflows == 7
    assert "kernel rx drops 7" in rt.core.status_line(clock.s)
    said = [r.getMessage() for r in caplog.records if "receive queue" in r.getMessage()]
    assert len(said) == 1 and "dropped 7 received frames" in said[0], said
    index = COUNTERS16.index("rx_overflows")
    values = set()
    for _, m in bus.sent:
        if m.arbitration_id != 0x203:
            continue
        d = db.decode_message(0x203, bytes(m.data), decode_choices=False)
        if d["StatusPage"] == 3:
            for side in "AB":
                if d[f"CounterId{side}"] == index:
                    values.add(int(d[f"CounterValue{side}"]))
    assert values == {0, 7} or values == {7}, values  # before and after the drop
