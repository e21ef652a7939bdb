"""The reference vehicle: chassis, tyres, wheels, brakes, powertrain, integrated at a fixed step.

Independent of the observer's model (:mod:`torque_observer.model` and the observer are not used):
a different tyre law (Magic Formula with relaxation and load dependence, :mod:`.tyre`), a
different rolling radius, rolling resistance and aerodynamic drag, suspension with pitch and heave,
hydraulic brakes that can lock a wheel, and a powertrain with gear shifts and driveline inertia.

Equations (SI units, wheel order FL, FR, RL, RR, forward positive):

* Chassis: ``m dvx/dt = sum Fx - 0.5 rho CdA vx |vx| - m g sin(gamma)`` on a road of grade
  angle ``gamma = atan(grade)`` (uphill, nose up, positive; the grade is a profile over the
  distance travelled, :attr:`~.params.VehicleParams.grade`); heave
  ``m z'' = dF_f + dF_r - m g (1 - cos gamma)``; pitch (nose down positive)
  ``Iy theta'' = -a dF_f + b dF_r - h sum Fx``, where ``dF_f``, ``dF_r`` are the axle suspension
  forces (spring + damper) about static equilibrium on the flat. Quasi-statically the front axle
  gains ``-h sum Fx / L``: the textbook ``m a h / L`` load transfer (on a grade the tyres' force
  that holds the car against gravity loads the rear axle the same way). Wheel loads are the
  static share plus half the axle's suspension force. Drag acts at the CG height.
* Tyre (transient, Pacejka s.7.2): the relaxed slip ``k'`` obeys
  ``sigma dk'/dt = (omega Re - vx) - |vx| k'`` and ``Fx = MF(k' + low-speed damping term, Fz)``.
  The relaxation length is the secant slip stiffness over the carcass stiffness,
  ``sigma = (Fx / k') / c_x`` (``Kx / c_x`` in the linear range), so the carcass deflection
  ``sigma k' = Fx / c_x`` stays physical when the tyre slides. At standstill this is a spring, so
  the slip stays finite at ``vx = 0`` (no division by the speed anywhere); a tyre that slides
  into a stop sticks with the force it had, on the elastic branch of the law. Below
  ``standstill_speed`` a wheel whose brake is on and that is stopped or turned back has a stuck
  patch: a Kelvin-Voigt tyre, ``dFx/dt = c_x (omega Re - vx)`` (elastic unloading with the carcass
  stiffness, not the law's flat loading branch) plus the damping as a force, up to friction.
* Wheel: ``Iw domega/dt = T_drive + T_brake - Rl Fx - M_rr``, ``Rl = R0 - Fz/kz``,
  ``Re = R0 - rolling_radius_factor Fz/kz`` (:func:`rolling_radii`), with each axle's ``R0``
  the tyre's free radius times its :attr:`~.params.VehicleParams.radius_scale` (a worn tread),
  ``M_rr = f_r Fz Rl tanh(omega/omega0)``. ``T_brake`` is dry friction: it opposes the rotation and
  can hold a stopped wheel with whatever torque is needed, up to its capacity (stick/slip is decided
  per step on the discrete update, so a locked wheel sits exactly at ``omega = 0``).
* Brakes: pedal -> line pressure with a first-order lag -> ``T = gain_axle * p``.
* Powertrain: engine full-load curve x throttle (first-order lag) x traction control; automated
  gearbox (upshift at ``shift_rpm``, torque interruption of ``shift_time``, torque ramp after);
  open differentials with an equal torque split; a slipping clutch at launch; when the clutch is
  closed the engine and gearbox inertia is coupled to the driven wheels, so the half-shaft torque
  differs from engine torque x ratio while the wheels accelerate.

Integration: semi-implicit Euler at ``integration.step`` (0.25 ms): the wheels first (with the
stick/slip friction decision), then the carcass deflection implicitly in its decay term, then the
chassis with the new forces. Tyre coefficients, the driver, the brake hydraulics and the
powertrain logic update at the record rate (1 kHz).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np

from ..errors import ScenarioError
from .driver import Driver, piecewise
from .params import G, VehicleParams
from .tyre import SURFACES, peak

_RPM = 60.0 / (2.0 * math.pi)
#: clutch states
OPEN, SLIP, LOCKED, SHIFTING = 0, 1, 2, 3
TCS_KP, TCS_KI = 0.3, 8.0  #: traction-control gains per relative slip error [-, 1/s]
_DRIVEN = {"fwd": (0, 1), "rwd": (2, 3), "awd": (0, 1, 2, 3)}


@dataclass
class SimResult:
    """Time histories at the record rate (1 kHz), arrays of shape (n,) or (n, 4) per wheel.

    ``torque`` is the resultant torque applied to each wheel by the powertrain and the brake [N m]
    (``drive + brake``; rolling resistance is not part of it); ``force`` the tyre's longitudinal
    contact force [N]; ``load`` the vertical tyre load [N]; ``omega`` [rad/s]; ``angle`` the
    unwrapped wheel angle [rad] (for the tooth-wheel sensor); ``vx`` [m/s], ``ax`` [m/s^2] its
    rate ``dvx/dt`` (gravity on a grade included); ``pitch`` [rad] the body's pitch against the
    road, nose down positive; ``grade`` [rad] the road's grade angle, uphill positive.
    """

    time: np.ndarray
    vx: np.ndarray
    ax: np.ndarray
    omega: np.ndarray
    angle: np.ndarray
    load: np.ndarray
    torque: np.ndarray
    force: np.ndarray
    drive: np.ndarray
    brake_torque: np.ndarray
    slip: np.ndarray
    pressure: np.ndarray
    pedal: np.ndarray
    throttle: np.ndarray
    gear: np.ndarray
    engine_rpm: np.ndarray
    clutch: np.ndarray
    pitch: np.ndarray
    heave: np.ndarray
    brake: np.ndarray  #: 0/1 brake flag (line pressure above the threshold)
    grade: np.ndarray  #: [rad] road grade angle under the car, uphill positive
    energy: dict[str, float] = field(default_factory=dict)
    params: VehicleParams = field(default_factory=VehicleParams)


def _curve(points: tuple[tuple[float, float], ...], rpm: float) -> float:
    if rpm <= points[0][0]:
        return points[0][1]
    for (r0, t0), (r1, t1) in pairwise(points):
        if rpm <= r1:
            return t0 + (t1 - t0) * (rpm - r0) / (r1 - r0)
    return 0.0


def _elastic_slip(
    force: float, b: float, c: float, d: float, e: float, k_peak: float, sign: float
) -> float:
    """The slip on ``[0, k_peak]`` where the Magic Formula gives ``force`` (bisection), signed."""
    target = min(force, d)
    lo, hi = 0.0, k_peak
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        x = b * mid
        if d * math.sin(c * math.atan(x - e * (x - math.atan(x)))) < target:
            lo = mid
        else:
            hi = mid
    return math.copysign(0.5 * (lo + hi), sign)


def static_loads(p: VehicleParams) -> tuple[float, float]:
    """Static vertical load per wheel ``(front, rear)`` [N] from the CG position."""
    ch = p.chassis
    w = ch.mass * G
    return 0.5 * w * ch.front_weight, 0.5 * w * (1.0 - ch.front_weight)


def free_radii(p: VehicleParams) -> tuple[float, float, float, float]:
    """Each wheel's free radius R0 [m]: the tyre's, times its axle's ``radius_scale``."""
    r0 = p.tyre.free_radius
    f, r = p.radius_scale
    return (r0 * f, r0 * f, r0 * r, r0 * r)


def rolling_radii(p: VehicleParams, load: np.ndarray) -> np.ndarray:
    """The effective rolling radius ``Re`` [m] of each wheel (n, 4) at the loads ``load`` [N]
    (n, 4) of a run (:attr:`SimResult.load`): the truth of what a wheel rolls per radian."""
    ty = p.tyre
    return (np.asarray(free_radii(p))[None, :]
            - ty.rolling_radius_factor * np.maximum(load, 50.0) / ty.vertical_stiffness)


def simulate(
    p: VehicleParams, driver: Driver, duration: float, initial_speed: float = 0.0
) -> SimResult:
    """Integrate the vehicle for ``duration`` seconds under ``driver``; return the histories."""
    if p.surface not in SURFACES:
        raise ScenarioError([("surface", f"unknown {p.surface!r}; one of {', '.join(SURFACES)}")])
    ch, ty, br, pt, ig = p.chassis, p.tyre, p.brakes, p.powertrain, p.integration
    h = ig.step
    n_sub = max(1, round(1.0 / (ig.record_rate * h)))
    dt_c = n_sub * h
    n_rec = round(duration / dt_c) + 1
    mf = p.magic_formula or SURFACES[p.surface]
    scale = (p.friction_scale[0],) * 2 + (p.friction_scale[1],) * 2
    iw = ty.wheel_inertia
    m, hcg, iy = ch.mass, ch.cg_height, ch.pitch_inertia
    a, b = ch.cg_to_front, ch.cg_to_rear
    kf, kr = ch.spring_front, ch.spring_rear
    kt = ty.vertical_stiffness
    # tyre compliance in series with the suspension spring
    kf_eff, kr_eff = kf * kt / (kf + kt), kr * kt / (kr + kt)
    cf, cr = ch.damper_front, ch.damper_rear
    fzf0, fzr0 = static_loads(p)
    aero = 0.5 * ch.air_density * ch.cda
    r0w, rfac = free_radii(p), ty.rolling_radius_factor
    cx, smin = ty.carcass_stiffness, ty.min_relaxation
    clow, vlow, cd = ty.low_speed_damping, ty.low_speed, ty.carcass_damping
    vst = ty.standstill_speed
    fr, om0 = ty.rolling_resistance, ty.rolling_omega0
    kb = (br.front_gain, br.front_gain, br.rear_gain, br.rear_gain)
    alpha_b = 1.0 - math.exp(-dt_c / br.lag)
    alpha_e = 1.0 - math.exp(-dt_c / pt.throttle_lag)
    driven = _DRIVEN.get(pt.drivetrain)
    if driven is None:
        raise ScenarioError(
            [("powertrain.drivetrain", f"unknown {pt.drivetrain!r}; one of fwd, rwd, awd")]
        )
    is_driven = [i in driven for i in range(4)]
    nd = len(driven)
    gears, fd, eta, je = pt.gears, pt.final_drive, pt.efficiency, pt.engine_inertia
    c_mf, e_mf = mf.c, mf.e
    kpk0 = peak(mf, mf.fz0, n=2001)[1]  # slip at the peak force, nominal load
    b_nom = mf.coefficients(mf.fz0)[0]
    v_stick = 0.3  # [m/s]

    # state
    fz = [fzf0, fzf0, fzr0, fzr0]
    re = [r0w[i] - rfac * fz[i] / kt for i in range(4)]
    vx = float(initial_speed)
    omega = [vx / re[i] for i in range(4)]
    krel = [0.0] * 4  # transient (relaxed) slip k' per wheel
    sig = [0.1] * 4
    phi = [0.0] * 4
    z = zd = th = thd = 0.0
    pressure = 0.0
    te = 0.0  # engine torque [N m]
    tcs = tcs_i = 1.0
    state = OPEN
    gear = 0  # index into gears
    shift_timer = 0.0
    engage = 1.0
    release_rate = 0.0
    coupled_c = False
    ax = ax_meas = 0.0
    pedal = throttle = 0.0
    e_brake = e_slip = e_rr = e_aero = e_drive = e_grav = 0.0
    # the road's grade under the car, from the distance travelled (refreshed at the record
    # rate): its angle, the gravity along the road and the loss of normal load [m/s^2]
    grade_pts = p.grade
    dist = gamma = g_along = g_normal = 0.0
    # per-wheel tyre coefficients (refreshed at the record rate)
    bb = [0.0] * 4
    dd = [0.0] * 4
    kx = [1.0] * 4
    kpk = [0.2] * 4
    rl = list(r0w)
    mrr = [0.0] * 4
    cap = [0.0] * 4
    ts = [0.0] * 4
    tb = [0.0] * 4
    fx = [0.0] * 4
    held = [False] * 4
    slope = [0.0] * 4  # dFx/dk' of a held wheel's tyre at its relaxed slip [N]

    def preselect(w_mean: float) -> int:
        for gi, ratio in enumerate(gears):
            if ratio * fd * w_mean * _RPM <= pt.cruise_rpm:
                return gi
        return len(gears) - 1

    gear = preselect(sum(omega[i] for i in driven) / nd)
    rec = np.empty((n_rec, 46))
    n_total = (n_rec - 1) * n_sub + 1
    pi = math.pi
    atan, sin, tanh = math.atan, math.sin, math.tanh

    for k in range(n_total):
        if k % n_sub == 0:
            # ---- control rate: tyre coefficients, driver, hydraulics, powertrain, record
            t = k * h
            fz = [fzf0 + 0.5 * (2 * (kf_eff * (a * th - z) + cf * (a * thd - zd))), 0.0,
                  fzr0 + 0.5 * (2 * (kr_eff * (-z - b * th) + cr * (-zd - b * thd))), 0.0]
            fz[1], fz[3] = fz[0], fz[2]
            for i in range(4):
                f = max(fz[i], 50.0)
                dfz = (f - mf.fz0) / mf.fz0
                mu = mf.d * (1.0 + mf.p_d2 * dfz)
                kpf = mf.b * c_mf * mf.d * (1.0 + mf.p_k2 * dfz) * math.exp(mf.p_k3 * dfz)
                bb[i] = kpf / (c_mf * mu)
                dd[i] = mu * f * scale[i]
                kx[i] = kpf * f * scale[i]
                kpk[i] = kpk0 * b_nom / bb[i]
                re[i] = r0w[i] - rfac * f / kt
                rl[i] = r0w[i] - f / kt
                mrr[i] = fr * f * rl[i]
            if grade_pts:
                gamma = math.atan(piecewise(grade_pts, dist))
                g_along = G * math.sin(gamma)
                g_normal = G * (1.0 - math.cos(gamma))
            if k == 0:
                # start in steady free rolling: the tyre force balances the rolling resistance
                for i in range(4):
                    kap0 = -fr * max(fz[i], 50.0) / kx[i] if vx > 0.0 else 0.0
                    krel[i] = kap0
                    omega[i] = vx * (1.0 + kap0) / re[i]
            ax_meas += (ax - ax_meas) * min(1.0, dt_c / 0.02)
            pedal, throttle = driver.control(t, vx, ax_meas, dt_c)
            p_cmd = min(br.max_pressure, br.pedal_gain * max(0.0, pedal - br.pedal_preload))
            pressure += (p_cmd - pressure) * alpha_b
            for i in range(4):
                cap[i] = kb[i] * pressure
            w_mean = sum(omega[i] for i in driven) / nd
            # gearbox / clutch logic. Torque is ramped out over release_time before the clutch
            # opens (a shift, or the throttle released), as an automated gearbox does, and the
            # clutch opens once it carries (almost) no torque.
            want = throttle > 0.01 and pedal < br.pedal_preload
            releasing = False
            unloaded = abs(ts[driven[0]]) < 20.0
            if state == SHIFTING:
                shift_timer -= dt_c
                releasing = (te > 0.0 or not unloaded) and shift_timer > 0.05
                if shift_timer <= 0.0:
                    gear += 1
                    state = LOCKED if want else OPEN
                    releasing = False
                    te = 0.0
                    engage = 0.0
            elif want:
                if state == OPEN:
                    gear = preselect(w_mean)
                    rpm_g = gears[gear] * fd * w_mean * _RPM
                    state = SLIP if rpm_g < pt.launch_rpm else LOCKED
                    engage = 0.0
                elif state == SLIP:
                    if gears[gear] * fd * w_mean * _RPM >= pt.launch_rpm:
                        state = LOCKED
                elif (state == LOCKED and gear < len(gears) - 1
                      and gears[gear] * fd * w_mean * _RPM >= pt.shift_rpm):
                    state = SHIFTING
                    shift_timer = pt.shift_time
                    releasing = True
            elif state in (SLIP, LOCKED) and (te > 0.0 or (state == LOCKED and not unloaded)):
                releasing = True
            else:
                state = OPEN
                gear = preselect(w_mean)
            ratio = gears[gear] * fd
            rpm = pt.launch_rpm if state == SLIP else max(pt.idle_rpm, ratio * w_mean * _RPM)
            # traction control: a PI loop on the driven wheels' slip that scales the torque
            # reaching the wheels (engine intervention plus brake-based TCS, no engine lag)
            if pt.traction_control and state in (SLIP, LOCKED):
                sl = max((omega[i] * re[i] - vx) / max(abs(vx), 2.0) for i in driven)
                err_s = (sl - pt.tcs_slip) / pt.tcs_slip
                tcs_i = min(1.0, max(0.05, tcs_i - dt_c * TCS_KI * err_s))
                tcs = min(1.0, max(0.05, tcs_i - TCS_KP * err_s))
            else:
                tcs_i = tcs = 1.0
            if releasing:
                if release_rate <= 0.0:
                    release_rate = max(te, 1.0) / pt.release_time
                te = max(0.0, te - release_rate * dt_c)
            else:
                release_rate = 0.0
                firing = state in (SLIP, LOCKED)
                te_cmd = _curve(pt.torque_curve, rpm) * throttle if firing else 0.0
                te += (te_cmd - te) * alpha_e
            coupled_c = state == LOCKED or (state == SHIFTING and releasing)
            engage = min(1.0, engage + dt_c / pt.engage_time) if pt.engage_time > 0 else 1.0
            record = True
            omega_rec = list(omega)
            phi_rec = list(phi)
            fz_rec = list(fz)
        else:
            record = False

        # ---- tyre forces and wheel torques
        avx = abs(vx)
        wlow = 0.5 * (1.0 + math.cos(pi * avx / vlow)) if avx < vlow else 0.0
        wst = 0.5 * (1.0 + math.cos(pi * avx / vst)) if avx < vst else 0.0
        q = [0.0] * 4
        for i in range(4):
            s = omega[i] * re[i] - vx
            # carcass damping (all speeds) and low-speed damping act on the deflection rate
            # sigma dk'/dt = s - |vx| k': no bias in steady state
            kap = krel[i] + (cd + wlow * clow) / kx[i] * (s - avx * krel[i])
            x = bb[i] * kap
            f = dd[i] * sin(c_mf * atan(x - e_mf * (x - atan(x))))
            # a wheel the brake holds, nearly stopped: its contact patch sticks, and the tyre is
            # a Kelvin-Voigt element: the carcass spring plus a damper in parallel, acting on the
            # force (not through the law's slope, which vanishes near the peak), up to friction
            held[i] = wst > 0.0 and cap[i] > 0.0 and omega[i] <= 0.0
            if held[i]:
                x = bb[i] * krel[i]
                ph = x - e_mf * (x - atan(x))
                cang = c_mf * atan(ph)
                slope[i] = (dd[i] * math.cos(cang) * c_mf / (1.0 + ph * ph) * bb[i]
                            * (1.0 - e_mf + e_mf / (1.0 + x * x)))
                f_kv = dd[i] * sin(cang) + (cd + wlow * clow) * (s - avx * krel[i])
                f += wst * (max(-dd[i], min(dd[i], f_kv)) - f)
            # relaxation length from the secant slip stiffness: Kx/c_x in the linear range,
            # shorter as the tyre saturates, so the carcass deflection sigma k' = Fx/c_x stays
            # physical when the tyre slides
            ak = abs(kap)
            sec = abs(f) / ak if ak > 1e-3 else kx[i]
            sig[i] = max(min(sec, kx[i]) / cx, smin)
            fx[i] = f
            q[i] = -rl[i] * f - mrr[i] * tanh(omega[i] / om0)

        coupled = coupled_c
        if coupled:
            tq = te * engage * tcs
            sinv = sum(1.0 / iw[i] for i in driven)
            sq = 0.0
            for i in driven:
                tbi = -cap[i] if omega[i] > 0 else (cap[i] if omega[i] < 0 else 0.0)
                tb[i] = tbi
                sq += (q[i] + tbi) / iw[i]
            tsh = (tq - je * ratio * sq / nd) / (je * ratio * sinv / nd + nd / (eta * ratio))
            for i in driven:
                ts[i] = tsh
        elif state == SLIP:
            tsh = eta * ratio * te * engage * tcs / nd
            for i in driven:
                ts[i] = tsh
        else:
            for i in driven:
                ts[i] = 0.0

        for i in range(4):
            w = omega[i]
            tother = ts[i] + q[i]
            if coupled and is_driven[i]:
                w_new = w + h * (tother + tb[i]) / iw[i]
            else:
                c = cap[i]
                if c > 0.0:
                    sgn = 1.0 if w > 0.0 else (-1.0 if w < 0.0 else 0.0)
                    trial = w + h * (tother - c * sgn) / iw[i]
                    if sgn == 0.0 or trial * w <= 0.0:
                        treq = -(iw[i] * w / h + tother)
                        if abs(treq) <= c:
                            tbi = treq
                            w_new = 0.0
                        else:
                            tbi = c if treq > 0 else -c
                            w_new = w + h * (tother + tbi) / iw[i]
                    else:
                        tbi = -c * sgn
                        w_new = trial
                else:
                    tbi = 0.0
                    w_new = w + h * tother / iw[i]
                tb[i] = tbi
            # energy bookkeeping (trapezoidal in omega)
            wm = 0.5 * (w + w_new)
            e_brake -= tb[i] * wm * h
            e_drive += ts[i] * wm * h
            e_rr -= (q[i] + rl[i] * fx[i]) * wm * h
            e_slip += fx[i] * (rl[i] * wm - vx) * h
            omega[i] = w_new
            phi[i] += h * wm
            s_new = w_new * re[i] - vx
            k_new = (krel[i] + h * s_new / sig[i]) / (1.0 + h * avx / sig[i])
            if held[i]:
                # stuck patch: the deflection Fx/c_x follows the hub's travel with the full
                # carcass stiffness (elastic unloading), not along the law's flat loading branch
                k_el = krel[i] + h * cx * (s_new - avx * krel[i]) / max(slope[i], 1e-3 * kx[i])
                k_new += wst * (max(-kpk[i], min(kpk[i], k_el)) - k_new)
            if avx < v_stick and abs(k_new) > kpk[i]:
                # nearly stopped while sliding: the patch sticks, holding the force it had on
                # the elastic (rising) branch of the law, from where it can only unload
                k_new = _elastic_slip(abs(f), bb[i], c_mf, dd[i], e_mf, kpk[i], k_new)
            krel[i] = k_new

        if record:
            j = k // n_sub
            sfx0 = fx[0] + fx[1] + fx[2] + fx[3]
            rec[j, 0] = t
            rec[j, 1] = vx
            rec[j, 2] = (sfx0 - aero * vx * avx) / m - g_along
            rec[j, 3:7] = omega_rec
            rec[j, 7:11] = phi_rec
            rec[j, 11:15] = fz_rec
            rec[j, 15:19] = [ts[i] + tb[i] for i in range(4)]
            rec[j, 19:23] = fx
            rec[j, 23:27] = ts
            rec[j, 27:31] = tb
            rec[j, 31:35] = [(omega_rec[i] * re[i] - vx) / max(avx, 0.1) for i in range(4)]
            rec[j, 35] = pressure
            rec[j, 36] = pedal
            rec[j, 37] = throttle
            rec[j, 38] = gear + 1 if state != OPEN else 0
            rec[j, 39] = rpm if state in (SLIP, LOCKED, SHIFTING) else 0.0
            rec[j, 40] = state
            rec[j, 41] = th
            rec[j, 42] = z
            rec[j, 43] = 1.0 if pressure > br.pressure_threshold else 0.0
            rec[j, 44] = gamma
        # ---- chassis
        sfx = fx[0] + fx[1] + fx[2] + fx[3]
        fa = aero * vx * avx
        ax = (sfx - fa) / m - g_along
        e_aero += fa * vx * h
        e_grav += m * g_along * vx * h
        dff = 2.0 * (kf_eff * (a * th - z) + cf * (a * thd - zd))
        dfr = 2.0 * (kr_eff * (-z - b * th) + cr * (-zd - b * thd))
        zd += h * (dff + dfr) / m - h * g_normal
        thd += h * (-a * dff + b * dfr - hcg * sfx) / iy
        z += h * zd
        th += h * thd
        dist += h * vx
        vx += h * ax

    if not np.all(np.isfinite(rec[:, :45])):
        raise ScenarioError("the simulation diverged (non-finite state); check the scenario")
    energy = {
        "brakes": e_brake, "drive": e_drive, "rolling": e_rr, "slip": e_slip, "aero": e_aero,
        "gravity": e_grav,  #: work against gravity on a grade (the potential energy gained)
    }
    return SimResult(
        time=rec[:, 0].copy(), vx=rec[:, 1].copy(), ax=rec[:, 2].copy(),
        omega=rec[:, 3:7].copy(), angle=rec[:, 7:11].copy(), load=rec[:, 11:15].copy(),
        torque=rec[:, 15:19].copy(), force=rec[:, 19:23].copy(), drive=rec[:, 23:27].copy(),
        brake_torque=rec[:, 27:31].copy(), slip=rec[:, 31:35].copy(), pressure=rec[:, 35].copy(),
        pedal=rec[:, 36].copy(), throttle=rec[:, 37].copy(), gear=rec[:, 38].copy(),
        engine_rpm=rec[:, 39].copy(), clutch=rec[:, 40].copy(), pitch=rec[:, 41].copy(),
        heave=rec[:, 42].copy(), brake=rec[:, 43].copy(), grade=rec[:, 44].copy(), energy=energy,
        params=p,
    )
