"""The observer's state between samples and its output, :class:`Estimate` (order FL, FR, RL, RR)."""

from __future__ import annotations

import math
from typing import NamedTuple

from .aided import AidState
from .params import Floats, Vec4


class LoopState(NamedTuple):
    """State of the drivetrain's speed/bias loop (:mod:`.drivetrain`; a project extension)."""

    bias: float = 0.0  #: force bias of the driven axle, all driven wheels together [N]
    bias_rate: float = 0.0  #: its rate [N/s] (the loop follows a ramping tyre-model error)
    t_free: float = math.inf  #: since when the undriven wheels roll free [s] (inf: they do not)
    t_ref: float = -math.inf  #: when the loop last had a speed reference [s]


class State(NamedTuple):
    """Observer state at sample time ``t``, plus the inputs of that sample (for the hold)."""

    t: float
    w: Floats  #: estimated wheel speeds [rad/s] (eq. 10/11)
    tau: Floats  #: estimated torque / inertia [rad/s^2] (eq. 10/11)
    vx: float  #: estimated vehicle speed [m/s]
    omega: Floats  #: measured wheel speeds of the sample [rad/s]
    u: Floats  #: model acceleration -(Rl Fx + M_rr)/Iw at the sample [rad/s^2]
    force: Floats  #: tyre forces at the sample [N]
    dfdv: Floats  #: d(force)/d vx of each wheel at the sample [N s/m]
    t_init: float  #: start of the last settling [s]: initialisation, re-anchoring, or low speed
    loop: LoopState = LoopState()
    #: the sample's measured longitudinal specific force [m/s^2] (forward positive; None: no
    #: accelerometer, or stale)
    ax: float | None = None
    scale: Floats = (1.0, 1.0)  #: friction scales of the law, front and rear axle [-]
    aid: AidState | None = None  #: the aided chassis row's filter (:mod:`.aided`; None: unused)
    #: free-radius scales, front and rear axle [-]: each axle's R0 is the configured one times
    #: this (the driven axle's adapts to the reference axle's, :func:`.drivetrain.adapt_radius`)
    radius: Floats = (1.0, 1.0)


class Estimate(NamedTuple):
    """One observer output, at the wheel-speed sample time ``t`` [s]. Order FL, FR, RL, RR.

    ``torque`` [N m] is the resultant torque applied to each wheel (> 0 drives, < 0 brakes when
    rolling forward); ``force`` [N] the longitudinal tyre forces (> 0 pushes the car forward);
    ``speed`` [m/s] the vehicle speed. ``degraded`` says the torques are not to be trusted (low
    speed, standstill, or just initialised); ``reset`` that this update re-initialised the
    observer; ``resets`` counts re-initialisations after the first; ``free_rolling`` says which
    wheels were taken to roll without torque on this update; ``accel`` [m/s^2] is the model's
    vehicle acceleration (sum of forces less drag, over the mass), which carries ``speed``
    forward to a publishing time shortly after ``t``. ``sigma``, ``scale``, ``grade``,
    ``mismatch`` and ``aided`` say how far to trust it (:mod:`.confidence`); ``radius`` the
    adapted tyre radii.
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
    #: 1-sigma uncertainty of one wheel's torque [N m], front and rear axle (:mod:`.confidence`)
    sigma: tuple[float, float] = (0.0, 0.0)
    scale: tuple[float, float] = (1.0, 1.0)  #: the law's friction scales, front and rear [-]
    grade: float = 0.0  #: g sin(grade) [m/s^2] the chassis row takes (uphill positive)
    mismatch: bool = False  #: the tyre law disagrees with what the car shows (:mod:`.confidence`)
    aided: bool = False  #: the accelerometer took part in this estimate
    #: free-radius scales, front and rear [-]: the driven axle's adapted against the reference
    #: axle's, which stays 1 (:func:`.drivetrain.adapt_radius`)
    radius: tuple[float, float] = (1.0, 1.0)

    def speed_at(self, t: float, max_age: float = 0.05) -> float:
        """The speed carried from the sample time to ``t`` [s] by ``accel`` (at most ``max_age``
        ahead; never backwards)."""
        age = t - self.t
        if age <= 0.0:
            return self.speed
        return self.speed + self.accel * (age if age < max_age else max_age)
