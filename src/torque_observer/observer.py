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
* **Implicit vehicle speed.** ``vx`` is stiff at low speed (the tyre slope divided by ``vx``); it is
  advanced with backward Euler (L-stable, exact for constant acceleration), solved by Newton.
* **Drivetrain.** Undriven wheels (``fwd``: rear, ``rwd``: front) can only brake: their reported
  torque is clipped to oppose the rotation. When they roll free (brake status off, or no brake
  status and the driven axle in traction) their torque is known to be ~0, so any torque the
  observer still sees there is a *phantom* caused by a wrong ``vx``: it is turned into a speed
  error through the tyre slope and fed back, proportional and integral, to ``vx`` and to a force
  bias ``B`` of the driven axle (natural frequency ``speed_feedback``). Free-rolling wheels are a
  speed sensor, so the driven axle's total force is then fixed by the car's acceleration rather
  than by the tyre law: ``B`` converges to the tyre model's error on the driven axle, which
  removes the seed's phantom rear torque (its Fig. 12a) and the driven wheels' share of the tyre
  mismatch, without losing braking estimates on the undriven wheels. Out of free rolling ``B``
  decays (``bias_decay``), as the mismatch in traction says little about braking.
* **Low speed.** The slip denominator is floored at ``v_floor``, so the model stays finite through
  standstill and reversing; below ``low_speed`` the estimate is flagged ``degraded``.
* **Guard.** Non-finite states re-initialise the observer from the current measurement, reported
  in ``Estimate.reset`` and counted in ``Estimate.resets``.

The step is a pure function of ``(state, params, sample)``; :class:`Observer` only holds state.
Plain floats (``math``) are used: a four-wheel update is too small for numpy to pay off.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

from .config import Config
from .model import (
    ROLLING_RADIUS_FACTOR,
    ROLLING_RESISTANCE_OMEGA0,
)

Vec4 = tuple[float, float, float, float]

#: Newton iterations of the implicit speed step, and their tolerance [m/s].
_NEWTON_MAX = 4
_NEWTON_TOL = 1e-7
#: Steepest-first: a free-rolling wheel whose tyre force changes less than this with vx [N s/m]
#: (past the friction peak, or unloaded) says nothing about the speed and is left out.
_MIN_DFDV = 100.0


@dataclass(frozen=True)
class Params:
    """Everything the step needs, resolved once from a :class:`~torque_observer.config.Config`."""

    theta: float
    mass: float
    inertia: Vec4
    r0: float
    kz: float
    c1: Vec4
    c2: Vec4
    c3: Vec4
    v_floor: float
    low_speed: float
    drag_k: float  #: 0.5 rho CdA [kg/m]
    f_r: float
    driven: tuple[bool, bool, bool, bool]
    speed_feedback: float  #: natural frequency of the speed/bias loop [rad/s]
    bias_decay: float  #: time constant of the bias outside free rolling [s]
    n_driven: int
    traction_threshold: float
    max_gap: float
    settle_time: float  #: [s] flagged degraded for this long after an initialisation

    @classmethod
    def from_config(cls, cfg: Config) -> Params:
        v, o, tires = cfg.vehicle, cfg.observer, cfg.tire.per_wheel
        return cls(
            theta=o.theta,
            mass=v.mass,
            inertia=v.wheel_inertia,
            r0=v.free_radius,
            kz=v.vertical_stiffness,
            c1=tuple(t.c1 for t in tires),  # type: ignore[arg-type]
            c2=tuple(t.c2 for t in tires),  # type: ignore[arg-type]
            c3=tuple(t.c3 for t in tires),  # type: ignore[arg-type]
            v_floor=o.v_floor,
            low_speed=o.low_speed,
            drag_k=0.5 * v.air_density * v.drag_area,
            f_r=v.rolling_resistance,
            driven=v.driven,
            speed_feedback=o.speed_feedback,
            bias_decay=o.bias_decay,
            n_driven=sum(v.driven),
            traction_threshold=o.traction_threshold,
            max_gap=o.max_gap,
            settle_time=max(10.0 / o.theta, 0.05),
        )


@dataclass(frozen=True)
class State:
    """Observer state at sample time ``t``, plus the inputs of that sample (for the hold)."""

    t: float
    w: Vec4  #: estimated wheel speeds [rad/s]
    tau: Vec4  #: estimated torque / inertia [rad/s^2]
    vx: float  #: estimated vehicle speed [m/s]
    omega: Vec4  #: measured wheel speeds of the sample [rad/s]
    u: Vec4  #: model acceleration -(Rl Fx + M_rr)/Iw at the sample [rad/s^2]
    force: Vec4  #: tyre forces at the sample [N]
    t_init: float  #: time of the last initialisation [s]
    bias: float = 0.0  #: force bias of the driven axle, all driven wheels together [N]


@dataclass(frozen=True)
class Estimate:
    """One observer output, at the wheel-speed sample time ``t`` [s]. Order FL, FR, RL, RR.

    ``torque`` [N m] is the resultant torque applied to each wheel (> 0 drives, < 0 brakes when
    rolling forward); ``force`` [N] the longitudinal tyre forces (> 0 pushes the car forward);
    ``speed`` [m/s] the vehicle speed. ``degraded`` says the torques are not to be trusted (low
    speed, standstill, or just initialised); ``reset`` that this update re-initialised the
    observer; ``resets`` counts re-initialisations after the first; ``free_rolling`` says which
    wheels were taken to roll without torque on this update.
    """

    t: float
    torque: Vec4
    force: Vec4
    speed: float
    degraded: bool
    reset: bool
    resets: int
    free_rolling: tuple[bool, bool, bool, bool] = (False, False, False, False)


def _hold_coefficients(theta: float, h: float) -> tuple[tuple[float, ...], ...]:
    """Exact first-order-hold discretisation of ``z' = A z + v(t)``, ``A = [[-2th, 1], [-th^2, 0]]``.

    Returns ``(Phi, P, Q)`` as row-major 2x2 tuples with ``z(h) = Phi z(0) + P v(0) + Q v(h)`` for
    ``v`` linear over ``[0, h]``. ``Phi = exp(A h) = e^{-x} [[1-x, h], [-th^2 h, 1+x]]`` (x = th h);
    ``P = N / h``, ``Q = M0 - N / h`` with ``M0 = int_0^h Phi``, ``N = int_0^h r Phi(r) dr``.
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
    p = tuple(v / h for v in n)
    q = tuple(m0[k] - p[k] for k in range(4))
    return phi, p, q


def _wheel_terms(
    p: Params, i: int, omega: float, vx: float, fz: float, bias: float = 0.0
) -> tuple[float, float, float]:
    """Tyre force [N], its derivative in ``vx`` [N s/m], and ``u`` [rad/s^2] of wheel ``i``.

    ``bias`` [N] is added to the force of this wheel (the driven axle's share of ``B``).
    """
    rl = p.r0 - fz / p.kz  # eq. 2
    rr = p.r0 - ROLLING_RADIUS_FACTOR * fz / p.kz  # eq. 4
    a = abs(vx)
    d = a if a > p.v_floor else p.v_floor
    g = (omega * rr - vx) / d  # eq. 3, sign corrected (REFERENCE.md s.1)
    ag = abs(g)
    c1, c2, c3 = p.c1[i], p.c2[i], p.c3[i]
    ex = math.exp(-c2 * ag)
    mu = c1 * (1.0 - ex) - c3 * ag  # eq. 6
    if g < 0.0:
        mu = -mu
    fx = mu * fz + bias  # eq. 5
    dg = -1.0 / d if a <= p.v_floor else -1.0 / d - (omega * rr - vx) * math.copysign(1.0, vx) / (
        d * d
    )
    dfdv = fz * (c1 * c2 * ex - c3) * dg
    m_rr = p.f_r * fz * rl * math.tanh(omega / ROLLING_RESISTANCE_OMEGA0) if p.f_r else 0.0
    u = -(rl * fx + m_rr) / p.inertia[i]  # eq. 1/7
    return fx, dfdv, u


def _clip_fz(p: Params, load: Sequence[float]) -> Vec4:
    """Loads clipped to what the model can take: >= 0 and a loaded radius >= R0 / 2."""
    top = 0.5 * p.r0 * p.kz
    return tuple(min(max(float(f), 0.0), top) for f in load)  # type: ignore[return-value]


def _free_rolling(p: Params, s: State, brake: bool | None) -> tuple[bool, bool, bool, bool]:
    """Which undriven wheels carry no torque now (their torque is known: ~0)."""
    if all(p.driven):
        return (False, False, False, False)
    if brake is None:
        # Without a brake signal: braking while the driven axle delivers traction is excluded.
        drive = sum(p.inertia[i] * s.tau[i] for i in range(4) if p.driven[i])
        direction = 1.0 if s.vx >= 0.0 else -1.0
        free = drive * direction > p.traction_threshold and abs(s.vx) > p.low_speed
    else:
        free = not brake
    return tuple(free and not p.driven[i] for i in range(4))  # type: ignore[return-value]


def initial_state(p: Params, t: float, omega: Sequence[float], load: Sequence[float]) -> State:
    """State from a first measurement: wheels at rest relative to the model (no acceleration)."""
    fz = _clip_fz(p, load)
    rr = [p.r0 - ROLLING_RADIUS_FACTOR * f / p.kz for f in fz]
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
    fz = _clip_fz(p, load)
    free = _free_rolling(p, s, brake)

    # Speed error seen by free-rolling undriven wheels: their (phantom) torque means vx is off.
    err = 0.0
    n = 0
    if any(free) and p.speed_feedback > 0.0:
        for i in range(4):
            if free[i]:
                _, dfdv, _ = _wheel_terms(p, i, s.omega[i], s.vx, fz[i])
                if dfdv > -_MIN_DFDV:
                    continue
                slope = (p.r0 - fz[i] / p.kz) * dfdv  # d(phantom torque)/d(vx error) < 0
                err += p.inertia[i] * s.tau[i] / slope  # estimated vx error [m/s]
                n += 1
    if n:
        err /= n
        wn = p.speed_feedback
        corr = -2.0 * wn * err  # proportional, critically damped with the integral below
        bias = s.bias - h * wn * wn * p.mass * err
    else:
        corr = 0.0
        bias = s.bias * math.exp(-h / p.bias_decay)
    share = bias / p.n_driven

    # Implicit (backward Euler) vehicle speed, eq. 10/11 chassis row, solved by Newton.
    vx = s.vx + h * ((sum(s.force) - p.drag_k * s.vx * abs(s.vx)) / p.mass + corr)
    forces: list[float] = [0.0] * 4
    us: list[float] = [0.0] * 4
    for _ in range(_NEWTON_MAX):
        total = 0.0
        dtotal = 0.0
        for i in range(4):
            fx, dfdv, u = _wheel_terms(p, i, omega[i], vx, fz[i], share if p.driven[i] else 0.0)
            forces[i] = fx
            us[i] = u
            total += fx
            dtotal += dfdv
        drag = p.drag_k * vx * abs(vx)
        g = vx - s.vx - h * ((total - drag) / p.mass + corr)
        dg = 1.0 - h * (dtotal - 2.0 * p.drag_k * abs(vx)) / p.mass
        delta = g / max(dg, 0.2)
        vx -= delta
        if abs(delta) < _NEWTON_TOL:
            break
    # The forces and u were evaluated at the last iterate, within _NEWTON_TOL of vx.

    # Exact first-order-hold step of each wheel's linear high-gain part (eqs. 10/11).
    phi, pp, qq = _hold_coefficients(p.theta, h)
    th, th2 = p.theta, p.theta * p.theta
    w_new = [0.0] * 4
    tau_new = [0.0] * 4
    for i in range(4):
        a0, b0 = 2.0 * th * s.omega[i] + s.u[i], th2 * s.omega[i]
        a1, b1 = 2.0 * th * omega[i] + us[i], th2 * omega[i]
        w0, t0 = s.w[i], s.tau[i]
        w_new[i] = (
            phi[0] * w0 + phi[1] * t0 + pp[0] * a0 + pp[1] * b0 + qq[0] * a1 + qq[1] * b1
        )
        tau_new[i] = (
            phi[2] * w0 + phi[3] * t0 + pp[2] * a0 + pp[3] * b0 + qq[2] * a1 + qq[3] * b1
        )

    new = State(
        t=t,
        w=tuple(w_new),  # type: ignore[arg-type]
        tau=tuple(tau_new),  # type: ignore[arg-type]
        vx=vx,
        omega=tuple(float(o) for o in omega),  # type: ignore[arg-type]
        u=tuple(us),  # type: ignore[arg-type]
        force=tuple(forces),  # type: ignore[arg-type]
        t_init=s.t_init,
        bias=bias,
    )
    return new, free


def _finite(s: State) -> bool:
    return all(math.isfinite(v) for v in (*s.w, *s.tau, s.vx, *s.force, *s.u, s.bias))


def output(
    p: Params, s: State, reset: bool, resets: int, free: tuple[bool, bool, bool, bool]
) -> Estimate:
    """The estimate of state ``s``: undriven wheels' torques clipped to braking only."""
    torque = []
    for i in range(4):
        tq = p.inertia[i] * s.tau[i]
        if not p.driven[i] and abs(s.omega[i]) > 1e-3:
            # An undriven wheel's torque can only oppose its rotation.
            tq = min(tq, 0.0) if s.omega[i] > 0.0 else max(tq, 0.0)
        torque.append(tq)
    degraded = abs(s.vx) < p.low_speed or (s.t - s.t_init) < p.settle_time
    return Estimate(
        t=s.t,
        torque=tuple(torque),  # type: ignore[arg-type]
        force=s.force,
        speed=s.vx,
        degraded=degraded,
        reset=reset,
        resets=resets,
        free_rolling=free,
    )


def _check4(name: str, values: Sequence[float]) -> Vec4:
    if len(values) != 4:
        raise ValueError(f"{name} needs 4 values (FL, FR, RL, RR), got {len(values)}")
    out = tuple(float(v) for v in values)
    if not all(math.isfinite(v) for v in out):
        raise ValueError(f"{name} must be finite, got {out}")
    return out  # type: ignore[return-value]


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

    def reset(self) -> None:
        """Forget the state; the next update initialises from its measurement."""
        self.state = None
        self._last = None

    @property
    def estimate(self) -> Estimate | None:
        """The latest estimate (``None`` before the first update or after ``reset``)."""
        return self._last

    def update(
        self,
        t: float,
        omega: Sequence[float],
        load: Sequence[float],
        brake: bool | None = None,
    ) -> Estimate:
        """Take the wheel-speed sample at time ``t`` [s] and return the estimate at ``t``.

        ``omega`` [rad/s] and ``load`` [N] hold four finite values (FL, FR, RL, RR); ``brake`` is
        the brake status when the bus has one (``None`` when unknown). A sample not later than the
        previous one changes nothing and returns the previous estimate; a gap longer than
        ``observer.max_gap`` re-initialises.
        """
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"t must be finite, got {t}")
        om = _check4("omega", omega)
        fz = _check4("load", load)
        p, s = self.params, self.state
        if s is not None and self._last is not None and t <= s.t:
            return self._last
        if s is None:
            s, reset, free = initial_state(p, t, om, fz), True, (False,) * 4
        elif t - s.t > p.max_gap:
            s, reset, free = initial_state(p, t, om, fz), True, (False,) * 4
            self.resets += 1
        else:
            s, free = step(p, s, t, om, fz, brake)  # type: ignore[assignment]
            reset = False
            if not _finite(s):
                s, reset, free = initial_state(p, t, om, fz), True, (False,) * 4
                self.resets += 1
                if not _finite(s):  # cannot happen for finite inputs; never emit NaN
                    raise ArithmeticError("observer initialisation is not finite")
        self.state = s
        est = output(p, s, reset, self.resets, free)  # type: ignore[arg-type]
        self._last = est
        return est

    def with_theta(self, theta: float) -> Observer:
        """A fresh observer of the same configuration with another tuning ``theta`` [1/s]."""
        cfg = replace(self.config, observer=replace(self.config.observer, theta=theta))
        return Observer(cfg)
