"""The high-gain unknown-input observer of the seed (eqs. 10/11), exact at any sample rate.

Per wheel ``i`` (order FL, FR, RL, RR) the observer carries the estimated wheel speed ``w_i``
[rad/s] and the unknown resultant torque ``T_i`` [N m]; one shared state is the vehicle speed
``vx`` [m/s]. With ``tau_i = T_i / Iw_i``:

    dw_i/dt   = u_i + tau_i + 2 theta (omega_i - w_i)              (eq. 10/11, wheel)
    dtau_i/dt = theta^2 (omega_i - w_i)                              (eq. 10/11, torque)
    dvx/dt    = (sum_i Fx_i - F_aero(vx)) / M [+ speed feedback]     (eq. 10/11, chassis)
    u_i       = -(Rl_i Fx_i + M_rr,i) / Iw_i,   Fx_i = mu(g(omega_i, vx)) Fz_i   (eqs. 2-6)

Design choices (each one answers a pitfall of REFERENCE.md s.2):

* **Output injection.** The tyre force is evaluated at the *measured* wheel speed ``omega_i``
  rather than at ``w_i``. The per-wheel error dynamics are then exactly linear with a double pole
  at ``-theta``, independent of the tyre's slope: the stiff wheel pole (``-c1 c2 Fz R^2/(Iw vx)``,
  growing as the car slows) never enters the wheel states, so nothing oscillates near standstill.
* **Exact discretisation with a first-order hold.** Between two wheel-speed samples the inputs
  (``omega_i`` and ``u_i``) are taken as linear in time, and the linear per-wheel system is
  integrated exactly (closed-form matrix exponential of the double pole). It is stable and
  accurate for any sample period and any ``theta``; and since the state lands exactly on the new
  sample's time, there is no half-sample lag (which alone biases torques by ~5 % at 100 Hz).
* **Implicit vehicle speed.** ``vx`` is stiff at low speed (the tyre slope divided by ``vx``). It is
  advanced with the implicit theta-method, solved by Newton: the trapezoidal rule (second order,
  exact for an acceleration linear in time) wherever that cannot oscillate, shifting towards
  backward Euler (L-stable) as the step gets stiff, with the weight ``max(1/2, 1 - 1/|lambda h|)``
  that keeps the step's amplification non-negative. (A 0.01 m/s speed error at 25 m/s moves the
  slip by 4e-4 and a front torque by ~15 N m: first-order integration is not good enough.)
* **Drivetrain.** Undriven wheels (``fwd``: rear, ``rwd``: front) can only brake: their reported
  torque is clipped to oppose the rotation. When they roll free (brake status off, or no brake
  status and the driven axle in traction) their torque is known to be ~0, so any torque the
  observer still sees there is a *phantom* caused by a wrong ``vx``: it is turned into a speed
  error through the tyre slope and fed back, proportional and integral, to ``vx`` and to a force
  bias ``B`` of the driven axle (natural frequency ``speed_feedback``). Free-rolling wheels are a
  speed sensor, so the driven axle's total force is then fixed by the car's acceleration rather
  than by the tyre law: ``B`` converges to the tyre model's error on the driven axle, which
  removes the seed's phantom rear torque (its Fig. 12a) and the driven wheels' share of the tyre
  mismatch, without losing braking estimates on the undriven wheels. The loop is third order
  (triple pole at ``-speed_feedback``: ``B`` has a rate state too), so a tyre-model error that
  ramps, as in a launch, leaves no steady speed error (a second-order loop left ~0.01 m/s, which
  at 5 m/s is a 30-40 N m phantom). It waits ``free_delay`` after free rolling begins (a released
  brake's torque takes its hydraulic lag to vanish), and its bandwidth is capped at 0.2 rad per
  sample (its update is explicit; 0.4 rad per sample diverged). Out of free rolling ``B`` decays
  (``bias_decay``), as the mismatch in traction says little about braking.
* **Output smoother** (optional, ``smoothing``/``smoothing_band``; :func:`smooth`). A real tone
  wheel's pitch error reaches the torques through the tyre slope; the estimates are low-passed
  for output only, never further than a band from the observer's own value, so a real torque
  change still passes at once. The observer's states are untouched.
* **Low speed.** The slip denominator is floored at ``v_floor``, so the model stays finite through
  standstill and reversing; below ``low_speed`` the estimate is flagged ``degraded``, and stays
  so for ``settle_time`` after the speed rises above it, as after an initialisation.
* **Guard.** Non-finite states re-initialise the observer from the current measurement, reported
  in ``Estimate.reset`` and counted in ``Estimate.resets``.

The step is a pure function of ``(state, params, sample)``; :class:`Observer` only holds state.
Plain floats (``math``) are used: a four-wheel update is too small for numpy to pay off. The
module is compiled with mypyc at install time (``setup.py``); the typing of the hot loops
(``Floats``, ``Final``) is for that, and the source is also the pure-Python fallback.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Final, NamedTuple, SupportsFloat

from .config import Config
from .model import ROLLING_RESISTANCE_OMEGA0

Vec4 = tuple[float, float, float, float]
Bool4 = tuple[bool, bool, bool, bool]
#: Per-wheel values indexed in the loops (always 4 long). Typed as variable-length tuples: when
#: compiled (mypyc), a fixed-length tuple is an unboxed C struct, which ``x[i]`` would box again.
Floats = tuple[float, ...]

#: Newton iterations of the implicit speed step; below this step [m/s] the last one is applied
#: to the forces linearly instead of evaluating them again (error F"" delta^2 / 2 < 0.02 N).
_NEWTON_MAX: Final = 5
_NEWTON_LINEAR: Final = 2e-3
_OMEGA0: Final = ROLLING_RESISTANCE_OMEGA0
#: Largest slip of a wheel taken as rolling free for the speed feedback.
_FREE_SLIP: Final = 0.05
#: Steepest-first: a free-rolling wheel whose tyre force changes less than this with vx [N s/m]
#: (past the friction peak, or unloaded) says nothing about the speed and is left out.
_MIN_DFDV: Final = 100.0
#: Largest speed-loop bandwidth x sample period [rad] (40 rad/s at 100 Hz, 0.4, diverged).
_LOOP_STEP: Final = 0.2


@dataclass(frozen=True)
class Params:
    """Everything the step needs, resolved once from a :class:`~torque_observer.config.Config`."""

    theta: float
    mass: float
    inertia: Floats
    r0: float
    kz: float
    rr_factor: float  #: Rr = R0 - rr_factor Fz / kz (eq. 4)
    c1: Floats
    c2: Floats
    c3: Floats
    v_floor: float
    low_speed: float
    drag_k: float  #: 0.5 rho CdA [kg/m]
    f_r: float
    driven: tuple[bool, ...]
    undriven: Bool4
    speed_feedback: float  #: natural frequency of the speed/bias loop [rad/s]
    feedback_speed: float  #: [m/s] free-rolling wheels are a speed reference above this
    bias_decay: float  #: time constant of the bias outside free rolling [s]
    n_driven: int
    traction_threshold: float
    max_gap: float
    settle_time: float  #: [s] flagged degraded for this long after an initialisation
    smoothing: float = 0.0  #: [s] time constant of the output smoother (0: off)
    free_delay: float = 0.0  #: [s] free rolling must last this long before the speed loop acts
    smoothing_band: float = 20.0  #: [N m] largest lag of a smoothed torque behind the raw one

    @classmethod
    def from_config(cls, cfg: Config) -> Params:
        v, o, tires = cfg.vehicle, cfg.observer, cfg.tire.per_wheel
        return cls(
            theta=o.theta,
            mass=v.mass,
            inertia=tuple(float(x) for x in v.wheel_inertia),
            r0=v.free_radius,
            kz=v.vertical_stiffness,
            rr_factor=v.rolling_radius_factor,
            c1=tuple(float(t.c1) for t in tires),
            c2=tuple(float(t.c2) for t in tires),
            c3=tuple(float(t.c3) for t in tires),
            v_floor=o.v_floor,
            low_speed=o.low_speed,
            drag_k=0.5 * v.air_density * v.drag_area,
            f_r=v.rolling_resistance,
            driven=tuple(bool(d) for d in v.driven),
            undriven=tuple(not d for d in v.driven),  # type: ignore[arg-type]
            speed_feedback=o.speed_feedback,
            feedback_speed=o.feedback_speed,
            bias_decay=o.bias_decay,
            n_driven=sum(v.driven),
            traction_threshold=o.traction_threshold,
            max_gap=o.max_gap,
            # the torques settle in ~10/theta; with a speed loop (fwd, rwd) it needs ~2/wn too
            settle_time=max(
                10.0 / o.theta,
                0.05,
                2.0 / o.speed_feedback if o.speed_feedback > 0.0 and sum(v.driven) < 4 else 0.0,
            ),
            smoothing=o.smoothing,
            free_delay=o.free_delay,
            smoothing_band=o.smoothing_band,
        )


class State(NamedTuple):
    """Observer state at sample time ``t``, plus the inputs of that sample (for the hold)."""

    t: float
    w: Vec4  #: estimated wheel speeds [rad/s]
    tau: Vec4  #: estimated torque / inertia [rad/s^2]
    vx: float  #: estimated vehicle speed [m/s]
    omega: Vec4  #: measured wheel speeds of the sample [rad/s]
    u: Vec4  #: model acceleration -(Rl Fx + M_rr)/Iw at the sample [rad/s^2]
    force: Vec4  #: tyre forces at the sample [N]
    dfdv: Vec4  #: d(force)/d vx of each wheel at the sample [N s/m]
    t_init: float  #: start of the last settling [s]: initialisation, re-anchoring, or low speed
    bias: float = 0.0  #: force bias of the driven axle, all driven wheels together [N]
    bias_rate: float = 0.0  #: its rate [N/s] (the loop follows a ramping tyre-model error)
    t_free: float = math.inf  #: since when the undriven wheels roll free [s] (inf: they do not)


class Estimate(NamedTuple):
    """One observer output, at the wheel-speed sample time ``t`` [s]. Order FL, FR, RL, RR.

    ``torque`` [N m] is the resultant torque applied to each wheel (> 0 drives, < 0 brakes when
    rolling forward); ``force`` [N] the longitudinal tyre forces (> 0 pushes the car forward);
    ``speed`` [m/s] the vehicle speed. ``degraded`` says the torques are not to be trusted (low
    speed, standstill, or just initialised); ``reset`` that this update re-initialised the
    observer; ``resets`` counts re-initialisations after the first; ``free_rolling`` says which
    wheels were taken to roll without torque on this update; ``accel`` [m/s^2] is the model's
    vehicle acceleration (sum of forces less drag, over the mass), which carries ``speed``
    forward to a publishing time shortly after ``t``.
    """

    t: float
    torque: Vec4
    force: Vec4
    speed: float
    degraded: bool
    reset: bool
    resets: int
    free_rolling: tuple[bool, bool, bool, bool] = (False, False, False, False)
    accel: float = 0.0

    def speed_at(self, t: float, max_age: float = 0.05) -> float:
        """The speed carried from the sample time to ``t`` [s] by ``accel`` (at most ``max_age``
        ahead; never backwards)."""
        age = t - self.t
        if age <= 0.0:
            return self.speed
        return self.speed + self.accel * (age if age < max_age else max_age)


@lru_cache(maxsize=64)
def hold_coefficients(theta: float, h: float) -> tuple[tuple[float, ...], ...]:
    """Exact first-order-hold discretisation of ``z' = A z + v(t)``, A = [[-2th, 1], [-th^2, 0]].

    Returns ``(Phi, P, Q)`` as row-major 2x2 tuples with ``z(h) = Phi z(0) + P v(0) + Q v(h)`` for
    ``v`` linear over ``[0, h]``. ``Phi = exp(A h) = e^{-x} [[1-x, h], [-th^2 h, 1+x]]`` (x = th h);
    ``P = N / h``, ``Q = M0 - N / h`` with ``M0 = int_0^h Phi``, ``N = int_0^h r Phi(r) dr``.
    Cached: at a steady bus rate the same few periods come back.
    """
    x = theta * h
    e = math.exp(-x)
    if x < 1e-3:  # series: avoids cancellation for tiny steps
        i0 = h * (1.0 - x / 2.0 + x * x / 6.0)
        i1 = h * h * (0.5 - x / 3.0 + x * x / 8.0)
        i2 = h * h * h * (1.0 / 3.0 - x / 4.0 + x * x / 10.0)
    else:
        one_e = -math.expm1(-x)
        i0 = one_e / theta
        i1 = (one_e - x * e) / theta**2
        i2 = (2.0 * one_e - e * x * (2.0 + x)) / theta**3
    th2 = theta * theta
    phi = (e * (1.0 - x), e * h, -th2 * h * e, e * (1.0 + x))
    m0 = (i0 - theta * i1, i1, -th2 * i1, i0 + theta * i1)
    n = (i1 - theta * i2, i2, -th2 * i2, i1 + theta * i2)
    pp = tuple(v / h for v in n)
    qq = tuple(m0[k] - pp[k] for k in range(4))
    return phi, pp, qq


def _wheel_terms(
    p: Params, i: int, omega: float, vx: float, fz: float, bias: float = 0.0
) -> tuple[float, float, float]:
    """Tyre force [N], its derivative in ``vx`` [N s/m], and ``u`` [rad/s^2] of wheel ``i``.

    ``bias`` [N] is added to the force of this wheel (the driven axle's share of ``B``).
    """
    rl = p.r0 - fz / p.kz  # eq. 2
    rr = p.r0 - p.rr_factor * fz / p.kz  # eq. 4
    fx, dfdv = _force(omega * rr, vx, fz, p.c1[i], p.c2[i], p.c3[i], p.v_floor)
    m_rr = p.f_r * fz * rl * math.tanh(omega / ROLLING_RESISTANCE_OMEGA0) if p.f_r else 0.0
    return fx + bias, dfdv, -(rl * (fx + bias) + m_rr) / p.inertia[i]  # eq. 1/7


def _force(
    wr: float, vx: float, fz: float, c1: float, c2: float, c3: float, v_floor: float
) -> tuple[float, float]:
    """Tyre force ``mu(g) Fz`` (eqs. 3, 5, 6) at wheel surface speed ``wr`` [m/s], and d/d vx."""
    a = abs(vx)
    if a > v_floor:
        g = (wr - vx) / a  # eq. 3, sign corrected (REFERENCE.md s.1)
        dg = -1.0 / a - (wr - vx) * (1.0 if vx > 0.0 else -1.0) / (a * a)
    else:
        g = (wr - vx) / v_floor
        dg = -1.0 / v_floor
    ag = g if g >= 0.0 else -g
    ex = math.exp(-c2 * ag)
    mu = c1 * (1.0 - ex) - c3 * ag  # eq. 6, odd in g
    return (mu if g >= 0.0 else -mu) * fz, fz * (c1 * c2 * ex - c3) * dg  # eq. 5


def _clip_fz(p: Params, load: Sequence[float]) -> list[float]:
    """Loads clipped to what the model can take: >= 0 and a loaded radius >= R0 / 2."""
    top = 0.5 * p.r0 * p.kz
    out = [0.0, 0.0, 0.0, 0.0]
    for i in range(4):
        f: float = load[i]
        out[i] = top if f > top else f if f > 0.0 else 0.0
    return out


def _free_rolling(p: Params, s: State, brake: bool | None) -> Bool4:
    """Which undriven wheels carry no torque now (their torque is known: ~0)."""
    if p.n_driven == 4:
        return _NONE_FREE
    if brake is None:
        # Without a brake signal: braking while the driven axle delivers traction is excluded.
        drive = 0.0
        driven, inertia = p.driven, p.inertia
        tau: Floats = s.tau
        for i in range(4):
            if driven[i]:
                drive += inertia[i] * tau[i]
        traction = drive if s.vx >= 0.0 else -drive
        free = traction > p.traction_threshold
    else:
        free = not brake
    return p.undriven if free else _NONE_FREE


_NONE_FREE: Final[Bool4] = (False, False, False, False)


def initial_state(p: Params, t: float, omega: Sequence[float], load: Sequence[float]) -> State:
    """State from a first measurement: wheels at rest relative to the model (no acceleration)."""
    fz = _clip_fz(p, load)
    rr = [p.r0 - p.rr_factor * f / p.kz for f in fz]
    ref = [i for i in range(4) if not p.driven[i]] or [0, 1, 2, 3]
    vx = sum(omega[i] * rr[i] for i in ref) / len(ref)
    w = tuple(float(o) for o in omega)
    terms = [_wheel_terms(p, i, w[i], vx, fz[i]) for i in range(4)]
    u = tuple(tm[2] for tm in terms)
    return State(
        t=t,
        w=w,  # type: ignore[arg-type]
        tau=tuple(-ui for ui in u),  # type: ignore[arg-type]
        vx=vx,
        omega=w,  # type: ignore[arg-type]
        u=u,  # type: ignore[arg-type]
        force=tuple(tm[0] for tm in terms),  # type: ignore[arg-type]
        dfdv=tuple(tm[1] for tm in terms),  # type: ignore[arg-type]
        t_init=t,
    )


def step(
    p: Params,
    s: State,
    t: float,
    omega: Sequence[float],
    load: Sequence[float],
    brake: bool | None = None,
) -> tuple[State, tuple[bool, bool, bool, bool]]:
    """Advance the observer from its state ``s`` to the new sample at ``t`` (``t > s.t``).

    Pure: returns the new state and which wheels were treated as free rolling.
    """
    h = t - s.t
    r0, kz, inertia, driven, rrk = p.r0, p.kz, p.inertia, p.driven, p.rr_factor
    fz = _clip_fz(p, load)
    om1: Floats = tuple(omega)
    rl = [0.0] * 4
    wr = [0.0] * 4
    for i in range(4):
        rl[i] = r0 - fz[i] / kz  # eq. 2
        wr[i] = om1[i] * (r0 - rrk * fz[i] / kz)  # eq. 4: omega Rr
    free = _free_rolling(p, s, brake)
    fr: tuple[bool, ...] = free
    any_free = fr[0] or fr[1] or fr[2] or fr[3]
    t_free = (s.t_free if s.t_free < t else t) if any_free else math.inf

    # Speed error seen by free-rolling undriven wheels: their (phantom) torque means vx is off.
    n = 0
    err = 0.0
    vx0 = s.vx
    t_init = s.t_init
    anchored = False
    # (not before free_delay: a released brake's torque takes its hydraulic lag to vanish)
    if any_free and p.speed_feedback > 0.0 and t - t_free >= p.free_delay:
        # the free wheels' surface speeds; a wheel the sensor reads (near) 0 on says nothing
        ref = [wr[i] for i in range(4) if fr[i] and abs(wr[i]) > 0.5 * p.feedback_speed]
        vref = sum(ref) / len(ref) if ref else 0.0
        if abs(vref) > p.feedback_speed and max(ref) - min(ref) < _FREE_SLIP * abs(vref):
            ahead = (vref - vx0) if vref > 0.0 else (vx0 - vref)
            if ahead > _FREE_SLIP * abs(vref):
                # Undriven wheels cannot run ahead of the car: the model lost the speed (a launch
                # on a law that saturates too early, say). Take the wheels' speed, restart the
                # bias and say so (degraded while the torques settle again). Wheels that lag the
                # model's speed prove nothing (they may be braking, or recovering from a lock).
                vx0, t_init, anchored = vref, t, True
            elif -ahead <= _FREE_SLIP * abs(vref):
                sd: Floats = s.dfdv
                st: Floats = s.tau
                for i in range(4):
                    # a wheel on the steep part of the law, rolling within the slip bound
                    if fr[i] and sd[i] < -_MIN_DFDV and abs(wr[i] - vref) < _FREE_SLIP * abs(vref):
                        # phantom torque = Rl dF/dvx * (vx error)
                        err += inertia[i] * st[i] / (rl[i] * sd[i])
                        n += 1
    if n:
        err /= n
        # at most _LOOP_STEP rad per sample: a longer sample period (a slow or lossy bus) lowers
        # the loop's bandwidth rather than letting the explicit loop update go unstable
        wn = p.speed_feedback if p.speed_feedback * h <= _LOOP_STEP else _LOOP_STEP / h
        # third order, triple pole at -wn: s^3 + 3 wn s^2 + 3 wn^2 s + wn^3 (the bias rate
        # integrates too, so a tyre-model error that ramps leaves no steady speed error)
        corr = -3.0 * wn * err
        bias_rate = s.bias_rate - h * wn * wn * wn * p.mass * err
        bias = s.bias + h * (bias_rate - 3.0 * wn * wn * p.mass * err)
    else:
        corr = 0.0
        bias_rate = 0.0
        bias = 0.0 if anchored or not s.bias else s.bias * math.exp(-h / p.bias_decay)
    share = bias / p.n_driven

    # Implicit theta-method vehicle speed (eq. 10/11 chassis row), solved by Newton. Each
    # iteration evaluates the forces once (eqs. 3, 5, 6, inlined: this is the hot loop); the
    # last Newton step is applied to them linearly.
    drag_k, mass, vf = p.drag_k, p.mass, p.v_floor
    f0, d0 = s.force, s.dfdv  # fixed-size: constant indices only
    a0 = (f0[0] + f0[1] + f0[2] + f0[3] - drag_k * s.vx * abs(s.vx)) / mass
    stiff = -(d0[0] + d0[1] + d0[2] + d0[3]) * h / mass
    alpha = max(0.5, 1.0 - 1.0 / stiff) if stiff > 0.0 else 0.5
    if anchored:  # the old forces belong to the lost speed: a backward-Euler step from vref
        alpha, a0 = 1.0, 0.0
    vx = vx0 + h * (a0 + corr)
    rhs0 = vx0 + h * ((1.0 - alpha) * a0 + corr)
    forces = [0.0] * 4
    dfdvs = [0.0] * 4
    c1s, c2s, c3s = p.c1, p.c2, p.c3
    for _ in range(_NEWTON_MAX):
        total: float = 0.0
        dtotal = 0.0
        av = vx if vx >= 0.0 else -vx
        if av > vf:
            inv = 1.0 / av
            sg = inv if vx > 0.0 else -inv
        else:
            inv = 1.0 / vf
            sg = 0.0
        for i in range(4):
            ds = wr[i] - vx
            g = ds * inv  # slip, eq. 3 (sign corrected, REFERENCE.md s.1)
            ag = g if g >= 0.0 else -g
            c1, c2, c3 = c1s[i], c2s[i], c3s[i]
            ex = math.exp(-c2 * ag)
            mu = c1 * (1.0 - ex) - c3 * ag  # eq. 6, odd in g
            fx = (mu if g >= 0.0 else -mu) * fz[i]  # eq. 5
            dfdv = fz[i] * (c1 * c2 * ex - c3) * (-inv - ds * sg * inv)
            if driven[i]:
                fx += share
            forces[i] = fx
            dfdvs[i] = dfdv
            total += fx
            dtotal += dfdv
        res = vx - rhs0 - h * alpha * (total - drag_k * vx * av) / mass
        dres = 1.0 - h * alpha * (dtotal - 2.0 * drag_k * av) / mass
        delta = res / (dres if dres > 0.2 else 0.2)
        vx -= delta
        if -_NEWTON_LINEAR < delta < _NEWTON_LINEAR:
            for i in range(4):
                forces[i] -= dfdvs[i] * delta
            break

    # Per wheel: the model term u (eq. 1/7, with the rolling-resistance moment), then the exact
    # first-order-hold step of the linear high-gain part (eqs. 10/11).
    cw, ct = _hold_rows(p.theta, h)
    f_r = p.f_r
    w_new = [0.0] * 4
    tau_new = [0.0] * 4
    us = [0.0] * 4
    om0: Floats = s.omega
    u0: Floats = s.u
    w0s: Floats = s.w
    t0s: Floats = s.tau
    for i in range(4):
        om = om1[i]
        m_rr = f_r * fz[i] * rl[i] * math.tanh(om / _OMEGA0) if f_r else 0.0
        u = -(rl[i] * forces[i] + m_rr) / inertia[i]
        us[i] = u
        w0, t0, o0, v0 = w0s[i], t0s[i], om0[i], u0[i]
        w_new[i] = cw[0] * w0 + cw[1] * t0 + cw[2] * o0 + cw[3] * v0 + cw[4] * om + cw[5] * u
        tau_new[i] = ct[0] * w0 + ct[1] * t0 + ct[2] * o0 + ct[3] * v0 + ct[4] * om + ct[5] * u

    new = State(
        t,
        tuple(w_new),  # type: ignore[arg-type]
        tuple(tau_new),  # type: ignore[arg-type]
        vx,
        tuple(om1),  # type: ignore[arg-type]
        tuple(us),  # type: ignore[arg-type]
        tuple(forces),  # type: ignore[arg-type]
        tuple(dfdvs),  # type: ignore[arg-type]
        # below low_speed the estimates are degraded; once above, they settle for settle_time
        t if (vx if vx >= 0.0 else -vx) < p.low_speed else t_init,
        bias,
        bias_rate,
        t_free,
    )
    return new, free


@lru_cache(maxsize=64)
def _hold_rows(theta: float, h: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """:func:`hold_coefficients` folded with the inputs ``v = (2 theta omega + u, theta^2 omega)``.

    Row ``r`` gives ``z_r(h) = c0 w0 + c1 tau0 + c2 omega0 + c3 u0 + c4 omega1 + c5 u1``.
    """
    phi, pp, qq = hold_coefficients(theta, h)
    a, b = 2.0 * theta, theta * theta
    rows = []
    for r in (0, 2):
        rows.append((
            phi[r], phi[r + 1],
            pp[r] * a + pp[r + 1] * b, pp[r],
            qq[r] * a + qq[r + 1] * b, qq[r],
        ))
    return rows[0], rows[1]


def _finite(s: State) -> bool:
    """All of the state finite? (A sum is finite only if every term is; forces and ``u`` follow
    from the others, but are checked too as they are what the next step starts from.)"""
    w, tau, f, u = s.w, s.tau, s.force, s.u
    return math.isfinite(
        s.vx + s.bias + w[0] + w[1] + w[2] + w[3] + tau[0] + tau[1] + tau[2] + tau[3]
        + f[0] + f[1] + f[2] + f[3] + u[0] + u[1] + u[2] + u[3]
    )


class Smoothed(NamedTuple):
    """State of the output smoother: the smoothed torques [N m] (before the undriven clip) and
    forces [N] at time ``t`` [s]."""

    t: float
    torque: Vec4
    force: Vec4


def raw_torques(p: Params, s: State) -> Vec4:
    """The observer's torques ``Iw tau`` [N m], before any clip or smoothing."""
    iw, tau = p.inertia, s.tau
    return (iw[0] * tau[0], iw[1] * tau[1], iw[2] * tau[2], iw[3] * tau[3])


def output(
    p: Params,
    s: State,
    reset: bool,
    resets: int,
    free: Bool4,
    smoothed: Smoothed | None = None,
) -> Estimate:
    """The estimate of state ``s`` (torques and forces from ``smoothed`` when given): undriven
    wheels' torques clipped to braking only."""
    if smoothed is None:
        torque = list(raw_torques(p, s))
        f = s.force
    else:
        torque = list(smoothed.torque)
        f = smoothed.force
    if p.n_driven < 4:
        om: Floats = s.omega
        undriven: tuple[bool, ...] = p.undriven
        for i in range(4):
            # An undriven wheel's torque can only oppose its rotation.
            if undriven[i] and (
                (om[i] > 1e-3 and torque[i] > 0.0) or (om[i] < -1e-3 and torque[i] < 0.0)
            ):
                torque[i] = 0.0
    degraded = is_degraded(p, s)
    fs = s.force
    accel = (fs[0] + fs[1] + fs[2] + fs[3] - p.drag_k * s.vx * abs(s.vx)) / p.mass
    return Estimate(s.t, tuple(torque), f, s.vx, degraded, reset, resets, free, accel)  # type: ignore[arg-type]


def is_degraded(p: Params, s: State) -> bool:
    """Low speed, standstill or just initialised: estimates not to be trusted."""
    return abs(s.vx) < p.low_speed or (s.t - s.t_init) < p.settle_time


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
    a = h / (p.smoothing + h)
    band_t = p.smoothing_band
    band_f = band_t / p.r0
    torque = [0.0, 0.0, 0.0, 0.0]
    force = [0.0, 0.0, 0.0, 0.0]
    for i in range(4):
        torque[i] = _follow(p_t[i], x_t[i], a, band_t)
        force[i] = _follow(p_f[i], x_f[i], a, band_f)
    return Smoothed(
        s.t, (torque[0], torque[1], torque[2], torque[3]), (force[0], force[1], force[2], force[3])
    )


def _follow(y: float, x: float, a: float, band: float) -> float:
    """One smoother step: ``y`` moved by the share ``a`` towards ``x``, then kept within ``band``
    of ``x``."""
    y += a * (x - y)
    return x - band if y < x - band else x + band if y > x + band else y


def _check4(name: str, values: Sequence[float]) -> Vec4:
    if len(values) != 4:
        raise ValueError(f"{name} needs 4 values (FL, FR, RL, RR), got {len(values)}")
    a, b, c, d = values
    out = (float(a), float(b), float(c), float(d))
    if not math.isfinite(out[0] + out[1] + out[2] + out[3]):
        raise ValueError(f"{name} must be finite, got {out}")
    return out


class Observer:
    """The wheel-torque observer. Feed it every wheel-speed sample at that sample's time.

    >>> obs = Observer(cfg)                                         # doctest: +SKIP
    >>> est = obs.update(t, omega, load)  # t [s], omega [rad/s] x4, load [N] x4; FL, FR, RL, RR
    """

    def __init__(self, config: Config) -> None:
        self.config = config
        self.params = Params.from_config(config)
        self.state: State | None = None
        self.resets = 0
        self._last: Estimate | None = None
        self._smoothed: Smoothed | None = None

    def reset(self) -> None:
        """Forget the state; the next update initialises from its measurement."""
        self.state = None
        self._last = None
        self._smoothed = None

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
    ) -> Estimate:
        """Take the wheel-speed sample at time ``t`` [s] and return the estimate at ``t``.

        ``omega`` [rad/s] and ``load`` [N] hold four finite values (FL, FR, RL, RR); ``brake`` is
        the brake status when the bus has one (``None`` when unknown; anything with a truth value,
        numpy's bools too). A sample not later than the previous one changes nothing and returns
        the previous estimate; a gap longer than ``observer.max_gap`` re-initialises.
        """
        # typed loosely on purpose: the compiled module checks argument types at the call, and
        # numpy scalars (float32 times, bool_ flags) must work as in pure Python
        tf = float(t)
        if not math.isfinite(tf):
            raise ValueError(f"t must be finite, got {tf}")
        return self._update(tf, omega, load, None if brake is None else bool(brake))

    def _update(
        self, t: float, omega: Sequence[float], load: Sequence[float], brake: bool | None
    ) -> Estimate:
        om = _check4("omega", omega)
        fz = _check4("load", load)
        p, s = self.params, self.state
        if s is not None and self._last is not None and t <= s.t:
            return self._last
        if s is None:
            s, reset, free = initial_state(p, t, om, fz), True, _NONE_FREE
        elif t - s.t > p.max_gap:
            s, reset, free = initial_state(p, t, om, fz), True, _NONE_FREE
            self.resets += 1
        else:
            s, free = step(p, s, t, om, fz, brake)
            reset = False
            if not _finite(s):
                s, reset, free = initial_state(p, t, om, fz), True, _NONE_FREE
                self.resets += 1
                if not _finite(s):  # cannot happen for finite inputs; never emit NaN
                    raise ArithmeticError("observer initialisation is not finite")
        self.state = s
        if p.smoothing > 0.0:
            self._smoothed = smooth(p, self._smoothed, s, reset or is_degraded(p, s))
            est = output(p, s, reset, self.resets, free, self._smoothed)
        else:
            est = output(p, s, reset, self.resets, free)
        self._last = est
        return est

    def with_theta(self, theta: float) -> Observer:
        """A fresh observer of the same configuration with another tuning ``theta`` [1/s]."""
        cfg = replace(self.config, observer=replace(self.config.observer, theta=theta))
        return Observer(cfg)
