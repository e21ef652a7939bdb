"""The seed's 4-wheel longitudinal vehicle model (eqs. 1-7), pure maths.

Conventions (written down once, tested in ``tests/test_model.py``):

* Wheel order is always FL, FR, RL, RR (index 0..3; 0, 1 front axle; 2, 3 rear axle).
* SI units: wheel speed ``omega`` [rad/s], vehicle speed ``vx`` [m/s], vertical load ``fz`` [N],
  longitudinal tyre force ``fx`` [N], wheel torque ``torque`` [N m], radii [m].
* Forward is positive. ``omega > 0`` is a wheel rolling forward, ``vx > 0`` the car moving
  forward. A torque ``> 0`` drives the wheel forward (traction), ``< 0`` brakes it (while moving
  forward). ``fx > 0`` pushes the car forward.
* Slip is ``g = (omega * Rr - vx) / max(|vx|, v_floor)``: positive in traction (the wheel turns
  faster than the car moves), negative in braking, -1 for a locked wheel. The seed's printed eq. 3
  has the opposite sign, which contradicts its own text; see docs/design.md s.1.
  The ``v_floor`` keeps the slip finite at standstill (the seed's model is singular at vx = 0).
* The friction law is odd, ``mu(-g) = -mu(g)``, so braking gives a negative force.
* Wheel equation (eq. 1/7): ``Iw domega/dt = torque - Rl fx``; chassis: ``M dvx/dt = sum fx``.
  Optionally (both default to zero, the seed's choice) a rolling-resistance moment ``M_rr`` on
  each wheel and an aerodynamic drag force on the chassis:
  ``Iw domega/dt = torque - Rl fx - M_rr`` and ``M dvx/dt = sum fx - F_aero``.
  ``torque`` is the resultant torque the powertrain and brakes apply to the wheel.

This is the one definition of the tyre law, the slip and the radii: the observer (on plain
floats; one update touches four wheels, where numpy's per-call overhead would cost more than
the arithmetic), the twin of ``tests/twin.py`` and the calibration (on numpy arrays: the
``*_array`` functions) all use it. It is compiled with mypyc in one group with the observer
(``torque_observer.compiled``), so the observer's calls into it stay native C calls.

Two roundings of the law are kept on purpose: :func:`friction` uses ``expm1`` (accurate to
the last bit near zero slip, for the model and the fit), :func:`burckhardt` the ``1 - exp``
that shares its exponential with the slope (the observer's hot loop needs both); they agree to
~1e-16. The slip is likewise available as a division (:func:`slip`) and, for a loop over the
four wheels at one ``vx``, as a product with the inverse denominator (:func:`slip_scale`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

if TYPE_CHECKING:  # the array forms take and give numpy arrays; numpy is imported when used
    import numpy as np

#: The standard gravity [m/s^2]: the one value of it in the project's code (the simulator,
#: the independent reference, keeps its own).
G: Final = 9.80665

WHEELS: tuple[str, str, str, str] = ("FL", "FR", "RL", "RR")
FRONT: tuple[int, int] = (0, 1)
REAR: tuple[int, int] = (2, 3)

#: Factor of the rolling radius (seed eq. 4, after Ellis): ``Rr = R0 - 0.28 Fz / kz``.
ROLLING_RADIUS_FACTOR = 0.28
#: Wheel speed [rad/s] over which the rolling-resistance moment changes sign (smoothly).
ROLLING_RESISTANCE_OMEGA0: Final = 1.0
#: ``math.tanh``, which mypyc does not compile natively, bound once: compiled, a Final module
#: value is a static load, where ``math.tanh`` looks the name up in the module on every call.
_TANH: Final = math.tanh


@dataclass(frozen=True)
class Burckhardt:
    """Simplified Burckhardt friction law (seed eq. 6): ``mu(g) = c1 (1 - exp(-c2 g)) - c3 g``.

    ``c1`` [-] is the asymptote, ``c2`` [-] the initial steepness, ``c3`` [-] the slope at large
    slip. Extended to negative slip as an odd function.
    """

    c1: float
    c2: float
    c3: float

    def mu(self, g: float) -> float:
        """Friction coefficient at slip ``g`` (odd in ``g``)."""
        return friction(g, self.c1, self.c2, self.c3)

    def slope(self, g: float) -> float:
        """``d mu / d g`` at slip ``g`` (even in ``g``); ``c1 c2 - c3`` at zero slip."""
        return friction_slope(g, self.c1, self.c2, self.c3)

    @property
    def peak_slip(self) -> float:
        """Slip magnitude where ``mu`` peaks (``inf`` if ``c3 == 0``: it never does)."""
        if self.c3 <= 0.0:
            return math.inf
        return math.log(self.c1 * self.c2 / self.c3) / self.c2

    @property
    def peak_mu(self) -> float:
        """The largest friction coefficient (at ``peak_slip``, or at slip 1 if that is earlier)."""
        return self.mu(min(self.peak_slip, 1.0))


#: Burckhardt presets (Kiencke & Nielsen after Burckhardt 1993; docs/design.md s.2).
#: Dry and wet asphalt are seen in public code; the others are unverified (docs/design.md s.2).
SURFACES: dict[str, Burckhardt] = {
    "dry_asphalt": Burckhardt(1.2801, 23.99, 0.52),
    "wet_asphalt": Burckhardt(0.857, 33.822, 0.347),
    "dry_concrete": Burckhardt(1.1973, 25.168, 0.5373),
    "dry_cobblestone": Burckhardt(1.3713, 6.4565, 0.6691),
    "wet_cobblestone": Burckhardt(0.4004, 33.708, 0.1204),
    "snow": Burckhardt(0.1946, 94.129, 0.0646),
    "ice": Burckhardt(0.05, 306.39, 0.0),
}


def friction(g: float, c1: float, c2: float, c3: float) -> float:
    """Odd simplified Burckhardt law (eq. 6): ``sign(g) (c1 (1 - exp(-c2 |g|)) - c3 |g|)``."""
    a = abs(g)
    m = c1 * -math.expm1(-c2 * a) - c3 * a
    return m if g >= 0.0 else -m


def friction_slope(g: float, c1: float, c2: float, c3: float) -> float:
    """Derivative of :func:`friction` with respect to slip (an even function)."""
    return c1 * c2 * math.exp(-c2 * abs(g)) - c3


def burckhardt(g: float, c1: float, c2: float, c3: float) -> tuple[float, float]:
    """``(mu(g), d mu / d g)`` of the odd law (eq. 6) from one exponential.

    ``mu = sign(g) (c1 (1 - e) - c3 |g|)``, ``d mu / d g = c1 c2 e - c3`` with
    ``e = exp(-c2 |g|)``: the observer's form (it needs the slope on every evaluation).
    A plain tuple: compiled, it is an unboxed C struct, not an object per call.
    """
    ag = g if g >= 0.0 else -g
    ex = math.exp(-c2 * ag)
    mu = c1 * (1.0 - ex) - c3 * ag
    return (mu if g >= 0.0 else -mu), c1 * c2 * ex - c3


def friction_array(g: np.ndarray, law: Burckhardt) -> np.ndarray:
    """:func:`friction` of ``law`` over an array of slips (``mu(0) = 0``)."""
    import numpy as np

    a = np.abs(g)
    return np.sign(g) * (law.c1 * -np.expm1(-law.c2 * a) - law.c3 * a)


def loaded_radius(r0: float, fz: float, kz: float) -> float:
    """Loaded radius ``Rl = R0 - Fz / kz`` [m] (eq. 2): the lever arm of the tyre force."""
    return r0 - fz / kz


def rolling_radius(
    r0: float, fz: float, kz: float, factor: float = ROLLING_RADIUS_FACTOR
) -> float:
    """Effective rolling radius ``Rr = R0 - factor Fz / kz`` [m] (eq. 4, Ellis: factor 0.28)."""
    return r0 - factor * fz / kz


def slip(omega: float, rr: float, vx: float, v_floor: float) -> float:
    """Longitudinal slip ``(omega Rr - vx) / max(|vx|, v_floor)`` (the corrected eq. 3).

    Positive in traction, negative in braking, -1 for a locked wheel at ``|vx| >= v_floor``.
    Valid when reversing too: all signs flip with the direction of travel.
    """
    return (omega * rr - vx) / max(abs(vx), v_floor)


def slip_scale(vx: float, v_floor: float) -> tuple[float, float]:
    """``(k, s)`` with slip ``g = (omega Rr - vx) k`` and ``dg/dvx = -k - (omega Rr - vx) s k``.

    ``k = 1 / max(|vx|, v_floor)``; ``s = sign(vx) k`` above the floor and 0 on it (the floor
    does not move with ``vx``). For four wheels at one ``vx``: one division instead of four.
    """
    av = vx if vx >= 0.0 else -vx
    if av > v_floor:
        inv = 1.0 / av
        return inv, (inv if vx > 0.0 else -inv)
    return 1.0 / v_floor, 0.0


def slip_dvx(omega: float, rr: float, vx: float, v_floor: float) -> float:
    """``d slip / d vx`` for :func:`slip` (negative wherever the car moves)."""
    d = abs(vx)
    if d <= v_floor:
        return -1.0 / v_floor
    return -1.0 / d - (omega * rr - vx) * math.copysign(1.0, vx) / (d * d)


def tire_force(
    omega: float,
    vx: float,
    fz: float,
    tire: Burckhardt,
    r0: float,
    kz: float,
    v_floor: float,
    rr_factor: float = ROLLING_RADIUS_FACTOR,
) -> float:
    """Longitudinal tyre force ``Fx = mu(g) Fz`` [N] (eq. 5) of one wheel."""
    g = slip(omega, rolling_radius(r0, fz, kz, rr_factor), vx, v_floor)
    return friction(g, tire.c1, tire.c2, tire.c3) * fz


def rolling_moment(omega: float, fz: float, rl: float, f_r: float) -> float:
    """Rolling-resistance moment ``f_r Fz Rl tanh(omega / omega0)`` [N m], opposing rotation.

    Not in the seed (``f_r = 0`` there): one of the project's optional model terms.
    """
    if f_r == 0.0:
        return 0.0
    return f_r * fz * rl * _TANH(omega / ROLLING_RESISTANCE_OMEGA0)


def radii_array(
    r0: float, fz: np.ndarray, kz: float, factor: float
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`loaded_radius` and :func:`rolling_radius` [m] over an array of loads [N]."""
    return r0 - fz / kz, r0 - factor * fz / kz


def rolling_moment_array(
    omega: np.ndarray, fz: np.ndarray, rl: np.ndarray, f_r: float
) -> np.ndarray:
    """:func:`rolling_moment` [N m] over arrays (computed even for ``f_r = 0``: zeros)."""
    import numpy as np

    return f_r * fz * rl * np.tanh(omega / ROLLING_RESISTANCE_OMEGA0)


def slip_array(
    omega: np.ndarray, rr: np.ndarray, vx: np.ndarray, v_floor: float
) -> np.ndarray:
    """:func:`slip` over arrays: ``omega``, ``rr`` (n, 4), ``vx`` (n,)."""
    import numpy as np

    return (omega * rr - vx[:, None]) / np.maximum(np.abs(vx), v_floor)[:, None]


#: The longest lag [s] :func:`reading_lag` gives: below ~2 rad/s a 48-tooth wheel's period is
#: longer, and the reading is the decaying estimate of a wheel near standstill, not a lagged mean.
READING_LAG_MAX: Final = 0.05


def reading_lag(omega: float, latency: float, window: float, teeth: int) -> float:
    """How long [s] before its frame's timestamp a tone-wheel speed reading ``omega`` [rad/s]
    was the wheel's speed (docs/design.md s.7, "The wheel speeds' lag").

    An ABS unit divides the angle of the edges inside the last ``window`` [s] by the time
    between the first and the last of them, at least one tooth period ``P = 2 pi / (teeth
    |omega|)``; the frame goes out ``latency`` [s] after the sample. For a wheel turning at a
    steady rate, averaged over where the sample falls between two edges, the reading is the
    speed at the middle of its span, which lies ``window / 2`` before the sample while
    ``P <= window / 2`` and ``P`` before it when the window holds fewer than two periods. So
    the lag is ``latency + max(window / 2, P)``, at most :data:`READING_LAG_MAX` beyond the
    latency; ``teeth`` 0 leaves the tooth period out, and all three 0 (the default) give 0.
    """
    lag = 0.5 * window
    if teeth > 0:
        w = omega if omega >= 0.0 else -omega
        period = READING_LAG_MAX if w <= 0.0 else 2.0 * math.pi / (teeth * w)
        if period > lag:
            lag = period if period < READING_LAG_MAX else READING_LAG_MAX
    return latency + lag


def aero_drag(vx: float, drag_area: float, air_density: float) -> float:
    """Aerodynamic drag ``0.5 rho CdA vx |vx|`` [N], positive when moving forward."""
    return 0.5 * air_density * drag_area * vx * abs(vx)


@dataclass(frozen=True)
class VehicleModel:
    """Parameters of the seed's model, per wheel where they can differ (order FL, FR, RL, RR).

    ``mass`` [kg]; ``inertia`` [kg m^2]; ``free_radius`` R0 [m]; ``vertical_stiffness`` kz [N/m];
    ``tires`` the Burckhardt law of each wheel; ``v_floor`` [m/s] the slip denominator floor;
    ``drag_area`` Cd*A [m^2], ``air_density`` [kg/m^3], ``rolling_resistance`` f_r [-] (zero in
    the seed).
    """

    mass: float
    inertia: tuple[float, float, float, float]
    free_radius: float
    vertical_stiffness: float
    tires: tuple[Burckhardt, Burckhardt, Burckhardt, Burckhardt]
    v_floor: float = 0.5
    drag_area: float = 0.0
    air_density: float = 1.2
    rolling_resistance: float = 0.0
    rolling_radius_factor: float = ROLLING_RADIUS_FACTOR

    def forces(self, omega: Sequence[float], vx: float, fz: Sequence[float]) -> list[float]:
        """The four tyre forces [N] (eq. 5)."""
        r0, kz, vf = self.free_radius, self.vertical_stiffness, self.v_floor
        k = self.rolling_radius_factor
        return [tire_force(omega[i], vx, fz[i], self.tires[i], r0, kz, vf, k) for i in range(4)]

    def derivatives(
        self, omega: Sequence[float], vx: float, fz: Sequence[float], torque: Sequence[float]
    ) -> tuple[list[float], float]:
        """Right-hand side of eq. 7: ``(domega/dt [rad/s^2] x4, dvx/dt [m/s^2])``."""
        r0, kz, f_r = self.free_radius, self.vertical_stiffness, self.rolling_resistance
        fx = self.forces(omega, vx, fz)
        domega = []
        for i in range(4):
            rl = loaded_radius(r0, fz[i], kz)
            m_rr = rolling_moment(omega[i], fz[i], rl, f_r)
            domega.append((torque[i] - rl * fx[i] - m_rr) / self.inertia[i])
        drag = aero_drag(vx, self.drag_area, self.air_density)
        return domega, (sum(fx) - drag) / self.mass
