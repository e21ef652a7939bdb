"""Parameters of the reference vehicle, as frozen dataclasses with SI units and their sources.

The default car is the observer's nominal car of ``config/default.yaml`` (1400 kg, R0 0.31 m,
kz 200 kN/m, Iw 1.2 kg m^2, front-driven); everything the observer does not model is chosen for a
typical compact/mid-size passenger car (docs/design.md s.2 ranges) and documented per field.
Wheel order everywhere: FL, FR, RL, RR.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .tyre import MagicFormula

G = 9.81  #: gravity [m/s^2]


@dataclass(frozen=True)
class ChassisParams:
    """Rigid body with longitudinal, heave and pitch freedom on per-axle springs and dampers."""

    mass: float = 1400.0  #: total vehicle mass [kg] (config/default.yaml)
    cg_height: float = 0.55  #: centre-of-gravity height above ground [m]
    wheelbase: float = 2.6  #: [m]
    front_weight: float = 0.60  #: static front-axle share of the weight [-] (sets the CG position)
    pitch_inertia: float = 2100.0  #: [kg m^2] (radius of gyration ~1.22 m, ~0.47 L)
    #: Per-wheel spring rates [N/m] (ride frequencies ~1.25 Hz front, ~1.45 Hz rear with the tyre
    #: compliance in series).
    spring_front: float = 30_000.0
    spring_rear: float = 26_000.0
    damper_front: float = 2_400.0  #: per-wheel damping [N s/m] (damping ratio ~0.35)
    damper_rear: float = 2_000.0
    cda: float = 0.65  #: drag area Cd A [m^2]
    air_density: float = 1.2  #: [kg/m^3]

    @property
    def cg_to_front(self) -> float:
        """Longitudinal distance CG -> front axle [m] (``a = (1 - front_weight) L``)."""
        return (1.0 - self.front_weight) * self.wheelbase

    @property
    def cg_to_rear(self) -> float:
        """Longitudinal distance CG -> rear axle [m]."""
        return self.front_weight * self.wheelbase


@dataclass(frozen=True)
class TyreParams:
    """Tyre geometry, relaxation and rolling resistance (the friction law is per surface)."""

    free_radius: float = 0.31  #: unloaded radius R0 [m] (config/default.yaml)
    vertical_stiffness: float = 200_000.0  #: kz [N/m] (config/default.yaml)
    #: Effective rolling radius ``Re = R0 - rolling_radius_factor Fz/kz``: ~1/3 of the deflection
    #: for radial tyres (Rajamani, Vehicle Dynamics and Control, s.13.4) -- not the seed's 0.28.
    rolling_radius_factor: float = 1.0 / 3.0
    #: Carcass longitudinal stiffness [N/m]: relaxation length sigma = Kx / c_x at small slip
    #: (~0.25 m at nominal load on dry asphalt; Pacejka s.7.2: 0.1-0.5 m for passenger tyres),
    #: shorter as the tyre saturates (secant stiffness).
    carcass_stiffness: float = 300_000.0
    min_relaxation: float = 0.005  #: floor of the relaxation length [m]
    #: Carcass longitudinal damping [N s/m] on the deflection rate: damps the wheel/tyre
    #: torsional mode (~24 Hz) to a damping ratio of ~0.3 without biasing steady forces.
    carcass_damping: float = 1200.0
    #: Low-speed damping [N s/m] on the deflection rate, faded in below ``low_speed`` (Pacejka
    #: s.8.6 k_Vlow): damps the tyre-spring modes the relaxation leaves undamped near standstill.
    low_speed_damping: float = 13_000.0
    low_speed: float = 3.0  #: [m/s]
    #: Below this speed [m/s] the contact patch of a wheel held by the brake sticks: the tyre
    #: unloads elastically with the carcass stiffness and the damping above acts on the force
    #: (faded in below it). It bounds the rock-back after a stop (< ~0.2 m/s), with margin.
    standstill_speed: float = 0.5
    rolling_resistance: float = 0.012  #: f_r [-]
    rolling_omega0: float = 0.2  #: [rad/s] tanh width of M_rr = f_r Fz Rl tanh(omega/omega0)
    wheel_inertia: tuple[float, float, float, float] = (1.2, 1.2, 1.2, 1.2)  #: [kg m^2]


@dataclass(frozen=True)
class BrakeParams:
    """Pedal -> booster/master cylinder -> line pressure (first-order lag) -> wheel torque."""

    pedal_gain: float = 0.4  #: line pressure per pedal force above the preload [bar/N]
    pedal_preload: float = 10.0  #: pedal force before pressure builds [N]
    max_pressure: float = 180.0  #: [bar]
    lag: float = 0.04  #: hydraulic time constant [s]
    #: Torque per bar per wheel [N m/bar]: at ~100 bar (1 g) 1550 N m front, 660 N m rear
    #: (docs/design.md s.2); a fixed 70/30 split.
    front_gain: float = 15.5
    rear_gain: float = 6.6
    pressure_threshold: float = 2.0  #: line pressure above which the brake flag is set [bar]


@dataclass(frozen=True)
class PowertrainParams:
    """Engine torque curve, throttle lag, automated gearbox with shift times, open differential."""

    drivetrain: str = "fwd"  #: fwd | rwd | awd (awd: equal axle split, open diffs)
    #: Full-load torque curve (rpm, N m) of a ~140 kW naturally aspirated 2.0 l engine:
    #: 230 N m at 4500 rpm, 140 kW at 6000 rpm.
    torque_curve: tuple[tuple[float, float], ...] = (
        (800.0, 120.0), (1500.0, 170.0), (2500.0, 205.0), (3500.0, 225.0), (4500.0, 230.0),
        (5500.0, 228.0), (6000.0, 223.0), (6500.0, 205.0), (7000.0, 170.0), (7200.0, 0.0),
    )
    gears: tuple[float, ...] = (3.46, 2.05, 1.42, 1.08, 0.88, 0.73)  #: gearbox ratios [-]
    final_drive: float = 3.65  #: [-]
    efficiency: float = 0.93  #: driveline torque efficiency in traction [-]
    engine_inertia: float = 0.20  #: engine + gearbox input inertia at the crank [kg m^2]
    throttle_lag: float = 0.08  #: engine torque response time constant [s]
    shift_rpm: float = 6300.0  #: upshift at full throttle [rpm]
    shift_time: float = 0.30  #: torque interruption per shift [s]
    engage_time: float = 0.12  #: torque ramp after a shift or an engagement [s]
    release_time: float = 0.10  #: torque ramp-out before the clutch opens (shift, lift-off) [s]
    launch_rpm: float = 2500.0  #: engine speed held by the slipping clutch at launch [rpm]
    idle_rpm: float = 900.0  #: [rpm]
    cruise_rpm: float = 4000.0  #: gear preselection when coasting: lowest gear below this [rpm]
    traction_control: bool = True  #: reduce engine torque when a driven wheel spins
    tcs_slip: float = 0.08  #: driven-wheel slip that traction control holds at most [-]


@dataclass(frozen=True)
class IntegrationParams:
    """Fixed-step integration (the wheel/tyre dynamics are stiff near standstill)."""

    step: float = 0.00025  #: internal step [s] (4 kHz)
    record_rate: float = 1000.0  #: internal record rate [Hz] (truth and sensor source)


@dataclass(frozen=True)
class VehicleParams:
    """The whole reference car."""

    chassis: ChassisParams = field(default_factory=ChassisParams)
    tyre: TyreParams = field(default_factory=TyreParams)
    brakes: BrakeParams = field(default_factory=BrakeParams)
    powertrain: PowertrainParams = field(default_factory=PowertrainParams)
    surface: str = "dry_asphalt"
    #: The tyre law; None: the surface's preset (:data:`.tyre.SURFACES`). A scenario's
    #: ``magic_formula:`` section overrides single coefficients of the preset.
    magic_formula: MagicFormula | None = None
    #: Friction multiplier per axle in the truth only (front, rear): 0.7 front = worn tyres.
    friction_scale: tuple[float, float] = (1.0, 1.0)
    #: Free-radius multiplier per axle in the truth only (front, rear): 0.98 = a worn tread
    #: (~6 mm of a 0.31 m tyre) against new tyres; both the rolling and the loaded radius follow.
    radius_scale: tuple[float, float] = (1.0, 1.0)
    #: The road's grade, rise over run [-] (uphill, nose up, positive): ``(distance [m],
    #: grade)`` points, piecewise linear over the distance travelled from the start and held at
    #: both ends; () = flat.
    grade: tuple[tuple[float, float], ...] = ()
    integration: IntegrationParams = field(default_factory=IntegrationParams)
