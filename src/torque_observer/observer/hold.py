"""Exact first-order-hold discretisation of the per-wheel high-gain part (seed eqs. 10/11).

Per wheel, with ``z = (w, tau)`` and the measured speed injected (the project's output
injection, :mod:`.core`), the seed's observer is linear with a double pole at ``-theta``::

    z' = A z + v(t),   A = [[-2 theta, 1], [-theta^2, 0]],   v = (2 theta omega + u, theta^2 omega)

The seed integrates it with a fixed step; the project's extension integrates it exactly,
taking ``omega`` and ``u`` linear over the sample period (first-order hold). That is stable and
accurate for any period and any ``theta``, and lands on the new sample's time (no half-sample
lag, which alone biases torques by ~5 % at 100 Hz).

Not cached: on a real bus the sample periods jitter, so the same ``h`` (to the bit) hardly ever
comes back, and a cache lookup costs more than the few exponentials it would save.

Computed every step, so written for the compiled module (mypyc, docs/observer.md): the rows
are plain classes (native when compiled: unboxed floats, built by one C call), not NamedTuples,
whose construction runs Python code; the powers are ``math.pow``, a native call where ``**`` is
a generic one (both are the C library's ``pow``: the same numbers).
"""

from __future__ import annotations

import math
from typing import Final, final

from .params import Vec4

#: ``math.expm1``, which mypyc does not compile natively, bound once: compiled, a Final module
#: value is a static load, where ``math.expm1`` looks the name up in the module on every call.
_EXPM1: Final = math.expm1


@final
class HoldRow:
    """One row of the step: ``z_r(h) = w w0 + tau tau0 + omega0 om0 + u0 u0 + omega1 om1 + u1 u1``
    for a state row ``r`` (wheel speed or torque / inertia). Not changed once built."""

    def __init__(
        self, w: float, tau: float, omega0: float, u0: float, omega1: float, u1: float
    ) -> None:
        self.w = w
        self.tau = tau
        self.omega0 = omega0
        self.u0 = u0
        self.omega1 = omega1
        self.u1 = u1


@final
class Hold:
    """The step of both state rows over one sample period. Not changed once built."""

    def __init__(self, w: HoldRow, tau: HoldRow) -> None:
        self.w = w
        self.tau = tau


def exact(theta: float, h: float) -> tuple[Vec4, Vec4, Vec4]:
    """``(Phi, P, Q)`` of ``z(h) = Phi z(0) + P v(0) + Q v(h)``, each matrix a row-major 4-tuple:
    ``Phi = exp(A h) = e^{-x} [[1-x, h], [-th^2 h, 1+x]]`` (x = th h); ``P = N / h``,
    ``Q = M0 - N / h`` with ``M0 = int_0^h Phi``, ``N = int_0^h r Phi(r) dr``. (Plain tuples:
    compiled, unboxed C structs.)"""
    x = theta * h
    e = math.exp(-x)
    if x < 1e-3:  # series: avoids cancellation for tiny steps
        i0 = h * (1.0 - x / 2.0 + x * x / 6.0)
        i1 = h * h * (0.5 - x / 3.0 + x * x / 8.0)
        i2 = h * h * h * (1.0 / 3.0 - x / 4.0 + x * x / 10.0)
    else:
        one_e = -_EXPM1(-x)
        i0 = one_e / theta
        i1 = (one_e - x * e) / math.pow(theta, 2.0)
        i2 = (2.0 * one_e - e * x * (2.0 + x)) / math.pow(theta, 3.0)
    th2 = theta * theta
    phi = (e * (1.0 - x), e * h, -th2 * h * e, e * (1.0 + x))
    m0 = (i0 - theta * i1, i1, -th2 * i1, i0 + theta * i1)
    n = (i1 - theta * i2, i2, -th2 * i2, i1 + theta * i2)
    pp = (n[0] / h, n[1] / h, n[2] / h, n[3] / h)
    qq = (m0[0] - pp[0], m0[1] - pp[1], m0[2] - pp[2], m0[3] - pp[3])
    return phi, pp, qq


def hold(theta: float, h: float) -> Hold:
    """:func:`exact` folded with the inputs ``v = (2 theta omega + u, theta^2 omega)``."""
    phi, pp, qq = exact(theta, h)
    a, b = 2.0 * theta, theta * theta
    return Hold(
        HoldRow(phi[0], phi[1], pp[0] * a + pp[1] * b, pp[0], qq[0] * a + qq[1] * b, qq[0]),
        HoldRow(phi[2], phi[3], pp[2] * a + pp[3] * b, pp[2], qq[2] * a + qq[3] * b, qq[2]),
    )


def advance(r: HoldRow, w0: float, t0: float, o0: float, v0: float, om: float, u: float) -> float:
    """Row ``r`` of the hold applied to one wheel's state and its inputs at both ends."""
    return r.w * w0 + r.tau * t0 + r.omega0 * o0 + r.u0 * v0 + r.omega1 * om + r.u1 * u
