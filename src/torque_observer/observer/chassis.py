"""The chassis row of the seed's observer (eqs. 10/11): the vehicle speed, stepped implicitly.

``M dvx/dt = sum_i Fx_i - F_aero(vx)`` (seed eq. 7; the drag is a project extension, 0 in the
seed) plus the drivetrain loop's correction. ``vx`` is stiff at low speed (the tyre slope
divided by ``vx``), so the project advances it with the implicit theta-method, solved by
Newton: the trapezoidal rule (second order, exact for an acceleration linear in time) wherever
that cannot oscillate, shifting towards backward Euler (L-stable) as the step gets stiff, with
the weight ``max(1/2, 1 - 1/|lambda h|)`` that keeps the step's amplification non-negative. (A
0.01 m/s speed error at 25 m/s moves the slip by 4e-4 and a front torque by ~15 N m:
first-order integration is not good enough.) The tyre forces are the seed's eqs. 3-6 from
:mod:`torque_observer.model`, at the *measured* wheel speeds (the project's output injection).
"""

from __future__ import annotations

import math
from typing import Final

from ..model import burckhardt, rolling_moment, slip, slip_dvx, slip_scale
from .drivetrain import LoopStep
from .params import Bools, Floats, VehicleParams
from .state import State

#: Newton iterations of the implicit speed step; below this step [m/s] the last one is applied
#: to the forces linearly instead of evaluating them again (error F"" delta^2 / 2 < 0.02 N).
NEWTON_MAX: Final = 5
NEWTON_LINEAR: Final = 2e-3


def wheel_terms(
    m: VehicleParams, i: int, omega: float, vx: float, fz: float, rl: float, rr: float
) -> tuple[float, float, float]:
    """Tyre force [N] (eq. 5), its derivative in ``vx`` [N s/m], and ``u`` [rad/s^2] of wheel
    ``i``: the model part of the wheel equation, ``u = -(Rl Fx + M_rr) / Iw`` (eq. 1/7)."""
    mu, slope = burckhardt(slip(omega, rr, vx, m.v_floor), m.c1[i], m.c2[i], m.c3[i])
    fx = mu * fz + 0.0  # (+ 0.0: a zero force is +0.0)
    dfdv = fz * slope * slip_dvx(omega, rr, vx, m.v_floor)
    m_rr = rolling_moment(omega, fz, rl, m.f_r)
    return fx, dfdv, -(rl * fx + m_rr) / m.inertia[i]


def speed_step(
    m: VehicleParams,
    s: State,
    h: float,
    loop: LoopStep,
    wr: Floats,
    fz: Floats,
    driven: Bools,
    share: float,
    scale: Floats = (1.0, 1.0),
    gam: float = 0.0,
    cap: float = math.inf,
) -> tuple[float, list[float], list[float]]:
    """The new speed [m/s], tyre forces [N] and their derivatives in ``vx`` [N s/m].

    From the loop's ``vx0`` [m/s] with its correction ``corr`` [m/s^2]; if it re-anchored the
    speed, the old forces belong to the lost speed: a backward-Euler step from ``vx0``. ``wr``
    are the measured surface speeds ``omega Rr`` [m/s]; each ``driven`` wheel carries ``share``
    [N] of the loop's bias; ``scale`` the friction scales (front, rear) of the law, ``gam``
    [m/s^2] ``g sin(grade)`` (uphill positive; from the accelerometer-aided filter, else 0),
    ``cap`` the friction ceiling a wheel lock proved (:func:`.aided._lock`; inf: none).
    """
    vx0, corr, anchored = loop.vx0, loop.corr - gam, loop.anchored
    drag_k, mass = m.drag_k, m.mass
    f0: Floats = s.force
    d0: Floats = s.dfdv
    a0 = (f0[0] + f0[1] + f0[2] + f0[3] - drag_k * s.vx * abs(s.vx)) / mass
    stiff = -(d0[0] + d0[1] + d0[2] + d0[3]) * h / mass
    alpha = max(0.5, 1.0 - 1.0 / stiff) if stiff > 0.0 else 0.5
    if anchored:
        alpha, a0 = 1.0, 0.0
    vx = vx0 + h * (a0 + corr)
    rhs0 = vx0 + h * ((1.0 - alpha) * a0 + corr)
    forces = [0.0, 0.0, 0.0, 0.0]
    dfdvs = [0.0, 0.0, 0.0, 0.0]
    for _ in range(NEWTON_MAX):
        av = vx if vx >= 0.0 else -vx
        total, dtotal = _forces(m, vx, wr, fz, driven, share, forces, dfdvs, scale, cap)
        res = vx - rhs0 - h * alpha * (total - drag_k * vx * av) / mass
        dres = 1.0 - h * alpha * (dtotal - 2.0 * drag_k * av) / mass
        delta = res / (dres if dres > 0.2 else 0.2)
        vx -= delta
        if -NEWTON_LINEAR < delta < NEWTON_LINEAR:
            for i in range(4):
                forces[i] = forces[i] - dfdvs[i] * delta  # (compiled: `-=` is generic)
            break
    return vx, forces, dfdvs


def _forces(
    m: VehicleParams,
    vx: float,
    wr: Floats,
    fz: Floats,
    driven: Bools,
    share: float,
    forces: list[float],
    dfdvs: list[float],
    scale: Floats,
    cap: float,
) -> tuple[float, float]:
    """Fill ``forces`` and ``dfdvs`` at speed ``vx`` (eqs. 3, 5, 6; driven wheels with their
    share of the bias; friction within ``cap``); return their sums. The hot loop: one division
    for the four slips."""
    inv, sg = slip_scale(vx, m.v_floor)
    c1s, c2s, c3s = m.c1, m.c2, m.c3
    total: float = 0.0
    dtotal = 0.0
    for i in range(4):
        ds = wr[i] - vx
        mu, slope = burckhardt(ds * inv, c1s[i], c2s[i], c3s[i])  # slip: eq. 3, sign corrected
        k: float = scale[0] if i < 2 else scale[1]
        mu *= k
        if mu > cap or mu < -cap:  # past the ceiling: flat (inf, the default, never is)
            mu, k = (cap if mu > 0.0 else -cap), 0.0
        fx = mu * fz[i]
        dfdv = k * fz[i] * slope * (-inv - ds * sg * inv)
        if driven[i]:
            fx += share
        forces[i] = fx
        dfdvs[i] = dfdv
        total += fx
        dtotal += dfdv
    return total, dtotal
