"""The accelerometer-aided speed, grade and offset (project): a three-state Kalman filter.

Not in the seed. The car's longitudinal accelerometer reads the body's specific force along its
x axis, which tilts with the body's pitch (docs/design.md s.6):

    ax = (1 + pitch_gain) (f + off) + offset,   f = (sum_i Fx_i - F_aero(vx)) / M
    dvx/dt = f - gam,                           gam = g sin(grade)  (uphill positive)

``pitch_gain`` is g times the body's nose-down pitch per unit specific force (from the pitch
gradient in deg/g), ``offset`` the sensor's offset as configured (calibrated standing on the
flat, or 0), ``off`` what the true offset has beyond it (over ``1 + pitch_gain``), within its
uncertainty ``offset_sigma`` (beyond it the chassis row takes it as grade). The filter's state
is ``(vx, gam, off)``; it predicts with the kinematics (``gam`` and ``off`` random walks, the
offset's far slower) and takes three scalar measurements:

* **speed reference** ``vx = omega Rr`` of the free-rolling undriven wheels (brake off, as the
  drivetrain loop finds them: :func:`.drivetrain.reference`), and ``vx = 0`` at standstill
  (every wheel and the speed near 0). With the kinematics this measures the sum
  ``gam + off``;
* **force balance** ``0 = M f + F_aero(vx) - sum_i Fx_i(vx)`` with the law's forces (eqs. 3-6,
  friction scales included) at the filter's speed, above ``min_speed`` and while no wheel
  slides (the law is least known there): it holds the speed in sustained braking, where the
  integrated ``ax`` alone would drift.

And one adaptation (:func:`_lock`): a wheel that slides while the measured total is far below
the law's proves a low friction peak; the ceiling it gives caps every wheel's law friction,
here and in the chassis row.

Observability (docs/design.md s.7): the sum ``gam + off`` is seen only through the kinematics
against a speed reference, so both adapt only while one is there (free rolling, standstill)
and hold otherwise. The force balance cannot tell the offset (a 0.01 m/s error of the reference
speed moves its offset by ~0.1 m/s^2) and is not let to. What splits the sum is time: the
road is taken flat at the start, so the start's sum is offset (the grade's random walk grows
from 0 over ``grade_settle``); a later change of the sum is grade, because the grade walks
(``grade_rate``) ten times faster than the offset (``offset_rate``). The chassis row takes
(:func:`grade_force`) the grade beyond ``grade_band`` (the sum's wander on a flat road) plus
what the offset has beyond the offset taken (:func:`offset_taken`: a flat road's or a grade's,
by their posterior; within its bound ``offset_sigma`` on a flat start, ~0 on a steep grade,
so that start is grade but for the offset's prior share); a grade the kinematics alone
confirm for longer than the flat road's pitch transients (:func:`_confirm`) is taken whole,
and, held through a braking, less its own walk since the last reference. A grade from the
start within the bound, and an offset that drifts during the drive, are not told apart: only a
calibrated offset (small ``offset_sigma``) gives those.

With the car's level-road load share (``static_share``, ``transfer``: config
``observer.static_load``) the wheel loads split them from the start (:func:`_load_offset`):
the front axle's share moves with the tyres' total force, which is the specific force the
accelerometer reads, but without its offset; grade and ``dvx/dt`` do not enter. The road is
then not taken flat (the grade has its prior from the start), the loads measure ``off`` on
free-rolling references with little tyre force, and the chassis row and the force balance
take the loads' offset once it is known (``loaded``). Observability condition, and what
breaks it: that share and ratio as the car is loaded; each 0.001 of the share is
``g 0.001 / transfer`` (~0.05 m/s^2) of offset (docs/design.md s.7, "The loads' offset").
The estimate's speed is the filter's.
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
#: Time constant [s] with which the witness's share rises between references, where it holds.
WITNESS_HOLD: Final = 0.5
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
#: The loads measure the offset (:func:`_load_offset`) on free-rolling reference samples
#: (not standstill: the body rocks after the stop) once the references have lasted this
#: long [s] without a break (the share's low-pass over :data:`REF_TIME` filled) ...
LOAD_TIME: Final = 0.3
#: ... while ``ax`` is within this of its low-pass at the references [m/s^2] (no pitch
#: transient: a gear shift, a tip-in) ...
LOAD_STEADY: Final = 0.3
#: ... and the tyres' total force the loads read is within this of zero [m/s^2] (cruising,
#: coasting): the load transfer ratio's error grows with the force (on the
#: simulated car the quasi-static ``h / L`` misses the loads by 6 % in traction at 1.3 m/s^2,
#: 4 % in braking), so the share is read where it was measured, near the level road's rest.
LOAD_FORCE: Final = 0.3
#: Each sample's measurement has its variance times this window [s] over the step: a window
#: of references carries one measurement's information, not one per sample (the level
#: share's error is a bias, not noise; the offset's walk keeps it from being averaged away).
LOAD_WINDOW: Final = 0.5
#: The balance reads the offset only where the law's total at the speed reference is within
#: this many :data:`LOAD_FORCE` of the loads' (:func:`_coasting`): beyond the law's force noise
#: there (the reference's 0.02 m/s noise is ~300 N of the law's force at 20 m/s).
LAW_AGREE: Final = 3.0
#: ... and while both axles' friction scales are above this [-] (:func:`_coasting`).
LAW_SCALE: Final = 0.5
#: The loads' offset is taken (the chassis row's grade and the force balance's offset are
#: the loads' from then on) once its variance is within this many times one measurement's:
#: before, the start's split is still the priors' (:func:`grade_force`).
LOAD_KNOWN: Final = 2.25
#: The front share's noise and pitch residual at the references [-], besides the level
#: share's own sigma: the 20 N load noise low-passed over REF_TIME (~0.0002) and the pitch
#: mode's overshoot in free rolling (~0.0003 on the simulated car's start).
LOAD_NOISE: Final = 0.0005
#: Time constant [s] over which the loads' check compares the front load share with ``ax``:
#: the body's pitch mode (~1.2 Hz on the simulated car) carries the load transfer with its own
#: overshoot and rebound, which the accelerometer does not read (:func:`_contradicted`).
PITCH_TIME: Final = 0.5
#: A free-rolling reference is inconsistent with the accelerometer when it misses the filter's
#: predicted speed by more than this many of its predicted sigmas ... (:func:`check_step`)
REF_SIGMAS: Final = 5.0
#: ... plus this [m/s] ...
REF_FLOOR: Final = 0.1
#: ... on every sample for this long [s]. Wheels ahead of it prove it at once (a free wheel
#: cannot run ahead of the car); wheels behind it only once the references have lasted
#: :data:`SPIN_TIME` (they may be spinning up after a lock or a hard brake).
REF_BAD_TIME: Final = 0.2
#: The longest a free wheel takes to spin up to the car's speed after a lock [s]: on ice
#: (friction 0.05) the icy road's rears take 1.0 s after the release.
SPIN_TIME: Final = 1.5
#: The filter's sum of grade and offset is low-passed over this time [s] ...
SUM_TIME: Final = 2.0
#: ... and may leave it by this much [m/s^2]: more than the offset's whole stated range
#: (0.6 m/s^2 uncalibrated; it walks ten times slower than the grade), 10 % of grade within
#: a gap in the references and 2 s, which no road gives, and more than the filter's own speed
#: error from a lock takes back through the references (0.72 on the icy road without the
#: ceiling).
SUM_STEP: Final = 1.0
#: A faulty accelerometer is taken back after this long [s] of consistent references.
CLEAR_TIME: Final = 5.0
#: A grade is confirmed when the filter's grade and the kinematics' own change of the sum
#: since the start both pass this many ``grade_band`` (same sign) ... (:func:`grade_force`)
CONFIRM_LEVEL: Final = 2.0
#: The kinematics' sum of grade and offset is still at its prior while its 1 sigma is above
#: this share of ``grade_prior`` (the first ~4 references of a start: 0.57, 0.57, 0.56, 0.55
#: m/s^2 of a 0.6 prior on the 8 % stops, then 0.54): the references have not yet said what
#: the grade is (:func:`sum_at_prior`).
PRIOR_LEVEL: Final = 0.9
#: ... on reference samples for this long [s]: on a flat road the sum leaves twice the band for
#: at most 0.6 s (pitch transients at gear shifts and brake releases; docs/design.md s.7) ...
CONFIRM_TIME: Final = 0.75
#: ... and then the band is released over this time [s] (no step in the chassis row's grade);
#: it comes back as fast once the condition fails.
RELEASE_TIME: Final = 0.5


@final
class AidState:
    """State of the aided filter. Not changed once built: a plain class (native when compiled,
    its floats unboxed), not a NamedTuple, as one is built every step (:mod:`.hold` says why)."""

    def __init__(
        self, vx: float, gam: float, p_vv: float, p_vg: float, p_gg: float, t_ref: float,
        v_kin: float = 0.0, law_share: float = 0.0, cap: float = math.inf, off: float = 0.0,
        p_vb: float = 0.0, p_gb: float = 0.0, p_bb: float = 0.0, t0: float = 0.0,
        share_ref: float = math.nan, ax_ref: float = 0.0, doubt: bool = False,
        innov: float = math.nan, innov_sd: float = 0.0, contra: bool = False,
        share_lp: float = math.nan, ax_lp: float = 0.0, confirm: float = 0.0,
        held: float = 0.0, kin_v: float = 0.0, kin_sum: float = 0.0, k_vv: float = 0.0,
        k_vs: float = 0.0, k_ss: float = 0.0, kin_sum0: float = math.nan,
        t_run: float = math.nan, loaded: bool = False, off_l: float = 0.0, taken: float = 0.0,
    ) -> None:
        self.vx = vx  #: speed [m/s]: the estimate's speed
        self.gam = gam  #: g sin(grade) [m/s^2], uphill positive: the chassis row takes it
        self.p_vv = p_vv  #: covariance of (vx, gam, off): [m^2/s^2]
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
        #: the accelerometer's offset less the configured one, times ``1 / (1 + pitch_gain)``
        #: [m/s^2]; beyond ``+-offset_sigma`` the chassis row takes the excess as grade
        self.off = off
        self.p_vb = p_vb  #: [m^2/s^3]
        self.p_gb = p_gb  #: [m^2/s^4]
        self.p_bb = p_bb  #: [m^2/s^4]
        self.t0 = t0  #: the filter's start [s]
        #: the front axle's share of the measured loads [-] and ``ax`` [m/s^2] at the speed
        #: references (low-passed; NaN: none yet): what the load transfer is measured from
        self.share_ref = share_ref
        self.ax_ref = ax_ref
        #: the loads contradicted the accelerometer since the last speed reference: no
        #: friction ceiling (:func:`_contradicted`)
        self.doubt = doubt
        #: this sample's free-rolling reference less the filter's predicted speed [m/s] (NaN:
        #: no reference now; taken or refused as lagging) and its predicted 1 sigma [m/s]: what
        #: :func:`check_step` tests the accelerometer with
        self.innov = innov
        self.innov_sd = innov_sd
        #: the loads contradict the accelerometer on this sample (:func:`_contradicted`)
        self.contra = contra
        #: the front load share [-] and ``ax`` [m/s^2] low-passed over the body's pitch mode
        #: (:data:`PITCH_TIME`; NaN: none yet): what the loads' check compares
        self.share_lp = share_lp
        self.ax_lp = ax_lp
        #: how long the grade has been confirmed beyond the band [s], counted up on reference
        #: samples that confirm it, down on the others, within 0 and
        #: ``CONFIRM_TIME + RELEASE_TIME`` (:func:`grade_force`)
        self.confirm = confirm
        #: the time since the last speed reference at this sample [s]
        self.held = held
        #: the kinematics alone (no force balance): speed [m/s] and sum of grade and offset
        #: [m/s^2] from ``ax`` and the speed references, their covariance, and the sum at
        #: ``2 grade_settle`` after the start (NaN: not yet): what confirms a grade
        self.kin_v = kin_v
        self.kin_sum = kin_sum
        self.k_vv = k_vv
        self.k_vs = k_vs
        self.k_ss = k_ss
        self.kin_sum0 = kin_sum0
        #: since when every sample has had a speed reference [s] (NaN: not now)
        self.t_run = t_run
        #: the loads have measured the offset (:func:`_load_offset`; only with a level share)
        self.loaded = loaded
        #: the sensor's offset beyond the configured one as the loads last measured it [m/s^2]
        #: (0: not yet): what the force balance reads the accelerometer with, a constant
        #: between the loads' measurements, as a calibrated offset is
        self.off_l = off_l
        #: the offset [m/s^2] the chassis row takes from ``gam`` and ``off`` (:func:`row_offset`:
        #: before the loads, the start's split by the two hypotheses' posterior), once per step:
        #: what the row's grade (:func:`grade_force`) and the balance's level read (0 at the
        #: start, the split of a zero sum)
        self.taken = taken


def start(a: AidParams, vx: float, t: float) -> AidState:
    """The filter at the first sample: the speed from the wheels; the road taken flat, the sum
    of grade and offset unknown (``grade_prior``) and taken as offset, so that the start's sum
    is offset within its bound ``offset_sigma`` and grade beyond (:func:`aided_step`). With the
    car's level load share (``a.loads``) the road is not taken flat: the grade has its prior
    ``grade_prior`` from the start, the offset its bound, and the loads split the sum
    (:func:`_load_offset`)."""
    p_gg = a.grade_prior * a.grade_prior if a.loads else 0.0
    p_bb = a.offset_sigma * a.offset_sigma if a.loads else a.grade_prior * a.grade_prior
    return AidState(vx, 0.0, a.speed_prior * a.speed_prior, 0.0, p_gg, t, vx, 0.0, math.inf,
                    0.0, 0.0, 0.0, p_bb, t,
                    kin_v=vx, k_vv=a.speed_prior * a.speed_prior,
                    k_ss=a.grade_prior * a.grade_prior)


def speed_rate(m: VehicleParams, a: AidParams, ax: float, gam: float, off: float) -> float:
    """``dvx/dt`` [m/s^2] the accelerometer's reading ``ax`` [m/s^2] says, with the filter's
    grade ``gam`` and offset ``off``: the model of the module docstring solved for it,
    ``(ax - offset) / (1 + pitch_gain) - gam - off``."""
    return (ax - a.offset) * (1.0 / (1.0 + m.pitch_gain)) - gam - off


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
    # predict: vx += h ((ax - offset) c - gam - off); F = [[1, -h, -h], [0, 1, 0], [0, 0, 1]]
    acc = speed_rate(m, a, 0.5 * (ax + ax_prev), s.gam, s.off)
    v = s.vx + h * acc
    v_kin = s.v_kin + h * acc
    gam, off = s.gam, s.off
    # the kinematics alone, (speed, sum): the same prediction without the split
    kin_v = s.kin_v + h * (acc + gam + off - s.kin_sum)
    k_vv = s.k_vv - 2.0 * h * s.k_vs + h * h * s.k_ss + math.pow(a.accel_noise * c * h, 2.0)
    k_vs = s.k_vs - h * s.k_ss
    psg, psb = s.p_vg + s.p_vb, s.p_gb + s.p_bb  # (vx's and off's covariances with gam + off)
    pvv = (s.p_vv - 2.0 * h * psg + h * h * (s.p_gg + s.p_gb + psb)
           + math.pow(a.accel_noise * c * h, 2.0))
    pvg = s.p_vg - h * (s.p_gg + s.p_gb)
    pvb = s.p_vb - h * psb
    # the grade walks from the start's flat road once the start's sum has settled as offset
    age = t - s.t0
    ramp = age / a.grade_settle if age < a.grade_settle and not a.loads else 1.0
    pgg = s.p_gg + a.grade_rate * a.grade_rate * h * ramp
    pgb = s.p_gb
    pbb = s.p_bb + a.offset_rate * a.offset_rate * h
    k_ss = s.k_ss + (a.grade_rate * a.grade_rate * ramp + a.offset_rate * a.offset_rate) * h
    kin_sum = s.kin_sum
    t_ref = s.t_ref
    share_ref, ax_ref, doubt = s.share_ref, s.ax_ref, s.doubt
    y = math.nan  # a speed measurement, and its variance
    var = 0.0
    innov_ref = math.nan
    innov_sd = 0.0
    fs = _front_share(fz)
    t_run = math.nan
    loaded = s.loaded
    off_l = s.off_l
    if vref == vref:
        sig = a.reference_noise + a.reference_share * (vref if vref >= 0.0 else -vref)
        innov_ref, innov_sd = vref - v, math.sqrt(pvv + sig * sig)
        if _plausible_reference(vref, v, pvv):
            y, var = vref, sig * sig
    elif _standing(wr, v):
        y, var = 0.25 * (wr[0] + wr[1] + wr[2] + wr[3]), STANDSTILL_NOISE * STANDSTILL_NOISE
    if y == y:
        # H = (1, 0, 0): the speed, and through the kinematics the sum gam + off, split
        # between the two by their covariances (the grade walks faster)
        sv = pvv + var
        k1, kg, kb = pvv / sv, pvg / sv, pvb / sv
        innov = y - v
        v += k1 * innov
        gam += kg * innov
        off += kb * innov
        pgg, pgb, pbb = pgg - kg * pvg, pgb - kg * pvb, pbb - kb * pvb
        pvv, pvg, pvb = (1.0 - k1) * pvv, (1.0 - k1) * pvg, (1.0 - k1) * pvb
        sv = k_vv + var
        k1, kg = k_vv / sv, k_vs / sv
        innov = y - kin_v
        kin_v += k1 * innov
        kin_sum += kg * innov
        k_ss -= kg * k_vs
        k_vv, k_vs = (1.0 - k1) * k_vv, (1.0 - k1) * k_vs
        t_ref = t
        v_kin = v
        doubt = False
        if fs == fs:
            share_ref, ax_ref = _follow_loads(share_ref, ax_ref, fs, ax, h, REF_TIME)
        t_run = s.t_run if s.held == 0.0 and s.t_run == s.t_run else t
        if (a.loads and vref == vref and t - t_run >= LOAD_TIME and share_ref == share_ref
                and (ax - ax_ref if ax >= ax_ref else ax_ref - ax) * c < LOAD_STEADY):
            yl, r1, ul = _load_offset(m, a, c, share_ref, ax_ref, v)
            if (ul if ul >= 0.0 else -ul) < LOAD_FORCE and h > 0.0:
                rl = r1 * LOAD_WINDOW / h
                # H = (0, 0, 1): the offset; the speed and the grade through their covariances
                # (the references hold the sum, so what the offset takes the grade gives)
                sv = pbb + rl
                k1, kg, kb = pvb / sv, pgb / sv, pbb / sv
                innov = yl - off
                v += k1 * innov
                gam += kg * innov
                off += kb * innov
                pvv, pvg, pgg = pvv - k1 * pvb, pvg - k1 * pgb, pgg - kg * pgb
                pvb, pgb, pbb = pvb - k1 * pbb, pgb - kg * pbb, pbb - kb * pbb
                if pbb < LOAD_KNOWN * r1:
                    loaded = True
                if loaded:
                    off_l = off / c
    av = v if v >= 0.0 else -v
    share = s.law_share
    cap = s.cap
    # the loads' check runs whatever the ceiling does: its doubt feeds the confidence and the
    # accelerometer's plausibility (:func:`check_step`)
    share_lp, ax_lp = s.share_lp, s.ax_lp
    if fs == fs:
        share_lp, ax_lp = _follow_loads(share_lp, ax_lp, fs, ax, h, PITCH_TIME)
    contra = _contradicted(ax_lp, c, share_lp, share_ref, ax_ref, True)
    # the ceiling's guard takes the sample as it is: a lock is over in a second, the pitch
    # mode's low-pass would let a faulty sensor set a ceiling first; a sound one that trips
    # it (the pitch mode's transients) costs only a ceiling, not the sensor
    doubt = doubt or contra or _contradicted(ax, c, fs, share_ref, ax_ref, False)
    # the offset the chassis row takes (:func:`row_offset`): the posterior's ``erf`` and ``exp``
    # run again only where the step has moved what it is of (the sum, or the offset alone)
    split = a.loads and not s.loaded
    x_tk = s.gam + s.off if split else s.off
    taken = s.taken
    if a.lock_time > 0.0:
        if doubt or share_ref != share_ref:
            cap = math.inf
        elif av > a.min_speed:
            now = a.loads and not loaded
            x = gam + off if now else off
            if x != x_tk or now != split:
                split, x_tk, taken = now, x, row_offset(a, loaded, gam, off)
            cap = _lock(m, a, cap, h, ax, c, taken, v, wr, fz, scale)
    # the offset the balance reads the accelerometer with: the one the loads, or the balance
    # itself while coasting, last measured (0 without the loads: the filter's offset may then
    # be grade, the start's sum), held between their measurements: a moving one would put the
    # offset into the balance's residual, which it does not model there. While coasting
    # (:func:`_coasting`) the row takes the filter's own offset and measures it
    # (:func:`_balance`; docs/design.md s.7, "The force balance's offset")
    if av > a.min_speed:
        total, dtotal, spread, top = _law(m, v, wr, fz, scale, cap)
        if top < a.max_slip:
            coast = a.loads and _coasting(m, a, share_lp, vref, wr, fz, scale, cap)
            r = m.mass * ((ax - a.offset) * c - (off if coast else off_l * c)) + (
                m.drag_k * v * av - total)
            hb = -m.mass if coast else 0.0  # d r / d off
            hv = 2.0 * m.drag_k * av - dtotal  # d r / d vx (the grade does not enter)
            noise = m.mass * a.accel_noise
            rv = noise * noise + math.pow(a.law_error * spread + a.force_noise, 2.0)
            v, gam, off, pvv, pvg, pvb, pgg, pgb, pbb = _balance(
                r, hv, hb, rv, t_ref == t, v, gam, off, pvv, pvg, pvb, pgg, pgb, pbb)
            if coast:
                off_l = off / c
            # the evidence rises with the witness and holds until the next reference: the
            # tyre that missed the total at the brake's onset, while the integrated speed was
            # still good, is no better later in the stop, when the speed's drift hides it
            w = _witness(m, a, ax - off_l, c, v_kin, wr, fz, scale, t - t_ref,
                         pgg + 2.0 * pgb + pbb, cap)
            if t_ref == t:
                share += h / (WITNESS_TIME + h) * (w - share)
            elif w > share:
                share += h / (WITNESS_HOLD + h) * (w - share)
    gam = -GAM_MAX if gam < -GAM_MAX else GAM_MAX if gam > GAM_MAX else gam
    now = a.loads and not loaded
    x = gam + off if now else off
    if x != x_tk or now != split:
        taken = row_offset(a, loaded, gam, off)
    kin_sum0 = s.kin_sum0
    if kin_sum0 != kin_sum0 and age >= 2.0 * a.grade_settle:
        kin_sum0 = kin_sum
    confirm = _confirm(a, s.confirm, h, t_ref == t, gam, kin_sum - kin_sum0)
    return AidState(v, gam, pvv, pvg, pgg, t_ref, v_kin, share, cap, off, pvb, pgb, pbb, s.t0,
                    share_ref, ax_ref, doubt, innov_ref, innov_sd, contra, share_lp, ax_lp,
                    confirm, t - t_ref, kin_v, kin_sum, k_vv, k_vs, k_ss, kin_sum0, t_run,
                    loaded, off_l, taken)


def _balance(
    r: float, hv: float, hb: float, rv: float, ref: bool, v: float, gam: float, off: float,
    pvv: float, pvg: float, pvb: float, pgg: float, pgb: float, pbb: float,
) -> tuple[float, float, float, float, float, float, float, float, float]:
    """The force balance's update (project; docs/design.md s.7, "The force balance's offset"):
    residual ``r`` [N], its derivatives ``hv`` in the speed [N s/m] and ``hb`` in the offset
    [N s^2/m] (0: the row reads the accelerometer with a constant offset), variance ``rv``
    [N^2]; ``ref``: a speed reference on this sample. Returns the speed, the grade, the offset
    and the covariances ``pvv, pvg, pvb, pgg, pgb, pbb``."""
    phv = pvv * hv + pvb * hb
    sv = hv * phv + hb * (pvb * hv + pbb * hb) + rv
    kv = phv / sv
    kg = (pvg * hv + pgb * hb) / sv if ref else 0.0
    kb = (pvb * hv + pbb * hb) / sv if ref else 0.0
    v -= kv * r
    gam -= kg * r
    off -= kb * r
    # A = I - K H with K = (kv, kg, kb), H = (hv, 0, hb); P = A P A' + K rv K'
    a11, a13, a21, a23, a31, a33 = (
        1.0 - kv * hv, -kv * hb, -kg * hv, -kg * hb, -kb * hv, 1.0 - kb * hb)
    r1v, r1g, r1b = a11 * pvv + a13 * pvb, a11 * pvg + a13 * pgb, a11 * pvb + a13 * pbb
    r2v, r2g, r2b = a21 * pvv + pvg + a23 * pvb, a21 * pvg + pgg + a23 * pgb, (
        a21 * pvb + pgb + a23 * pbb)
    r3v, r3b = a31 * pvv + a33 * pvb, a31 * pvb + a33 * pbb
    return (
        v, gam, off,
        a11 * r1v + a13 * r1b + kv * kv * rv,
        a21 * r1v + r1g + a23 * r1b + kv * kg * rv,
        a31 * r1v + a33 * r1b + kv * kb * rv,
        a21 * r2v + r2g + a23 * r2b + kg * kg * rv,
        a31 * r2v + a33 * r2b + kg * kb * rv,
        a31 * r3v + a33 * r3b + kb * kb * rv,
    )


def _coasting(
    m: VehicleParams, a: AidParams, share: float, vref: float, wr: Floats, fz: Floats,
    scale: Floats, cap: float,
) -> bool:
    """The balance may read the accelerometer's offset (project; docs/design.md s.7, "The
    force balance's offset"): the tyres' total force the loads read (:func:`_load_offset`,
    from the front load share ``share`` low-passed over the pitch mode; NaN: none) is within
    :data:`LOAD_FORCE` of zero, where the law's forces are the free-rolling wheels' rolling
    resistance and spin, known to a few tens of N; and, with a speed reference ``vref`` [m/s]
    (NaN: none), the law's total there is within :data:`LAW_AGREE` ``LOAD_FORCE`` of that
    force: a law that misses a coasting car's force by more (a wrong rolling radius, 3400 N on
    worn front radius) says nothing of the offset; nor does one whose friction scale ``scale``
    has moved below :data:`LAW_SCALE` on either axle (bent to take another error: worn front
    radius's front scale falls to 0.17 with the friction scale on)."""
    if share != share or scale[0] < LAW_SCALE or scale[1] < LAW_SCALE:
        return False
    lim = LOAD_FORCE * m.mass
    u = m.mass * G * (a.static_share - share) / a.transfer
    if (u if u >= 0.0 else -u) >= lim:
        return False
    if vref != vref:
        return True
    d = _law(m, vref, wr, fz, scale, cap)[0] - u
    return (d if d >= 0.0 else -d) < LAW_AGREE * lim


def _load_offset(
    m: VehicleParams, a: AidParams, c: float, share: float, ax_: float, v: float
) -> tuple[float, float, float]:
    """The accelerometer's offset ``off`` [m/s^2] the loads measure, its variance [m^2/s^4]
    and the tyres' total force over the mass they read [m/s^2] (project; docs/design.md s.7,
    "The loads' offset").

    The tyres' forces act at the ground, the CG ``transfer`` x the wheelbase above it, so the
    front axle's share of the loads moves from the level road's ``static_share`` by
    ``-transfer sum Fx / (M g)`` (quasi-static; a grade acts the same way through the force
    that holds the car on it). With the share ``share`` and the reading ``ax_`` low-passed
    together at the speed references, ``sum Fx / M = g (static_share - share) / transfer``,
    the specific force ``f = sum Fx / M - F_aero(v) / M``, and ``off = (ax_ - offset) c - f``:
    neither the grade nor ``dvx/dt`` enters, and no offset: the loads read the tyres' force,
    not the sensor. Its error: the level share's sigma and :data:`LOAD_NOISE` over
    ``transfer``, and the ratio's sigma times the force."""
    u = G * (a.static_share - share) / a.transfer
    y = (ax_ - a.offset) * c - u + m.drag_k * v * (v if v >= 0.0 else -v) / m.mass
    gt = G / a.transfer
    du = u * a.transfer_sigma / a.transfer
    r = gt * gt * (a.static_share_sigma * a.static_share_sigma + LOAD_NOISE * LOAD_NOISE)
    return y, r + du * du, u


def _confirm(a: AidParams, confirm: float, h: float, ref: bool, gam: float, moved: float
             ) -> float:
    """The grade's confirmation [s] after a step of ``h`` [s] (project; :func:`grade_force`).

    Observability condition: with a speed reference (``ref``), the filter's grade ``gam`` and
    the kinematics' own change of the sum since the start ``moved`` (NaN: not yet) [m/s^2]
    both beyond :data:`CONFIRM_LEVEL` ``grade_band``, with the same sign: the count rises. On
    a flat road the sum leaves that level only in the pitch transients, for at most 0.6 s, so
    past :data:`CONFIRM_TIME` it is a grade. On a reference sample that does not confirm it
    the count falls, so the band comes back; without a reference (braking) it holds, as the
    grade does."""
    if not ref:
        return confirm
    lev = CONFIRM_LEVEL * a.grade_band
    yes = (gam > lev and moved > lev) or (gam < -lev and moved < -lev)
    confirm += h if yes else -h
    top = CONFIRM_TIME + RELEASE_TIME
    return 0.0 if confirm < 0.0 else top if confirm > top else confirm


def _lock(
    m: VehicleParams, a: AidParams, cap: float, h: float, ax: float, c: float, off: float,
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
    release would). ``F = M ((ax - offset) c - off) + F_aero``, ``off`` the part of the
    filter's ``gam + off`` the chassis row does not take as grade (:func:`row_offset`): the
    offset's error would otherwise be half of an icy road's force. The ceiling follows it with
    ``lock_time`` and holds otherwise; it is dropped (inf) when the measured mean friction
    passes :data:`LOCK_RELEASE` times the ceiling plus the accelerometer's noise and offset
    uncertainty in friction (grip is back).

    The low measured force must be the accelerometer's truth, not its fault: the caller learns
    no ceiling, and drops one, while the loads contradict it (:func:`_contradicted`).
    """
    inv, _ = slip_scale(v, m.v_floor)
    load = fz[0] + fz[1] + fz[2] + fz[3]
    if load <= 0.0:
        return cap
    f = m.mass * ((ax - a.offset) * c - off) + m.drag_k * v * (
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


def _contradicted(
    ax: float, c: float, fs: float, share_ref: float, ax_ref: float, signed: bool
) -> bool:
    """The loads prove the accelerometer wrong (stuck, dead, off; project). Braking moves load
    to the front axle in proportion to the specific force, at most :data:`TRANSFER_MAX` of the
    total load per g, so the front share's move since the speed references (``share_ref``,
    where ``ax`` read ``ax_ref`` [m/s^2]) proves at least ``G |move| / TRANSFER_MAX`` of change
    in specific force; past the accelerometer's own change by :data:`TRANSFER_MARGIN`, the
    accelerometer is contradicted. ``signed``: the change must also be in the direction the
    loads prove (opposite to the share's move: braking moves load forward), which catches a
    reversed sign; the plausibility check (:func:`check_step`) takes it so, over the pitch mode
    (:data:`PITCH_TIME`), the ceiling's guard by magnitude on each sample. Without a reference
    yet (NaN) nothing is proved. The caller holds the ceiling's doubt until the next speed
    reference: after a lock a dead sensor's speed stays high, every wheel seems to slide at no
    load transfer, and only a reference ends it."""
    if fs != fs or share_ref != share_ref:
        return False
    moved = G * (fs - share_ref) / TRANSFER_MAX
    seen = (ax - ax_ref) * c
    if not signed:
        return (moved if moved >= 0.0 else -moved) - (seen if seen >= 0.0 else -seen) > (
            TRANSFER_MARGIN)
    # (the loads' move is the specific force's, opposite in sign: braking moves load forward)
    if moved > TRANSFER_MARGIN:
        return seen > -(moved - TRANSFER_MARGIN)
    if moved < -TRANSFER_MARGIN:
        return seen < -(moved + TRANSFER_MARGIN)
    return False


def _follow_loads(
    share: float, ax_: float, fs: float, ax: float, h: float, tau: float
) -> tuple[float, float]:
    """The front load share ``share`` [-] and the accelerometer's ``ax_`` [m/s^2] beside it,
    low-passed together with time constant ``tau`` [s] towards this sample's ``fs`` and ``ax``
    over ``h`` [s]; from the sample itself while they have none (NaN)."""
    if share != share:
        return fs, ax
    k = h / (tau + h)
    return share + k * (fs - share), ax_ + k * (ax - ax_)


def _front_share(fz: Floats) -> float:
    """The front axle's share of the measured loads [-] (NaN: no load)."""
    load = fz[0] + fz[1] + fz[2] + fz[3]
    return (fz[0] + fz[1]) / load if load > 0.0 else math.nan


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


def grade_force(a: AidParams, s: AidState) -> float:
    """The grade term [m/s^2] the chassis row takes: the filter's ``gam`` less a band towards
    0, plus what the offset ``off`` has beyond the offset taken (:func:`offset_taken`: within
    its bound ``offset_sigma``, the sensor's spec, on a flat road; a sum well beyond it is a
    grade, from the start's road taken flat, and the offset its prior share of it).

    The band is ``grade_band`` (on a flat road the sum still wanders by some 0.05 m/s^2: pitch
    transients, the law's error), released once the grade is confirmed (:func:`_confirm`: a
    sustained grade is not the wander); none for the loads' grade (:func:`_load_grade`) while
    the kinematics have not confirmed a change. A confirmed grade held without a speed reference
    (braking) is taken less its own random walk since the last one, ``grade_rate
    sqrt(held)``: only beyond what it may have changed by since it was last seen (a road's
    grade ends somewhere; the road taken flat where unseen, as at the start). An unconfirmed
    one keeps the band.

    With the car's level load share (``a.loads``) the start's split is the priors' until the
    loads have measured the offset (:func:`_load_offset`): until then the chassis row splits
    the sum by the two hypotheses' posterior, as without the level share (:func:`offset_taken`),
    not at the bound's extreme."""
    gam = s.gam
    if a.loads and not s.loaded:
        return gam + s.off - s.taken
    band = a.grade_band
    if s.confirm > CONFIRM_TIME:
        band *= 1.0 - (s.confirm - CONFIRM_TIME) / RELEASE_TIME
        if s.held > 0.0:
            band += a.grade_rate * math.sqrt(s.held)
    elif _load_grade(a, s):
        band = 0.0
    return gam - _bounded(gam, band) + s.off - s.taken


def row_offset(a: AidParams, loaded: bool, gam: float, off: float) -> float:
    """The accelerometer's offset [m/s^2] the chassis row and the friction ceiling take from the
    filter's grade ``gam`` and offset ``off`` (project): :func:`offset_taken` of ``off``; with
    the car's level load share before the loads have measured the offset (``loaded`` false)
    the split of the sum ``gam + off`` by the two hypotheses' posterior (:func:`grade_force`).
    The ceiling (:func:`_lock`) reads the tyres' force as ``M ((ax - offset) c - off)``, the
    force the row's own grade needs for the sensor's reading: with another offset than the
    row's, a ceiling on an icy road would not be the friction the row's forces explain."""
    if a.loads and not loaded:
        return _split_offset(a, gam + off)
    return offset_taken(a, off)


def flat_posterior(a: AidParams, x: float) -> float:
    """Without the car's level load share (or with it, before the loads have measured the
    offset: :func:`grade_force`): the probability [-] that ``x`` [m/s^2], the start's sum of
    grade and offset (the filter's offset, or with the share the sum), is a flat road's (project;
    docs/design.md s.7, "The start's split without the level share").

    Two hypotheses, ``flat_prior`` for the first (``observer.flat_prior``): the flat road, the
    offset uniform within
    its bound ``b = offset_sigma`` (the sensor's spec) plus the sum's wander ``w = grade_band``;
    or a grade, the sum normal with the start's prior ``grade_prior`` (grade and offset
    together) and the same wander."""
    b, w = a.offset_sigma, a.grade_band
    r = math.sqrt(2.0) * w
    flat = 0.25 * (math.erf((x + b) / r) - math.erf((x - b) / r)) / b
    sd = math.sqrt(a.grade_prior * a.grade_prior + w * w)
    graded = math.exp(-0.5 * x * x / (sd * sd)) / (math.sqrt(2.0 * math.pi) * sd)
    p0 = a.flat_prior * flat
    den = p0 + (1.0 - a.flat_prior) * graded
    return p0 / den if den > 0.0 else 0.0


def offset_taken(a: AidParams, x: float) -> float:
    """The accelerometer's offset [m/s^2] the chassis row, the friction ceiling and the brake
    balance's level take from the filter's offset ``x`` (project): with the car's level load
    share ``x`` within its bound ``offset_sigma`` (the loads split the sum). Without it ``x`` is
    the start's sum of grade and offset (the road taken flat at the start), split by the two
    hypotheses' posterior (:func:`flat_posterior`): on the flat road ``x`` within the bound (the
    rule before); on a grade the offset's posterior mean, ``x b^2 / 3`` over the sum's
    variance (the uniform offset's variance, ``b^2 / 3``, of the prior's ``grade_prior^2``):
    ~0, so a sum well beyond the bound is grade but for the prior's share, not grade but for
    the bound's extreme, whichever sign the true offset has (docs/design.md s.7)."""
    if a.loads:
        return _bounded(x, a.offset_sigma)
    return _split_offset(a, x)


def _split_offset(a: AidParams, x: float) -> float:
    """:func:`offset_taken`'s split of the start's sum ``x`` [m/s^2] by the two hypotheses'
    posterior, without the loads' measurement (also with the level share until the loads have
    measured the offset, :func:`grade_force`)."""
    b = a.offset_sigma
    if b <= 0.0:
        return _bounded(x, b)
    q = flat_posterior(a, x)
    w = a.grade_band
    k = b * b / 3.0 / (a.grade_prior * a.grade_prior + w * w)
    return q * _bounded(x, b) + (1.0 - q) * k * x


def grade_settling(a: AidParams, s: AidState, gam: float) -> bool:
    """The chassis row takes a grade ``gam`` [m/s^2] (:func:`grade_force`) beyond the flat
    road's wander ``grade_band`` while the kinematics' sum of grade and offset is still being
    learnt (its 1 sigma beyond :data:`CONFIRM_LEVEL` ``grade_band``) or, with the car's level
    load share, before the loads have measured the offset (for at most ``LOAD_TIME + 2
    LOAD_WINDOW`` after the filter's start: in traction they never do): the start on a grade
    (project; docs/design.md s.7, "The loop's bias while the grade is learnt").

    The drivetrain loop's bias is the driven axle's force the chassis row misses, which on a
    coasting car is the law's error *or* a grade the row does not take yet: the two are one
    force. While this holds the row's grade is still moving towards the sum's, and what the
    bias took of it is wrong once it has: the bias and its rate hold (the loop's speed
    correction still runs) instead of integrating the grade's arrival and unwinding it."""
    if -a.grade_band <= gam <= a.grade_band:
        return False
    if a.loads and not s.loaded and s.t_ref - s.t0 < LOAD_TIME + 2.0 * LOAD_WINDOW:
        return True
    lev = CONFIRM_LEVEL * a.grade_band
    return s.k_ss > lev * lev


def sum_at_prior(a: AidParams, s: AidState) -> bool:
    """The kinematics' sum of grade and offset still at its prior: its 1 sigma beyond
    :data:`PRIOR_LEVEL` ``grade_prior`` (project; docs/design.md s.7, "The loop's bias while the
    grade is learnt").

    In the first references of a start the sum has not yet moved from its prior's zero, so
    the grade the chassis row takes is ~0 (within ``grade_band`` or the offset's bound) even on
    a steep grade: :func:`grade_settling` does not see one, and the drivetrain loop's bias
    would take the whole grade as a braking force of the driven axle in those few samples
    (-500 N, 75 N m on each front wheel, on the 8 % uphill stop of seed 8), then hold it while
    the grade arrives. While this holds the loop's speed correction runs alone."""
    lev = PRIOR_LEVEL * a.grade_prior
    return s.k_ss > lev * lev


def _load_grade(a: AidParams, s: AidState) -> bool:
    """The grade is the loads' (:func:`_load_offset`): measured beyond twice ``grade_band`` and
    its own 2 sigma with the offset split off by the loads. It needs no change since the start
    to be told from the flat road's wander, and was not seen to change: the chassis row takes
    it whole, held through a braking as a grade from a calibrated offset is."""
    if not s.loaded:
        return False
    lev = CONFIRM_LEVEL * a.grade_band + 2.0 * math.sqrt(s.p_gg)
    return s.gam > lev or s.gam < -lev


def _bounded(x: float, band: float) -> float:
    """``x`` within ``+-band``."""
    return -band if x < -band else band if x > band else x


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


@final
class AxCheck:
    """The accelerometer's plausibility against the wheels (project; :func:`check_step`). Not
    changed once built: a plain class, native when compiled (:mod:`.hold` says why)."""

    def __init__(
        self, fault: bool = False, t_bad: float = math.inf, t_ok: float = math.inf,
        shadow: AidState | None = None, gam0: float = 0.0, off0: float = 0.0,
        t_ref0: float = math.inf, sum_lp: float = math.nan,
    ) -> None:
        #: the accelerometer is found faulty (latched): the observer runs as without it
        self.fault = fault
        #: since when the free-rolling references have missed the filter's speed beyond the
        #: bound without a break [s] (inf: they do not)
        self.t_bad = t_bad
        #: while faulty: since when every sample has had a consistent reference [s] (inf: not)
        self.t_ok = t_ok
        #: while faulty: the filter, stepped as before but unused, re-anchored to the chassis
        #: row's speed at each new contradiction: what the references are checked against
        self.shadow = shadow
        #: the filter's grade and offset [m/s^2] before the fault: the shadow's at each anchor
        self.gam0 = gam0
        self.off0 = off0
        #: since when every sample has had a free-rolling reference [s] (inf: not now)
        self.t_ref0 = t_ref0
        #: the filter's sum of grade and offset, low-passed over :data:`SUM_TIME` while the
        #: references have lasted :data:`SPIN_TIME`, held otherwise [m/s^2] (NaN: not yet)
        self.sum_lp = sum_lp


#: The accelerometer is sound (the check's start).
CHECK_OK: Final = AxCheck()


def check_step(
    a: AidParams, c: AxCheck, prev: AidState, new: AidState, t: float, h: float, vx: float
) -> AxCheck:
    """The accelerometer's plausibility after the filter's step from ``prev`` to ``new`` over
    ``h`` to ``t`` [s] (project; docs/design.md s.7, "The accelerometer's plausibility");
    ``vx`` [m/s] the chassis row's speed (the speed without the accelerometer).

    Three tests, any one proves a fault: the loads (:func:`_contradicted`, on this sample); the
    free-rolling reference, whose miss of the filter's predicted speed ``new.innov`` passes
    :data:`REF_SIGMAS` times its predicted sigma (the accelerometer's stated noise, the offset's
    and grade's walks: the filter's covariance) plus :data:`REF_FLOOR` on every sample for
    :data:`REF_BAD_TIME` (wheels behind the filter only after :data:`SPIN_TIME` of references);
    and the filter's sum of grade and offset leaving its low-pass by more than
    :data:`SUM_STEP` once the references have lasted :data:`SPIN_TIME` (a step of the offset
    the filter would otherwise take as grade). Then the fault is latched: the caller runs as
    without the accelerometer, and the filter goes on, unused, re-anchored to ``vx`` with the
    grade and offset it had before at each new contradiction. It is released once every
    sample for
    :data:`CLEAR_TIME` has had a consistent reference."""
    innov = new.innov
    ref = innov == innov
    t_ref0 = (c.t_ref0 if c.t_ref0 < t else t) if ref else math.inf
    # the wheels ahead of the filter's speed (+) or behind it (-), beyond the bound
    ahead = innov if new.vx >= 0.0 else -innov
    bound = REF_SIGMAS * new.innov_sd + REF_FLOOR
    bad = ref and (ahead > bound or (ahead < -bound and t - t_ref0 >= SPIN_TIME))
    t_bad = (c.t_bad if c.t_bad < t else t) if bad else math.inf
    # the sum of grade and offset against its low-pass, which moves and is tested only while
    # the references have lasted SPIN_TIME, and once the start's sum has settled
    total = new.gam + new.off
    sum_lp = c.sum_lp
    jump = 0.0
    if ref and t - t_ref0 >= SPIN_TIME and t - new.t0 >= 2.0 * a.grade_settle:
        jump = total - sum_lp if sum_lp == sum_lp else 0.0
        sum_lp = total if sum_lp != sum_lp else sum_lp + h / (SUM_TIME + h) * (total - sum_lp)
    if (new.contra or t - t_bad >= REF_BAD_TIME
            or (jump if jump >= 0.0 else -jump) > SUM_STEP):
        gam0, off0 = (c.gam0, c.off0) if c.fault else (prev.gam, prev.off)
        shadow = AidState(
            vx, gam0, new.p_vv, new.p_vg, new.p_gg, t, vx, 0.0, math.inf, off0,
            new.p_vb, new.p_gb, new.p_bb, new.t0, new.share_ref, new.ax_ref, True,
            kin_v=vx, kin_sum=new.kin_sum, k_vv=new.k_vv, k_vs=new.k_vs, k_ss=new.k_ss,
            kin_sum0=new.kin_sum0, loaded=new.loaded, off_l=new.off_l,
            taken=row_offset(a, new.loaded, gam0, off0),
        )
        return AxCheck(True, math.inf, math.inf, shadow, gam0, off0, t_ref0, sum_lp)
    if not c.fault:
        return AxCheck(False, t_bad, math.inf, None, 0.0, 0.0, t_ref0, sum_lp)
    t_ok = (c.t_ok if c.t_ok < t else t) if ref and not bad else math.inf
    if t - t_ok >= CLEAR_TIME:
        return AxCheck(False, math.inf, math.inf, None, 0.0, 0.0, t_ref0, sum_lp)
    return AxCheck(True, t_bad, t_ok, new, c.gam0, c.off0, t_ref0, sum_lp)
