"""The observer's parameters, one small frozen group per part, resolved once before the first step.

Built from a configuration by ``Config.observer_params()`` (``torque_observer.config``): this
package reads no files and imports no configuration code. Per-wheel values are in the order FL,
FR, RL, RR, typed as variable-length tuples (:data:`Floats`): when compiled (mypyc), a
fixed-length tuple is an unboxed C struct, which ``x[i]`` in a loop would box again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Vec4 = tuple[float, float, float, float]
Bool4 = tuple[bool, bool, bool, bool]
#: Per-wheel values indexed in the loops (always 4 long).
Floats = tuple[float, ...]
Bools = tuple[bool, ...]


@dataclass(frozen=True)
class VehicleParams:
    """The seed's vehicle model (eqs. 1-7), plus the project's optional drag and rolling terms."""

    mass: float  #: [kg]
    inertia: Floats  #: wheel inertias Iw [kg m^2]
    r0: float  #: free tyre radius R0 [m]
    kz: float  #: tyre vertical stiffness [N/m]
    rr_factor: float  #: Rr = R0 - rr_factor Fz / kz (eq. 4)
    c1: Floats  #: Burckhardt law per wheel (eq. 6)
    c2: Floats
    c3: Floats
    v_floor: float  #: slip denominator floor [m/s] (project: the seed is singular at vx = 0)
    drag_k: float = 0.0  #: 0.5 rho CdA [kg/m] (project extension; 0 in the seed)
    f_r: float = 0.0  #: rolling-resistance coefficient [-] (project extension; 0 in the seed)
    #: g x the body's pitch per specific force [-]: the accelerometer reads (1 + pitch_gain) x
    #: the specific force along the road (docs/design.md s.6; from the pitch gradient in deg/g)
    pitch_gain: float = 0.0
    #: Time constant [s] of the mass read from the wheel loads' sum (``Observer``; docs/design.md
    #: s.7, "The mass from the loads"): 0 keeps ``mass`` as configured.
    mass_time: float = 0.0


@dataclass(frozen=True)
class DrivetrainParams:
    """Which wheels are driven, and the speed/bias loop of the free-rolling undriven wheels."""

    driven: Bools
    undriven: Bool4
    n_driven: int
    speed_feedback: float  #: natural frequency of the speed/bias loop [rad/s] (0: off)
    feedback_speed: float  #: [m/s] free-rolling wheels are a speed reference above this
    bias_decay: float  #: time constant of the bias outside free rolling [s]
    traction_threshold: float  #: [N m] driven-axle torque that means the undriven roll free
    free_delay: float = 0.0  #: [s] free rolling must last this long before the loop acts
    friction_time: float = 0.0  #: [s] time constant of the driven axle's friction scale (0: off)
    friction_force: float = 0.05  #: ... which adapts above this driven-axle force / (M g)
    friction_min: float = 0.1  #: bounds of the friction scales [-]
    friction_max: float = 1.5
    radius_time: float = 0.0  #: [s] time constant of the driven axle's radius scale (0: off)
    radius_force: float = 0.04  #: ... which adapts below this driven-axle force / (M g)
    radius_max: float = 0.05  #: ... within 1 +- this [-]


@dataclass(frozen=True)
class SmootherParams:
    """The output smoother (:mod:`.smoother`)."""

    time_constant: float = 0.0  #: [s] (0: off)
    band: float = 20.0  #: [N m] largest lag of a smoothed torque behind the raw one


@dataclass(frozen=True)
class AidParams:
    """The accelerometer-aided speed and grade (:mod:`.aided`): the filter's noises, priors and
    the grade's random walk."""

    enabled: bool = True  #: use the accelerometer when the bus has one
    offset: float = 0.0  #: [m/s^2] the accelerometer's offset as calibrated (standing, flat)
    offset_sigma: float = 0.3  #: [m/s^2] its uncertainty (uncalibrated: the sensor's spec)
    accel_noise: float = 0.05  #: [m/s^2] white noise of the accelerometer
    reference_noise: float = 0.02  #: [m/s] the free-rolling wheels' speed reference ...
    reference_share: float = 0.002  #: ... plus this share of the speed (radius, rolling slip)
    speed_prior: float = 0.2  #: [m/s] 1 sigma of the first speed (the wheels')
    #: [m/s^2] 1 sigma at start of the sum g sin(grade) + the offset's error; the start's sum is
    #: taken as offset within ``offset_sigma`` (roads mostly flat), the rest as grade
    grade_prior: float = 0.6
    grade_rate: float = 0.05  #: [m/s^2 / sqrt(s)] its random walk
    #: [m/s^2 / sqrt(s)] the offset's random walk: far slower than the grade's, so a change of
    #: their sum is grade (:mod:`.aided`)
    offset_rate: float = 0.005
    #: [s] the grade's random walk grows to ``grade_rate`` over this time from the start, so
    #: that the start's sum settles as offset (:func:`.aided.aided_step`)
    grade_settle: float = 1.0
    #: [m/s^2] the chassis row takes the grade's change beyond this (:func:`.aided.grade_force`)
    grade_band: float = 0.05
    #: [-] without the car's level load share (with it, before the loads have measured the
    #: offset), the prior probability that the road of a cold start is flat (its sum of grade
    #: and offset the offset within ``offset_sigma``, plus the flat road's wander
    #: ``grade_band``) against a grade of 1 sigma ``grade_prior`` (:func:`.aided.flat_posterior`):
    #: most starts are on the flat, and a flat start's sum within the bound must stay offset.
    #: The grade the row takes from a sum within the bound is the grade hypothesis' share of
    #: it, ``1 - flat_prior`` times a few: 0.95 moved the flat twins' fronts by up to 0.04 % of
    #: peak, 0.99 the icy road's rears by 0.03, 0.999 nothing beyond 0.01 (docs/results.md,
    #: "The offset's split without the level share"). The row's grade from the sum then: ~0 up
    #: to 0.3 (2e-4), 0.05 at 0.35, 0.10 at 0.4, 0.20 at 0.45, 0.43 at 0.5, beyond 0.55 the sum
    #: less 0.08 of it.
    flat_prior: float = 0.999
    law_error: float = 0.05  #: the law's error in the force balance, share of the forces
    force_noise: float = 150.0  #: [N] the force balance's noise besides ax (wheel-speed noise)
    min_speed: float = 2.0  #: [m/s] the force balance is used above this speed ...
    max_slip: float = 0.15  #: ... while no wheel slips more than this [-]
    #: [s] time constant of the friction ceiling a wheel lock proves (:func:`.aided._lock`;
    #: 0: off)
    lock_time: float = 0.1
    #: [-] the front axle's share of the measured loads on a level road, at rest or cruising
    #: (NaN, the default: not known): with it the loads measure the specific force without the
    #: accelerometer's offset, so the offset and a grade present from the start separate
    #: (:func:`.aided._load_offset`)
    static_share: float = math.nan
    static_share_sigma: float = 0.002  #: [-] its 1-sigma uncertainty
    #: [-] the load transfer ratio, CG height over wheelbase: the front share moves by this x
    #: the tyres' total force over the weight ...
    transfer: float = 0.2
    transfer_sigma: float = 0.02  #: [-] ... and its 1-sigma uncertainty

    @property
    def loads(self) -> bool:
        """Do the loads measure the offset (a level-road front share configured)?"""
        return self.static_share == self.static_share


@dataclass(frozen=True)
class ConfidenceParams:
    """The torque uncertainty and the mismatch flag (:mod:`.confidence`)."""

    law_error: float = 0.03  #: the calibrated law's relative force error [-]
    grade_error: float = 0.3  #: [m/s^2] an unseen grade (3 %), without the accelerometer ...
    reference_age: float = 1.0  #: [s] ... in full once the last speed reference is this old
    offset_share: float = 0.3  #: share of the accelerometer's offset sigma left in the grade
    mismatch_share: float = 0.1  #: the law disagrees past this share (scale moved, bias)
    floor: float = 2.0  #: [N m] the least uncertainty (the output's resolution and more)


@dataclass(frozen=True)
class BalanceParams:
    """The car's brake balance (:mod:`.balance`): the front axle's share of the brake torque at
    equal line pressure, below where EBD or ABS change it. NaN (the default): not known, off."""

    front_share: float = math.nan  #: [-] the front axle's share of the four wheels' torque
    sigma: float = 0.02  #: [-] its 1-sigma uncertainty (pad friction, front against rear)
    max_decel: float = 4.0  #: [m/s^2] the split holds up to this deceleration (EBD above)
    time: float = 0.2  #: [s] time constant of the per-axle friction scales it adapts

    @property
    def active(self) -> bool:
        """Is a balance configured?"""
        return self.front_share == self.front_share


@dataclass(frozen=True)
class WheelTiming:
    """How the wheel-speed readings lag their frames' timestamps (the ABS unit's spec;
    :func:`torque_observer.model.reading_lag`): the published speed is moved over that lag with
    the speed's own rate of change (:func:`.core.output`). All 0 (the default): not moved."""

    latency: float = 0.0  #: [s] from the reading's sample to its frame's timestamp
    window: float = 0.0  #: [s] the edges inside this window before the sample are averaged
    teeth: int = 0  #: teeth of the tone wheel (0: the tooth period left out)

    @property
    def active(self) -> bool:
        """Is there a lag to move the published speed over?"""
        return self.latency > 0.0 or self.window > 0.0 or self.teeth > 0


@dataclass(frozen=True)
class Params:
    """Everything the step needs. ``theta`` [1/s] is the seed's high gain (eqs. 10/11)."""

    theta: float
    vehicle: VehicleParams
    drivetrain: DrivetrainParams
    smoother: SmootherParams
    low_speed: float  #: [m/s] below this |vx| the estimate is degraded
    max_gap: float  #: [s] a longer gap between samples re-initialises
    settle_time: float  #: [s] flagged degraded for this long after an initialisation
    aid: AidParams = AidParams()
    confidence: ConfidenceParams = ConfidenceParams()
    wheel_timing: WheelTiming = WheelTiming()
    balance: BalanceParams = BalanceParams()


def settle_time(theta: float, speed_feedback: float, n_driven: int) -> float:
    """How long [s] the estimates are degraded after an initialisation: the torques settle in
    ~10/theta; with a speed loop (fwd, rwd) it needs ~2/wn too."""
    return max(
        10.0 / theta,
        0.05,
        2.0 / speed_feedback if speed_feedback > 0.0 and n_driven < 4 else 0.0,
    )
