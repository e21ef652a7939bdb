"""The observer's step and :class:`Observer`, the object that holds its state.

One step (:func:`step`) from the state at the previous sample to the new one:

1. loads clipped, radii ``Rl`` (eq. 2) and ``Rr`` (eq. 4) from :mod:`torque_observer.model`;
2. the drivetrain's speed/bias loop (:mod:`.drivetrain`, project), and in braking with the
   car's brake balance known, the axles' friction scales (:mod:`.balance`, project);
3. the chassis row, the vehicle speed, implicit (:mod:`.chassis`; seed eqs. 7, 10/11);
4. per wheel the model term ``u = -(Rl Fx + M_rr) / Iw`` (eq. 1/7; ``M_rr`` project) and the
   exact first-order hold of the seed's high-gain rows (:mod:`.hold`; eqs. 10/11):

       dw_i/dt   = u_i + tau_i + 2 theta (omega_i - w_i)
       dtau_i/dt = theta^2 (omega_i - w_i)

   with the tyre force evaluated at the *measured* ``omega_i`` (project: output injection; the
   per-wheel error dynamics are then exactly linear with a double pole at ``-theta``, whatever
   the tyre's slope, so nothing oscillates near standstill).

Then the output (:func:`output`): undriven wheels' torques clipped to braking only, the
optional smoother (:mod:`.smoother`). Low speed (project): the slip denominator is floored at
``v_floor``, so the model stays finite through standstill and reversing; below ``low_speed``
the estimate is ``degraded``, and stays so for ``settle_time`` after the speed rises above it.
Guard: non-finite states re-initialise the observer from the current measurement.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Protocol, SupportsFloat

from ..model import G, loaded_radius, reading_lag, rolling_moment, rolling_radius
from .aided import (
    CHECK_OK,
    AidState,
    AxCheck,
    aided_step,
    check_step,
    grade_force,
    grade_settling,
    speed_rate,
    start,
    sum_at_prior,
)
from .balance import adapt as adapt_balance
from .balance import holds as balance_holds
from .balance import level as adapt_level
from .chassis import speed_step, wheel_terms
from .confidence import ConfState, confidence
from .confidence import start as start_confidence
from .drivetrain import NONE_FREE, LoopStep, free_rolling, free_speed, speed_loop
from .hold import advance, hold
from .params import Bool4, Floats, Params, Vec4, VehicleParams, WheelTiming
from .smoother import Smoothed, raw_torques, smooth
from .state import Estimate, LoopState, State


def _clip_fz(p: Params, load: Sequence[float]) -> list[float]:
    """Loads clipped to what the model can take: >= 0 and a loaded radius >= R0 / 2."""
    top = 0.5 * p.vehicle.r0 * p.vehicle.kz
    ld: Floats = tuple(load)  # (compiled: a tuple is indexed natively, a Sequence is not)
    out: list[float] = []  # (compiled: appended, as a list literal boxes its zeros first)
    for i in range(4):
        f: float = ld[i]
        out.append(top if f > top else f if f > 0.0 else 0.0)
    return out


def initial_state(
    p: Params, t: float, omega: Sequence[float], load: Sequence[float], ax: float | None = None
) -> State:
    """State from a first measurement: wheels at rest relative to the model (no acceleration);
    ``ax`` [m/s^2] the measured specific force, carried (not used yet)."""
    m = p.vehicle
    fz = _clip_fz(p, load)
    rr = [rolling_radius(m.r0, f, m.kz, m.rr_factor) for f in fz]
    ref = [i for i in range(4) if not p.drivetrain.driven[i]] or [0, 1, 2, 3]
    vx = sum(omega[i] * rr[i] for i in ref) / len(ref)
    w = tuple(float(o) for o in omega)
    terms = [
        wheel_terms(m, i, w[i], vx, fz[i], loaded_radius(m.r0, fz[i], m.kz), rr[i])
        for i in range(4)
    ]
    u = tuple(tm[2] for tm in terms)
    return State(
        t=t,
        w=w,
        tau=tuple(-ui for ui in u),
        vx=vx,
        omega=w,
        u=u,
        force=tuple(tm[0] for tm in terms),
        dfdv=tuple(tm[1] for tm in terms),
        t_init=t,
        ax=ax,
    )


def step(
    p: Params,
    s: State,
    t: float,
    omega: Sequence[float],
    load: Sequence[float],
    brake: bool | None = None,
    ax: float | None = None,
) -> tuple[State, Bool4]:
    """Advance the observer from its state ``s`` to the new sample at ``t`` (``t > s.t``).

    Pure: returns the new state and which wheels were treated as free rolling. ``ax`` [m/s^2],
    the measured specific force, goes into the new state as it is: the estimator does not use
    it yet (the accelerometer aiding of the speed is still to come).
    """
    h = t - s.t
    m = p.vehicle
    fz = _clip_fz(p, load)
    om1: Floats = tuple(omega)
    rl, wr = _radii(m, s.radius, om1, fz)
    free = free_rolling(p, s, brake)
    loop = speed_loop(p, s, t, h, tuple(wr), tuple(rl), free)
    if loop.radius != s.radius:  # the radius adapted: this sample's forces take it already
        rl, wr = _radii(m, loop.radius, om1, fz)
    # the tuples the steps below take, built once (each `tuple(...)` builds a new one)
    wr4: Floats = tuple(wr)
    fz4: Floats = tuple(fz)
    scale: Floats = loop.scale
    t_brake = (s.t_brake if s.t_brake < t else t) if brake else math.inf
    split = math.inf
    if p.balance.active and balance_holds(p, s, t, wr4, t_brake):
        # braking on the brake system's own split: the axles' friction scales follow it
        scale, split = adapt_balance(p, s, h, scale)
    aid: AidState | None = None
    gam = 0.0
    cap = math.inf
    check: AxCheck | None = s.check
    if ax is not None and p.aid.enabled:
        # the accelerometer-aided speed and grade (project, :mod:`.aided`); the chassis row
        # takes the grade from it, unless the wheels prove the accelerometer faulty: then the
        # step is the one without it
        c0 = CHECK_OK if check is None else check
        prev = c0.shadow if c0.fault else s.aid
        if prev is None:
            prev = start(p.aid, s.vx, s.t)
        # the free wheels' speed as the car's: less their rolling slip
        vref = free_speed(m, loop.vref, om1, wr4, fz4, tuple(rl), scale, free, p.drivetrain,
                          speed_rate(m, p.aid, ax, prev.gam, prev.off))
        new_aid = aided_step(
            m, p.aid, prev, t, h, ax, ax if s.ax is None else s.ax, wr4, fz4, scale, vref,
        )
        check = check_step(p.aid, c0, prev, new_aid, t, h, s.vx)
        if not check.fault:
            aid = new_aid
        elif not c0.fault and loop.vref == loop.vref:
            # found now, with free-rolling wheels: their speed is the car's, the chassis row's
            # may carry the faulty aiding (its grade, or its speed past a ceiling), and the
            # loop's bias what it took of that grade: restart both from the wheels, as the loop
            # does when they run ahead (degraded while it settles)
            lp = loop.loop
            loop = LoopStep(loop.vref, t, True, loop.corr, LoopState(0.0, 0.0, lp.t_free, lp.t_ref),
                            loop.scale, loop.vref, loop.radius)
    if aid is not None:
        gam = grade_force(p.aid, aid)
        cap = aid.cap
        # the loop's first speed reference, and those while the kinematics' sum of grade and
        # offset is still at its prior: their error is the chassis row's open-loop drift
        # since the start (a grade it does not take yet, the law's error), not a force the
        # law misses now, so it goes into the speed correction only
        first = loop.loop.t_ref == t and (s.loop.t_ref == -math.inf or sum_at_prior(p.aid, aid))
        if not loop.anchored and (first or (s.aid is not None
                                            and grade_settling(p.aid, aid, gam))):
            # or the grade the chassis row takes is still arriving: the loop's bias would
            # take its missing force as the driven axle's and give it back once it has (a
            # transient of the driven torques). Either way the bias and its rate hold, and so
            # do the adaptations that learn from them (:func:`.aided.grade_settling`,
            # :func:`.aided.sum_at_prior`; docs/design.md s.7, "The loop's bias while the
            # grade is learnt")
            lp = loop.loop
            if scale is loop.scale:
                scale = s.scale
            loop = LoopStep(loop.vx0, loop.t_init, False, loop.corr,
                            LoopState(s.loop.bias, s.loop.bias_rate, lp.t_free, lp.t_ref),
                            s.scale, loop.vref, s.radius)
        if cap != math.inf and _flat(s.dfdv):
            # every wheel was past the ceiling: none said anything of the speed, which was
            # only the capped forces integrated; the filter's speed is the accelerometer's
            loop = LoopStep(aid.vx, loop.t_init, True, loop.corr, loop.loop, loop.scale,
                            loop.vref, loop.radius)
    if aid is not None and ax is not None and split != math.inf:
        # the balance held: the common level of its two scales from the accelerometer's
        # witness, which also takes the previous sample's surface speeds
        _, wp = _radii(m, loop.radius, s.omega, fz)
        scale = adapt_level(p, aid, ax, wr4, tuple(wp), fz4, scale, h)
    share = loop.loop.bias / p.drivetrain.n_driven
    vx, forces, dfdvs = speed_step(
        m, s, h, loop, wr4, fz4, p.drivetrain.driven, share, scale, gam, cap
    )
    # per wheel: the model term u (eq. 1/7), then the exact hold of eqs. 10/11
    rows = hold(p.theta, h)
    w_new: list[float] = []
    tau_new: list[float] = []
    us: list[float] = []
    om0: Floats = s.omega
    u0: Floats = s.u
    w0s: Floats = s.w
    t0s: Floats = s.tau
    for i in range(4):
        om = om1[i]
        u = -(rl[i] * forces[i] + rolling_moment(om, fz[i], rl[i], m.f_r)) / m.inertia[i]
        us.append(u)
        w_new.append(advance(rows.w, w0s[i], t0s[i], om0[i], u0[i], om, u))
        tau_new.append(advance(rows.tau, w0s[i], t0s[i], om0[i], u0[i], om, u))
    # below low_speed the estimates are degraded; once above, they settle for settle_time
    t_init = t if (vx if vx >= 0.0 else -vx) < p.low_speed else loop.t_init
    new = State(
        t, tuple(w_new), tuple(tau_new), vx, om1, tuple(us), tuple(forces), tuple(dfdvs), t_init,
        loop.loop, ax, scale, aid, loop.radius, check, t_brake, split, gam,
    )
    return new, free


def _flat(dfdv: Floats) -> bool:
    """No wheel's law force changes with the speed (each past the friction ceiling)."""
    return dfdv[0] == 0.0 and dfdv[1] == 0.0 and dfdv[2] == 0.0 and dfdv[3] == 0.0


def _radii(
    m: VehicleParams, radius: Floats, om: Floats, fz: list[float]
) -> tuple[list[float], list[float]]:
    """The loaded radii ``rl`` (eq. 2) [m] and surface speeds ``wr = omega Rr`` (eq. 4) [m/s],
    each axle's free radius R0 times its ``radius`` scale (:func:`.drivetrain.adapt_radius`)."""
    rl: list[float] = []
    wr: list[float] = []
    for i in range(4):
        r0 = m.r0 * (radius[0] if i < 2 else radius[1])
        rl.append(loaded_radius(r0, fz[i], m.kz))
        wr.append(om[i] * rolling_radius(r0, fz[i], m.kz, m.rr_factor))
    return rl, wr


def _finite(s: State) -> bool:
    """All of the state finite? (A sum is finite only if every term is; forces and ``u`` follow
    from the others, but are checked too as they are what the next step starts from.)"""
    w, tau, f, u = s.w, s.tau, s.force, s.u
    return _is_finite(
        s.vx + s.loop.bias + w[0] + w[1] + w[2] + w[3] + tau[0] + tau[1] + tau[2] + tau[3]
        + f[0] + f[1] + f[2] + f[3] + u[0] + u[1] + u[2] + u[3]
    )


def _is_finite(x: float) -> bool:
    """``math.isfinite(x)``, from the two tests mypyc compiles natively (it calls
    ``math.isfinite`` through the module, as Python does)."""
    return not (math.isinf(x) or math.isnan(x))


def published_torques(p: Params, s: State, smoothed: Smoothed | None = None) -> Vec4:
    """The torques [N m] the estimate of state ``s`` reports (from ``smoothed`` when given):
    undriven wheels' torques clipped to braking only."""
    torque = list(raw_torques(p, s) if smoothed is None else smoothed.torque)
    if p.drivetrain.n_driven < 4:
        om: Floats = s.omega
        undriven: tuple[bool, ...] = p.drivetrain.undriven
        for i in range(4):
            # An undriven wheel's torque can only oppose its rotation.
            if undriven[i] and (
                (om[i] > 1e-3 and torque[i] > 0.0) or (om[i] < -1e-3 and torque[i] < 0.0)
            ):
                torque[i] = 0.0
    return (torque[0], torque[1], torque[2], torque[3])


def output(
    p: Params,
    s: State,
    reset: bool,
    resets: int,
    free: Bool4,
    torque: Vec4,
    smoothed: Smoothed | None = None,
    sigma: tuple[float, float] = (0.0, 0.0),
    mismatch: bool = False,
) -> Estimate:
    """The estimate of state ``s`` with the published ``torque`` (:func:`published_torques`),
    forces from ``smoothed`` when given; ``sigma`` and ``mismatch`` from
    :func:`.confidence.confidence`."""
    f: Floats = s.force if smoothed is None else smoothed.force
    fs = s.force
    accel = (fs[0] + fs[1] + fs[2] + fs[3] - p.vehicle.drag_k * s.vx * abs(s.vx)) / p.vehicle.mass
    aid = s.aid
    speed = s.vx if aid is None else aid.vx
    grade = s.grade
    timing = p.wheel_timing
    if timing.active:
        speed += _reading_lag(timing, s.omega) * _speed_rate(p, s, accel)
    scale: Floats = s.scale
    radius: Floats = s.radius
    return Estimate(
        s.t, torque, (f[0], f[1], f[2], f[3]), speed,
        is_degraded(p, s), reset, resets, free, accel, sigma, (scale[0], scale[1]), grade,
        mismatch, aid is not None, (radius[0], radius[1]),
    )


def _reading_lag(timing: WheelTiming, omega: Floats) -> float:
    """The wheel-speed readings' lag [s] behind the sample's time at their mean speed."""
    w = 0.0
    for i in range(4):
        o: float = omega[i]
        w += o if o >= 0.0 else -o
    return reading_lag(0.25 * w, timing.latency, timing.window, timing.teeth)


def _speed_rate(p: Params, s: State, accel: float) -> float:
    """``dvx/dt`` [m/s^2] to move the speed over the readings' lag: with the accelerometer the
    aided filter's kinematics (its ``ax`` less the offset, pitch, grade), else the model's
    ``accel`` (the law's forces less drag over the mass)."""
    aid = s.aid
    ax = s.ax
    if aid is None or ax is None:
        return accel
    return speed_rate(p.vehicle, p.aid, ax, aid.gam, aid.off)


def is_degraded(p: Params, s: State) -> bool:
    """Low speed, standstill or just initialised: estimates not to be trusted."""
    return abs(s.vx) < p.low_speed or (s.t - s.t_init) < p.settle_time


def _check4(name: str, values: Sequence[float]) -> Floats:
    """``values`` as a tuple of 4 floats, or a clear error. (The tuple is what the step takes:
    compiled, a fixed-length one would be boxed again at each call.)"""
    # (compiled: a tuple is indexed natively, a Sequence generically; tuple() of a tuple is
    # the tuple itself)
    v: tuple[SupportsFloat, ...] = tuple(values)
    if len(v) != 4:
        raise ValueError(f"{name} needs 4 values (FL, FR, RL, RR), got {len(v)}")
    a = float(v[0])
    b = float(v[1])
    c = float(v[2])
    d = float(v[3])
    if not _is_finite(a + b + c + d):
        raise ValueError(f"{name} must be finite, got {(a, b, c, d)}")
    return (a, b, c, d)


#: The mass read from the loads is bounded to this share of the configured mass [-]
#: (:meth:`Observer._read_mass`): an empty car is not lighter than ~0.7 of one with a driver,
#: nor a loaded passenger car heavier than ~1.6.
MASS_LOW = 0.7
MASS_HIGH = 1.6
#: The parameters take the mass read when it has moved this share of the configured mass [-]
#: from the mass they hold (2 %: 28 kg on 1400, a third of a passenger). Smaller steps follow
#: the body's heave after each brake onset and the grade's cos (docs/design.md s.7).
MASS_STEP = 0.02


class ParamsSource(Protocol):
    """Anything that gives the observer its parameters (``Config`` does)."""

    def observer_params(self) -> Params: ...


class Observer:
    """The wheel-torque observer. Feed it every wheel-speed sample at that sample's time.

    >>> obs = Observer(load_config("config/default.yaml"))          # doctest: +SKIP
    >>> est = obs.update(t, omega, load)  # t [s], omega [rad/s] x4, load [N] x4; FL, FR, RL, RR
    >>> est = obs.update(t, omega, load, brake, ax)  # optional: brake flag, ax [m/s^2]

    Built from :class:`Params` or from anything with an ``observer_params()`` method (a
    ``torque_observer.config.Config``).
    """

    def __init__(self, params: Params | ParamsSource) -> None:
        self.params: Params = params if isinstance(params, Params) else params.observer_params()
        #: the parameters as configured (``params`` holds the mass read from the loads)
        self.configured: Params = self.params
        #: the mass read from the loads [kg] (< 0: none yet)
        self.mass_read = -1.0
        self.state: State | None = None
        self.resets = 0
        self._last: Estimate | None = None
        self._smoothed: Smoothed | None = None
        self._conf: ConfState | None = None

    def reset(self) -> None:
        """Forget the state (and the mass read); the next update initialises from its
        measurement."""
        self.state = None
        self.params = self.configured
        self.mass_read = -1.0
        self._last = None
        self._smoothed = None
        self._conf = None

    def _read_mass(self, t: float, fz: tuple[float, ...]) -> None:
        """The car's mass from the wheel loads' sum, ``sum Fz = M g cos(grade)`` plus the body's
        heave (docs/design.md s.7, "The mass from the loads"): ``sum Fz / g`` from the first
        sample, low-passed with ``mass_time``, bounded, and taken into ``params`` when it has
        moved ``MASS_STEP`` of the configured mass from the mass they hold. The grade is not
        divided out (an 8 % grade reads 0.3 % light; the grade estimate, up to 0.5 g, would
        cost more where it is wrong than it gains)."""
        c = self.configured
        m0 = c.vehicle.mass
        meas = (fz[0] + fz[1] + fz[2] + fz[3]) / G
        s = self.state
        if self.mass_read < 0.0 or s is None:
            m = meas if self.mass_read < 0.0 else self.mass_read
        else:
            k = (t - s.t) / c.vehicle.mass_time
            m = self.mass_read + (k if k < 1.0 else 1.0) * (meas - self.mass_read)
        m = min(max(m, MASS_LOW * m0), MASS_HIGH * m0)
        self.mass_read = m
        held = self.params.vehicle.mass
        if (m - held if m >= held else held - m) > MASS_STEP * m0:
            self.params = replace(c, vehicle=replace(c.vehicle, mass=m))

    @property
    def estimate(self) -> Estimate | None:
        """The latest estimate (``None`` before the first update or after ``reset``)."""
        return self._last

    def update(
        self,
        t: SupportsFloat,
        omega: Sequence[float],
        load: Sequence[float],
        brake: object = None,
        ax: SupportsFloat | None = None,
    ) -> Estimate:
        """Take the wheel-speed sample at time ``t`` [s] and return the estimate at ``t``.

        ``omega`` [rad/s] and ``load`` [N] hold four finite values (FL, FR, RL, RR); ``brake`` is
        the brake status when the bus has one (``None`` when unknown; anything with a truth value,
        numpy's bools too); ``ax`` [m/s^2] the latest longitudinal specific force of the car's
        accelerometer (forward positive: ``dvx/dt + g sin(grade)`` plus the pitch term;
        ``None`` when unknown). ``ax`` is kept in the state (``State.ax``) but not yet used:
        the estimate is the same with and without it. A sample not later than the previous one
        changes nothing and returns the previous estimate; a gap longer than
        ``observer.max_gap`` re-initialises.
        """
        # typed loosely on purpose: the compiled module checks argument types at the call, and
        # numpy scalars (float32 times, bool_ flags) must work as in pure Python
        tf = float(t)
        if not _is_finite(tf):
            raise ValueError(f"t must be finite, got {tf}")
        axf: float | None = None
        if ax is not None:
            axf = float(ax)
            if not _is_finite(axf):
                raise ValueError(f"ax must be finite, got {axf}")
        return self._update(tf, omega, load, None if brake is None else bool(brake), axf)

    def _update(
        self, t: float, omega: Sequence[float], load: Sequence[float], brake: bool | None,
        ax: float | None = None,
    ) -> Estimate:
        om = _check4("omega", omega)
        fz = _check4("load", load)
        s = self.state
        if s is not None and self._last is not None and t <= s.t:
            return self._last
        if self.configured.vehicle.mass_time > 0.0:
            self._read_mass(t, fz)
        p = self.params
        if s is None:
            s, reset, free = initial_state(p, t, om, fz, ax), True, NONE_FREE
        elif t - s.t > p.max_gap:
            s, reset, free = initial_state(p, t, om, fz, ax), True, NONE_FREE
            self.resets += 1
        else:
            s, free = step(p, s, t, om, fz, brake, ax)
            reset = False
            if not _finite(s):
                s, reset, free = initial_state(p, t, om, fz, ax), True, NONE_FREE
                self.resets += 1
                if not _finite(s):  # cannot happen for finite inputs; never emit NaN
                    raise ArithmeticError("observer initialisation is not finite")
        self.state = s
        raw = raw_torques(p, s)
        smoothed: Smoothed | None = None
        if p.smoother.time_constant > 0.0:
            smoothed = smooth(p, self._smoothed, s, reset or is_degraded(p, s))
            self._smoothed = smoothed
        torque = published_torques(p, s, smoothed)
        conf = self._conf
        if reset or conf is None:
            conf = start_confidence(t, raw, torque)
        conf, sigma, mismatch = confidence(p, s, conf, raw, torque)
        self._conf = conf
        est = output(p, s, reset, self.resets, free, torque, smoothed, sigma, mismatch)
        self._last = est
        return est
