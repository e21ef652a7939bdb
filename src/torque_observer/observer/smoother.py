"""The output smoother (project extension, off by default): for output only, never the states.

A real tone wheel's pitch error reaches the torques through the tyre slope; the estimates are
low-passed for output, never further than a band from the observer's own value, so a real
torque change still passes at once.
"""

from __future__ import annotations

from typing import final

from .params import Floats, Params, Vec4
from .state import State


@final
class Smoothed:
    """State of the output smoother: the smoothed torques [N m] (before the undriven clip) and
    forces [N] at time ``t`` [s]. Not changed once built: a plain class (native when compiled),
    not a NamedTuple, as one is built every step (:mod:`.hold` says why)."""

    def __init__(self, t: float, torque: Floats, force: Floats) -> None:
        self.t = t
        self.torque = torque
        self.force = force


def raw_torques(p: Params, s: State) -> Vec4:
    """The observer's torques ``Iw tau`` [N m], before any clip or smoothing."""
    iw, tau = p.vehicle.inertia, s.tau
    return (iw[0] * tau[0], iw[1] * tau[1], iw[2] * tau[2], iw[3] * tau[3])


def smooth(p: Params, prev: Smoothed | None, s: State, restart: bool) -> Smoothed:
    """The output smoother: torques and forces low-passed, never further than a band from raw.

    Per wheel, ``y += h / (smoothing + h) * (x - y)`` (first order, time constant ``smoothing``),
    then ``y`` is pulled back to within ``smoothing_band`` [N m] of the observer's raw torque ``x``
    (forces: within ``smoothing_band / R0`` [N]). In established phases the raw estimate only
    wanders by its noise (mostly the tone wheel's pitch error, seen through the tyre slope), which
    stays inside the band, so the output is the low-passed value; a real change in torque leaves
    the band at once and the output follows it with a lag of at most the band. It smooths the
    torques *before* the undriven wheels' braking-only clip (clipping first would rectify the
    noise of a free-rolling wheel into a phantom braking torque). ``restart`` (a reset, a degraded
    estimate) or no ``prev`` starts it again from the raw values.
    """
    if restart or prev is None or s.t <= prev.t:
        return Smoothed(s.t, raw_torques(p, s), s.force)
    x_t: Floats = raw_torques(p, s)
    x_f: Floats = s.force
    p_t: Floats = prev.torque
    p_f: Floats = prev.force
    h = s.t - prev.t
    a = h / (p.smoother.time_constant + h)
    band_t = p.smoother.band
    band_f = band_t / p.vehicle.r0
    torque: list[float] = []  # (compiled: appended, as a list literal boxes its zeros first)
    force: list[float] = []
    for i in range(4):
        torque.append(_follow(p_t[i], x_t[i], a, band_t))
        force.append(_follow(p_f[i], x_f[i], a, band_f))
    return Smoothed(s.t, tuple(torque), tuple(force))


def _follow(y: float, x: float, a: float, band: float) -> float:
    """One smoother step: ``y`` moved by the share ``a`` towards ``x``, then kept within ``band``
    of ``x``."""
    y += a * (x - y)
    return x - band if y < x - band else x + band if y > x + band else y
