"""The accelerometer-aided speed and grade (project): a two-state Kalman filter.

Not in the seed. The car's longitudinal accelerometer reads the body's specific force along its
x axis, which tilts with the body's pitch (docs/design.md s.6):

    ax = (1 + pitch_gain) f + offset,   f = (sum_i Fx_i - F_aero(vx)) / M
    dvx/dt = f - gam,                   gam = g sin(grade)  (uphill positive)

``pitch_gain`` is g times the body's nose-down pitch per unit specific force (from the pitch
gradient in deg/g), ``offset`` the sensor's offset as calibrated (standing on the flat). The
filter's state is ``(vx, gam)``; it predicts with the kinematics and takes three scalar
measurements:

* **speed reference** ``vx = omega Rr`` of the free-rolling undriven wheels (brake off, as the
  drivetrain loop finds them: :func:`.drivetrain.reference`), and ``vx = 0`` at standstill
  (every wheel and the speed near 0). With the kinematics this measures the grade;
* **force balance** ``0 = M f + F_aero(vx) - sum_i Fx_i(vx)`` with the law's forces (eqs. 3-6,
  friction scales included) at the filter's speed, above ``min_speed`` and while no wheel
  slides (the law is least known there): it holds the speed in sustained braking, where the
  integrated ``ax`` alone would drift.

And one adaptation (:func:`_lock`): a wheel that slides while the measured total is far below
the law's proves a low friction peak; the ceiling it gives caps every wheel's law friction,
here and in the chassis row.

Observability: the grade is seen only through the kinematics against a speed reference, so it
adapts only while one is there (free rolling, standstill) and holds otherwise; the offset
cannot be told from the grade by these sensors (a 0.01 m/s error of the reference speed moves
the force balance's offset by ~0.1 m/s^2), so it is a configured constant and its error
appears as grade. The chassis row (:mod:`.chassis`) takes ``gam``; the estimate's speed is the
filter's.
"""

from __future__ import annotations

import math
from typing import Final, final

from ..model import G, burckhardt, slip_scale
from .params import AidParams, Floats, VehicleParams

#: Below this wheel surface speed and estimated speed [m/s] the car is taken to stand still.
STANDSTILL: Final = 0.3
#: Measurement noise of the standstill reference [m/s].
STANDSTILL_NOISE: Final = 0.05
#: Largest lag of a speed reference behind the filter's speed, share of the speed [-], beyond
#: its 3 sigma: free wheels that lag more may be recovering from a lock.
FREE_LAG: Final = 0.05
#: Time constant [s] of the law witness's share (:func:`_witness`).
WITNESS_TIME: Final = 0.2
#: The most g sin(grade) can be [m/s^2] (a 60 % grade).
GAM_MAX: Final = 0.5 * G
#: A lock proves a low friction peak when the measured total is below this share of the
#: law's forces at the filter's speed (:func:`_lock`): far beyond the law's shape error (~7 %).
LOCK_SHARE: Final = 0.5
#: The ceiling is contradicted, and dropped, when the measured mean friction exceeds it this
#: many times, beyond the accelerometer's noise and offset (:func:`_lock`).
LOCK_RELEASE: Final = 2.0
#: The largest load transfer of a passenger car: the front axle's share of the total load moves
#: by at most this x the specific force over g (the CG height over the wheelbase, 0.2 on the
#: simulated car; 0.3 allows a tall van) (:func:`_lock`).
TRANSFER_MAX: Final = 0.3
#: The specific force [m/s^2] the loads may prove beyond the accelerometer's before they
#: contradict it: the body's pitch overshoot and the load sensors' noise (:func:`_lock`).
TRANSFER_MARGIN: Final = 1.0
#: Time constant [s] of the front load share and ``ax`` kept at the speed references.
REF_TIME: Final = 0.3


@final
class AidState:
    """State of the aided filter. Not changed once built: a plain class (native when compiled,
    its floats unboxed), not a NamedTuple, as one is built every step (:mod:`.hold` says why)."""

    def __init__(
        self, vx: float, gam: float, p_vv: float, p_vg: float, p_gg: float, t_ref: float,
        v_kin: float = 0.0, law_share: float = 0.0, cap: float = math.inf,
        share_ref: float = math.nan, ax_ref: float = 0.0, doubt: bool = False,
    ) -> None:
        self.vx = vx  #: speed [m/s]: the estimate's speed
        self.gam = gam  #: g sin(grade) [m/s^2], uphill positive (with the offset's error)
        self.p_vv = p_vv  #: covariance of (vx, gam): [m^2/s^2]
        self.p_vg = p_vg  #: [m^2/s^3]
        self.p_gg = p_gg  #: [m^2/s^4]
        self.t_ref = t_ref  #: time of the last speed reference [s]
        #: the speed integrated from ``ax`` alone since the last reference [m/s] (the law's
        #: witness)
        self.v_kin = v_kin
        #: the share of the law's forces the accelerometer contradicts at ``v_kin``, beyond
        #: noise [-]
        self.law_share = law_share
        #: the friction ceiling a wheel lock proved [-] (inf: none): no wheel's law force
        #: exceeds ``cap Fz`` (:func:`_lock`)
        self.cap = cap
        #: the front axle's share of the measured loads [-] and ``ax`` [m/s^2] at the speed
        #: references (low-passed; NaN: none yet): what the load transfer is measured from
        self.share_ref = share_ref
        self.ax_ref = ax_ref
        #: the loads contradicted the accelerometer since the last speed reference: no
        #: friction ceiling (:func:`_contradicted`)
        self.doubt = doubt


def start(a: AidParams, vx: float, t: float) -> AidState:
    """The filter at the first sample: the speed from the wheels, the grade unknown."""
    return AidState(vx, 0.0, a.speed_prior * a.speed_prior, 0.0,
                    a.grade_prior * a.grade_prior, t, vx, 0.0, math.inf)


def aided_step(
    m: VehicleParams,
    a: AidParams,
    s: AidState,
    t: float,
    h: float,
    ax: float,
    ax_prev: float,
    wr: Floats,
    fz: Floats,
    scale: Floats,
    vref: float,
) -> AidState:
    """One filter step over ``h`` [s] to the sample at ``t``: predict with the mean of
    ``ax_prev`` and ``ax`` [m/s^2], then take the speed reference ``vref`` [m/s] (NaN: none),
    the standstill reference and the force balance. ``wr`` are the measured surface speeds
    ``omega Rr`` [m/s], ``fz`` the loads [N], ``scale`` the law's friction scales (front, rear).
    """
    c = 1.0 / (1.0 + m.pitch_gain)
    # predict: vx += h ((ax - offset) c - gam)
    acc = (0.5 * (ax + ax_prev) - a.offset) * c - s.gam
    v = s.vx + h * acc
    v_kin = s.v_kin + h * acc
    gam = s.gam
    pvv = s.p_vv - 2.0 * h * s.p_vg + h * h * s.p_gg + math.pow(a.accel_noise * c * h, 2.0)
    pvg = s.p_vg - h * s.p_gg
    pgg = s.p_gg + a.grade_rate * a.grade_rate * h
    t_ref = s.t_ref
    share_ref, ax_ref, doubt = s.share_ref, s.ax_ref, s.doubt
    y = math.nan  # a speed measurement, and its variance
    var = 0.0
    if vref == vref and _plausible_reference(vref, v, pvv):
        sig = a.reference_noise + a.reference_share * (vref if vref >= 0.0 else -vref)
        y, var = vref, sig * sig
    elif _standing(wr, v):
        y, var = 0.25 * (wr[0] + wr[1] + wr[2] + wr[3]), STANDSTILL_NOISE * STANDSTILL_NOISE
    if y == y:
        # H = (1, 0): the speed, and through the kinematics the grade
        sv = pvv + var
        kv, kg = pvv / sv, pvg / sv
        innov = y - v
        v += kv * innov
        gam += kg * innov
        pvv, pvg, pgg = (1.0 - kv) * pvv, (1.0 - kv) * pvg, pgg - kg * pvg
        t_ref = t
        v_kin = v
        doubt = False
        load = fz[0] + fz[1] + fz[2] + fz[3]
        if load > 0.0:
            fs = (fz[0] + fz[1]) / load
            if share_ref != share_ref:
                share_ref, ax_ref = fs, ax
            else:
                k = h / (REF_TIME + h)
                share_ref += k * (fs - share_ref)
                ax_ref += k * (ax - ax_ref)
    av = v if v >= 0.0 else -v
    share = s.law_share
    cap = s.cap
    if a.lock_time > 0.0:
        doubt = doubt or _contradicted(ax, c, fz, share_ref, ax_ref)
        if doubt or share_ref != share_ref:
            cap = math.inf
        elif av > a.min_speed:
            cap = _lock(m, a, cap, h, ax, c, gam, v, wr, fz, scale)
    if av > a.min_speed:
        total, dtotal, spread, top = _law(m, v, wr, fz, scale, cap)
        if top < a.max_slip:
            r = m.mass * (ax - a.offset) * c + m.drag_k * v * av - total
            hv = 2.0 * m.drag_k * av - dtotal  # d r / d vx (the grade does not enter)
            noise = m.mass * a.accel_noise
            rv = noise * noise + math.pow(a.law_error * spread + a.force_noise, 2.0)
            sv = hv * hv * pvv + rv
            kv = pvv * hv / sv
            # without a reference now the balance says nothing of the grade (only the law
            # would, through the speed): the grade holds
            kg = pvg * hv / sv if t_ref == t else 0.0
            v -= kv * r
            gam -= kg * r
            # Joseph form: exact for the held grade's gain too
            a11, a21 = 1.0 - kv * hv, -kg * hv
            pvv, pvg, pgg = (
                a11 * a11 * pvv + kv * kv * rv,
                a11 * (a21 * pvv + pvg) + kv * kg * rv,
                a21 * a21 * pvv + 2.0 * a21 * pvg + pgg + kg * kg * rv,
            )
            share += h / (WITNESS_TIME + h) * (
                _witness(m, a, ax, c, v_kin, wr, fz, scale, t - t_ref, pgg, cap) - share)
    gam = -GAM_MAX if gam < -GAM_MAX else GAM_MAX if gam > GAM_MAX else gam
    return AidState(v, gam, pvv, pvg, pgg, t_ref, v_kin, share, cap, share_ref, ax_ref, doubt)


def _lock(
    m: VehicleParams, a: AidParams, cap: float, h: float, ax: float, c: float, gam: float,
    v: float, wr: Floats, fz: Floats, scale: Floats,
) -> float:
    """The friction ceiling [-] a wheel lock proves, with the accelerometer (project).

    Observability condition: a wheel slides (slip beyond ``max_slip`` at the filter's speed
    ``v``) while the measured total force is below :data:`LOCK_SHARE` of the law's there. Past
    the law's peak its force hardly changes with the speed, so the speed's error does not
    enter; the law says such a deceleration cannot lock a wheel, which no shape error of a
    calibrated law explains: the road's friction peak is low (ice). Sliding, each wheel carries
    its sliding friction, so with every wheel sliding the measured mean friction
    ``|F| / sum Fz`` is that peak (a little under it); with only some sliding it is less than
    the peak, so it sets a first ceiling or raises one, never lowers it (the spin-up after a
    release would). ``F = M ((ax - offset) c - o) + F_aero``, ``o`` the part of the filter's ``gam``
    the chassis row takes as offset (:func:`grade_force`): the offset's error would otherwise be
    half of an icy road's force. The ceiling follows it with ``lock_time`` and holds otherwise;
    it is dropped (inf) when the measured mean friction passes :data:`LOCK_RELEASE` times the
    ceiling plus the accelerometer's noise and offset uncertainty in friction (grip is back).

    The low measured force must be the accelerometer's truth, not its fault: the caller learns
    no ceiling, and drops one, while the loads contradict it (:func:`_contradicted`).
    """
    inv, _ = slip_scale(v, m.v_floor)
    load = fz[0] + fz[1] + fz[2] + fz[3]
    if load <= 0.0:
        return cap
    f = m.mass * ((ax - a.offset) * c - (gam - grade_force(a, gam))) + m.drag_k * v * (
        v if v >= 0.0 else -v)
    mu = (f if f >= 0.0 else -f) / load
    n = 0
    for i in range(4):
        g = (wr[i] - v) * inv
        if (g if g >= 0.0 else -g) > a.max_slip:
            n += 1
    if n:
        total = _law(m, v, wr, fz, scale, math.inf)[0]
        if (f if f >= 0.0 else -f) < LOCK_SHARE * (total if total >= 0.0 else -total):
            if cap == math.inf:
                return mu
            if n == 4 or mu > cap:
                return cap + h / (a.lock_time + h) * (mu - cap)
        return cap
    if cap != math.inf and mu > LOCK_RELEASE * cap + (a.accel_noise + a.offset_sigma) / G:
        return math.inf
    return cap


def _contradicted(ax: float, c: float, fz: Floats, share_ref: float, ax_ref: float) -> bool:
    """The loads prove the accelerometer wrong (stuck, dead, off; project). Braking moves load
    to the front axle in proportion to the specific force, at most :data:`TRANSFER_MAX` of the
    total load per g, so the front share's move since the speed references (``share_ref``,
    where ``ax`` read ``ax_ref`` [m/s^2]) proves at least ``G |move| / TRANSFER_MAX`` of change
    in specific force; past the accelerometer's own change by :data:`TRANSFER_MARGIN`, the
    accelerometer is contradicted. Without a reference yet (NaN) nothing is proved. The
    caller holds the doubt until the next speed reference: after a lock a dead sensor's speed
    stays high, every wheel seems to slide at no load transfer, and only a reference ends it."""
    load = fz[0] + fz[1] + fz[2] + fz[3]
    if load <= 0.0 or share_ref != share_ref:
        return False
    moved = G * ((fz[0] + fz[1]) / load - share_ref) / TRANSFER_MAX
    seen = (ax - ax_ref) * c
    return (moved if moved >= 0.0 else -moved) - (seen if seen >= 0.0 else -seen) > TRANSFER_MARGIN


def _witness(
    m: VehicleParams, a: AidParams, ax: float, c: float, v_kin: float, wr: Floats, fz: Floats,
    scale: Floats, age: float, pgg: float, cap: float,
) -> float:
    """How far the law's forces at the speed of the accelerometer alone (``v_kin``, integrated
    since the last reference ``age`` [s] ago) miss the measured total, as a share of the forces,
    beyond what the accelerometer's noise and the grade's uncertainty ``pgg`` allow. The
    filter's own speed cannot say it: the force balance pulls it onto the law."""
    av = v_kin if v_kin >= 0.0 else -v_kin
    if av <= a.min_speed:
        return 0.0
    total, dtotal, spread, top = _law(m, v_kin, wr, fz, scale, cap)
    if top >= a.max_slip or spread <= 0.0:
        return 0.0
    r = m.mass * (ax - a.offset) * c + m.drag_k * v_kin * av - total
    # the speed's drift since the reference: the grade's sigma over the time, and the noise
    sv = math.sqrt(pgg) * age + a.reference_noise
    noise = m.mass * a.accel_noise + (dtotal if dtotal >= 0.0 else -dtotal) * sv
    e = (r if r >= 0.0 else -r) - 2.0 * noise
    return e / spread if e > 0.0 else 0.0


def grade_force(a: AidParams, gam: float) -> float:
    """The grade term [m/s^2] the chassis row takes: the filter's ``gam`` less the offset's
    uncertainty ``offset_sigma`` towards 0 (soft threshold). The filter sees the grade and the
    offset's error as one sum; a sum within the offset's uncertainty is taken as offset (the
    road flat), beyond it as grade. With a calibrated offset (small sigma) it is ``gam``."""
    band = a.offset_sigma
    if gam > band:
        return gam - band
    if gam < -band:
        return gam + band
    return 0.0


def _law(
    m: VehicleParams, vx: float, wr: Floats, fz: Floats, scale: Floats, cap: float
) -> tuple[float, float, float, float]:
    """The law's total force [N] at speed ``vx``, its derivative in ``vx`` [N s/m], the sum of
    the forces' magnitudes [N] and the largest wheel slip magnitude [-]; each wheel's friction
    within the ceiling ``cap`` (:func:`_lock`; inf: none)."""
    inv, sg = slip_scale(vx, m.v_floor)
    total = 0.0
    dtotal = 0.0
    spread = 0.0
    top = 0.0
    for i in range(4):
        k: float = scale[0] if i < 2 else scale[1]
        ds = wr[i] - vx
        g = ds * inv
        mu, slope = burckhardt(g, m.c1[i], m.c2[i], m.c3[i])
        mu *= k
        if mu > cap or mu < -cap:
            mu, slope, k = (cap if mu > 0.0 else -cap), 0.0, 0.0
        f = mu * fz[i]
        total += f
        dtotal += k * fz[i] * slope * (-inv - ds * sg * inv)
        spread += f if f >= 0.0 else -f
        ag = g if g >= 0.0 else -g
        if ag > top:
            top = ag
    return total, dtotal, spread, top


def _plausible_reference(vref: float, vx: float, var: float) -> bool:
    """Free-rolling wheels that lag the filter's speed by more than 3 sigma and
    :data:`FREE_LAG` prove nothing (they may be recovering from a lock); wheels ahead of it
    are taken."""
    lag = (vx - vref) if vx >= 0.0 else (vref - vx)
    return lag < 3.0 * math.sqrt(var) + FREE_LAG * (vx if vx >= 0.0 else -vx)


def _standing(wr: Floats, vx: float) -> bool:
    """Every wheel and the speed near 0: the car stands (a locked wheel at speed is not)."""
    if (vx if vx >= 0.0 else -vx) >= STANDSTILL:
        return False
    for i in range(4):
        w: float = wr[i]
        if (w if w >= 0.0 else -w) >= STANDSTILL:
            return False
    return True
