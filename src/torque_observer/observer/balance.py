"""The car's brake balance as a measurement of the split between the axles (project).

Not in the seed. In braking the observer's total force is right (the chassis row follows the
wheels' deceleration, with the accelerometer the force balance holds it), but how that total
splits between the axles is the law's: a law whose friction is wrong on one axle (worn front
tyres) or on both by different amounts (the dry law on a wet road, the undriven axle never
adapted) splits it wrongly, and nothing in the wheel speeds says so (docs/design.md s.7). The
brake system does: below EBD and ABS intervention the line pressure is the same at every wheel
and each axle's brake torque is its gain times it, so the front axle carries the share

    beta = 2 k_front / (2 k_front + 2 k_rear)

of the four wheels' brake torque (``observer.brake_balance.front_share``; 0.70 on the simulated
car: 15.5 and 6.6 N m/bar per wheel). The observer's torques are the applied torques
(``T = Iw domega/dt + Rl Fx + M_rr``), so with no drive torque they are the brake torques and
their front share must be ``beta``.

Observability condition, all of (:func:`holds`): the brake on for :data:`BRAKE_DELAY` (the
drive's ramp-out before the clutch opens, the rows' settling); the estimate established (above
``low_speed``, ``settle_time`` after an initialisation); no wheel beyond ``max_slip`` at the
chassis row's speed (a sliding wheel's torque is ABS's and the law's least known part) and none
past a friction ceiling (:func:`.aided._lock`: its force does not move with its scale); the
law's deceleration below ``max_decel`` (EBD would lower the rear pressure above it); both axles
braking, each with at least :data:`MIN_FORCE` M g. Then a share ``h / time`` of the front
axle's torque beyond ``beta`` of the total, ``T_F - beta T``, moves between the axles' friction
scales at the current speed: the front axle's law force by ``dF = (h / time) (beta T - T_F) /
R0``, the rear's by ``-dF``, ``k += k dF / L`` with ``L`` each axle's law force (the driven
axle's without the loop's bias), so the law's total at that speed, and with it the speed, does
not move. The common level of the two scales is not observable from the split (s.7): with the
accelerometer its witness gives it in the stop's first second (:func:`level`); without it the
speed comes from the law, and the level would follow the speed's drift at the brake onset (worn
front tyres read 0.88 and 1.50, the truth's 0.70 and 1.00), so the undriven axle's scale keeps it
(:func:`level_axle`) and the driven one takes the whole move, the law's total and with it the
speed following; at its bound both move. Bounded like the driven axle's scale
(``friction_min``, ``friction_max``); it holds when the condition fails.
"""

from __future__ import annotations

import math
from typing import Final

from ..model import G
from .aided import AidState, _bounded, _law
from .params import Floats, Params
from .state import State

#: The brake must have been on this long [s] before its torques are taken as the balance's:
#: the drive's torque ramps out and the clutch opens (0.1 s on the simulated car), and the
#: high-gain rows follow the brake's onset within ~2 / theta.
BRAKE_DELAY: Final = 0.2
#: Each axle's law force must be at least this share of M g [-]: below it the relative update of
#: its scale would divide by ~0, and the rolling and drag terms are a large part of the torque.
MIN_FORCE: Final = 0.005


def holds(p: Params, s: State, t: float, wr: Floats, t_brake: float) -> bool:
    """Does the balance's observability condition hold at ``t`` [s], from the state ``s``
    before the step, the surface speeds ``wr`` [m/s] of this sample and the brake on since
    ``t_brake`` [s] (inf: off)? (Module docstring.)"""
    b = p.balance
    vx = s.vx
    av = vx if vx >= 0.0 else -vx
    if (t - t_brake < BRAKE_DELAY or av < p.low_speed or av <= 0.0
            or s.t - s.t_init < p.settle_time):
        return False
    sd: Floats = s.dfdv
    f: Floats = s.force
    total = 0.0
    for i in range(4):
        g = (wr[i] - vx) / av
        if (g if g >= 0.0 else -g) > p.aid.max_slip or sd[i] == 0.0:
            return False
        total += f[i]
    decel = -total / p.vehicle.mass if vx >= 0.0 else total / p.vehicle.mass
    return 0.0 < decel <= b.max_decel


def adapt(p: Params, s: State, h: float, scale: Floats) -> tuple[Floats, float]:
    """The friction scales (front, rear) after one step of ``h`` [s] and the split's
    deviation: the front axle's share of the observer's torques in ``s`` less the balance's
    [-] (inf: an axle's force too small to say). The caller checks :func:`holds` first."""
    b = p.balance
    m = p.vehicle
    d = p.drivetrain
    tau: Floats = s.tau
    f: Floats = s.force
    t_front = m.inertia[0] * tau[0] + m.inertia[1] * tau[1]
    t_total = t_front + m.inertia[2] * tau[2] + m.inertia[3] * tau[3]
    # the axles' law forces: the driven axle's without the loop's bias
    l_front = f[0] + f[1]
    l_rear = f[2] + f[3]
    if d.n_driven < 4:
        if d.driven[0]:
            l_front -= s.loop.bias
        else:
            l_rear -= s.loop.bias
    floor = MIN_FORCE * m.mass * G
    sign = -1.0 if s.vx >= 0.0 else 1.0  # braking forces oppose the motion
    if sign * l_front < floor or sign * l_rear < floor or sign * t_total <= 0.0:
        return scale, math.inf
    dev = t_front / t_total - b.front_share
    # the front axle's law force moves by a share of its miss, the rear's by as much the other
    # way (dev T = T_F - beta T [N m])
    df = -h / (b.time + h) * dev * t_total / m.r0
    k_front: float = scale[0]
    k_rear: float = scale[1]
    lo, hi = d.friction_min, d.friction_max
    both = s.aid is not None
    if not both:
        # without the accelerometer one axle keeps the common level, the other takes the
        # whole move (the share moves by (1 - beta) of the front's change): the speed follows;
        # at its bound it cannot, and both move
        if level_axle(p) == 1:
            k = k_front * (1.0 + df / ((1.0 - b.front_share) * l_front))
            both = k < lo or k > hi
            if not both:
                k_front = k
        else:
            k = k_rear * (1.0 - df / (b.front_share * l_rear))
            both = k < lo or k > hi
            if not both:
                k_rear = k
    if both:
        k_front *= 1.0 + df / l_front
        k_rear *= 1.0 - df / l_rear
    k_front = lo if k_front < lo else hi if k_front > hi else k_front
    k_rear = lo if k_rear < lo else hi if k_rear > hi else k_rear
    return (k_front, k_rear), dev


def level_axle(p: Params) -> int:
    """Without the accelerometer, the axle (0: front, 1: rear) whose friction scale the
    balance does not move: the common level of the two is not observable in braking (module
    docstring). The undriven axle's (an ``awd`` car's rear): it carries force only in braking,
    so nothing measures its scale without the accelerometer, and it stays at its calibrated 1
    while the driven axle takes the ratio. (Holding the driven one instead while the traction
    adaptation measures it gave worn front tyres braking only, never in traction, a rear of
    1.50 again: docs/design.md s.7.)"""
    d = p.drivetrain
    if d.n_driven == 4:
        return 1
    return 1 if d.driven[0] else 0


#: The level's window: the witness's speed (the speed integrated from the accelerometer alone
#: since the last speed reference, ``AidState.v_kin``) is taken for at most this long [s] after
#: the reference (a brake onset); later its drift, not the law, is what the total misses.
LEVEL_AGE: Final = 1.0
#: ... and from this long after it [s]: past the brake's ramp (0.3 s from the onset on the
#: simulated stops, ~20 m/s^3), where the accelerometer frame's age (:data:`FRAME_AGE`) times
#: the jerk puts the measured total off the wheels' by a few %.
LEVEL_START: Final = 0.35
#: The level's evidence is taken while the witness's own error in the law's total (the
#: speed's drift since the reference through the law's slope, and the accelerometer's noise)
#: is within this share of the total [-].
LEVEL_ERROR: Final = 0.05
#: Time constant [s] of the common level of the two scales.
LEVEL_TIME: Final = 0.3
#: The accelerometer's reading is the latest frame at the wheel-speed sample, so it is older
#: than the wheel speeds by between 0 and one sample period, on average half of one (frames
#: of equal period, unknown phase); so are the witness's speed and total: they are compared
#: with the law at the surface speeds this share of a sample before the sample's [-].
FRAME_AGE: Final = 0.5


def level(
    p: Params, a: AidState, ax: float, wr: Floats, wr_prev: Floats, fz: Floats, scale: Floats,
    h: float,
) -> Floats:
    """The friction scales (front, rear) after one step of ``h`` [s] of their common level,
    from the accelerometer's witness, with the aided filter ``a`` after this sample's step,
    the accelerometer's reading ``ax`` [m/s^2], the surface speeds ``wr`` of this sample and
    ``wr_prev`` of the previous one [m/s] and the loads ``fz`` [N]. The caller checks the
    balance's :func:`holds` first: the balance keeps the two scales' ratio, this their level.

    Observability condition (docs/design.md s.7, "The level of the two scales, from the
    witness"), all of: no friction ceiling and no contradiction by the loads; the last speed
    reference :data:`LEVEL_START` to :data:`LEVEL_AGE` ago; the witness's speed ``a.v_kin`` above
    ``min_speed`` with no wheel beyond ``max_slip`` at it; the witness's own error in the law's
    total there (the speed's sigma since the reference, the grade's and offset's over the time
    plus the reference's noise, through the law's slope; the accelerometer's noise) within
    :data:`LEVEL_ERROR` of the total. Then the miss of the measured total ``M ax`` (less the
    offset the chassis row takes, :func:`.aided.row_offset`, or the loads' measured one within
    its bound) against the law's total at ``a.v_kin``, as a share of
    the law's, beyond that error, moves both scales by the same factor with :data:`LEVEL_TIME`.
    Bounded like the balance's scales; they hold when the condition fails."""
    m = p.vehicle
    ap = p.aid
    v = a.v_kin
    av = v if v >= 0.0 else -v
    if (a.held < LEVEL_START or a.held > LEVEL_AGE or a.cap != math.inf or a.doubt or a.contra
            or av <= ap.min_speed):
        return scale
    x = FRAME_AGE
    wm: Floats = (x * wr_prev[0] + (1.0 - x) * wr[0], x * wr_prev[1] + (1.0 - x) * wr[1],
                  x * wr_prev[2] + (1.0 - x) * wr[2], x * wr_prev[3] + (1.0 - x) * wr[3])
    total, dtotal, _, top = _law(m, v, wm, fz, scale, a.cap)
    force = -total if v >= 0.0 else total  # braking forces oppose the motion
    if top >= ap.max_slip or force <= MIN_FORCE * m.mass * G:
        return scale
    c = 1.0 / (1.0 + m.pitch_gain)
    off = _bounded(a.off_l * c, ap.offset_sigma) if a.loaded else a.taken
    meas = m.mass * ((ax - ap.offset) * c - off) + m.drag_k * v * av
    sv = math.sqrt(max(a.p_gg + 2.0 * a.p_gb + a.p_bb, 0.0)) * a.held + ap.reference_noise
    err = ((dtotal if dtotal >= 0.0 else -dtotal) * sv + m.mass * ap.accel_noise) / force
    if err > LEVEL_ERROR:
        return scale
    miss = meas / total - 1.0
    miss = miss - err if miss > err else miss + err if miss < -err else 0.0
    if miss == 0.0:
        return scale
    g = 1.0 + h / (LEVEL_TIME + h) * miss
    lo, hi = p.drivetrain.friction_min, p.drivetrain.friction_max
    k_front = scale[0] * g
    k_rear = scale[1] * g
    k_front = lo if k_front < lo else hi if k_front > hi else k_front
    k_rear = lo if k_rear < lo else hi if k_rear > hi else k_rear
    return (k_front, k_rear)
