"""The drivetrain's speed/bias loop: free-rolling undriven wheels as a speed sensor (project).

Not in the seed. Undriven wheels (``fwd``: rear, ``rwd``: front) can only brake. When they roll
free (brake status off, or no brake status and the driven axle in traction) their torque is
known to be ~0, so any torque the observer still sees there is a *phantom* caused by a wrong
``vx``: it is turned into a speed error through the tyre slope and fed back, proportional and
integral, to ``vx`` and to a force bias ``B`` of the driven axle (natural frequency
``speed_feedback``). ``B`` then converges to the tyre model's error on the driven axle, which
removes the seed's phantom rear torque (its Fig. 12a). The loop is third order (triple pole at
``-speed_feedback``: ``B`` has a rate state too), so a ramping tyre-model error leaves no steady
speed error. It waits ``free_delay`` after free rolling begins (a released brake's torque takes
its hydraulic lag to vanish), and its bandwidth is capped at :data:`LOOP_STEP` rad per sample
(its update is explicit). Out of free rolling ``B`` decays (``bias_decay``). Undriven wheels
that run ahead of the model's speed re-anchor it (the model lost the speed).

``B`` is the driven axle's force the law misses; two adaptations move it into the law, each
under its own observability condition (docs/design.md s.7): the driven axle's radius scale
(:func:`adapt_radius`) while the true force is small, and its friction scale (:func:`_adapt`)
while the law's force is large.
"""

from __future__ import annotations

import math
from typing import Final, final

from ..model import G, rolling_moment
from .params import Bool4, DrivetrainParams, Floats, Params, VehicleParams
from .state import LoopState, State

#: Largest slip of a wheel taken as rolling free for the speed feedback.
FREE_SLIP: Final = 0.05
#: Steepest-first: a free-rolling wheel whose tyre force changes less than this with vx [N s/m]
#: (past the friction peak, or unloaded) says nothing about the speed and is left out.
MIN_DFDV: Final = 100.0
#: Largest speed-loop bandwidth x sample period [rad] (40 rad/s at 100 Hz, 0.4, diverged).
LOOP_STEP: Final = 0.2
#: The loop's bias has settled this many loop time constants ``1 / speed_feedback`` after free
#: rolling (and its ``free_delay``) began: the radius adapts from then on (its triple pole
#: leaves e^-x (1 + x + x^2 / 2) of a step: 42 % after 3, 12 % after 5).
RADIUS_SETTLE: Final = 5.0
#: The radius adapts above this speed [m/s] only: the driven wheels' slip the bias stands for
#: is (wheel-speed resolution) / speed, and a tooth-wheel reading is coarse at low speed.
RADIUS_SPEED: Final = 5.0

NONE_FREE: Final[Bool4] = (False, False, False, False)


@final
class LoopStep:
    """What the loop gives the chassis step: the speed to start from [m/s] (re-anchored or the
    old one), the speed correction [m/s^2], the loop's new state, the friction scales
    (front, rear) of the law and the speed reference it used. A plain class (native when
    compiled), not a NamedTuple, as one is built every step (:mod:`.hold` says why)."""

    def __init__(
        self, vx0: float, t_init: float, anchored: bool, corr: float, loop: LoopState,
        scale: Floats, vref: float, radius: Floats = (1.0, 1.0),
    ) -> None:
        self.vx0 = vx0
        self.t_init = t_init
        self.anchored = anchored
        self.corr = corr
        self.loop = loop
        self.scale = scale
        self.vref = vref  #: the free-rolling wheels' speed reference [m/s] (NaN: none now)
        self.radius = radius  #: free-radius scales (front, rear) for the next sample [-]


def free_rolling(p: Params, s: State, brake: bool | None) -> Bool4:
    """Which undriven wheels carry no torque now (their torque is known: ~0)."""
    d = p.drivetrain
    if d.n_driven == 4:
        return NONE_FREE
    if brake is None:
        # Without a brake signal: braking while the driven axle delivers traction is excluded.
        drive = 0.0
        driven, inertia = d.driven, p.vehicle.inertia
        tau: Floats = s.tau
        for i in range(4):
            if driven[i]:
                drive += inertia[i] * tau[i]
        traction = drive if s.vx >= 0.0 else -drive
        free = traction > d.traction_threshold
    else:
        free = not brake
    return d.undriven if free else NONE_FREE


def in_reference(d: DrivetrainParams, free: bool, w: float) -> bool:
    """Does a wheel of surface speed ``w`` [m/s] count in the speed reference: rolling free
    (``free``) and read above half ``feedback_speed`` (a wheel the sensor reads (near) 0 on
    says nothing)."""
    return free and (w if w >= 0.0 else -w) > 0.5 * d.feedback_speed


def reference(
    d: DrivetrainParams, s: State, t: float, wr: Floats, fr: tuple[bool, ...]
) -> tuple[float, float]:
    """The free-rolling undriven wheels' speed reference [m/s] (NaN: none now) and since when
    they roll free [s] (inf: they do not). A reference needs free rolling for ``free_delay``
    (a released brake's torque takes its hydraulic lag to vanish), a speed above
    ``feedback_speed`` and the free wheels within :data:`FREE_SLIP` of each other, of those
    that count (:func:`in_reference`)."""
    any_free = fr[0] or fr[1] or fr[2] or fr[3]
    t_free = (s.loop.t_free if s.loop.t_free < t else t) if any_free else math.inf
    if any_free and t - t_free >= d.free_delay:
        ref = [wr[i] for i in range(4) if in_reference(d, fr[i], wr[i])]
        vref = sum(ref) / len(ref) if ref else 0.0
        if abs(vref) > d.feedback_speed and max(ref) - min(ref) < FREE_SLIP * abs(vref):
            return vref, t_free
    return math.nan, t_free


def free_speed(
    m: VehicleParams, vref: float, om: Floats, wr: Floats, fz: Floats, rl: Floats,
    scale: Floats, fr: tuple[bool, ...], d: DrivetrainParams, acc: float,
) -> float:
    """The car's speed [m/s] the free-rolling wheels say (project; docs/design.md s.7, "The
    free wheels' rolling slip"): ``vref`` [m/s] (NaN: none) is the mean surface speed ``omega
    Rr`` of the free wheels ``fr`` that count in it (:func:`in_reference`); each
    rolls at the slip its own free-rolling force takes on the law's zero-slip slope, ``Fx =
    -(M_rr + Iw domega/dt) / Rl`` (rolling resistance, and the wheel's spin-up at the car's
    ``acc`` [m/s^2]), and the car runs at ``omega Rr / (1 + slip)``: ahead of a coasting
    wheel's surface by ~0.07 % on the simulated car (0.013 m/s at 20 m/s), as the law's forces
    say."""
    if vref != vref:
        return vref
    total = 0.0
    n = 0
    for i in range(4):
        w: float = wr[i]
        if in_reference(d, fr[i], w):
            k = (m.c1[i] * m.c2[i] - m.c3[i]) * (scale[0] if i < 2 else scale[1]) * fz[i]
            r: float = rl[i]
            if k > 0.0 and r > 0.0:
                f = -(rolling_moment(om[i], fz[i], r, m.f_r) + m.inertia[i] * acc / r) / r
                w /= 1.0 + f / k
            total += w
            n += 1
    return total / n if n else vref


def speed_loop(
    p: Params, s: State, t: float, h: float, wr: Floats, rl: Floats, fr: tuple[bool, ...]
) -> LoopStep:
    """One step of the loop from state ``s`` to the sample at ``t`` (``h = t - s.t``), given the
    wheels' surface speeds ``wr = omega Rr`` [m/s], loaded radii ``rl`` [m] and free wheels."""
    d = p.drivetrain
    vref, t_free = reference(d, s, t, wr, fr)
    vx0, t_init, anchored = s.vx, s.t_init, False
    err, n = 0.0, 0
    if d.speed_feedback > 0.0 and vref == vref:  # (not NaN: a reference)
        ahead = (vref - vx0) if vref > 0.0 else (vx0 - vref)
        if ahead > FREE_SLIP * abs(vref):
            # Undriven wheels cannot run ahead of the car: the model lost the speed (a launch
            # on a law that saturates too early, say). Take the wheels' speed, restart the
            # bias and say so (degraded while the torques settle again). Wheels that lag the
            # model's speed prove nothing (they may be braking, or recovering from a lock).
            vx0, t_init, anchored = vref, t, True
        elif -ahead <= FREE_SLIP * abs(vref):
            err, n = _speed_error(p, s, wr, rl, fr, vref)
    corr, bias, bias_rate = _update(d, p.vehicle.mass, s.loop, h, err, n, anchored)
    scale: Floats = s.scale
    radius: Floats = s.radius
    rolling = False
    if n and d.radius_time > 0.0 and not anchored:
        rolling, radius, bias = adapt_radius(p, s, t, t_free, h, bias)
    if n and d.friction_time > 0.0 and not rolling:
        scale, bias = _adapt(p, s, h, bias)
    t_ref = t if n else s.loop.t_ref
    return LoopStep(
        vx0, t_init, anchored, corr, LoopState(bias, bias_rate, t_free, t_ref), scale, vref,
        radius,
    )


def adapt_radius(
    p: Params, s: State, t: float, t_free: float, h: float, bias: float
) -> tuple[bool, Floats, float]:
    """The driven axle's free-radius scale ``rho`` against the undriven axle's (project).

    Whether the condition held, the new scales (front, rear) and the new bias [N]. The
    reference axle is the undriven one (``fwd``: rear, ``rwd``: front), whose scale stays 1:
    rolling free it carries no torque, so its surface speed is the car's speed (less a rolling
    slip of ~f_r / slip stiffness, 6e-4) whatever the law; without an accelerometer nothing
    gives the absolute scale (the speed itself comes from these wheels), so only the ratio is
    observable. ``awd`` has no free axle: no adaptation.

    Observability condition, all of: the loop runs on this sample (undriven wheels rolling free:
    brake off, within :data:`FREE_SLIP` of each other, on the law's steep part) and has run
    :data:`RADIUS_SETTLE` ``/ speed_feedback`` past ``free_delay``; the estimate settled
    (``settle_time``); forward above :data:`RADIUS_SPEED` and ``low_speed``; and the driven
    axle's force the loop now gives, ``L + B`` (law plus bias: the true force), below
    ``radius_force`` M g. Then the driven wheels' slip is small and the law's slope near
    zero slip (``c1 c2 - c3``) turns their force into the slip they should show; a radius error
    ``d rho`` shows as a law force error ``dL/d rho d rho`` the bias takes up, while a friction
    scale error ``dk`` only gives ``dk (L + B)``, small at a small force (it is the other way
    round in traction: :func:`_adapt`). So a share ``h / radius_time`` of ``B`` moves into
    ``rho``, ``rho += (h / tau) B / (dL/d rho)``, and out of the bias, the total force
    unchanged; bounded by ``1 +- radius_max``; it holds whenever the condition fails.
    ``dL/d rho = sum k Fz mu'(g) omega R0 / vx`` is ``-vx sum dFx/dvx`` within R0 / Rr - 1 (1 %,
    which only changes the rate). Without an accelerometer an unseen grade ``gam`` is in ``B``
    too and biases ``rho`` by ``M gam / (dL/d rho)`` (docs/design.md s.7).
    """
    d = p.drivetrain
    if d.n_driven == 4 or s.vx < RADIUS_SPEED or s.vx < p.low_speed:
        return False, s.radius, bias
    if (t - s.t_init < p.settle_time
            or t - t_free < d.free_delay + RADIUS_SETTLE / d.speed_feedback):
        return False, s.radius, bias
    f: Floats = s.force
    sd: Floats = s.dfdv
    driven = d.driven
    total = 0.0  # the driven axle's force now: law plus bias [N]
    slope = 0.0  # -sum dFx/dvx of the driven wheels [N s/m]
    for i in range(4):
        if driven[i]:
            total += f[i]
            slope -= sd[i]
    if (total if total >= 0.0 else -total) >= d.radius_force * p.vehicle.mass * G:
        return False, s.radius, bias
    dl = slope * s.vx  # dL / d rho [N]
    if dl < MIN_DFDV * s.vx:  # the driven wheels off the law's steep part: no slip to read
        return False, s.radius, bias
    axle = 0 if driven[0] else 1
    r0: float = s.radius[axle]
    r = r0 + h / d.radius_time * bias / dl
    lo, hi = 1.0 - d.radius_max, 1.0 + d.radius_max
    r = lo if r < lo else hi if r > hi else r
    bias -= (r - r0) * dl
    return True, ((r, s.radius[1]) if axle == 0 else (s.radius[0], r)), bias


def _adapt(p: Params, s: State, h: float, bias: float) -> tuple[Floats, float]:
    """The driven axle's friction scale, from the loop's bias (project).

    While the undriven wheels roll free and the loop runs, the bias ``B`` [N] is the driven
    axle's force the law misses: the axle's true force is ``L + B`` with ``L`` its law force.
    Observability condition: ``|L|`` above ``friction_force`` M g (traction, or engine braking;
    at small slip the law's force is ~0 whatever its scale), one driven axle (``fwd``, ``rwd``:
    an ``awd`` car has no free wheels). Then a share ``h / friction_time`` of ``B`` moves into
    the scale, ``k += (h / tau) k B / L``, and out of the bias, so the total force is unchanged
    and the scale keeps what the bias would lose when the loop stops (braking). Bounded by
    ``friction_min`` and ``friction_max``; it holds whenever the condition fails.
    """
    d = p.drivetrain
    f: Floats = s.force
    driven = d.driven
    law = -s.loop.bias  # the driven wheels' forces carry the old bias: take it out
    for i in range(4):
        if driven[i]:
            law += f[i]
    if (law if law >= 0.0 else -law) < d.friction_force * p.vehicle.mass * G:
        return s.scale, bias
    axle = 0 if driven[0] else 1
    k0: float = s.scale[axle]
    k = k0 + h / d.friction_time * k0 * bias / law
    k = d.friction_min if k < d.friction_min else d.friction_max if k > d.friction_max else k
    bias -= (k - k0) / k0 * law
    return ((k, s.scale[1]) if axle == 0 else (s.scale[0], k)), bias


def _speed_error(
    p: Params, s: State, wr: Floats, rl: Floats, fr: tuple[bool, ...], vref: float
) -> tuple[float, int]:
    """The summed speed error [m/s] the free wheels' phantom torques imply, and their number."""
    err = 0.0
    n = 0
    inertia = p.vehicle.inertia
    sd: Floats = s.dfdv
    st: Floats = s.tau
    for i in range(4):
        # a wheel on the steep part of the law, rolling within the slip bound
        if fr[i] and sd[i] < -MIN_DFDV and abs(wr[i] - vref) < FREE_SLIP * abs(vref):
            # phantom torque = Rl dF/dvx * (vx error)
            err += inertia[i] * st[i] / (rl[i] * sd[i])
            n += 1
    return err, n


def _update(
    d: DrivetrainParams, mass: float, s: LoopState, h: float, err: float, n: int, anchored: bool
) -> tuple[float, float, float]:
    """The loop's speed correction [m/s^2], new bias [N] and bias rate [N/s]."""
    if n:
        err /= n
        # at most LOOP_STEP rad per sample: a longer sample period (a slow or lossy bus) lowers
        # the loop's bandwidth rather than letting the explicit loop update go unstable
        wn = d.speed_feedback if d.speed_feedback * h <= LOOP_STEP else LOOP_STEP / h
        # third order, triple pole at -wn: s^3 + 3 wn s^2 + 3 wn^2 s + wn^3 (the bias rate
        # integrates too, so a tyre-model error that ramps leaves no steady speed error)
        corr = -3.0 * wn * err
        bias_rate = s.bias_rate - h * wn * wn * wn * mass * err
        bias = s.bias + h * (bias_rate - 3.0 * wn * wn * mass * err)
        return corr, bias, bias_rate
    bias = 0.0 if anchored or not s.bias else s.bias * math.exp(-h / d.bias_decay)
    return 0.0, bias, 0.0
