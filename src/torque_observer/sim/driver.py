"""Driver models: what the pedal and the throttle do, as a function of time and the car's state.

Each driver is called at the control rate (1 kHz) with the time [s], the vehicle speed [m/s] and a
measured longitudinal acceleration [m/s^2] (a 20 ms low-pass of the true one, like an
accelerometer), and returns ``(pedal force [N], throttle [0..1])``.
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol


class Driver(Protocol):
    def control(self, t: float, vx: float, ax: float, dt: float) -> tuple[float, float]: ...


def piecewise(points: Sequence[tuple[float, float]], t: float) -> float:
    """Piecewise-linear interpolation through ``(time, value)`` points, held at both ends."""
    if not points:
        return 0.0
    times = [p[0] for p in points]
    i = bisect_right(times, t)
    if i == 0:
        return points[0][1]
    if i == len(points):
        return points[-1][1]
    (t0, v0), (t1, v1) = points[i - 1], points[i]
    if t1 <= t0:
        return v1
    return v0 + (v1 - v0) * (t - t0) / (t1 - t0)


@dataclass
class DecelerationDriver:
    """Holds a target deceleration through the brake pedal (the seed's Fig. 5 manoeuvre).

    Feed-forward pedal from the nominal brake gain plus a PI loop on the measured deceleration.
    The target is ramped in over ``ramp`` seconds from ``start``. Below ``stop_speed`` the pedal
    is held; once the car has stopped it rises gently to ``hold_pedal`` (keeping the car stopped).
    """

    target: float  #: deceleration [m/s^2], > 0
    start: float = 1.0  #: [s]
    ramp: float = 0.3  #: [s]
    feedforward: float = 0.0  #: pedal force per m/s^2 of target [N s^2/m]
    kp: float = 8.0  #: [N per m/s^2]
    ki: float = 60.0  #: [N per m/s]
    stop_speed: float = 0.3  #: [m/s]
    hold_pedal: float = 120.0  #: [N] minimum pedal once stopped
    preload: float = 0.0  #: pedal force before the brakes build pressure [N]
    hold_rate: float = 200.0  #: [N/s] pedal rise to ``hold_pedal`` once stopped
    #: the driver's idea of the car's own deceleration, ``resist0 + resist2 vx^2`` [m/s^2]
    #: (rolling resistance and drag), taken off the feed-forward
    resist0: float = 0.0
    resist2: float = 0.0
    _integral: float = field(default=0.0, init=False)
    _stopped: bool = field(default=False, init=False)
    _pedal: float = field(default=0.0, init=False)

    def control(self, t: float, vx: float, ax: float, dt: float) -> tuple[float, float]:
        if t < self.start:
            return 0.0, 0.0
        if self._stopped or vx < self.stop_speed:
            # hold the pedal through the stop, then press to the holding force gently
            self._stopped = True
            if abs(vx) < 0.02 and self._pedal < self.hold_pedal:
                self._pedal = min(self.hold_pedal, self._pedal + self.hold_rate * dt)
            return self._pedal, 0.0
        ramp = min(1.0, (t - self.start) / self.ramp) if self.ramp > 0 else 1.0
        target = self.target * ramp
        error = target + ax  # > 0: not braking hard enough
        if t - self.start > self.ramp + 0.15:  # no wind-up while the pressure builds
            self._integral += error * dt
        brake_decel = max(0.0, target - self.resist0 - self.resist2 * vx * vx)
        pedal = (self.preload + self.feedforward * brake_decel + self.kp * error
                 + self.ki * self._integral)
        self._pedal = max(0.0, pedal)
        return self._pedal, 0.0


@dataclass
class ThrottleDriver:
    """Full (or fixed) throttle from ``start``: the seed's Fig. 12 acceleration run."""

    throttle: float = 1.0
    start: float = 0.5

    def control(self, t: float, vx: float, ax: float, dt: float) -> tuple[float, float]:
        return 0.0, (self.throttle if t >= self.start else 0.0)


@dataclass
class ScriptDriver:
    """Scripted pedal force [N] and throttle [0..1], piecewise linear in time."""

    pedal: tuple[tuple[float, float], ...] = ()
    throttle: tuple[tuple[float, float], ...] = ()

    def control(self, t: float, vx: float, ax: float, dt: float) -> tuple[float, float]:
        return max(0.0, piecewise(self.pedal, t)), min(1.0, max(0.0, piecewise(self.throttle, t)))
