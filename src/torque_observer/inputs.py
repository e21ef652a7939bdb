"""Received inputs: sample-and-hold with freshness, E2E counters, and the sample clock.

No bus and no clock here: every time is an argument. ``arrival`` is when the runtime took the
frame off the bus (``time.monotonic()`` live, the log's time in replay). A frame's own
``timestamp`` (the kernel's receive time on socketcan, in CLOCK_REALTIME, which NTP may step) is
turned into a time on the arrival clock by :class:`SampleClock`; freshness and timeouts are
judged on that time, so a frame that waited in a queue is as old as it is.
:class:`PeriodicGrid` takes out the arrival jitter of a periodic sender, :class:`CycleMonitor`
compares a sender's cycle with the configured one.
"""

from __future__ import annotations

import logging
import math
from typing import Any, Generic, TypeVar

from .codec import Drop, FrameError, InputSpec
from .e2e import CounterCheck, CounterStatus, counter_of

T = TypeVar("T")


class InputState:
    """The latest accepted values of one input, when they arrived, and its counter check."""

    def __init__(self, spec: InputSpec) -> None:
        self.spec = spec
        #: the spec's fields read per frame, typed (``spec`` is an interpreted dataclass)
        self.name: str = spec.name
        self.timeout: float = float(spec.timeout)
        #: the DBC's FD flag and length [bytes] a frame must have (the frame-kind check)
        self.fd: bool = bool(spec.message.is_fd)
        self.length: int = int(spec.message.length)
        self.values: tuple[float, ...] | None = None
        self.arrival: float | None = None  #: [s] on the arrival clock
        self.accepted = 0
        self.counter = CounterCheck(spec.e2e_max_delta) if spec.e2e_ids is not None else None
        #: the spec's compiled reader of a good frame (None: every frame takes its checks)
        self._fast = spec.fast

    def reset(self) -> None:
        """Forget the held values (replay after a jump of the log's clock)."""
        self.values = None
        self.arrival = None
        if self.counter is not None:
            self.counter.resync()

    def age(self, now: float) -> float:
        """[s] since the last accepted frame; +inf if none yet."""
        return math.inf if self.arrival is None else max(0.0, now - self.arrival)

    def fresh(self, now: float) -> bool:
        return self.age(now) <= self.timeout

    def read(self, data: bytes | bytearray, arrival: float) -> tuple[float, ...]:
        """Decode and check a frame (DLC, SNA, range, E2E CRC and counter); raises
        :class:`FrameError`. Nothing is held yet: the sample's plausibility decides
        (:meth:`hold`)."""
        fast = self._fast
        values = None if fast is None else fast.decode(data)
        if values is None:  # not a good frame of plain integer signals: the checked path
            values = self.spec.decode(data)
        if self.counter is not None:
            counter = counter_of(data)
            if not self.fresh(arrival):
                # after a timeout any counter starts a new sequence, but the one the sender
                # stood on: a stuck sender must not get a frame in once per timeout
                stood = self.counter.last
                self.counter.resync()
                if counter == stood:
                    self.counter.last = stood
            status = self.counter.check(counter)
            if status is not CounterStatus.OK:
                raise FrameError(Drop.E2E_COUNTER,
                                 f"{self.spec.message.name}: counter {status.value}")
        return values

    def hold(self, values: tuple[float, ...], arrival: float) -> None:
        """Take a plausible sample: it is the input's value until the next, or its timeout."""
        self.values = values
        self.arrival = arrival
        self.accepted += 1

    def accept(self, data: bytes | bytearray, arrival: float) -> tuple[float, ...]:
        """:meth:`read` and :meth:`hold` a frame that needs no plausibility check (the brake)."""
        values = self.read(data, arrival)
        self.hold(values, arrival)
        return values


class SampleClock:
    """Frame timestamps -> sample times on the arrival clock, robust to clock steps.

    Two ways to map, by what the caller knows:

    * ``wall`` given (the live loop: the wall clock minus the arrival clock, read when the frame
      was taken off the bus): ``t = timestamp - wall``, exactly. socketcan stamps frames with
      CLOCK_REALTIME in the kernel, python-can's virtual bus with ``time.time()`` when sent; so a
      frame that sat in a queue for 27 s maps to 27 s before its arrival and counts as 27 s old
      (freshness is judged on ``t``). A frame more than ``future`` seconds after its arrival is
      refused (:class:`FrameError` ``Drop.TIME_FUTURE``). A stamp more than ``foreign`` seconds
      from the wall clock is on some other clock (an interface's own counter): mapped as below.
    * otherwise ``t = timestamp - offset``; the offset is set on the first frame and re-anchored
      (counted in ``jumps``) when the mapped time leaves the arrival time by more than
      ``tolerance`` seconds (an NTP step of CLOCK_REALTIME). Between steps the kernel's exact
      spacing is kept, which the observer needs (it integrates between consecutive sample
      times). In replay arrival == timestamp, so the offset stays 0 and the log's times pass
      through unchanged.

    A sample that does not advance (a duplicate timestamp, a small step back) keeps its time:
    the observer ignores samples not later than the previous one.
    """

    def __init__(self, tolerance: float = 0.5, future: float = 0.5,
                 foreign: float = 3600.0) -> None:
        self.tolerance = tolerance
        self.future = future
        self.foreign = foreign
        self.offset: float | None = None
        self.last: float | None = None
        self.jumps = 0
        self.foreign_stamps = 0  #: frames whose stamp was not on the wall clock

    def __call__(self, timestamp: float, arrival: float, wall: float | None = None) -> float:
        return self.map(timestamp, arrival, wall)

    def map(self, timestamp: float, arrival: float, wall: float | None = None) -> float:
        """The sample time [s] of a frame stamped ``timestamp``: what calling it answers (the
        compiled ``Core`` calls this natively)."""
        if wall is not None:
            t = timestamp - wall
            if t - arrival > self.future:
                if t - arrival <= self.foreign:
                    raise FrameError(Drop.TIME_FUTURE, f"stamped {t - arrival:.3f} s after "
                                     "its arrival")
            elif arrival - t <= self.foreign:
                self.last = t if self.last is None else max(t, self.last)
                return t
            self.foreign_stamps += 1
        if self.offset is None:
            self.offset = timestamp - arrival
        t = timestamp - self.offset
        if abs(t - arrival) > self.tolerance:
            self.jumps += 1
            t = arrival if self.last is None else max(arrival, self.last)
            self.offset = timestamp - t
        self.last = t if self.last is None else max(t, self.last)
        return t

    def reset(self) -> None:
        self.offset = None
        self.last = None


class CycleMonitor:
    """An input's measured cycle time against the configured one.

    The measured cycle is a window's span over its frame count (``window`` [s] of frames), so
    single drops cost a few per cent and jitter nothing. A window holding a gap longer than
    ``max_gap`` [s] (a timeout, a stall) is not judged. ``mismatch`` is set while the measured
    cycle is more than ``limit`` (0.2 = 20 %) off the configured ``cycle`` [s]: a wrong
    ``cycle_time`` makes every timeout and the sample grid wrong without any frame being bad.
    """

    def __init__(self, cycle: float, window: float = 2.0, limit: float = 0.2,
                 max_gap: float = 0.2) -> None:
        self.cycle = cycle
        self.window = max(window, 20 * cycle) if math.isfinite(cycle) else window
        self.limit = limit
        self.max_gap = max(max_gap, 3 * cycle) if math.isfinite(cycle) else max_gap
        self.mismatch = False
        self.measured: float | None = None  #: [s] the last judged window's cycle
        self._start: float | None = None
        self._last = 0.0
        self._n = 0
        self._gap = False

    def update(self, t: float) -> bool:
        """Take one frame's time [s]; True when :attr:`mismatch` changed."""
        if self._start is None or t < self._last:
            self._start, self._last, self._n, self._gap = t, t, 0, False
            return False
        self._gap = self._gap or t - self._last > self.max_gap
        self._last = t
        self._n += 1
        if t - self._start < self.window:
            return False
        was = self.mismatch
        if not self._gap:
            self.measured = (t - self._start) / self._n
            self.mismatch = abs(self.measured / self.cycle - 1.0) > self.limit
        self._start, self._n, self._gap = t, 0, False
        return self.mismatch != was

    def reset(self) -> None:
        self._start = None


class PeriodicGrid(Generic[T]):
    """Sample times of a periodic sender, with the bus's arrival jitter and stalls taken out.

    A wheel-speed ECU samples on its own fixed clock; the frame's receive time adds the bus and
    scheduling jitter on top (milliseconds on a loaded machine, where python-can's virtual bus
    stamps the send time). The observer integrates between consecutive sample times, so a 1 ms
    error in a 10 ms interval is a 10 % error of the wheel acceleration it sees for that step.
    This tracks the sender's grid ``t_k = t_0 + k T`` as a phase-locked loop: each stamp moves the
    grid phase by ``phase_gain`` of its residual and the period by ``period_gain``, so the grid
    follows clock drift but not jitter. A stamp more than ``tolerance`` periods off the grid
    (a sender that is not periodic, a restart) re-anchors the grid on it (counted in
    ``anchors``); dropped frames just skip grid points.

    Delivery stalls (a reader that did not run for a while, then took the queued frames at once,
    each stamped at that moment) are told apart from drops:

    * With an alive counter (``counter`` given to :meth:`push`, modulo ``modulo``) a frame's slot
      is exact: ``last + delta T`` for a counter step ``delta``, whenever that slot is not later
      than the stamp (+ ``tolerance`` T) and the gap is shorter than the counter's range. A frame
      later than ``tolerance`` T behind its slot is part of a backlog: placed, counted in
      ``backlog``, and left out of the phase-locked loop (its lateness is the stall's, not the
      sender's phase).
    * Without one, a frame after a gap of more than ``1 + tolerance`` periods is held until the
      next frame or the next tick (:meth:`flush`) says whether a burst follows it. A burst frame
      is stamped less than ``1 - tolerance`` periods after the frame before it; it takes the slot
      after the last one as long as that slot does not run ahead of its stamp by more than
      ``tolerance`` T, so a backlog is never longer than the stall plus the tolerance (more
      frames re-anchor). A held frame that a burst follows was the oldest of the backlog and
      takes the next slot; otherwise the gap was a drop and it is placed exactly as without the
      hold. Burst frames are counted in ``backlog`` and left out of the loop. On traffic without
      bursts the sample times are the plain phase-locked loop's, and a sample after a drop is
      fed before the same tick as without the hold.

    Items (whatever the caller pairs with a sample) travel with their frame: :meth:`push` and
    :meth:`flush` return ``(sample time, item)`` pairs in frame order.
    """

    def __init__(
        self,
        period: float,
        phase_gain: float = 0.02,
        period_gain: float = 0.001,
        tolerance: float = 0.4,
        max_skip: int = 20,
        modulo: int = 16,
    ) -> None:
        self.nominal = period
        self.phase_gain = phase_gain
        self.period_gain = period_gain
        self.tolerance = tolerance
        self.max_skip = max_skip
        self.modulo = modulo
        self.period = period
        self.last: float | None = None  #: [s] the last sample's grid time
        self.anchors = 0
        self.backlog = 0  #: samples placed as a stall's backlog (left out of the loop)
        self._stamp: float | None = None  #: [s] the previous frame's stamp
        self._counter: int | None = None  #: the previous frame's alive counter
        #: the last counted frame was late on its slot while not in a burst
        self._late = False
        #: counters place samples only while their slots agree with the stamps: a sender whose
        #: real cycle is not ``period`` (a wrong cycle_time) falls back to the stamps, counted
        self.trust_counter = True
        self.distrusts = 0
        #: a frame after a gap (stamp, item), held until a burst behind it, or none, places it
        self._held: tuple[float, T] | None = None

    def push(self, t: float, item: T, counter: int | None = None) -> list[tuple[float, T]]:
        """Take a frame stamped ``t`` [s], with its alive counter if it has one."""
        period, tol = self.period, self.tolerance
        out: list[tuple[float, T]] = []
        prev, self._stamp = self._stamp, t
        prev_counter, self._counter = self._counter, counter
        burst = prev is not None and t - prev < (1.0 - tol) * period
        held, self._held = self._held, None
        if held is not None:  # the oldest of a backlog if a burst follows it, else after a drop
            out.append((self._next() if burst else self._place(held[0]), held[1]))
        last = self.last
        if last is None:
            self.last = t
            out.append((t, item))
            return out
        steps = (t - last) / self.period
        counted = counter is not None and self.trust_counter
        if counted and prev_counter is not None:
            delta = (counter - prev_counter) % self.modulo  # type: ignore[operator]
            if delta > 0 and delta - tol <= steps < self.modulo:
                # a stall's first released frame is late on its slot, the burst behind it is
                # not spaced; two late frames in a row at normal spacing mean the slots drift
                # from the stamps: the sender's cycle is not ``period``
                late = steps - delta > tol and not burst
                if not (late and self._late):
                    self._late = late
                    out.append((self._counted(t, delta), item))
                    return out
                self.trust_counter, self._late, counted = False, False, False
                self.distrusts += 1
        if burst and steps >= 1.0 - tol:
            out.append((self._next(), item))
        elif steps > 1.0 + tol and not counted:
            self._held = (t, item)
        else:
            out.append((self._place(t), item))
        return out

    def flush(self) -> list[tuple[float, T]]:
        """The held frame, placed as after a drop: no burst followed it.

        Called before each tick: the runtime reads every queued frame before it ticks, and
        replay ticks only once the log has passed the tick's time, so a burst that follows a
        held frame has been pushed by then.
        """
        held, self._held = self._held, None
        return [] if held is None else [(self._place(held[0]), held[1])]

    def _next(self) -> float:
        """The slot after the last one, for a frame of a backlog (no phase information)."""
        assert self.last is not None
        self.last += self.period
        self.backlog += 1
        return self.last

    def _counted(self, t: float, n: int) -> float:
        """The slot ``n`` periods after the last one (an alive counter's step)."""
        assert self.last is not None
        slot = self.last + n * self.period
        residual = t - slot
        if residual > self.tolerance * self.period:  # late: delivered after a stall
            self.backlog += 1
            self.last = slot
            return slot
        self.period += self.period_gain * residual / n
        self.last = slot + self.phase_gain * residual
        return self.last

    def _place(self, t: float) -> float:
        """A frame on time, or after drops: the phase-locked loop, or a new anchor."""
        last, period = self.last, self.period
        assert last is not None
        n = round((t - last) / period)
        if n < 1 or n > self.max_skip or abs(t - last - n * period) > self.tolerance * period:
            self.anchors += 1
            self.period = self.nominal
            self.last = t
            return t
        residual = t - (last + n * period)
        self.period = period + self.period_gain * residual / n
        self.last = last + n * period + self.phase_gain * residual
        return self.last

    def reset(self) -> None:
        self.last = None
        self.period = self.nominal
        self._stamp = None
        self._counter = None
        self._held = None
        self._late = False
        self.trust_counter = True


class RateLimitedLog:
    """At most one message per key every ``interval`` seconds (of the caller's clock).

    Suppressed messages are counted and the count is appended to the next one that gets through.
    """

    def __init__(self, logger: logging.Logger, interval: float = 10.0) -> None:
        self.logger = logger
        self.interval = interval
        self._last: dict[str, float] = {}
        self._suppressed: dict[str, int] = {}

    def log(self, level: int, key: str, now: float, msg: str, *args: Any) -> None:
        last = self._last.get(key)
        if last is not None and now - last < self.interval:
            self._suppressed[key] = self._suppressed.get(key, 0) + 1
            return
        self._last[key] = now
        n = self._suppressed.pop(key, 0)
        if n:
            msg += " (%d more like this suppressed)"
            args = (*args, n)
        self.logger.log(level, msg, *args)

    def warning(self, key: str, now: float, msg: str, *args: Any) -> None:
        self.log(logging.WARNING, key, now, msg, *args)
