"""Physical plausibility of every input sample, before the observer sees it.

Pure: no bus, no DBC library, no clock (times are arguments, in seconds). A sample that fails a
check is rejected with a :class:`Reject` reason, counted, and never reaches the observer; the
caller keeps holding the last good sample within its timeout (:class:`~.inputs.InputState`).
A :class:`Qualifier` per input turns single rejections into a fault only n-out-of-m, so one
frame neither sets nor clears a fault.

The bounds (:class:`PlausibilityLimits`, SI units) follow from the car, not from tuning:

* **Wheel acceleration.** ``Iw dw/dt = T - R Fx`` with ``|T| <= T_max`` (the larger of the brake
  and drive torque one wheel can get) and ``|Fx| <= mu_max Fz_max``, so

      |dw/dt| <= (T_max + R mu_max Fz_max) / Iw.

  A lock-up (full brake torque, the road's force on the other side) and a spin-up (the road
  alone, or the engine) both stay inside it; 2790 N m of brake, R 0.31 m, mu 1.2 and 5.6 kN give
  ~4000 rad/s^2 for the 1.2 kg m^2 wheel of the project's car: 40 rad/s in one 10 ms sample,
  where a real lock-up on ice takes ~300 rad/s^2. Between two samples ``dt`` apart the step
  may be ``a_max max(dt, cycle) + quantum``: a burst after a stall is not an acceleration.
* **All four at once.** Four same-sign steps each larger than the weakest wheel can make: the
  rear brake (slowing) or the road alone on an undriven wheel (speeding up), plus the road's
  friction force. A common jump beyond that is the sender, not the car.
* **Speed ceiling.** ``|w| <= v_max (1 + spin) / R``.
* **One wheel against the car.** Above ``low_speed`` a wheel may not turn backwards, and an
  undriven wheel not faster than the speed estimate by more than ``max_slip`` plus a margin
  (nothing drives it); a locked or spinning driven wheel is physical and passes. Without a
  speed estimate only the backwards wheel is caught: the wheels alone give no upper bound of
  the car's speed while they all brake.
* **Loads.** Each in ``[-margin, load_factor M g]`` (0.6: a whole axle and then some on one
  wheel); their sum within ``load_band`` of ``M g``:
  load transfer moves load between wheels and keeps the sum; a 10 % grade changes it by 0.5 %,
  aerodynamic lift by a few %; heave on a bump is the rest of the band.
* **Raw values.** All-ones patterns (SNA), DBC value-table entries that name an invalid value,
  or configured raw values (:func:`invalid_raw`, called with the raw integer).
* **Frozen sender.** An identical payload more than ``frozen_cycles`` times in a row while the
  wheels turn (:class:`FrozenDetector`; locked wheels read 0 for seconds, rightly).
* **Frame kind.** A frame whose FD flag or length does not match the DBC (checked in
  ``runtime.Core.on_frame`` against the DBC's values, looked up once per input).
* **The estimate.** Beyond the same physics (:func:`estimate_beyond`): a torque above
  ``T_max + R mu_max Fz_max``, a force above ``mu_max Fz_max``, a speed above the ceiling.
"""

from __future__ import annotations

import enum
import math
import re
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from .model import G  # the standard gravity, for kg and g

#: [m/s^2] the largest plausible longitudinal acceleration of a car: > 2 g, beyond any braking
#: or launch on a road; a larger accelerometer reading is a fault, not a manoeuvre
MAX_ACCELERATION = 20.0
#: Value-table names that mean "no valid value" (SNA, invalid, init, error...).
INVALID_NAME = re.compile(r"\b(sna|invalid|not[ _]?avail\w*|n/?a|error|fault|init\w*|undef\w*)\b",
                          re.IGNORECASE)


class Reject(enum.Enum):
    """Why a decoded sample was not used (parallel to :class:`~.codec.Drop`)."""

    WHEEL_ACCEL = "wheel acceleration beyond physics"
    COMMON_JUMP = "all four wheels jumped"
    SPEED_CEILING = "wheel speed above the ceiling"
    WHEEL_INCONSISTENT = "wheel inconsistent with the car"
    LOAD_RANGE = "load outside physical bounds"
    LOAD_SUM = "load sum departs from the weight"
    INVALID_RAW = "SNA or invalid raw value"
    FROZEN = "frozen sender"
    FRAME_KIND = "classic/FD or length mismatch"


@dataclass(frozen=True)
class PlausibilityLimits:
    """Bounds of physical input samples, SI units (see the module docstring for the physics)."""

    max_wheel_accel: float  #: [rad/s^2] any single wheel
    max_common_accel: float  #: [rad/s^2] all four wheels together, same sign
    max_speed: float  #: [rad/s] |w| ceiling
    radius: float  #: [m] to compare wheel and vehicle speeds
    driven: tuple[bool, bool, bool, bool]  #: FL, FR, RL, RR
    max_slip: float = 0.15  #: an undriven wheel's largest (w R - v) / v [-]
    speed_margin: float = 1.0  #: [m/s] on top of the slip bound (sensor lag, estimate error)
    low_speed: float = 3.0  #: [m/s] below this the wheel-vs-car check is off
    quantum: float = 0.05  #: [rad/s] sensor/DBC resolution allowed on any step
    cycle: float = 0.01  #: [s] the wheel-speed sender's period
    max_gap: float = 0.5  #: [s] longer without a good sample: the next one starts afresh
    weight: float = 1400.0 * G  #: [N] M g
    load_max: float = 1400.0 * G  #: [N] one wheel
    load_margin: float = 200.0  #: [N] below 0 tolerated (sensor offset)
    load_band: float = 0.25  #: relative departure of the load sum from M g allowed [-]
    frozen_cycles: int = 25  #: identical payloads in a row while moving that mean frozen
    moving_speed: float = 2.0  #: [m/s] the car counts as moving above this
    #: [N m] the largest |torque| on one wheel: brake or drive torque plus the road's R mu Fz
    max_torque: float = math.inf
    max_force: float = math.inf  #: [N] the largest |tyre force|: mu_max Fz_max

    @classmethod
    def from_vehicle(
        cls,
        mass: float,
        wheel_inertia: Sequence[float],
        radius: float,
        max_brake_torque: tuple[float, float],
        max_drive_torque: float,
        driven: Sequence[bool],
        *,
        mu_max: float = 1.2,
        max_speed: float = 70.0,
        spin: float = 0.5,
        cycle: float = 0.01,
        load_factor: float = 0.6,
    ) -> PlausibilityLimits:
        """Limits of a car: mass [kg], Iw [kg m^2] x4, R [m], brake torque per wheel (front,
        rear) [N m], drive torque per driven wheel [N m], driven wheels (FL, FR, RL, RR), road
        friction ``mu_max``, top speed [m/s] and the spin a driven wheel may add to it [-],
        the sender's cycle [s] and the largest load of one wheel as a share of the weight."""
        weight = mass * G
        fz_max = load_factor * weight
        road = radius * mu_max * fz_max  # [N m] the most the road can put on one wheel
        iw = min(wheel_inertia)
        t_max = max(max(max_brake_torque), max_drive_torque)
        drive = tuple(bool(d) for d in driven)
        up = max_drive_torque if all(drive) else 0.0  # an undriven wheel: the road alone
        down = min(max_brake_torque)
        return cls(
            max_wheel_accel=(t_max + road) / iw,
            max_common_accel=(min(up, down) + road) / max(wheel_inertia),
            max_speed=max_speed * (1.0 + spin) / radius,
            radius=radius,
            driven=drive,  # type: ignore[arg-type]
            cycle=cycle,
            weight=weight,
            load_max=fz_max,
            max_torque=t_max + road,
            max_force=mu_max * fz_max,
        )


class Qualifier:
    """n-out-of-m debouncing: a fault is set after ``n`` bad of the last ``m`` samples and
    cleared after ``clear`` good ones in a row, so one frame neither sets nor clears it."""

    def __init__(self, n: int = 3, m: int = 5, clear: int = 5) -> None:
        if not 1 <= n <= m or clear < 1:
            raise ValueError(f"need 1 <= n <= m and clear >= 1, got n={n}, m={m}, clear={clear}")
        self.n, self.clear = n, clear
        self.m = m
        self.window: deque[bool] = deque(maxlen=m)
        self.bad = 0  #: the bad verdicts in :attr:`window` (its sum, kept as it moves)
        self.good_run = 0
        self.faulted = False

    def update(self, bad: bool) -> bool:
        """Record one sample's verdict; returns whether the input is faulted now."""
        window = self.window
        if len(window) == self.m and window[0]:  # the oldest verdict leaves the window
            self.bad -= 1
        window.append(bad)
        if bad:
            self.bad += 1
        self.good_run = 0 if bad else self.good_run + 1
        if not self.faulted and self.bad >= self.n:
            self.faulted = True
        elif self.faulted and self.good_run >= self.clear:
            self.faulted = False
            window.clear()
            self.bad = 0
        return self.faulted


class SpeedCheck:
    """Wheel-speed samples against the limits and the last good sample.

    Typed loops over the wheels (no generators, no ``zip``): the checks, their order and the
    floats compared are those of the expressions in the comments."""

    def __init__(self, limits: PlausibilityLimits) -> None:
        self.limits = limits
        self.last_t = 0.0  #: [s] the last good sample's time (when :attr:`last_w` is set)
        self.last_w: list[float] | None = None  #: [rad/s] its wheel speeds

    @property
    def last(self) -> tuple[float, tuple[float, ...]] | None:
        """(t [s], w [rad/s]) of the last good sample."""
        return None if self.last_w is None else (self.last_t, tuple(self.last_w))

    def check(self, t: float, omega: Sequence[float], v_est: float | None = None) -> Reject | None:
        """``None`` if the sample at ``t`` [s] is plausible (then it becomes the reference)."""
        lim = self.limits
        w: list[float] = [float(x) for x in omega]
        n = len(w)
        ceiling = lim.max_speed
        for x in w:  # all(isfinite(x) and |x| <= max_speed); x - x: 0.0 iff finite
            if not (x - x == 0.0 and abs(x) <= ceiling):
                return Reject.SPEED_CEILING
        prev = self.last_w
        if prev is not None and 0.0 <= t - self.last_t <= lim.max_gap:
            if len(prev) != n:
                raise ValueError("wheel speed samples of different lengths")
            dt = max(t - self.last_t, lim.cycle)
            one = lim.max_wheel_accel * dt + lim.quantum
            bound = lim.max_common_accel * dt + lim.quantum
            up = True  # all(step > bound)
            down = True  # all(step < -bound)
            for i in range(n):
                step = w[i] - prev[i]
                if abs(step) > one:  # any(|step| > a_max dt + quantum)
                    return Reject.WHEEL_ACCEL
                up = up and step > bound
                down = down and step < -bound
            if up or down:
                return Reject.COMMON_JUMP
        r = lim.radius
        if v_est is None:
            if n == 0:
                raise ValueError("no wheel speeds")
            top_w = w[0]  # max(w)
            for x in w:
                if x > top_w:
                    top_w = x
            speed = top_w * r
        else:
            speed = v_est
        if speed > lim.low_speed:
            top = math.inf if v_est is None else v_est * (1.0 + lim.max_slip) + lim.speed_margin
            driven = lim.driven
            if len(driven) != n:
                raise ValueError("wheel speeds and driven wheels of different lengths")
            margin = lim.speed_margin
            for i in range(n):
                x = w[i]
                if x * r < -margin or (not driven[i] and x * r > top):
                    return Reject.WHEEL_INCONSISTENT
        self.last_t = t
        self.last_w = w
        return None


def estimate_beyond(
    limits: PlausibilityLimits, speed: float, torque: Sequence[float], force: Sequence[float],
) -> bool:
    """Is an estimate (speed [m/s], wheel torques [N m], tyre forces [N]) beyond what the car
    can do: faster than the wheel-speed ceiling, a torque beyond ``max_torque`` or a force
    beyond ``max_force``? Plausible inputs can still give one (a transient of the high-gain
    observer on forged but plausible samples without E2E): it is never valid."""
    return (abs(speed) > limits.max_speed * limits.radius
            or any(abs(t) > limits.max_torque for t in torque)
            or any(abs(f) > limits.max_force for f in force))


def check_loads(limits: PlausibilityLimits, loads: Sequence[float]) -> Reject | None:
    """``None`` if the four vertical loads [N] are physical."""
    lo, hi = -limits.load_margin, limits.load_max
    for f in loads:  # all(isfinite(f) and lo <= f <= hi); f - f: 0.0 iff finite
        if not (f - f == 0.0 and lo <= f <= hi):
            return Reject.LOAD_RANGE
    if abs(sum(loads) - limits.weight) > limits.load_band * limits.weight:
        return Reject.LOAD_SUM
    return None


@dataclass(frozen=True)
class RawCheck:
    """What makes one signal's raw value invalid: all ones, value-table names, listed values."""

    length: int  #: [bit]
    all_ones: bool = False  #: the all-ones pattern means "signal not available"
    invalid: frozenset[int] = frozenset()  #: raw values (unsigned bit patterns) that are invalid

    @classmethod
    def from_choices(
        cls, length: int, choices: Mapping[int, object] | None, *, all_ones: bool = False,
        extra: Sequence[int] = (),
    ) -> RawCheck:
        """From a DBC value table (cantools ``signal.choices``): entries named SNA, invalid..."""
        mask = (1 << length) - 1
        bad = {int(k) & mask for k, name in (choices or {}).items()
               if INVALID_NAME.search(str(name))}
        return cls(length, all_ones, frozenset(bad | {int(v) & mask for v in extra}))


def invalid_raw(raw: int, check: RawCheck) -> bool:
    """Is the raw bit pattern ``raw`` (unsigned, before sign and scaling) an invalid value?"""
    mask = (1 << check.length) - 1
    raw &= mask
    return (check.all_ones and raw == mask) or raw in check.invalid


class FrozenDetector:
    """An identical payload (or counter) repeated more than ``cycles`` times while moving."""

    def __init__(self, cycles: int) -> None:
        self.cycles = cycles
        self.last: bytes | int | None = None
        self.repeats = 0

    def update(self, payload: bytes | int, moving: bool) -> bool:
        """Take one frame's payload; True if the sender is frozen (reject this frame)."""
        self.repeats = self.repeats + 1 if payload == self.last else 0
        self.last = payload
        return moving and self.repeats >= self.cycles


#: The inputs the checks qualify, in the order of ObserverStatus.FaultInput (1, 2).
INPUTS = ("wheel_speeds", "wheel_loads")


class Plausibility:
    """The checks of the wheel-speed and load inputs with their qualifiers and reject counts.

    Fault memory: ``fault`` is the last ``(input, reason)`` whose qualifier set a fault (the
    reason of the sample that set it), ``faults`` how many times one was set since start.
    """

    def __init__(
        self, limits: PlausibilityLimits, qualifier: Callable[[], Qualifier] = Qualifier,
        *, physical: bool = True,
    ) -> None:
        self.limits = limits
        self.physical = physical  #: False: only :meth:`reject` (raw values, frame kind) counts
        self.speed_check = SpeedCheck(limits)
        self.frozen = FrozenDetector(limits.frozen_cycles)
        self.qualifiers = {name: qualifier() for name in INPUTS}
        self.counts: dict[Reject, int] = dict.fromkeys(Reject, 0)
        self.fault: tuple[str, Reject] | None = None
        self.faults = 0

    def _verdict(self, name: str, reason: Reject | None) -> Reject | None:
        q = self.qualifiers[name]
        was = q.faulted
        if q.update(reason is not None) and not was and reason is not None:
            self.fault = (name, reason)
            self.faults += 1
        if reason is not None:
            self.counts[reason] += 1
        return reason

    def restart(self) -> None:
        """The input clock restarted (replay across a gap): the last good sample and the
        frozen-payload run are forgotten; counts, qualifiers and the fault memory stay."""
        self.speed_check = SpeedCheck(self.limits)
        self.frozen = FrozenDetector(self.limits.frozen_cycles)

    def reject(self, name: str, reason: Reject) -> None:
        """A sample of ``name`` rejected before its values were known (SNA, frame kind)."""
        if name in self.qualifiers:
            self._verdict(name, reason)
        else:  # the brake: counted, not qualified (a stale brake is only "unknown")
            self.counts[reason] += 1

    def speeds(
        self, t: float, omega: Sequence[float], payload: bytes | None = None,
        v_est: float | None = None,
    ) -> Reject | None:
        """Check one wheel-speed sample at ``t`` [s]; ``None`` = use it."""
        if not self.physical:
            return None
        reason = self.speed_check.check(t, omega, v_est)
        if reason is None and payload is not None:
            # the wheels' own speed: four locked wheels read 0 for seconds, rightly
            fastest = 0.0  # max(|x| for x in omega): finite here (the ceiling passed)
            for x in omega:
                a = abs(float(x))
                if a > fastest:
                    fastest = a
            v = fastest * self.limits.radius
            frame = payload if isinstance(payload, bytes) else bytes(payload)
            if self.frozen.update(frame, v > self.limits.moving_speed):
                reason = Reject.FROZEN
        return self._verdict("wheel_speeds", reason)

    def loads(self, loads: Sequence[float]) -> Reject | None:
        """Check one load sample [N]; ``None`` = use it."""
        if not self.physical:
            return None
        return self._verdict("wheel_loads", check_loads(self.limits, loads))

    def faulted(self, name: str) -> bool:
        return self.qualifiers[name].faulted

    @property
    def any_faulted(self) -> bool:
        return any(q.faulted for q in self.qualifiers.values())
