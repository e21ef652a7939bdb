"""How far to trust an estimate (project): a torque uncertainty per axle and a mismatch flag.

Not in the seed. One wheel's torque is ``T = Iw domega/dt + Rl Fx + M_rr``; its error comes
from these sources, taken as independent (docs/design.md s.7):

* **noise** of the estimate itself (the wheel-speed noise through the high gain): the running
  RMS of the raw torque about its own low-pass, per axle; where the braking split has a term
  of its own (the accelerometer's witness, or the car's brake balance), about that low-pass
  plus its lag behind a ramp (``NOISE_TIME`` times its low-passed rate), which is the ramp's
  and not noise (where nothing sees the split the raw measure stays: docs/design.md s.7,
  "Sigma with a margin");
* **the tyre law**, ``Rl |Fx| s_law`` with ``s_law`` the law's relative error: ``law_error``
  (a calibrated law away from its fitted slips), plus the evidence that the law is off where it
  cannot be adapted: the share of the driven axle's force the loop's bias still explains
  (without the accelerometer, the part of it an unseen grade explains against the law's own
  error at that force: :func:`_grade_weight`; between references against the larger of the
  law's force now and at the last reference, which the bias was seen against: at a brake
  onset the law's force passes 0 while the bias decays), with
  the accelerometer the share of the law's forces it contradicts at the speed integrated from
  it alone (:func:`.aided._witness`: in braking, where nothing else says which axle is off;
  with the car's brake balance known and its condition holding, :mod:`.balance`, the torques'
  front share off the balance and the balance's own uncertainty instead, since it says). The
  witness's miss, all on one axle's law, is not all that axle's torque error: the kinematics
  move the speed until the law's total is the measured one, which leaves on each axle the
  other axle's ``dF/dvx`` share of it (the larger of the two taken).
  Not the driven axle's adapted scale on the undriven axle: worn driven tyres (the undriven
  axle right) and a wet road (off too) move it alike, so it says nothing of that axle;
* **the grade** the chassis row may get wrong, ``Rl M sigma_g / 4``: with the accelerometer the
  filter's own grade uncertainty plus what its offset leaves (``offset_sigma``), and the part
  of the kinematics' sum of grade and offset the row does not take (:func:`.aided.grade_force`:
  an offset or a grade, half of it 1 sigma, spread by ``dF/dvx``; where the sum is beyond the
  offset's bound, which proves the road not flat, half the bound more: the sensor's offset is
  then anywhere within it, and the row's grade up to twice the bound off, :func:`_split_proven`);
  with the car's level load share (``observer.static_load``) the loads split the sum: once they
  have measured the offset (``loaded``) the filter's grade variance alone, its offset's variance
  not below the level share's own error (``G sigma / transfer``: a bias, which no window of
  references averages away), and the untaken part less the offset the loads measured (an
  offset, not a grade); before, the row takes the sum split as without the level share
  (:func:`.aided.offset_taken`'s posterior), not the filter's grade: the sum's own variance,
  the split the untaken part's
  (docs/design.md s.7, "The grade the loads measured, and the loop's own lag");
  without it,
  ``grade_error`` once the last speed reference is older than ``reference_age`` (the loop's
  bias holds the grade only while it has one); without it and with the brake balance, the
  grade's change since that reference over the distance driven (:data:`GRADE_CHANGE`, up to
  ``grade_error``), spread over the wheels by their ``dF/dvx`` as the kinematics spread a
  missed total;
* **the bias held** without the accelerometer: the loop's bias at the last speed reference
  [N] (up to :data:`HELD_GRADE` of the car's weight) is an unseen grade or the driven axle's
  law error, not told apart; the bias decays in the braking, its cause does not, and the
  kinematics put a grade's force on the axles as they brake: each wheel takes
  ``Rl |B_ref| |Fx| / sum|Fx|``, ramped in over ``reference_age`` like the grade term, or
  faster: what the loop's bias has let go of it is on the axles at once. (The
  wheel loads tell the tyres' total force, but only against the static front share: docs/design.md
  s.7, "Without the accelerometer: the bias held, and what the loads cannot tell".)
* **lag** of the high-gain observer behind a changing torque, ``|dT/dt| 2 / theta``, with the
  published torque's rate (the raw torque's change from step to step is mostly the wheel-speed
  noise, ``theta h ~ 1``, which the noise term counts already); where the split is seen, plus
  the output smoother's (its time constant times the rate, up to its band), and the rate is
  the low-passed one plus the step's part beyond the noise's own rate, ``sqrt(ms) / tau``
  (at low speed, ~1 tooth per sample, the smoother's step is mostly the noise); without the
  accelerometer, for :data:`ONSET_TIME` after the brake comes on, the undriven axle's rate is
  at least the driven axle's (times :data:`ONSET_SHARE` for an undriven rear): the pedal acts
  on both, and a slow ramp reaches the undriven estimate late; on the driven wheels, the
  drivetrain loop's own lag: its bias's rate state over its natural frequency
  ``speed_feedback``, per driven wheel (``Rl |dB/dt| / (wn n_driven)``: while the bias still
  moves towards the driven axle's force, a start on worn tyres, the torques are behind it; ~0
  once the loop has settled);
* **the driven law's scale error** on the undriven axle in braking, without the accelerometer:
  the slope of the loop's bias against the driven axle's force while the loop ran
  (:func:`_slope`), times the driven axle's force, spread as the held bias
  (``Rl slope |F_driven| |Fx| / sum|Fx|``): the kinematics split a driven law that over-reads
  between the axles (the undriven one taken right, the worst case for the split).

Without the accelerometer, while the brake balance's condition holds (:mod:`.balance`), the
kinematics hold the braking total and the balance its split: the law term (its own error, the
bias share) and the driven law's slope on the undriven axle stood for the split and give way
to the balance's term, ``R0 sum|Fx| sqrt(split^2 + sigma^2) / 2`` per wheel; the held bias
keeps only the share an unseen grade explains (its law part is split right); the grade, the
noise and the lag stay (docs/design.md s.7, "The brake balance without the accelerometer").

An undriven axle that rolls free (brake off for ``free_delay``, no drive) has a known torque,
~0: its sigma is the published torques' own RMS about 0 (taken at once when it grows, let go
with :data:`NOISE_TIME`), which is their error, not the terms above (the loop's reference, it
takes no grade or law error: the loop's bias carries those to the driven axle).

The flag ``mismatch`` says the tyre law disagrees with the car: the driven axle's scale has
moved more than ``mismatch_share`` from 1, the bias carries more than that share of the
driven axle's force, the accelerometer contradicts more than that share of the forces, or a
wheel lock has put a ceiling on the friction (:func:`.aided._lock`; the law's share then
takes the ceiling's own uncertainty).
"""

from __future__ import annotations

import math
from typing import Final, final

from ..model import G
from .aided import AidState, offset_taken
from .params import Floats, Params, Vec4
from .state import State

#: The terms of the variance, in the order :func:`confidence` appends them to ``parts``:
#: ``free`` is a free-rolling undriven axle's published mean square (then the others are 0).
PARTS: Final = ("noise", "law", "grade", "lag", "witness", "held", "split", "free", "floor")
#: Time constant [s] of the low-pass the noise is measured about, and of its mean square.
NOISE_TIME: Final = 0.05
RMS_TIME: Final = 0.5
#: Without the accelerometer, the loop's bias held into the braking is taken up to this many
#: g of grade [-] (a 10 % road): beyond it, the bias is the driven axle's law (a radius error:
#: 0.25 g of phantom traction), which the speed absorbs in braking.
HELD_GRADE: Final = 0.1
#: Without the accelerometer: the time constant [s] over which the loop's bias is regressed on
#: the driven axle's total force while the loop runs (its slope is the law's scale error).
SLOPE_TIME: Final = 5.0
#: At a brake onset, for this long [s] after the brake comes on, the undriven axle's lag term
#: takes the driven axle's published rate too, times :data:`ONSET_SHARE` for an undriven rear.
ONSET_TIME: Final = 0.2
#: The undriven rear's brake torque per wheel against the driven front's, at most [-]: a rear
#: brake carries less than the front's (the simulated car's capacities: 1188 / 2790 N m).
ONSET_SHARE: Final = 0.5
#: Without the accelerometer, the driven law's relative force error in traction, 1 sigma [-]:
#: the prior that, with the grade's ``grade_error``, says how much of the loop's bias is an
#: unseen grade (:func:`_grade_weight`). A law calibrated in braking, or tyres worn or wet
#: since: the seed's worn fronts are 30 % off, a wet road under the dry law 12-14 %, the
#: calibrated law in first gear's traction 18 % (docs/design.md s.7).
TRACTION_PRIOR: Final = 0.2
#: Without the accelerometer, with the brake balance: how fast a road's grade may change with the
#: distance driven [1/m], 1 sigma: 1 % per 20 m, a vertical curve of a road built for ~70 km/h.
#: The loop's bias holds the grade seen at the last speed reference; the grade term is then the
#: change since, ``G GRADE_CHANGE d`` over the distance ``d`` since it, up to ``grade_error``.
GRADE_CHANGE: Final = 0.0005


@final
class ConfState:
    """The running values the uncertainty needs, per wheel (order FL, FR, RL, RR). Not changed
    once built: a plain class (native when compiled), not a NamedTuple, as one is built every
    step (:mod:`.hold` says why)."""

    def __init__(
        self, t: float, low: Floats, ms: tuple[float, float], last: Floats,
        free_ms: tuple[float, float] = (0.0, 0.0), held: float = 0.0,
        fit: Floats = (0.0, 0.0, 0.0, 0.0, 0.0), weight: float = 1.0,
        ref_force: float = 0.0, rate: Floats = (0.0, 0.0, 0.0, 0.0), dist: float = 0.0,
    ) -> None:
        self.t = t
        self.low = low  #: low-passed raw torque [N m]
        self.ms = ms  #: mean square of raw - low, per axle [N^2 m^2]
        self.last = last  #: the previous published torque [N m]
        #: per axle, the variance [N^2 m^2] of a free-rolling undriven axle's torques: their
        #: published values' mean square about the known 0; else the axle's whole variance
        self.free_ms = free_ms
        #: without the accelerometer: the loop's bias [N] at the last speed reference, held
        #: until the next (a grade or the driven axle's law error, not told apart)
        self.held = held
        #: without the accelerometer: the loop's bias against the driven axle's total force
        #: (law plus bias) while the loop runs, exponentially weighted over :data:`SLOPE_TIME`:
        #: the weight, and the weighted sums of the force, the bias, the force squared and the
        #: force times the bias (:func:`_slope`)
        self.fit = fit
        #: without the accelerometer: the share [-] of the loop's bias an unseen grade
        #: explains (:func:`_grade_weight`), at the last speed reference, held until the next
        self.weight = weight
        #: without the accelerometer: the driven axle's law force [N] at the last speed
        #: reference, held until the next: what the bias was seen against
        self.ref_force = ref_force
        #: the low-passed rate [N m/s] of the low-passed raw torque (its lag behind a ramp is
        #: ``NOISE_TIME`` times it: taken off the noise where the split is seen)
        self.rate = rate
        #: without the accelerometer, with the brake balance: the distance [m] driven since the
        #: last speed reference (the grade term's; 0 otherwise)
        self.dist = dist


def start(t: float, torque: Vec4, published: Vec4) -> ConfState:
    """The running values at the first estimate: raw torques ``torque``, published ones
    ``published`` [N m]."""
    x4: Floats = torque
    return ConfState(t, x4, (0.0, 0.0), published)


def confidence(
    p: Params, s: State, c: ConfState, torque: Vec4, published: Vec4,
    parts: list[float] | None = None,
) -> tuple[ConfState, tuple[float, float], bool]:
    """The new running values, the 1-sigma torque uncertainty [N m] of one wheel of each axle
    (front, rear), and the mismatch flag, for state ``s`` with raw torques ``torque`` and the
    torques the estimate reports, ``published``. With ``parts`` (a measurement's, not the
    observer's), the variance [N^2 m^2] each term adds is appended to it, per axle
    (front, rear) in the order of :data:`PARTS`."""
    h = s.t - c.t
    m = p.vehicle
    c_ = p.confidence
    a_low = h / (NOISE_TIME + h) if h > 0.0 else 0.0
    a_ms = h / (RMS_TIME + h) if h > 0.0 else 0.0
    # (compiled, a fixed-length tuple indexed in a loop is boxed on every access: once here)
    x4: Floats = torque
    low0: Floats = c.low
    last4: Floats = c.last
    rate0: Floats = c.rate
    # the braking split has a term of its own (the accelerometer's witness, or the brake
    # balance's): then the noise term is the noise only, and the lag term the smoother's lag
    # too; where nothing sees the split, the raw measure (with a ramp's lag in it) stays
    seen = s.aid is not None or p.balance.active
    low = [0.0, 0.0, 0.0, 0.0]
    rate = [0.0, 0.0, 0.0, 0.0]
    dev0 = 0.0  # per axle: front, rear
    dev1 = 0.0
    for i in range(4):
        lo: float = low0[i]
        x: float = x4[i]
        ro: float = rate0[i]
        step = a_low * (x - lo)
        lo += step
        low[i] = lo
        dx = x - lo
        if h > 0.0:
            # the low-pass's own rate, low-passed: a ramp's lag behind it is NOISE_TIME times
            # that, which is the ramp's and not noise
            ro += a_low * (step / h - ro)
        rate[i] = ro
        if seen:
            dx -= NOISE_TIME * ro
        if i < 2:
            dev0 += 0.5 * dx * dx
        else:
            dev1 += 0.5 * dx * dx
    ms0: float = c.ms[0]
    ms1: float = c.ms[1]
    ms = (ms0 + a_ms * (dev0 - ms0), ms1 + a_ms * (dev1 - ms1))
    # the law's evidence: the driven axle's scale, and the force the bias still carries
    d = p.drivetrain
    driven_axle = -1 if d.n_driven == 4 else (0 if d.driven[0] else 1)
    share = 0.0
    grade_share = 0.0  # the part of the share an unseen grade may explain
    weight = c.weight
    ref_force = c.ref_force
    moved = 0.0
    law = 0.0  # the driven axle's law force, without the bias [N]
    drv = 0.0  # the driven axle's force now, |sum| [N]
    f4: Floats = s.force
    if driven_axle >= 0:
        k: float = s.scale[driven_axle]
        moved = k - 1.0 if k >= 1.0 else 1.0 - k
        bias = s.loop.bias
        law = -bias
        for i in range(4):
            if d.driven[i]:
                law += f4[i]
        al = law if law >= 0.0 else -law
        drv = law + bias if law + bias >= 0.0 else -(law + bias)
        b = bias if bias >= 0.0 else -bias
        floor = d.friction_force * m.mass * G  # (a share of ~0 force says nothing)
        share = b / (al if al > floor else floor)
        grade_share = share
        if s.aid is None:
            # without the accelerometer the bias is an unseen grade or the law's own error in
            # traction: what a grade explains at the force of the last reference (a grade does
            # not change with the force; the law's error does), held into the braking
            if s.t - s.loop.t_ref <= 0.0:
                weight = _grade_weight(p, al)
                ref_force = al
            elif ref_force > al:
                # between references the bias is what was seen against the reference's force;
                # the law's force now (through 0 at a brake onset) is not what it missed
                share = b / (ref_force if ref_force > floor else floor)
            grade_share = weight * share
    s_bal = p.balance.sigma
    if p.balance.active:
        # the brake balance moves both axles' scales (:mod:`.balance`)
        for axle in range(2):
            kb: float = s.scale[axle]
            mb = kb - 1.0 if kb >= 1.0 else 1.0 - kb
            moved = mb if mb > moved else moved
    # with the accelerometer: the law's forces it contradicts (either axle's: not told apart)
    witness = 0.0 if s.aid is None else s.aid.law_share
    # a friction ceiling from a wheel lock (:func:`.aided._lock`): the law's peak is wrong, and
    # the ceiling is as good as the measured force: the accelerometer's noise and what is left
    # of its offset, in friction, relative to the ceiling
    cap = math.inf if s.aid is None else s.aid.cap
    # the accelerometer found faulty (:func:`.aided.check_step`): the speed it may have
    # carried off before, and the law's forces at it, may be anything: each force is as
    # uncertain as itself
    doubt = s.check is not None and s.check.fault
    s_cap = 0.0
    if cap != math.inf:
        e_mu = (p.aid.accel_noise + c_.offset_share * p.aid.offset_sigma) / G
        s_cap = e_mu / cap if e_mu < cap else 1.0
    mismatch = (moved > c_.mismatch_share or share > c_.mismatch_share
                or witness > c_.mismatch_share or cap != math.inf or doubt)
    sg = _grade_sigma(p, s)
    # without the accelerometer: the distance since the last speed reference; with the brake
    # balance, the grade term is the grade's change over it (the held bias has the grade seen)
    dist = c.dist
    if s.aid is None and p.balance.active:
        if s.t - s.loop.t_ref <= 0.0:
            dist = 0.0
        else:
            dist += (s.vx if s.vx >= 0.0 else -s.vx) * h
        gc = G * GRADE_CHANGE * dist
        sg = gc if gc < sg else sg
    spread = 0.0
    for i in range(4):
        fi: float = f4[i]
        spread += fi if fi >= 0.0 else -fi
    # without the accelerometer, the bias the loop had at its last reference (an unseen grade
    # or the driven axle's law, not told apart) is held into the braking: the bias decays
    # there, its cause stays, and the kinematics put a grade's force on the axles as they brake
    held = c.held
    held_f = 0.0
    if s.aid is None and driven_axle >= 0:
        ref_age = s.t - s.loop.t_ref
        if ref_age <= 0.0:
            bl = s.loop.bias
            top = HELD_GRADE * m.mass * G
            held = (bl if bl >= 0.0 else -bl) if (bl if bl >= 0.0 else -bl) < top else top
        else:
            ramp = ref_age / c_.reference_age if ref_age < c_.reference_age else 1.0
            if held > 0.0:
                # what the loop's bias has let go of the held one the kinematics put on the
                # axles at once (the bias decays with bias_decay, quicker than the ramp)
                bn = s.loop.bias if s.loop.bias >= 0.0 else -s.loop.bias
                gone = 1.0 - bn / held if bn < held else 0.0
                ramp = gone if gone > ramp else ramp
            held_f = held * ramp / spread if spread > 0.0 else 0.0
    # without the accelerometer, the law's scale error on the driven axle: the slope of the
    # loop's bias against the axle's total force while the loop runs (a grade's or a radius's
    # bias does not grow with the force, a scale error's does; the radius and friction
    # adaptations move the bias into the law at a constant total, so they add no slope); in
    # braking the kinematics put that error on the axles by their forces, the undriven one too
    fit = c.fit
    slope = 0.0
    if s.aid is None and driven_axle >= 0:
        if s.t - s.loop.t_ref <= 0.0 and h > 0.0:
            fit = _fit(fit, h, law + s.loop.bias, s.loop.bias)
        slope = _slope(fit, d.friction_force * m.mass * G)
    lag = 2.0 / p.theta
    # the drivetrain loop's own lag: while its bias still moves towards the driven axle's
    # force (its rate state, the speed error integrated), it is behind that force by about
    # the rate over the loop's natural frequency, shared by the driven wheels (a start on
    # worn tyres: -9 kN/s, 50-80 N m on each front; ~0 once it has settled)
    loop_f = 0.0
    if d.speed_feedback > 0.0 and d.n_driven > 0:
        br = s.loop.bias_rate
        loop_f = (br if br >= 0.0 else -br) / (d.speed_feedback * d.n_driven)
    # the smoother's lag behind a ramp (its time constant times the rate, up to its band)
    tau_s = p.smoother.time_constant if seen else 0.0
    band_s = p.smoother.band
    # a missed total force the kinematics put on the wheels by their dF/dvx (the speed shifts
    # until the law's total makes it up): the grade's without the accelerometer, with the
    # balance; the witness's miss on one axle shows on both as the other's share of it
    dv4: Floats = s.dfdv
    gf = 0.0
    gr = 0.0
    for i in range(4):
        g_i: float = dv4[i]
        g_i = g_i if g_i >= 0.0 else -g_i
        if i < 2:
            gf += g_i
        else:
            gr += g_i
    gsum = gf + gr
    by_dfdv = s.aid is None and p.balance.active and gsum > 0.0
    # with the accelerometer: the part of the kinematics' sum of grade and offset that the
    # chassis row does not take (within the flat road's band and the offset's bound,
    # :func:`.aided.grade_force`) is an offset or a grade, not told apart: all of it a grade,
    # a total the row misses and the kinematics put on the wheels by their dF/dvx, is the
    # 2-sigma case (the start on a grade, while it is learnt); where the sum is beyond the
    # offset's bound the road is not flat and the offset anywhere within the bound: the row
    # takes the offset's posterior mean (:func:`.aided.offset_taken`, ~0), so its grade may be
    # off by the bound plus what it took as offset, half the bound more as 1 sigma
    untaken = 0.0
    if s.aid is not None and gsum > 0.0:
        un = s.aid.gam + s.aid.off - s.grade
        if p.aid.loads and s.aid.loaded:
            # the offset the loads measured is an offset, not a grade the row misses
            un -= offset_taken(p.aid, s.aid.off)
        untaken = 0.5 * (un if un >= 0.0 else -un)
        untaken += 0.5 * p.aid.offset_sigma * _split_proven(p, s.aid)
    pub: Floats = published
    # the driven axle's published rate, for the undriven axle at a brake onset (the pedal
    # acts on both axles; a slow ramp at low speed reaches the undriven estimate late)
    onset = 0.0
    if s.aid is None and driven_axle >= 0 and s.t - s.t_brake < ONSET_TIME and h > 0.0:
        for i in range(2 * driven_axle, 2 * driven_axle + 2):
            yd: float = pub[i]
            ld: float = last4[i]
            rd = (yd - ld) / h
            rd = rd if rd >= 0.0 else -rd
            onset = rd if rd > onset else onset
        onset *= ONSET_SHARE if driven_axle == 0 else 1.0
    fm0: tuple[float, float] = c.free_ms
    free_ms = [0.0, 0.0]
    # the undriven axle rolls free (brake off for free_delay, no drive): its torque is known
    free = driven_axle >= 0 and s.t - s.loop.t_free >= d.free_delay
    out = [0.0, 0.0]
    # without the accelerometer, while the brake balance holds (:mod:`.balance`): the
    # kinematics hold the braking total and the balance its split, so the law's error (without
    # them the split's) gives way to the balance's term, and of the bias (the law share's and
    # the held one's evidence) only an unseen grade's part is left: the held bias's
    split_known = s.aid is None and s.split != math.inf
    for axle in range(2):
        # (not the driven axle's scale on the undriven axle: worn driven tyres, this axle
        # right, and a wet road, this axle off too, move it alike; it says nothing of this
        # axle, for which the witness speaks in braking)
        s_law = s_cap if split_known else c_.law_error + grade_share + s_cap
        if doubt:
            s_law += 1.0
        var = ms[0] if axle == 0 else ms[1]
        # the force the accelerometer says the law misses may sit on either axle (the brake
        # split is unknown): all of it on this axle, half per wheel, is the 2-sigma case;
        # while the brake balance holds (:mod:`.balance`) the split is known, to the
        # torques' share off it now and the balance's own uncertainty, half per wheel
        e_wit = m.r0 * witness * spread * 0.25
        if gsum > 0.0:
            # the miss on one axle's law: the kinematics move the speed until the law's total
            # is the measured one, leaving on each axle the other axle's dF/dvx share of it
            e_wit *= (gf if gf > gr else gr) / gsum
        if s.split != math.inf:
            e_wit = 0.5 * m.r0 * spread * math.sqrt(s.split * s.split + s_bal * s_bal)
        pub_ms = 0.0
        at = 0  # (``parts`` only: where this axle's terms start)
        if parts is not None:
            at = len(parts)
            parts.extend((var, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, c_.floor * c_.floor))
        for i in range(2 * axle, 2 * axle + 2):
            rl = m.r0  # (the loaded radius is within a few % of it)
            fx: float = f4[i]
            y: float = pub[i]
            last: float = last4[i]
            e_law = rl * s_law * fx
            e_grade = rl * m.mass * sg * 0.25
            if by_dfdv:
                g_w: float = dv4[i]
                e_grade = rl * m.mass * sg * (g_w if g_w >= 0.0 else -g_w) / gsum
            if untaken > 0.0:
                g_u: float = dv4[i]
                e_un = rl * m.mass * untaken * (g_u if g_u >= 0.0 else -g_u) / gsum
                e_grade = math.sqrt(e_grade * e_grade + e_un * e_un)
            # the published torque's rate: the raw torque's step to step change is mostly the
            # wheel-speed noise (theta h ~ 1), which the noise term counts already
            r_pub = (y - last) / h if h > 0.0 else 0.0
            if seen and tau_s > 0.0:
                # the smoother's step is h / tau_s times the raw torque's deviation from it:
                # one step's rate is the low-passed rate plus that deviation over tau_s, whose
                # noise (RMS sqrt(ms) / tau_s) the noise term counts; only its part beyond that
                # is a change the low-pass has not caught up with (docs/design.md s.7, "The
                # lag at low speed: the published rate's noise")
                r_lp: float = rate[i]
                dr = r_pub - r_lp
                thr = math.sqrt(ms[0] if axle == 0 else ms[1]) / tau_s
                r_pub = r_lp + (dr - thr if dr > thr else dr + thr if dr < -thr else 0.0)
            r_pub = r_pub if r_pub >= 0.0 else -r_pub
            lag_s = tau_s * r_pub
            e_lag = lag * r_pub + (lag_s if lag_s < band_s else band_s)
            if loop_f > 0.0 and d.driven[i]:
                e_loop = rl * loop_f
                e_lag = math.sqrt(e_lag * e_lag + e_loop * e_loop)
            e_held = rl * held_f * (fx if fx >= 0.0 else -fx)
            if split_known:
                # (its law part the balance splits right: only its grade's share stays)
                e_held *= weight
            e_split = 0.0
            if axle != driven_axle and driven_axle >= 0:
                ra = e_lag if e_lag >= 0.0 else -e_lag
                e_lag = ra if ra > lag * onset else lag * onset
                if spread > 0.0 and not split_known:  # (the driven law's split: known)
                    e_split = rl * slope * drv * (fx if fx >= 0.0 else -fx) / spread
            var += 0.5 * (e_law * e_law + e_grade * e_grade + e_lag * e_lag + e_wit * e_wit
                         + e_held * e_held + e_split * e_split)
            pub_ms += 0.5 * y * y
            if parts is not None:
                parts[at + 1] += 0.5 * e_law * e_law
                parts[at + 2] += 0.5 * e_grade * e_grade
                parts[at + 3] += 0.5 * e_lag * e_lag
                parts[at + 4] += 0.5 * e_wit * e_wit
                parts[at + 5] += 0.5 * e_held * e_held
                parts[at + 6] += 0.5 * e_split * e_split
        fm: float = fm0[axle]
        if free and axle != driven_axle:
            # a known torque of 0: the published torques' own size is their error, taken at
            # once when it grows and let go with the noise's time constant
            fm += a_low * (pub_ms - fm)
            var = pub_ms if pub_ms > fm else fm
            fm = var
            if parts is not None:  # (it replaces the terms)
                for j in range(7):
                    parts[at + j] = 0.0
                parts[at + 7] = var
        else:
            fm = var
        free_ms[axle] = fm
        out[axle] = math.sqrt(var + c_.floor * c_.floor)
    new = ConfState(s.t, tuple(low), ms, pub, (free_ms[0], free_ms[1]), held, fit,
                    weight, ref_force, tuple(rate), dist)
    return new, (out[0], out[1]), mismatch


def _grade_sigma(p: Params, s: State) -> float:
    """1 sigma [m/s^2] of the grade term the chassis row may have wrong."""
    a = s.aid
    if a is not None:
        if p.aid.loads and a.loaded:
            # the loads have measured the offset: the filter's grade variance carries its
            # uncertainty (the references hold the sum), but for the level share's own error,
            # a bias no window of references averages away: the offset's variance not below it
            bias = G * p.aid.static_share_sigma / p.aid.transfer
            lack = bias * bias - a.p_bb
            return math.sqrt(a.p_gg + (lack if lack > 0.0 else 0.0))
        if p.aid.loads:
            # before the loads have measured it the row takes the sum split by the start's
            # posterior (:func:`.aided.grade_force`), not the filter's grade: its error is the
            # sum's own and the split, which the untaken term counts
            v = a.p_gg + 2.0 * a.p_gb + a.p_bb
            return math.sqrt(v if v > 0.0 else 0.0)
        return math.sqrt(a.p_gg) + p.confidence.offset_share * p.aid.offset_sigma
    age = s.t - s.loop.t_ref
    c = p.confidence
    return c.grade_error * (age / c.reference_age if age < c.reference_age else 1.0)


def _split_proven(p: Params, a: AidState) -> float:
    """With the accelerometer, how far [0-1] the kinematics' sum of grade and offset proves the
    road not flat: the sum's part beyond the offset's bound ``offset_sigma`` (the filter's
    offset beyond it; with the level load share, before the loads have measured the offset, the
    sum), over the flat road's wander ``grade_band``. 0 once the loads have measured the offset
    (the split is then theirs). Before, the row takes the offset's posterior mean there
    (:func:`.aided.offset_taken`), and the sensor's is anywhere within the bound of it."""
    c = p.aid
    if c.loads:
        if a.loaded:
            return 0.0
        x = a.gam + a.off
    else:
        x = a.off
    ex = (x if x >= 0.0 else -x) - c.offset_sigma
    if ex <= 0.0:
        return 0.0
    return ex / c.grade_band if ex < c.grade_band else 1.0


def _grade_weight(p: Params, force: float) -> float:
    """Without the accelerometer: the share [-] of the loop's bias that an unseen grade explains,
    with the driven axle's law force ``force`` [N]. The bias is a grade's force (1 sigma
    ``grade_error`` times the mass, whatever the force) or the law's error (1 sigma
    :data:`TRACTION_PRIOR` of the force it carries), not told apart by one operating point: the
    grade's part of it, in the mean, is its variance's share, ~1 in a cruise (a few hundred N:
    the bias is the grade's) and small in full traction (8 kN: the law's)."""
    sg = p.confidence.grade_error * p.vehicle.mass
    se = TRACTION_PRIOR * force
    return sg * sg / (sg * sg + se * se) if sg > 0.0 else 0.0


def _fit(fit: Floats, h: float, force: float, bias: float) -> Floats:
    """The bias-against-force sums ``fit`` (:attr:`ConfState.fit`) after one more sample of the
    driven axle's total force ``force`` and the loop's bias ``bias`` [N], ``h`` [s] after the
    last."""
    a = h / (SLOPE_TIME + h)
    w: float = fit[0]
    sl: float = fit[1]
    sb: float = fit[2]
    sll: float = fit[3]
    slb: float = fit[4]
    return (w + a * (1.0 - w), sl + a * (force - sl), sb + a * (bias - sb),
            sll + a * (force * force - sll), slb + a * (force * bias - slb))


def _slope(fit: Floats, floor: float) -> float:
    """|d bias / d force| [-] of the sums ``fit``: the driven axle's law scale error (a scale
    ``k`` gives ``1 - 1 / k``). 0 while the force has not spread by ``floor`` [N] (1 sigma) over
    the weighted samples: one operating point does not tell a scale error from a grade's or a
    radius's bias."""
    w: float = fit[0]
    if w <= 0.0:
        return 0.0
    ml = fit[1] / w
    mb = fit[2] / w
    vl = fit[3] / w - ml * ml
    if vl <= floor * floor:
        return 0.0
    k = (fit[4] / w - ml * mb) / vl
    return k if k >= 0.0 else -k
