"""The daemon: one loop that drains the bus, feeds the observer and ticks on absolute deadlines.

Two layers, so that replay runs exactly the same logic:

* :class:`Core` has no I/O and no clock. ``on_frame(msg, arrival)`` decodes and checks one frame
  and feeds each new wheel-speed sample to the observer at that sample's time (docs/design.md s.2:
  the observer must integrate between sample times, not tick times); ``tick(now)`` returns the
  estimate frames to send (and, every status period, the ObserverStatus pages), marked invalid
  when an input is older than its timeout, the bus is down, or a value is non-finite or clamped.
* :class:`Runtime` owns the bus and the monotonic clock: it waits for frames until the next
  deadline, drains the bus with ``recv(0)`` (single thread, no Notifier), ticks, sends, counts
  overruns without drifting (:class:`TickGrid`), feeds the systemd watchdog from the loop, and
  applies the bus-fault policies of docs/design.md s.4: ENETDOWN -> keep going with invalid outputs
  and recover; ENODEV/ENXIO -> :class:`~torque_observer.errors.BusError` (exit non-zero);
  ENOBUFS or a full transmit queue -> drop that frame, count it, never block the tick.
"""

from __future__ import annotations

import errno
import logging
import math
import signal
import threading
import time
from collections.abc import Callable
from typing import Any, NamedTuple

import can

from .busio import FrameIO
from .codec import (
    Drop,
    FrameError,
    Mapping,
    ObserverState,
    Published,
    StatusValues,
)
from .config import Config
from .decoding import Frame
from .e2e import counter_of
from .encoding import EstimateEncoder, Frames, Payload, StatusEncoder
from .errors import BusError
from .files import DataFrame
from .inputs import CycleMonitor, InputState, PeriodicGrid, RateLimitedLog, SampleClock
from .observer import Estimate, Observer
from .plausibility import INPUTS, Plausibility, Reject, estimate_beyond
from .sdnotify import Notifier

log = logging.getLogger(__name__)

#: errnos that mean the CAN device is gone for good: a new Bus (a restart) is needed.
FATAL_ERRNOS = frozenset({errno.ENODEV, errno.ENXIO, errno.EBADF})
#: At most this many frames per drain, and this many tick periods, so that a flood cannot
#: starve the ticks for ever. Generous on purpose: a loop that cannot read its inputs as fast as
#: they come (a slow or emulated CPU) must catch up on them and tick less often, rather than tick
#: on ever older samples; half a period left a growing backlog in the TCG guest (samples 30-60 ms
#: old at every tick, the published speed 0.3 m/s behind the car).
MAX_DRAIN = 5000
DRAIN_SHARE = 4.0
#: Frames a virtual receive bus queues at most (a sender blocks beyond, as on a full bus).
RX_QUEUE = 4096
#: Wheel speeds [rad/s] with the loads [N], brake (or None) and longitudinal acceleration [m/s^2]
#: (or None) held when they arrived: what the sample grid holds until it knows the sample's time.
Paired = tuple[tuple[float, ...], tuple[float, ...], bool | None, float | None]
#: [s] a frame may be stamped before the previous frame of its input (reordering in a log)
BACKWARD = 0.001
#: consecutive E2E CRC failures of one input after which the log names its data ID
CRC_HINT = 50
#: [s] between STATUS= lines to systemd and between periodic log lines.
STATUS_INTERVAL = 1.0


class Sample(NamedTuple):
    """One wheel-speed sample as the observer gets it (FL, FR, RL, RR)."""

    t: float  #: [s] sample time on the arrival clock, after the sample clock and de-jitter
    omega: tuple[float, ...]  #: [rad/s] wheel speeds
    load: tuple[float, ...]  #: [N] the latest accepted wheel loads
    brake: bool | None  #: the brake pedal, None when unknown (no input, or stale)
    #: [m/s^2] the latest longitudinal specific force (forward positive), None when unknown
    #: (no input, or stale)
    ax: float | None = None


class TickGrid:
    """The tick times ``origin + k * period``: the one tick grid of the live loop and of replay.

    Ticks fall on the absolute grid, never at ``previous + period``, so they do not drift; a
    missed deadline skips grid points (and says how many) rather than moving the phase. Any unit
    works: integer nanoseconds live (exact), float seconds of the log's clock in replay.
    """

    def __init__(self, period: Any) -> None:
        self.period = period
        self.origin: Any = None
        self.k = 0
        #: the next tick's time, ``origin + k * period`` (valid once the grid was started;
        #: computed when ``k`` moves, not at every read: replay reads it at every frame)
        self.due: Any = None

    def start(self, origin: Any) -> None:
        """(Re)anchor the grid: the next tick is at ``origin``."""
        self.origin, self.k = origin, 0
        self.due = origin + 0 * self.period  # origin's type and value, as k * period adds

    def advance(self) -> None:
        """The tick at :attr:`due` is done."""
        self.k += 1
        self.due = self.origin + self.k * self.period

    def skip_missed(self, now: Any) -> int:
        """Skip the grid points at or before ``now`` (deadlines missed); returns their number."""
        due = self.due
        if now < due:
            return 0
        missed = int((now - due) // self.period) + 1
        self.k += missed
        self.due = self.origin + self.k * self.period
        return missed


def _errno_name(code: int | None) -> str:
    return errno.errorcode.get(code, str(code)) if code is not None else "no errno"


class Core:
    """Inputs -> observer -> estimate frames, with every time passed in (seconds).

    ``arrival`` and ``now`` share one clock: ``time.monotonic()`` live, the log's time in replay.
    """

    def __init__(self, cfg: Config, mapping: Mapping, observer: Observer | None = None) -> None:
        self.cfg = cfg
        self.mapping = mapping
        self.encoder = mapping.encoder
        #: its compiled estimate encoder (a native call per tick, no interpreted frames between)
        self.estimates: EstimateEncoder | None = None if self.encoder is None \
            else self.encoder.estimates
        #: and its status pages'
        self.status_pages: StatusEncoder | None = None if self.encoder is None \
            else self.encoder.status
        self.observer = observer if observer is not None else Observer(cfg)
        self.speeds = InputState(mapping.speeds)
        self.loads = InputState(mapping.loads)
        self.brake = InputState(mapping.brake) if mapping.brake is not None else None
        accel = mapping.acceleration
        self.acceleration = InputState(accel) if accel is not None else None
        self._by_id = {k: self._state_for(spec.name) for k, spec in mapping.by_id.items()}
        #: the same by ``2 * ID + extended`` (an int key: no tuple per frame)
        self._by_key = {2 * i + int(ext): st for (i, ext), st in self._by_id.items()}
        self.clock = SampleClock()
        states = self.states()
        #: per input: the latest frame time [s] (a frame more than BACKWARD before it is refused)
        self._stamp: dict[str, float] = {}
        self.cycles = {st.spec.name: CycleMonitor(st.spec.cycle_time) for st in states}
        #: per input: (consecutive E2E CRC failures, accepted count when they began)
        self._crc_run: dict[str, tuple[int, int]] = {}
        speeds = mapping.speeds
        resolution = abs(speeds.factor * float(
            speeds.message.get_signal_by_name(speeds.signals[0]).scale))
        #: every wheel-speed and load sample passes these before the observer sees it
        self.plausibility = Plausibility(
            cfg.plausibility_limits(speeds.cycle_time, resolution), cfg.qualifier,
            physical=cfg.plausibility.enabled)
        #: wheel-speed sample times de-jittered on the sender's grid (``can.dejitter``)
        self.grid: PeriodicGrid[Paired | None] | None = (
            PeriodicGrid(mapping.speeds.cycle_time) if cfg.can.dejitter else None)
        self.period = 1.0 / cfg.observer.rate_hz
        status_cycle = 0.1
        if self.encoder is not None:
            ct = self.encoder.messages["ObserverStatus"].cycle_time
            status_cycle = ct / 1000.0 if ct else status_cycle
        self.status_every = max(1, round(status_cycle / self.period))
        self.stats = StatusValues()
        self.estimate: Estimate | None = None
        self.observer_errors = 0
        self.samples = 0
        #: called with every sample the observer is fed (after E2E, sample clock, de-jitter)
        self.on_sample: Callable[[Sample], None] | None = None
        self.ticks = 0
        self.bus_up = True
        #: the latest tick's :class:`Published` arguments (:attr:`last` makes it when read)
        self._published: tuple[Any, ...] | None = None
        self._last: Published | None = None
        self._last_valid = False  #: the latest tick's valid (False before one)
        self._reset_pending = False
        self._was_valid: bool | None = None
        self.limited = RateLimitedLog(log)
        #: replay clears the BusUp latch itself; the live loop only once a status frame was sent
        self.auto_clear_bus_event = True

    @property
    def last(self) -> Published | None:
        """The values the latest tick published (None before one), made when first read: a
        replay that reads no tick's values makes none."""
        if self._last is None and self._published is not None:
            self._last = Published(*self._published)
        return self._last

    def states(self) -> list[InputState]:
        """Every configured input: wheel speeds, loads, and the brake and acceleration if any."""
        return [st for st in (self.speeds, self.loads, self.brake, self.acceleration)
                if st is not None]

    def _state_for(self, name: str) -> InputState:
        if name == "wheel_speeds":
            return self.speeds
        if name == "wheel_loads":
            return self.loads
        state = self.acceleration if name == "acceleration" else self.brake
        assert state is not None
        return state

    # -- receiving ------------------------------------------------------------------------

    def on_frame(self, msg: can.Message | Frame, arrival: float,
                 wall: float | None = None) -> None:
        """Take one received frame; bad frames are counted and logged at a rate limit.

        ``wall`` [s]: the wall clock minus the arrival clock when the frame was taken off the bus
        (the live loop knows it), so that the frame's own timestamp says how old it is; None:
        the timestamp is anchored on the arrival (replay, where they are the same clock).
        Each wheel-speed sample it gives the observer (none, one, or a held one and this one
        after a stall) also goes to :attr:`on_sample`, so that calibration reads its inputs
        exactly as the daemon does.
        """
        if isinstance(msg, Frame):  # the candump reader's classical data frame: typed fields
            state = self._by_key.get(2 * msg.arbitration_id + int(msg.is_extended_id))
            if state is None:
                self._unknown(msg.arbitration_id, arrival)
            elif self._kind_ok(state, False, msg.dlc, arrival):
                self._take(state, msg.timestamp, msg.data, arrival, wall)
            return
        if msg.is_error_frame:
            self.stats.error_frames += 1
            self.limited.warning("errframe", arrival, "CAN error frame received (id %#x)",
                                 msg.arbitration_id)
            return
        state = None if msg.is_remote_frame else self._by_id.get(
            (msg.arbitration_id, bool(msg.is_extended_id)))
        if state is None:
            self._unknown(msg.arbitration_id, arrival)
        elif self._kind_ok(state, bool(msg.is_fd), int(msg.dlc), arrival):
            self._take(state, float(msg.timestamp), msg.data, arrival, wall)

    def _unknown(self, can_id: Any, arrival: float) -> None:
        self.stats.unknown_ids += 1
        self.limited.log(logging.DEBUG, "unknown", arrival, "ignoring frame id %#x", can_id)

    def _kind_ok(self, state: InputState, fd: bool, dlc: int, arrival: float) -> bool:
        """A frame of an input: is it of the DBC's kind (FD flag, length)? Counted if not."""
        self.bus_up = True
        if fd == state.fd and dlc == state.length:
            return True
        spec = state.spec
        self.stats.dlc_errors += 1
        self.plausibility.reject(spec.name, Reject.FRAME_KIND)
        self._rejected(Reject.FRAME_KIND, arrival, "%s: FD %s, %d bytes; the DBC: FD %s, %d",
                       spec.message.name, fd, dlc, spec.message.is_fd, spec.message.length)
        return False

    def _take(self, state: InputState, stamp: float, data: bytes | bytearray, arrival: float,
              wall: float | None) -> None:
        """A frame of an input, of its kind: timed, decoded, checked, held, sampled."""
        try:
            t = self._frame_time(state, stamp, arrival, wall)
        except FrameError as err:
            self._drop_time(state, err, arrival)
            return
        try:
            values = state.read(data, t)
        except FrameError as err:
            self._count_drop(err.reason)
            if err.reason is Drop.INVALID:
                self.plausibility.reject(state.name, Reject.INVALID_RAW)
            self.limited.warning(f"drop-{err.reason.name}", arrival, "dropped frame: %s", err)
            self._hint_e2e(state, err)
            return
        self._commit_time(state, t)
        if state is self.loads:
            reason = self.plausibility.loads(values)
            if reason is None:
                state.hold(values, t)
            else:
                self._rejected(reason, arrival, "%s %s N", state.spec.message.name, values)
            return
        if state is not self.speeds:
            state.hold(values, t)
            return
        payload = data if isinstance(data, bytes) else bytes(data)
        reason = self.plausibility.speeds(t, values, payload, self._speed_reference(t))
        if reason is not None:
            self._rejected(reason, arrival, "%s %s rad/s", state.spec.message.name, values)
            return
        state.hold(values, t)
        paired = self._pair(values, t)
        if self.grid is None:
            self._sample(t, paired, arrival)
            return
        counter = counter_of(data) if state.counter is not None else None
        for ts, held in self.grid.push(t, paired, counter):
            self._sample(ts, held, arrival)

    def _speed_reference(self, arrival: float) -> float | None:
        """The observer's speed estimate [m/s] to judge a wheel against, while it is worth it:
        an estimate that is not degraded, from wheel speeds still fresh (so that an estimate
        gone wrong cannot lock out the samples that would correct it)."""
        est = self.estimate
        if est is None or est.degraded or not self.speeds.fresh(arrival):
            return None
        return float(est.speed)

    def _rejected(self, reason: Reject, arrival: float, what: str, *args: Any) -> None:
        """Log a rejected sample at the rate limit (formatted only when it is written)."""
        self.limited.warning(f"reject-{reason.name}", arrival, "rejected sample (%s): " + what,
                             reason.value, *args)

    def input_faulted(self) -> bool:
        """Is an input faulted now (n of its last m samples rejected)? Estimates are invalid
        then: a fault means the sender is not to be trusted, held values or not."""
        return self.plausibility.any_faulted

    def _count_drop(self, reason: Drop) -> None:
        s = self.stats
        if reason is Drop.DLC:
            s.dlc_errors += 1
        elif reason in (Drop.RANGE, Drop.INVALID):
            s.range_errors += 1
        else:
            s.e2e_errors += 1
            if reason is Drop.E2E_COUNTER:
                s.e2e_sequence += 1

    # -- time (docs/daemon.md, "Time faults") ---------------------------------------------

    def _frame_time(
        self, state: InputState, ts: float, arrival: float, wall: float | None
    ) -> float:
        """The frame's time [s] on the arrival clock, from its own timestamp; or FrameError.

        Refused: a non-finite stamp (or arrival), one after its arrival, one more than
        :data:`BACKWARD` before the previous decoded frame of its input
        (:meth:`_commit_time`). A stamp of exactly 0.0 while the arrival is not 0 is
        python-can's "not stamped": timed by its arrival, counted, and said once.
        """
        if not (ts - ts == 0.0 and arrival - arrival == 0.0):  # both finite
            raise FrameError(Drop.TIME_INVALID, f"timestamp {ts!r}, arrival {arrival!r}")
        if ts == 0.0 and arrival != 0.0:
            self.stats.zero_stamps += 1
            if self.stats.zero_stamps == 1:
                log.warning("frames from the bus are stamped 0.0 (the interface or sender "
                            "does not stamp them): timing them by their arrival instead, "
                            "which adds the receive loop's jitter to the sample times")
            t = arrival
        else:
            t = self.clock.map(ts, arrival, wall)
        prev = self._stamp.get(state.name)
        if prev is not None and t < prev - BACKWARD:
            raise FrameError(Drop.TIME_BACKWARD, f"{state.spec.message.name}: stamped "
                             f"{prev - t:.3f} s before the previous one")
        return t

    def _commit_time(self, state: InputState, t: float) -> None:
        """A frame at ``t`` [s] decoded (length, E2E, raw values and range good): it is the
        sender's, so its time is the input's latest and its cycle is measured. A frame that
        failed to decode is not the sender's: a bad CRC stamped ahead must not make the
        sender's next frames "backward", nor a flood on its ID its cycle."""
        name = state.name
        prev = self._stamp.get(name)
        self._stamp[name] = t if prev is None else max(t, prev)
        mon = self.cycles[name]
        if mon.update(t):
            self.stats.cycle_mismatch = any(m.mismatch for m in self.cycles.values())
            if mon.mismatch:
                log.warning("%s arrives every %.1f ms, but %s is %.1f ms: set its cycle_time",
                            state.spec.message.name, (mon.measured or 0.0) * 1000,
                            f"{state.spec.key}.cycle_time", mon.cycle * 1000)
            else:
                log.info("%s arrives at its configured cycle again", state.spec.message.name)

    def _drop_time(self, state: InputState, err: FrameError, arrival: float) -> None:
        s = self.stats
        if err.reason is Drop.TIME_INVALID:
            s.time_invalid += 1
        elif err.reason is Drop.TIME_BACKWARD:
            s.time_backward += 1
        else:
            s.time_future += 1
        now = arrival if math.isfinite(arrival) else 0.0
        self.limited.warning(f"drop-{err.reason.name}", now, "dropped %s frame: %s: %s",
                             state.spec.name, err.reason.value, err)

    def _hint_e2e(self, state: InputState, err: FrameError) -> None:
        """After :data:`CRC_HINT` consecutive CRC failures of one input, say its data ID once:
        every CRC failing is a wrong data ID far more often than a broken sender."""
        if err.reason is not Drop.E2E:
            return
        name = state.spec.name
        n, since = self._crc_run.get(name, (0, state.accepted))
        n = n + 1 if since == state.accepted else 1
        self._crc_run[name] = (n, state.accepted)
        if n == CRC_HINT:
            did = state.spec.e2e_data_id
            log.warning("%s: the last %d frames all failed the E2E CRC with data ID %s (%#x): "
                        "check %s.e2e_data_id and the DBC's E2EDataID, or set %s.e2e: false",
                        state.spec.message.name, n, did, did or 0, state.spec.key, state.spec.key)

    def restart_time(self) -> None:
        """The log's clock stepped back or jumped: forget every input and restart the observer
        (replay; no sample or tick spans the gap)."""
        self.stats.time_resets += 1
        for st in self.states():
            st.reset()
        self.clock.reset()
        self._stamp.clear()
        for mon in self.cycles.values():
            mon.reset()
        self.plausibility.restart()
        if self.grid is not None:
            self.grid.reset()
        self.observer.reset()
        self.estimate = None
        self._reset_pending = True

    def _pair(self, omega: tuple[float, ...], arrival: float) -> Paired | None:
        """Wheel speeds with the loads, brake and acceleration held when they arrived (None: no
        loads yet); the brake and the acceleration are None when not configured or stale."""
        if self.loads.values is None:
            return None
        brake: bool | None = None
        if self.brake is not None and self.brake.values is not None and self.brake.fresh(arrival):
            brake = self.brake.values[0] > self.brake.spec.threshold
        ax: float | None = None
        acc = self.acceleration
        if acc is not None and acc.values is not None and acc.fresh(arrival):
            ax = acc.values[0]
        return omega, self.loads.values, brake, ax

    def _sample(self, t: float, paired: Paired | None, arrival: float) -> None:
        if paired is None:
            return  # nothing to pair the speeds with yet
        omega, load, brake, ax = paired
        if self.on_sample is not None:  # the Sample only for it: a NamedTuple is costly to make
            self.on_sample(Sample(t, omega, load, brake, ax))
        try:
            est = self.observer.update(t, omega, load, brake, ax)
        except (ValueError, ArithmeticError) as err:
            self.observer_errors += 1
            self.limited.warning("observer", arrival, "observer rejected a sample: %s", err)
            self.observer.reset()
            self.estimate = None
            return
        self.samples += 1
        if est.reset:
            self._reset_pending = True
        self.estimate = est

    def on_bus_down(self, now: float) -> None:
        """The interface reported ENETDOWN: outputs invalid, and ``BusUp = 0`` latched."""
        self.bus_up = False
        self.stats.bus_up = False

    def status_delivered(self) -> None:
        """A status frame went out: the latched ``BusUp = 0`` has been reported, clear it."""
        self.stats.bus_up = self.bus_up

    # -- publishing -----------------------------------------------------------------------

    def inputs_fresh(self, now: float) -> bool:
        return self.speeds.fresh(now) and self.loads.fresh(now)

    def status(self, now: float) -> StatusValues:
        """Refresh and return the status values at ``now``."""
        s = self.stats
        est = self.estimate
        s.speeds_age, s.loads_age = self.speeds.age(now), self.loads.age(now)
        s.speeds_fresh, s.loads_fresh = self.speeds.fresh(now), self.loads.fresh(now)
        if self.brake is not None:
            s.brake_age, s.brake_fresh = self.brake.age(now), self.brake.fresh(now)
        else:
            s.brake_age, s.brake_fresh = math.inf, True
        s.resets = (est.resets if est is not None else 0) + self.observer_errors
        s.estimates_valid = self._last_valid
        s.bus_up = s.bus_up and self.bus_up
        p = self.plausibility
        s.rejects = tuple(p.counts.values())  # every Reject, in its order (dict.fromkeys)
        s.speeds_fault, s.loads_fault = (p.faulted(name) for name in INPUTS)
        s.fault_latched = p.fault is not None
        s.fault_input = 0 if p.fault is None else INPUTS.index(p.fault[0]) + 1
        s.fault_reason = 0 if p.fault is None else list(Reject).index(p.fault[1]) + 1
        s.clock_jumps = self.clock.jumps
        if self.grid is not None:
            s.grid_anchors, s.grid_backlog = self.grid.anchors, self.grid.backlog
        ever = self.speeds.arrival is not None or self.loads.arrival is not None
        if not self.bus_up:
            s.state = ObserverState.BUS_DOWN
        elif ever and not (s.speeds_fresh and s.loads_fresh):
            s.state = ObserverState.INPUT_TIMEOUT
        elif est is None:
            s.state = ObserverState.STARTING
        elif self._published is not None and not self._last_valid:
            s.state = ObserverState.INVALID_ESTIMATE
        elif est.degraded:
            s.state = ObserverState.DEGRADED
        else:
            s.state = ObserverState.RUNNING
        return s

    def tick(self, now: float) -> list[can.Message]:
        """The frames of the tick at ``now`` [s], timestamped ``now``: the estimate frames (5,
        6 or 7: 0x204 and 0x205 when the output DBC has them), plus the 4 status pages every
        ``status_every``-th tick (100 ms)."""
        return [DataFrame(now, i, e, d) for i, e, d in self.tick_payloads(now)]

    def tick_payloads(self, now: float) -> list[Payload]:
        """:meth:`tick`'s frames as ``(arbitration ID, extended, data)``, without frame
        objects."""
        out = Frames()
        self.tick_into(now, out)
        return out.payloads

    def tick_into(self, now: float, out: Frames) -> None:
        """:meth:`tick`'s frames handed to ``out`` one by one as they are sealed (replay's
        candump text takes them so, as ``encoding.CandumpLines``: no payload objects)."""
        out.begin(now)
        if self.grid is not None:  # a sample held after a gap that no burst followed
            for ts, held in self.grid.flush():
                self._sample(ts, held, now)
        est = self.estimate
        valid = (est is not None and self.bus_up and self.inputs_fresh(now)
                 and not self.input_faulted())
        reset = False  # a reset pending is published with the first estimate after it
        if est is None:
            degraded = False
            speed = 0.0
            # tuple objects (not typed fixed-length tuples): made once, packed and published
            # as they are
            torque: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
            force = torque
            # codec.Published's defaults
            sigma: tuple[float, ...] = (math.nan, math.nan)
            scale: tuple[float, ...] = (1.0, 1.0)
            grade = 0.0
            mismatch = aided = False
            radius: tuple[float, ...] = (1.0, 1.0)
        else:
            # the speed of the latest sample, carried to this tick by the model's acceleration
            speed = est.speed_at(now, 2.0 * self.period)
            # read once: a compiled Estimate builds its tuple fields anew at every read
            torque, force = est.torque, est.force
            # a degraded estimate (low speed, standstill) is flagged "not to be trusted" and
            # may be beyond (tyre forces of 10 kN at 0.2 m/s); a trusted one never may be
            if valid and not est.degraded and self.plausibility.physical and estimate_beyond(
                    self.plausibility.limits, speed, torque, force):
                valid = False
                self.stats.estimates_beyond += 1
                self.limited.warning("beyond", now, "estimate beyond the car's physics, "
                                     "invalid: %.2f m/s, %s N m, %s N", speed, torque, force)
            degraded, reset = est.degraded, self._reset_pending
            sigma, scale, grade = est.sigma, est.scale, est.grade
            mismatch, aided, radius = est.mismatch, est.aided, est.radius
        self._reset_pending = False
        enc = self.estimates
        if enc is not None:  # what OutputEncoder.clamp_estimate and estimate_payloads do
            valid, speed, torque, force = enc.clamp(valid, speed, torque, force)
            enc.seal_into(out, valid, degraded, reset, speed, torque, force, sigma, scale,
                          grade, mismatch, aided, radius)
        self._published = (now, valid, degraded, reset, speed, torque, force, sigma, scale,
                           grade, mismatch, aided, radius)
        self._last = None
        self._last_valid = valid
        if valid != self._was_valid:
            if self._was_valid is None:
                log.info("waiting for inputs: %s", self.describe_inputs(now))
            elif valid:
                log.info("estimates valid: %s", self.describe_inputs(now))
            else:
                self.limited.warning("invalid", now, "estimates invalid: %s",
                                     self.describe_inputs(now))
            self._was_valid = valid
        if self.ticks % self.status_every == 0:
            st = self.status(now)
            if self.status_pages is not None:
                self.status_pages.seal_into(st, out)
            if self.auto_clear_bus_event:
                self.status_delivered()
        self.ticks += 1

    def describe_inputs(self, now: float) -> str:
        parts = []
        for label, st in (("speeds", self.speeds), ("loads", self.loads), ("brake", self.brake),
                          ("acceleration", self.acceleration)):
            if st is None:
                continue
            age = st.age(now)
            state = "never" if st.arrival is None else "ok" if st.fresh(now) else "STALE"
            parts.append(f"{label} {state}"
                         + ("" if not math.isfinite(age) else f" ({age * 1000:.0f} ms)"))
        for name in INPUTS:
            if self.plausibility.faulted(name):
                parts.append(f"{name.replace('_', ' ')} FAULTED")
        if not self.bus_up:
            parts.append("bus DOWN")
        return ", ".join(parts)

    def status_line(self, now: float, overruns: int = 0) -> str:
        """One human line for systemd's STATUS= and the log."""
        s = self.status(now)
        s.overruns = overruns
        drops = s.dlc_errors + s.range_errors + s.e2e_errors  # of the configured inputs
        by_reason = ", ".join(f"{r.name.lower()} {n}" for r, n in zip(Reject, s.rejects,
                                                                     strict=True) if n)
        fault = self.plausibility.fault
        memory = "" if fault is None else (f", last fault {fault[0].replace('_', ' ')}: "
                                           f"{fault[1].value}")
        e2e = "" if not s.e2e_errors else (f" (e2e crc {s.e2e_errors - s.e2e_sequence}, "
                                           f"alive counter {s.e2e_sequence})")
        return (f"{self.cfg.observer.rate_hz:g} Hz, {s.state.name.lower()}, "
                f"{self.describe_inputs(now)}; drops {drops}{e2e}, foreign frames "
                f"{s.unknown_ids}, "
                f"rejects {sum(s.rejects)}"
                f"{f' ({by_reason})' if by_reason else ''}{memory}, error frames "
                f"{s.error_frames}, tx drops {s.tx_drops}, kernel rx drops {s.rx_overflows}, "
                f"overruns {overruns}, resets "
                f"{s.resets}, clock jumps {s.clock_jumps}, grid anchors {s.grid_anchors}, "
                f"estimates beyond physics {s.estimates_beyond}")


def open_bus(
    interface: str, channel: str, mapping: Mapping | None = None, filters: bool | str = "auto",
    **options: Any,
) -> can.BusABC:
    """A python-can bus with interface and channel given explicitly (no can.rc, no env).

    The one place a bus is opened (the daemon, the demo, the injector): an interface that cannot
    be opened is a :class:`~torque_observer.errors.BusError` of one line. ``mapping``: install
    kernel receive filters for its input IDs, ``filters`` says when; ``"auto"`` = on socketcan
    (elsewhere python-can would filter in Python, where ``recv(0)`` returns None on a filtered
    frame and would end the drain early). Without a ``mapping`` (a sender) nothing is filtered.
    ``options`` go to :class:`can.Bus` as they are (e.g. ``preserve_timestamps``); a virtual
    receiver's queue is bounded (:data:`RX_QUEUE`) unless they say otherwise.
    """
    use_filters = mapping is not None and (
        (interface == "socketcan") if filters == "auto" else bool(filters))
    kwargs: dict[str, Any] = {"interface": interface, "channel": channel, **options}
    if interface == "virtual" and mapping is not None:
        # python-can's virtual bus queues without bound by default: a receiver that falls
        # behind a flood would grow without end (a socket's receive buffer is bounded)
        kwargs.setdefault("rx_queue_size", RX_QUEUE)
    if use_filters:
        assert mapping is not None
        kwargs["can_filters"] = mapping.can_filters()
    try:
        return can.Bus(**kwargs)
    except (OSError, can.CanError, ValueError, ImportError) as err:
        raise BusError(f"cannot open CAN {interface} channel {channel}: {err}") from err


class Runtime:
    """The live loop around a :class:`Core`: bus, monotonic clock, deadlines, sends, sd_notify."""

    def __init__(
        self,
        core: Core,
        bus: can.BusABC,
        *,
        channel: str = "",
        notifier: Notifier | None = None,
        send: bool = True,
        clock: Callable[[], int] = time.monotonic_ns,
        wall: Callable[[], float] | None = None,
        on_tick: Callable[[Core, float], None] | None = None,
    ) -> None:
        self.core = core
        self.bus = bus
        self.io = FrameIO(bus)  #: the bus's frame I/O, lean on SocketCAN
        #: sleep between ticks and take the frames at the tick, by their kernel timestamps
        #: (SocketCAN's lean path), instead of waking for each frame: the estimate is the same,
        #: each wake-up costs a loop iteration (docs/daemon.md, "Frame I/O")
        self.batch = self.io.lean
        self.channel = channel or str(getattr(bus, "channel_info", "")) or "the CAN bus"
        self.notifier = notifier if notifier is not None else Notifier({})
        self.send_enabled = send
        self.clock = clock
        #: the clock frames are stamped with (socketcan: the kernel's CLOCK_REALTIME; virtual:
        #: time.time() at send), by default time.time with the default clock; without one the
        #: frames' stamps are anchored on their arrival (a time-lapsed or a test's clock)
        self.wall = wall if wall is not None or clock is not time.monotonic_ns else time.time
        self.on_tick = on_tick
        self.period_ns = max(1, round(1e9 / core.cfg.observer.rate_hz))
        self.overruns = 0
        self.sent = 0
        self.stop_event = threading.Event()
        self.ready = False
        self.limited = RateLimitedLog(log)
        core.auto_clear_bus_event = False
        for path, message in core.mapping.warnings:
            log.warning("%s: %s", path, message)
        enc = core.encoder
        self._status_id = -1 if enc is None else int(enc.messages["ObserverStatus"].frame_id)

    # -- bus I/O with the fault policies ------------------------------------------------------

    def _fatal(self, err: can.CanError, what: str) -> BusError:
        code = getattr(err, "error_code", None)
        return BusError(f"the CAN interface {self.channel} is gone ({_errno_name(code)} on "
                        f"{what}): {err}; exiting so that it can be reopened")

    def _recv(self, timeout: float, now: float) -> can.Message | None:
        try:
            return self.io.recv(timeout)
        except can.CanOperationError as err:
            code = err.error_code
            if code in FATAL_ERRNOS:
                raise self._fatal(err, "receive") from err
            if code == errno.ENETDOWN:
                self.core.on_bus_down(now)
                self.limited.warning("down", now, "the CAN interface %s appears to be down "
                                     "(ENETDOWN); outputs invalid until it is back", self.channel)
            else:
                self.limited.warning("recv", now, "receive error on %s: %s", self.channel, err)
            time.sleep(min(max(timeout, 0.0), 0.01))  # never spin on a failing socket
            return None
        except can.CanError as err:  # other interfaces' errors: log, keep going
            self.limited.warning("recv", now, "receive error on %s: %s", self.channel, err)
            time.sleep(min(max(timeout, 0.0), 0.01))
            return None

    def _send(self, frame: can.Message, now: float) -> None:
        try:
            self.io.send(frame)
        except can.CanOperationError as err:
            code = err.error_code
            self.core.stats.tx_drops += 1
            if code in FATAL_ERRNOS:
                raise self._fatal(err, "send") from err
            if code == errno.ENETDOWN:
                self.core.on_bus_down(now)
                self.limited.warning("down", now, "the CAN interface %s appears to be down "
                                     "(ENETDOWN); outputs invalid until it is back", self.channel)
            else:  # ENOBUFS, full transmit queue: drop this sample, never block the tick
                self.limited.warning("tx", now, "estimate frame %#x dropped: %s",
                                     frame.arbitration_id, err)
            return
        except can.CanError as err:
            self.core.stats.tx_drops += 1
            self.limited.warning("tx", now, "estimate frame %#x dropped: %s",
                                 frame.arbitration_id, err)
            return
        self.sent += 1
        if not self.core.bus_up:
            log.info("the CAN interface %s is back", self.channel)
            self.core.bus_up = True
        if frame.arbitration_id == self._status_id:
            self.core.status_delivered()

    def _overflowed(self, now: float) -> None:
        """The kernel dropped frames from the full receive queue since the last tick: counted
        (ObserverStatus page 3, ``RxOverflows``) and said; the inputs they belonged to miss
        those samples (their alive counters jump, their ages grow)."""
        stats = self.core.stats
        new = self.io.dropped - stats.rx_overflows
        stats.rx_overflows = self.io.dropped
        self.limited.warning("rxq", now, "the kernel dropped %d received frames (%d in all): "
                             "the receive queue of %d bytes was full; raise net.core.rmem_max "
                             "or give the daemon CAP_NET_ADMIN", new, stats.rx_overflows,
                             self.io.receive_queue)

    def _take(self, msg: can.Message) -> None:
        """One frame into the core, timed by the arrival clock and the wall clock's offset from
        it (so its own stamp says how old it is); nothing a frame holds may end the loop."""
        arrival = self.clock() / 1e9
        wall = None if self.wall is None else self.wall() - arrival
        try:
            self.core.on_frame(msg, arrival, wall)
        except Exception as err:  # a bug on one frame: count it, keep running
            self.core.stats.frame_faults += 1
            self.limited.warning("fault", arrival, "frame %#x dropped, handling it failed: %r",
                                 getattr(msg, "arbitration_id", -1), err)

    def _drain(self, now: float) -> None:
        """Everything queued, but at most :data:`MAX_DRAIN` frames and :data:`DRAIN_SHARE` of a
        period, so that a flood cannot starve the ticks; under a longer flood the frames left
        queued are read on the next tick, stamped with their own (older) time."""
        end = self.clock() + int(DRAIN_SHARE * self.period_ns)
        for _ in range(MAX_DRAIN):
            msg = self._recv(0.0, now)
            if msg is None:
                return
            self._take(msg)
            if self.clock() >= end:
                return

    # -- the loop -------------------------------------------------------------------------

    def stop(self, *_: Any) -> None:
        """Ask the loop to end after the current iteration (signal-handler safe)."""
        self.stop_event.set()

    def run(self, duration: float | None = None) -> int:
        """Run until :meth:`stop` (or ``duration`` seconds); returns 0. Raises BusError."""
        core, clock = self.core, self.clock
        start = clock()
        end = None if duration is None else start + int(duration * 1e9)
        grid = TickGrid(self.period_ns)
        grid.start(start)
        wd_interval = self.notifier.watchdog_interval
        next_wd = start
        next_status = start + int(STATUS_INTERVAL * 1e9)
        while not self.stop_event.is_set():
            now = clock()
            if end is not None and now >= end:
                break
            if now < grid.due:
                wait = (grid.due - now) / 1e9
                if self.batch:  # the kernel queues the frames; the tick drains them
                    time.sleep(wait)
                    continue
                msg = self._recv(wait, now / 1e9)
                if msg is not None:
                    self._take(msg)
                continue
            self._drain(now / 1e9)
            t = clock() / 1e9
            core.stats.overruns = self.overruns
            if self.io.dropped != core.stats.rx_overflows:
                self._overflowed(t)
            frames = core.tick(t)
            if self.send_enabled:
                for frame in frames:
                    self._send(frame, t)
            if self.on_tick is not None:
                self.on_tick(core, t)
            after = clock()
            if not self.ready:
                self.ready = True
                self.notifier.ready(core.status_line(t, self.overruns))
                log.info("running at %g Hz on %s%s", core.cfg.observer.rate_hz, self.channel,
                         f" (receive queue {self.io.receive_queue} bytes)"
                         if self.io.receive_queue else "")
            if wd_interval is not None and after >= next_wd:
                self.notifier.watchdog()
                next_wd = after + int(wd_interval * 1e9)
            if after >= next_status:
                line = core.status_line(t, self.overruns)
                self.notifier.status(line)
                log.debug("%s", line)
                next_status = after + int(STATUS_INTERVAL * 1e9)
            grid.advance()
            self.overruns += grid.skip_missed(after)  # missed deadlines: counted, phase kept
        return 0


def install_signal_handlers(stop: Callable[..., None]) -> dict[int, Any]:
    """SIGTERM and SIGINT end the loop cleanly; returns the previous handlers."""
    previous: dict[int, Any] = {}
    for sig in (signal.SIGTERM, signal.SIGINT):
        previous[sig] = signal.signal(sig, stop)
    return previous


def restore_signal_handlers(previous: dict[int, Any]) -> None:
    for sig, handler in previous.items():
        signal.signal(sig, handler)

