"""The observer's state between samples and its output, :class:`Estimate` (order FL, FR, RL, RR).

Built on every update, so written for the compiled module (mypyc, docs/observer.md): plain
classes (native when compiled: floats unboxed, built by one C call), not NamedTuples, whose
construction runs Python code (:mod:`.hold`). :class:`Record` gives them what the project uses
of a NamedTuple: ``_fields``, iteration in field order, ``_replace``, ``_asdict``, equality
field by field, the same ``repr`` and pickling. They are no tuples: no indexing, no hash.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any, ClassVar, Final, TypeVar, final

from .aided import AidState, AxCheck
from .params import Bool4, Floats, Vec4

_R = TypeVar("_R", bound="Record")


class Record:
    """A record's NamedTuple-like reading (not on the update's path): its fields in
    :attr:`_fields` order, each a constructor argument of the same name and position."""

    _fields: ClassVar[tuple[str, ...]] = ()

    def __iter__(self) -> Iterator[Any]:
        return iter([getattr(self, f) for f in self._fields])

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Record) and type(other) is type(self) and list(self) == list(other)

    def __repr__(self) -> str:
        inner = ", ".join(f"{f}={getattr(self, f)!r}" for f in self._fields)
        return f"{type(self).__name__}({inner})"

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # pickle and copy: rebuilt by the constructor (compiled, a native class has no
        # instance dict for pickle's default to fill)
        return type(self), tuple(self)

    def _asdict(self) -> dict[str, Any]:
        return {f: getattr(self, f) for f in self._fields}

    def _replace(self: _R, **changes: Any) -> _R:
        """A copy with the given fields changed (an unknown name: ``ValueError``)."""
        unknown = sorted(set(changes) - set(self._fields))
        if unknown:
            raise ValueError(f"got unexpected field names: {unknown}")
        make: Any = type(self)
        new: _R = make(*[changes.get(f, getattr(self, f)) for f in self._fields])
        return new


@final
class LoopState(Record):
    """State of the drivetrain's speed/bias loop (:mod:`.drivetrain`; a project extension)."""

    _fields = ("bias", "bias_rate", "t_free", "t_ref")

    def __init__(
        self, bias: float = 0.0, bias_rate: float = 0.0, t_free: float = math.inf,
        t_ref: float = -math.inf,
    ) -> None:
        self.bias = bias  #: force bias of the driven axle, all driven wheels together [N]
        self.bias_rate = bias_rate  #: its rate [N/s] (the loop follows a ramping tyre-model error)
        self.t_free = t_free  #: since when the undriven wheels roll free [s] (inf: they do not)
        self.t_ref = t_ref  #: when the loop last had a speed reference [s]


#: The loop's state at initialisation (shared: never changed).
LOOP_START: Final = LoopState()


@final
class State(Record):
    """Observer state at sample time ``t``, plus the inputs of that sample (for the hold)."""

    _fields = ("t", "w", "tau", "vx", "omega", "u", "force", "dfdv", "t_init", "loop", "ax",
               "scale", "aid", "radius", "check", "t_brake", "split", "grade")

    def __init__(
        self, t: float, w: Floats, tau: Floats, vx: float, omega: Floats, u: Floats,
        force: Floats, dfdv: Floats, t_init: float, loop: LoopState = LOOP_START,
        ax: float | None = None, scale: Floats = (1.0, 1.0), aid: AidState | None = None,
        radius: Floats = (1.0, 1.0), check: AxCheck | None = None,
        t_brake: float = math.inf, split: float = math.inf, grade: float = 0.0,
    ) -> None:
        self.t = t
        self.w = w  #: estimated wheel speeds [rad/s] (eq. 10/11)
        self.tau = tau  #: estimated torque / inertia [rad/s^2] (eq. 10/11)
        self.vx = vx  #: estimated vehicle speed [m/s]
        self.omega = omega  #: measured wheel speeds of the sample [rad/s]
        self.u = u  #: model acceleration -(Rl Fx + M_rr)/Iw at the sample [rad/s^2]
        self.force = force  #: tyre forces at the sample [N]
        self.dfdv = dfdv  #: d(force)/d vx of each wheel at the sample [N s/m]
        #: start of the last settling [s]: initialisation, re-anchoring, or low speed
        self.t_init = t_init
        self.loop = loop
        #: the sample's measured longitudinal specific force [m/s^2] (forward positive; None:
        #: no accelerometer, or stale)
        self.ax = ax
        self.scale = scale  #: friction scales of the law, front and rear axle [-]
        self.aid = aid  #: the aided chassis row's filter (:mod:`.aided`; None: unused)
        #: free-radius scales, front and rear axle [-]: each axle's R0 is the configured one
        #: times this (the driven axle's adapts to the reference axle's,
        #: :func:`.drivetrain.adapt_radius`)
        self.radius = radius
        #: the accelerometer's plausibility (:func:`.aided.check_step`; None: no accelerometer
        #: yet); while it holds the sensor faulty, ``aid`` is None
        self.check = check
        #: since when the brake is on [s] (inf: off, or no brake status)
        self.t_brake = t_brake
        #: the front axle's share of the torques less the configured brake balance [-], while
        #: the balance's condition holds (:mod:`.balance`; inf: it does not, or none is set;
        #: not NaN, which would make a state unequal to itself)
        self.split = split
        #: the grade term [m/s^2] the chassis row took for this sample, ``aid``'s
        #: :func:`.aided.grade_force` (0 without it), kept for the confidence and the estimate
        self.grade = grade


@final
class Estimate(Record):
    """One observer output, at the wheel-speed sample time ``t`` [s]. Order FL, FR, RL, RR.

    ``torque`` [N m] is the resultant torque applied to each wheel (> 0 drives, < 0 brakes when
    rolling forward); ``force`` [N] the longitudinal tyre forces (> 0 pushes the car forward);
    ``speed`` [m/s] the vehicle speed. ``degraded`` says the torques are not to be trusted (low
    speed, standstill, or just initialised); ``reset`` that this update re-initialised the
    observer; ``resets`` counts re-initialisations after the first; ``free_rolling`` says which
    wheels were taken to roll without torque on this update; ``accel`` [m/s^2] is the model's
    vehicle acceleration (sum of forces less drag, over the mass), which carries ``speed``
    forward to a publishing time shortly after ``t``. ``sigma``, ``scale``, ``grade``,
    ``mismatch`` and ``aided`` say how far to trust it (:mod:`.confidence`); ``radius`` the
    adapted tyre radii.
    """

    _fields = ("t", "torque", "force", "speed", "degraded", "reset", "resets", "free_rolling",
               "accel", "sigma", "scale", "grade", "mismatch", "aided", "radius")

    def __init__(
        self, t: float, torque: Vec4, force: Vec4, speed: float, degraded: bool, reset: bool,
        resets: int, free_rolling: Bool4 = (False, False, False, False), accel: float = 0.0,
        sigma: tuple[float, float] = (0.0, 0.0), scale: tuple[float, float] = (1.0, 1.0),
        grade: float = 0.0, mismatch: bool = False, aided: bool = False,
        radius: tuple[float, float] = (1.0, 1.0),
    ) -> None:
        self.t = t
        self.torque = torque
        self.force = force
        self.speed = speed
        self.degraded = degraded
        self.reset = reset
        self.resets = resets
        self.free_rolling = free_rolling
        self.accel = accel
        #: 1-sigma uncertainty of one wheel's torque [N m], front and rear axle
        #: (:mod:`.confidence`)
        self.sigma = sigma
        self.scale = scale  #: the law's friction scales, front and rear [-]
        self.grade = grade  #: g sin(grade) [m/s^2] the chassis row takes (uphill positive)
        #: the tyre law disagrees with what the car shows (:mod:`.confidence`)
        self.mismatch = mismatch
        self.aided = aided  #: the accelerometer took part in this estimate
        #: free-radius scales, front and rear [-]: the driven axle's adapted against the
        #: reference axle's, which stays 1 (:func:`.drivetrain.adapt_radius`)
        self.radius = radius

    def speed_at(self, t: float, max_age: float = 0.05) -> float:
        """The speed carried from the sample time to ``t`` [s] by ``accel`` (at most ``max_age``
        ahead; never backwards)."""
        age = t - self.t
        if age <= 0.0:
            return self.speed
        return self.speed + self.accel * (age if age < max_age else max_age)
