"""A "twin" of the observer's own model (seed eq. 7), integrated finely, for exactness tests.

It integrates exactly the equations the observer assumes (same tyre law, same radii), so an
observer fed with its samples must recover the torques to within discretisation error. This is
not the independent simulator (``torque_observer.sim``): it exists to test the numerics.

Each wheel's resultant torque is ``drive_i(t) - brake_i(t) tanh(omega_i / eps)``: a brake is
friction, so it cannot reverse the wheel, and a locked wheel gets exactly the torque that holds it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from torque_observer.config import Config
from torque_observer.model import VehicleModel, rolling_radius

Profile = Callable[[float], tuple[float, float, float, float]]
BRAKE_EPS = 0.05  # rad/s


def ramp(t: float, t0: float, t1: float, a: float, b: float) -> float:
    """``a`` before ``t0``, ``b`` after ``t1``, linear between."""
    if t <= t0:
        return a
    if t >= t1:
        return b
    return a + (b - a) * (t - t0) / (t1 - t0)


@dataclass
class TwinRun:
    t: np.ndarray  # sample times [s]
    omega: np.ndarray  # (n, 4) rad/s
    load: np.ndarray  # (n, 4) N
    torque: np.ndarray  # (n, 4) N m, resultant
    force: np.ndarray  # (n, 4) N
    vx: np.ndarray  # (n,) m/s


def simulate(
    cfg: Config,
    v0: float,
    duration: float,
    drive: Profile,
    brake: Profile,
    load: Profile,
    rate_hz: float,
    t0: float = 0.0,
) -> TwinRun:
    """Integrate eq. 7 with Radau (tight tolerances) and sample it at ``rate_hz``."""
    m: VehicleModel = cfg.model()
    rr0 = [rolling_radius(m.free_radius, f, m.vertical_stiffness, m.rolling_radius_factor)
           for f in load(0.0)]

    def torques(t: float, omega: np.ndarray) -> list[float]:
        d, b = drive(t), brake(t)
        return [d[i] - b[i] * float(np.tanh(omega[i] / BRAKE_EPS)) for i in range(4)]

    def rhs(t: float, y: np.ndarray) -> list[float]:
        omega, vx = y[:4], y[4]
        dom, dvx = m.derivatives(omega, vx, load(t), torques(t, omega))
        return [*dom, dvx]

    y0 = [v0 / rr0[i] for i in range(4)] + [v0]
    n = round(duration * rate_hz) + 1
    ts = t0 + np.arange(n) / rate_hz
    sol = solve_ivp(
        rhs, (t0, ts[-1]), y0, method="Radau", t_eval=ts, rtol=1e-10, atol=1e-10, max_step=2e-3
    )
    assert sol.success, sol.message
    omega = sol.y[:4].T
    vx = sol.y[4]
    loads = np.array([load(t) for t in ts])
    tq = np.array([torques(t, omega[k]) for k, t in enumerate(ts)])
    fx = np.array([m.forces(omega[k], vx[k], loads[k]) for k in range(n)])
    return TwinRun(t=ts, omega=omega, load=loads, torque=tq, force=fx, vx=vx)


def run_observer(obs, run: TwinRun, brake: np.ndarray | None = None):
    """Feed a twin run sample by sample; return arrays (torque (n,4), force (n,4), speed (n,))."""
    tq, fx, sp, deg = [], [], [], []
    for k, t in enumerate(run.t):
        b = None if brake is None else bool(brake[k])
        e = obs.update(t, run.omega[k], run.load[k], b)
        tq.append(e.torque)
        fx.append(e.force)
        sp.append(e.speed)
        deg.append(e.degraded)
    return np.array(tq), np.array(fx), np.array(sp), np.array(deg)
