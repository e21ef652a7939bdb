"""Configuration: YAML -> frozen dataclasses, validated in one pass with key paths.

Every problem found is collected with its key path (``vehicle.mass``, ``tire.front.c2``, unknown
keys too) and raised together as one :class:`~torque_observer.errors.ConfigError`, so a half-built
configuration can never exist. Units are SI and written beside each field.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields, is_dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from .canconfig import CanConfig, CanInputs, InputConfig, read_can
from .errors import ConfigError
from .merge import merge
from .model import SURFACES, Burckhardt, VehicleModel
from .plausibility import PlausibilityLimits, Qualifier
from .resources import data_path
from .validate import Reader

if TYPE_CHECKING:
    from .observer import Params

DRIVETRAINS = ("awd", "fwd", "rwd")


@dataclass(frozen=True)
class VehicleConfig:
    """The car, as the observer models it."""

    mass: float  #: [kg]
    wheel_inertia: tuple[float, float, float, float]  #: [kg m^2], FL, FR, RL, RR
    free_radius: float  #: unloaded tyre radius R0 [m]
    vertical_stiffness: float  #: tyre vertical stiffness kz [N/m]
    drivetrain: str  #: awd | fwd | rwd: which wheels an engine can drive
    drag_area: float = 0.0  #: aerodynamic Cd*A [m^2]; 0 neglects drag, as the seed does
    air_density: float = 1.2  #: [kg/m^3]
    rolling_resistance: float = 0.0  #: coefficient f_r [-]; 0 neglects it, as the seed does
    #: rolling radius Rr = R0 - factor Fz / kz (eq. 4; the seed's 0.28 after Ellis)
    rolling_radius_factor: float = 0.28
    #: the body's pitch per g of longitudinal specific force [deg/g] (nose down in braking);
    #: only the accelerometer aiding uses it (docs/design.md s.6); 0: not known
    pitch_gradient: float = 0.0
    #: time constant [s] of the mass the observer reads from the wheel loads' sum (docs/design.md
    #: s.7, "The mass from the loads"); 0: the configured mass always
    mass_from_loads: float = 0.0

    @property
    def driven(self) -> tuple[bool, bool, bool, bool]:
        """Per wheel (FL, FR, RL, RR): can the powertrain drive it?"""
        return {
            "awd": (True, True, True, True),
            "fwd": (True, True, False, False),
            "rwd": (False, False, True, True),
        }[self.drivetrain]


@dataclass(frozen=True)
class TireConfig:
    """Tyre friction law per axle; ``surface`` is the preset name when one was used for both."""

    front: Burckhardt
    rear: Burckhardt
    surface: str | None = None
    #: ``tire.calibrated_timing``: the ``observer.wheel_speed_timing`` the law was fitted with
    #: (``calibrate`` writes it); None when not known (a preset, or a law from elsewhere)
    calibrated_timing: WheelSpeedTiming | None = None

    @property
    def per_wheel(self) -> tuple[Burckhardt, Burckhardt, Burckhardt, Burckhardt]:
        return (self.front, self.front, self.rear, self.rear)

    @property
    def uncalibrated(self) -> bool:
        """True when an axle's law is a surface preset: generic, not fitted to this car's tyres
        (the torque errors of such a law are several % of peak; ``calibrate`` fits one)."""
        presets = set(SURFACES.values())
        return self.front in presets or self.rear in presets

    def describe(self) -> str:
        """One phrase naming the law: ``preset dry-asphalt (uncalibrated)`` or the coefficients."""
        names = {law: name for name, law in SURFACES.items()}

        def one(law: Burckhardt) -> str:
            if law in names:
                return f"preset {names[law].replace('_', '-')}"
            return f"c1 {law.c1:g}, c2 {law.c2:g}, c3 {law.c3:g}"

        text = (one(self.front) if self.front == self.rear
                else f"front {one(self.front)}; rear {one(self.rear)}")
        return text + (" (uncalibrated)" if self.uncalibrated else "")


@dataclass(frozen=True)
class WheelSpeedTiming:
    """``observer.wheel_speed_timing``: the wheel-speed readings' lag behind their frames'
    timestamps, from the ABS unit's spec (docs/design.md s.7, "The wheel speeds' lag"). The
    published speed is moved over it, and ``calibrate`` pairs each reading with the reference of
    the time it describes. All 0 (the default): no lag."""

    latency: float = 0.0  #: [s] from the reading's sample to its frame's timestamp
    window: float = 0.0  #: [s] the tooth edges inside this window before the sample are averaged
    teeth: int = 0  #: teeth of the tone wheel (0: the tooth period left out)


@dataclass(frozen=True)
class BrakeBalance:
    """``observer.brake_balance``: the car's brake balance, the front axle's share of the four
    wheels' brake torque at equal line pressure (``2 k_front / (2 k_front + 2 k_rear)`` of the
    gains in N m/bar per wheel), below EBD and ABS intervention (docs/design.md s.7, "The brake
    balance"). ``null`` (the default): not known, the split between the axles is the law's."""

    front_share: float  #: [-]
    sigma: float = 0.02  #: [-] its 1-sigma uncertainty (pad friction front against rear)
    max_decel: float = 4.0  #: [m/s^2] the split holds up to this deceleration (EBD acts above)
    time: float = 0.2  #: [s] time constant of the axles' friction scales it adapts


@dataclass(frozen=True)
class StaticLoad:
    """``observer.static_load``: the front axle's share of the measured wheel loads on a level
    road, at rest or cruising, and the load transfer ratio (CG height over wheelbase): with
    them the loads measure the accelerometer's offset, so a grade present from the start is
    told from it (docs/design.md s.7, "The loads' offset"). ``null`` (the default): not known,
    the road is taken flat at the start."""

    front_share: float  #: [-] (FL + FR) / (FL + FR + RL + RR) of the load sensors, level
    sigma: float = 0.002  #: [-] its 1-sigma uncertainty (load sensors' zero, payload)
    transfer: float = 0.2  #: [-] CG height over wheelbase
    transfer_sigma: float = 0.02  #: [-] its 1-sigma uncertainty


@dataclass(frozen=True)
class ObserverConfig:
    """Tuning of the unknown-input observer."""

    theta: float = 700.0  #: high-gain tuning [1/s] (double pole at -theta; seed: 700)
    rate_hz: float = 100.0  #: daemon tick rate [Hz]
    v_floor: float = 0.5  #: slip denominator floor [m/s] (keeps the model finite at standstill)
    low_speed: float = 1.5  #: below this |vx| [m/s] estimates are flagged degraded
    speed_feedback: float = 10.0  #: [rad/s] bandwidth of the correction from free-rolling wheels
    feedback_speed: float = 1.0  #: [m/s] free-rolling wheels serve as speed reference above this
    bias_decay: float = 0.3  #: [s] time constant of the driven-axle force bias out of free rolling
    traction_threshold: float = 30.0  #: [N m] driven-axle torque that means the undriven roll free
    free_delay: float = 0.1  #: [s] free rolling must last this long before the speed loop acts
    max_gap: float = 0.5  #: [s] a longer gap between samples re-initialises the observer
    smoothing: float = 0.0  #: [s] time constant of the output smoother (0: off)
    smoothing_band: float = 20.0  #: [N m] the smoothed torque stays within this of the observer's
    #: [s] time constant of the driven axle's friction scale, adapted from the speed loop's bias
    #: in traction (docs/design.md s.7); 0: off
    friction_time: float = 0.0
    friction_force: float = 0.05  #: [-] ... above this driven-axle force / (M g)
    #: [s] time constant of the driven axle's free-radius scale against the undriven axle's,
    #: adapted from the speed loop's bias while both roll nearly free (docs/design.md s.7); 0: off
    radius_time: float = 0.0
    radius_force: float = 0.04  #: [-] ... below this driven-axle force / (M g)
    radius_max: float = 0.05  #: [-] ... within 1 +- this
    aiding: bool = True  #: use the accelerometer (can.inputs.acceleration) when there is one
    #: [m/s^2] the accelerometer's offset, calibrated standing on the flat
    accel_offset: float = 0.0
    accel_offset_sigma: float = 0.3  #: [m/s^2] its uncertainty (0.3: uncalibrated, the spec)
    accel_noise: float = 0.05  #: [m/s^2] its white noise (1 sigma)
    grade_rate: float = 0.05  #: [m/s^2 / sqrt(s)] how fast g sin(grade) may change (random walk)
    #: [-] the prior probability that a cold start's road is flat, against a grade, that splits
    #: the start's sum of grade and offset (:func:`.observer.aided.flat_posterior`)
    flat_prior: float = 0.999
    #: [s] time constant of the friction ceiling a wheel lock proves with the accelerometer
    #: (docs/design.md s.7); 0: off
    lock_time: float = 0.1
    #: the wheel-speed readings' lag behind their frames' timestamps (docs/design.md s.7)
    wheel_speed_timing: WheelSpeedTiming = WheelSpeedTiming()
    #: the car's brake balance (docs/design.md s.7); None: not known
    brake_balance: BrakeBalance | None = None
    #: the car's level-road load share and load transfer ratio (docs/design.md s.7); None: not
    #: known
    static_load: StaticLoad | None = None


@dataclass(frozen=True)
class PlausibilityConfig:
    """The input plausibility checks (:mod:`.plausibility`): the car's limits the bounds follow
    from, and the n-out-of-m qualification. The defaults are the project's car (docs/daemon.md,
    "Input plausibility")."""

    enabled: bool = True  #: false: no physical checks (raw SNA values are still dropped)
    #: [N m] the largest brake torque of one front and one rear wheel (line pressure x gain)
    max_brake_torque: tuple[float, float] = (2790.0, 1188.0)
    max_drive_torque: float = 1351.0  #: [N m] the largest drive torque of one driven wheel
    mu_max: float = 1.2  #: the highest road friction coefficient [-]
    max_speed: float = 70.0  #: [m/s] the car's top speed
    load_factor: float = 0.6  #: one wheel's largest load as a share of the weight [-]
    load_band: float = 0.25  #: the load sum may depart this much from M g [-]
    frozen_cycles: int = 4  #: identical payloads in a row while moving that mean frozen
    fault_n: int = 3  #: a fault is set after fault_n rejected samples of the last fault_m
    fault_m: int = 5
    clear_after: int = 5  #: and cleared after this many accepted samples in a row
    sna_all_ones: bool = True  #: the all-ones raw value of an unsigned signal means SNA


@dataclass(frozen=True)
class Config:
    """The whole configuration. Sections other issues add sit beside these three."""

    vehicle: VehicleConfig
    tire: TireConfig
    observer: ObserverConfig = field(default_factory=ObserverConfig)
    can: CanConfig = field(default_factory=CanConfig)  #: the daemon's bus and signal mapping
    plausibility: PlausibilityConfig = field(default_factory=PlausibilityConfig)
    source: str | None = None

    def plausibility_limits(self, cycle: float, quantum: float = 0.05) -> PlausibilityLimits:
        """The input bounds of this car (:meth:`PlausibilityLimits.from_vehicle`), for a
        wheel-speed sender of period ``cycle`` [s] whose resolution is ``quantum`` [rad/s]."""
        v, p = self.vehicle, self.plausibility
        lim = PlausibilityLimits.from_vehicle(
            v.mass, v.wheel_inertia, v.free_radius, p.max_brake_torque, p.max_drive_torque,
            v.driven, mu_max=p.mu_max, max_speed=p.max_speed, cycle=cycle,
            load_factor=p.load_factor)
        return replace(lim, load_band=p.load_band, frozen_cycles=p.frozen_cycles,
                       quantum=max(lim.quantum, 2.0 * quantum), max_gap=self.observer.max_gap)

    def qualifier(self) -> Qualifier:
        """A fresh n-out-of-m qualifier of one input."""
        p = self.plausibility
        return Qualifier(p.fault_n, p.fault_m, p.clear_after)

    def model(self) -> VehicleModel:
        """The seed's model parameterised by this configuration."""
        return VehicleModel(
            mass=self.vehicle.mass,
            inertia=self.vehicle.wheel_inertia,
            free_radius=self.vehicle.free_radius,
            vertical_stiffness=self.vehicle.vertical_stiffness,
            tires=self.tire.per_wheel,
            v_floor=self.observer.v_floor,
            drag_area=self.vehicle.drag_area,
            air_density=self.vehicle.air_density,
            rolling_resistance=self.vehicle.rolling_resistance,
            rolling_radius_factor=self.vehicle.rolling_radius_factor,
        )

    def observer_params(self) -> Params:
        """The observer's parameters (``Observer(config)`` calls this; the observer package
        imports no configuration code)."""
        from .observer import DrivetrainParams, Params, SmootherParams, VehicleParams
        from .observer.params import AidParams, BalanceParams, WheelTiming, settle_time

        v, o, tires = self.vehicle, self.observer, self.tire.per_wheel
        d = v.driven
        return Params(
            theta=o.theta,
            vehicle=VehicleParams(
                mass=v.mass,
                inertia=tuple(float(x) for x in v.wheel_inertia),
                r0=v.free_radius,
                kz=v.vertical_stiffness,
                rr_factor=v.rolling_radius_factor,
                c1=tuple(float(t.c1) for t in tires),
                c2=tuple(float(t.c2) for t in tires),
                c3=tuple(float(t.c3) for t in tires),
                v_floor=o.v_floor,
                drag_k=0.5 * v.air_density * v.drag_area,
                f_r=v.rolling_resistance,
                pitch_gain=math.radians(v.pitch_gradient),
                mass_time=v.mass_from_loads,
            ),
            drivetrain=DrivetrainParams(
                driven=tuple(bool(x) for x in d),
                undriven=(not d[0], not d[1], not d[2], not d[3]),
                n_driven=sum(d),
                speed_feedback=o.speed_feedback,
                feedback_speed=o.feedback_speed,
                bias_decay=o.bias_decay,
                traction_threshold=o.traction_threshold,
                free_delay=o.free_delay,
                friction_time=o.friction_time,
                friction_force=o.friction_force,
                radius_time=o.radius_time,
                radius_force=o.radius_force,
                radius_max=o.radius_max,
            ),
            aid=AidParams(
                enabled=o.aiding, offset=o.accel_offset, offset_sigma=o.accel_offset_sigma,
                accel_noise=o.accel_noise,
                grade_rate=o.grade_rate,
                flat_prior=o.flat_prior,
                lock_time=o.lock_time,
                **({} if o.static_load is None else dict(
                    static_share=o.static_load.front_share,
                    static_share_sigma=o.static_load.sigma,
                    transfer=o.static_load.transfer,
                    transfer_sigma=o.static_load.transfer_sigma)),
            ),
            smoother=SmootherParams(time_constant=o.smoothing, band=o.smoothing_band),
            wheel_timing=WheelTiming(latency=o.wheel_speed_timing.latency,
                                     window=o.wheel_speed_timing.window,
                                     teeth=o.wheel_speed_timing.teeth),
            balance=(BalanceParams() if o.brake_balance is None else BalanceParams(
                front_share=o.brake_balance.front_share, sigma=o.brake_balance.sigma,
                max_decel=o.brake_balance.max_decel, time=o.brake_balance.time)),
            low_speed=o.low_speed,
            max_gap=o.max_gap,
            settle_time=settle_time(o.theta, o.speed_feedback, sum(d)),
        )


def _read_vehicle(r: Reader) -> VehicleConfig:
    v = VehicleConfig(
        mass=r.number("mass", gt=0, le=100_000),
        wheel_inertia=r.numbers4("wheel_inertia", gt=0, le=100),  # type: ignore[arg-type]
        free_radius=r.number("free_radius", gt=0.05, le=2.0),
        vertical_stiffness=r.number("vertical_stiffness", gt=1_000, le=1e8),
        drivetrain=r.choice("drivetrain", DRIVETRAINS),
        drag_area=r.number("drag_area", 0.0, ge=0, le=20),
        air_density=r.number("air_density", 1.2, gt=0, le=5),
        rolling_resistance=r.number("rolling_resistance", 0.0, ge=0, le=0.2),
        rolling_radius_factor=r.number("rolling_radius_factor", 0.28, ge=0, le=1),
        pitch_gradient=r.number("pitch_gradient", 0.0, ge=0, le=10),
        mass_from_loads=r.number("mass_from_loads", 0.0, ge=0, le=600),
    )
    r.finish()
    return v


_NAN_LAW = Burckhardt(math.nan, math.nan, math.nan)


def _read_burckhardt(r: Reader) -> Burckhardt | None:
    """``surface: NAME`` or explicit ``c1, c2, c3`` (not both)."""
    if r.has("surface"):
        name = r.choice("surface", tuple(SURFACES))
        for k in ("c1", "c2", "c3"):
            if r.has(k):
                r.raw(k)
                r.error(k, "give either surface or c1/c2/c3, not both")
        return SURFACES.get(name, _NAN_LAW)
    if any(r.has(k) for k in ("c1", "c2", "c3")):
        return Burckhardt(
            c1=r.number("c1", gt=0, le=5),
            c2=r.number("c2", gt=0, le=5000),
            c3=r.number("c3", ge=0, le=5),
        )
    return None


def _read_calibrated_timing(r: Reader) -> WheelSpeedTiming | None:
    """``tire.calibrated_timing``, when given: the wheel-speed timing the law was fitted with."""
    return _read_wheel_speed_timing(r.sub("calibrated_timing")) if r.has("calibrated_timing") \
        else None


def _read_tire(r: Reader) -> TireConfig:
    if r.has("front") or r.has("rear"):
        axles = {}
        for axle in ("front", "rear"):
            sub = r.sub(axle, required=True)
            law = _read_burckhardt(sub)
            if law is None and sub.present:
                sub.error("", "needs surface or c1, c2, c3")
            sub.finish()
            axles[axle] = law
        for k in ("surface", "c1", "c2", "c3"):
            if r.has(k):
                r.raw(k)
                r.error(k, "give per-axle laws (front/rear) or one law, not both")
        timing = _read_calibrated_timing(r)
        r.finish()
        return TireConfig(front=axles["front"] or _NAN_LAW, rear=axles["rear"] or _NAN_LAW,
                          calibrated_timing=timing)
    law = _read_burckhardt(r)
    if law is None:
        if r.present:
            r.error("", "needs surface (one of " + ", ".join(SURFACES) + ") or c1, c2, c3")
        law = _NAN_LAW
    surface = r.data.get("surface") if isinstance(r.data.get("surface"), str) else None
    timing = _read_calibrated_timing(r)
    r.finish()
    return TireConfig(front=law, rear=law, surface=surface, calibrated_timing=timing)


def _check_law_timing(tire: TireConfig, observer: ObserverConfig,
                      errors: list[tuple[str, str]]) -> None:
    """A law fitted with one wheel-speed timing has the difference from another in it: fitted
    without the readings' lag it has absorbed that lag as slip, and moving the published speed
    over the lag as well counts it twice (docs/design.md s.7, "The wheel speeds' lag"). So the
    law's and the observer's timing must be the same."""
    law, car = tire.calibrated_timing, observer.wheel_speed_timing
    bad = ("tire.calibrated_timing.", "observer.wheel_speed_timing.")
    if law is None or law == car or any(k.startswith(bad) for k, _ in errors):
        return  # nothing to compare, or one of the two already reported as wrong

    def text(t: WheelSpeedTiming) -> str:
        return f"latency {t.latency:g} s, window {t.window:g} s, teeth {t.teeth}"

    errors.append(("tire.calibrated_timing",
                   f"the law was calibrated with {text(law)} but observer.wheel_speed_timing "
                   f"is {text(car)}: calibrate the law again with this timing"))


def _read_wheel_speed_timing(r: Reader) -> WheelSpeedTiming:
    """``observer.wheel_speed_timing``: ``latency`` and ``window`` [s] within 0-0.1 s (a reading
    older than that is no speed for a 100 Hz observer), ``teeth`` 0-1000 (0: the tooth period
    left out)."""
    d = WheelSpeedTiming()
    out = WheelSpeedTiming(
        latency=r.number("latency", d.latency, ge=0, le=0.1),
        window=r.number("window", d.window, ge=0, le=0.1),
        teeth=r.integer("teeth", d.teeth, ge=0, le=1000),
    )
    r.finish()
    return out


def _read_brake_balance(r: Reader) -> BrakeBalance:
    """``observer.brake_balance`` (a mapping; ``null``: off): ``front_share`` within 0.05-0.95
    (the front axle's share of the brake torque), ``sigma`` 0-0.2, ``max_decel`` [m/s^2]
    0.5-20 and ``time`` [s] 0.01-3600."""
    d = BrakeBalance(front_share=math.nan)
    out = BrakeBalance(
        front_share=r.number("front_share", ge=0.05, le=0.95),
        sigma=r.number("sigma", d.sigma, ge=0, le=0.2),
        max_decel=r.number("max_decel", d.max_decel, ge=0.5, le=20),
        time=r.number("time", d.time, ge=0.01, le=3600),
    )
    r.finish()
    return out


def _read_static_load(r: Reader) -> StaticLoad:
    """``observer.static_load`` (a mapping; ``null``: off): ``front_share`` within 0.2-0.8,
    ``sigma`` 0-0.05, ``transfer`` 0.05-0.5 (CG height over wheelbase), ``transfer_sigma``
    0-0.2."""
    d = StaticLoad(front_share=math.nan)
    out = StaticLoad(
        front_share=r.number("front_share", ge=0.2, le=0.8),
        sigma=r.number("sigma", d.sigma, ge=0, le=0.05),
        transfer=r.number("transfer", d.transfer, ge=0.05, le=0.5),
        transfer_sigma=r.number("transfer_sigma", d.transfer_sigma, ge=0, le=0.2),
    )
    r.finish()
    return out


def _read_observer(r: Reader) -> ObserverConfig:
    d = ObserverConfig()
    balance = r.sub("brake_balance")  # (a value that is no mapping is reported here)
    static = r.sub("static_load")
    o = ObserverConfig(
        theta=r.number("theta", d.theta, ge=1.0, le=20_000),
        rate_hz=r.number("rate_hz", d.rate_hz, ge=1.0, le=10_000),
        v_floor=r.number("v_floor", d.v_floor, gt=0.01, le=10),
        low_speed=r.number("low_speed", d.low_speed, ge=0, le=50),
        speed_feedback=r.number("speed_feedback", d.speed_feedback, ge=0, le=200),
        feedback_speed=r.number("feedback_speed", d.feedback_speed, gt=0, le=50),
        bias_decay=r.number("bias_decay", d.bias_decay, gt=0, le=1000),
        traction_threshold=r.number("traction_threshold", d.traction_threshold, ge=0),
        free_delay=r.number("free_delay", d.free_delay, ge=0, le=10),
        max_gap=r.number("max_gap", d.max_gap, gt=0, le=60),
        smoothing=r.number("smoothing", d.smoothing, ge=0, le=10),
        smoothing_band=r.number("smoothing_band", d.smoothing_band, gt=0, le=10_000),
        friction_time=r.number("friction_time", d.friction_time, ge=0, le=3600),
        friction_force=r.number("friction_force", d.friction_force, gt=0, le=1),
        radius_time=r.number("radius_time", d.radius_time, ge=0, le=3600),
        radius_force=r.number("radius_force", d.radius_force, gt=0, le=1),
        radius_max=r.number("radius_max", d.radius_max, gt=0, le=0.2),
        aiding=r.boolean("aiding", d.aiding),
        accel_offset=r.number("accel_offset", d.accel_offset, ge=-5, le=5),
        accel_offset_sigma=r.number("accel_offset_sigma", d.accel_offset_sigma, ge=0, le=5),
        accel_noise=r.number("accel_noise", d.accel_noise, gt=0, le=5),
        grade_rate=r.number("grade_rate", d.grade_rate, ge=0, le=10),
        flat_prior=r.number("flat_prior", d.flat_prior, gt=0, lt=1),
        lock_time=r.number("lock_time", d.lock_time, ge=0, le=3600),
        wheel_speed_timing=_read_wheel_speed_timing(r.sub("wheel_speed_timing")),
        brake_balance=(_read_brake_balance(balance)
                       if isinstance(r.data.get("brake_balance"), Mapping) else None),
        static_load=(_read_static_load(static)
                     if isinstance(r.data.get("static_load"), Mapping) else None),
    )
    top = min(o.theta / 5.0, 0.2 * o.rate_hz)
    if o.speed_feedback > top:
        # the speed loop reads the torque states: it must stay well inside their bandwidth, and
        # its explicit update well inside the sample rate (docs/results.md, finding 2)
        r.error(
            "speed_feedback",
            f"must be <= min(theta / 5, 0.2 rate_hz) = {top:g}, got {o.speed_feedback:g}",
        )
    r.finish()
    return o


def _read_int(r: Reader, name: str, default: int, lo: int, hi: int) -> int:
    value = r.raw(name, default)
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        r.error(name, f"must be an integer {lo}..{hi}, got {value!r}")
        return default
    return value


def _read_plausibility(r: Reader) -> PlausibilityConfig:
    d = PlausibilityConfig()
    brake = r.raw("max_brake_torque", list(d.max_brake_torque))
    if not isinstance(brake, list | tuple) or len(brake) != 2:
        r.error("max_brake_torque", "must be two numbers [front, rear] in N m")
        brake = list(d.max_brake_torque)
    torques = tuple(r._check_number(f"max_brake_torque[{i}]", x, gt=0, le=50_000)
                    for i, x in enumerate(brake))
    p = PlausibilityConfig(
        enabled=r.boolean("enabled", d.enabled),
        max_brake_torque=torques,  # type: ignore[arg-type]
        max_drive_torque=r.number("max_drive_torque", d.max_drive_torque, ge=0, le=50_000),
        mu_max=r.number("mu_max", d.mu_max, gt=0, le=5),
        max_speed=r.number("max_speed", d.max_speed, gt=0, le=200),
        load_factor=r.number("load_factor", d.load_factor, gt=0.25, le=1),
        load_band=r.number("load_band", d.load_band, gt=0, le=1),
        frozen_cycles=_read_int(r, "frozen_cycles", d.frozen_cycles, 2, 10_000),
        fault_n=_read_int(r, "fault_n", d.fault_n, 1, 100),
        fault_m=_read_int(r, "fault_m", d.fault_m, 1, 100),
        clear_after=_read_int(r, "clear_after", d.clear_after, 1, 10_000),
        sna_all_ones=r.boolean("sna_all_ones", d.sna_all_ones),
    )
    if p.fault_n > p.fault_m:
        r.error("fault_n", f"must be <= fault_m = {p.fault_m}, got {p.fault_n}")
    r.finish()
    return p


#: Extra top-level sections: name -> reader(Reader) -> value. Other modules register theirs
#: (e.g. the CAN mapping) so that one pass validates the whole file.
SECTIONS: dict[str, Callable[[Reader], Any]] = {"can": read_can}


def parse_config(data: Any, source: str | None = None) -> Config:
    """Validate a parsed YAML tree; raise :class:`ConfigError` listing every problem."""
    errors: list[tuple[str, str]] = []
    root = Reader(data, "", errors)
    vehicle = _read_vehicle(root.sub("vehicle", required=True))
    tire = _read_tire(root.sub("tire", required=True))
    observer = _read_observer(root.sub("observer"))
    plausibility = _read_plausibility(root.sub("plausibility"))
    extra = {name: reader(root.sub(name)) for name, reader in SECTIONS.items()}
    root.finish()
    _check_law_timing(tire, observer, errors)
    if errors:
        raise ConfigError(errors, source)
    return Config(vehicle=vehicle, tire=tire, observer=observer, plausibility=plausibility,
                  source=source, **extra)


#: Bounds of a configuration file, so that a hostile or broken file gives one line, never a
#: traceback, a MemoryError or a hang: its size [bytes], the nesting depth of its mappings and
#: lists, and the digits of one number (Python refuses to parse integers of > 4300 digits).
#: Anchors and aliases (``&a`` / ``*a``) are refused outright: no configuration needs them, and
#: nested aliases expand exponentially (an "alias bomb").
YAML_MAX_BYTES = 1 << 20
YAML_MAX_DEPTH = 32
YAML_MAX_DIGITS = 30


def _yaml_position(event: Any) -> str:
    mark = getattr(event, "start_mark", None)
    return "" if mark is None else f" (line {mark.line + 1}, column {mark.column + 1})"


def parse_yaml(data: bytes, source: str | None = None) -> Any:
    """A YAML document from the bytes of a file, within the bounds above.

    The file is checked on PyYAML's event stream first (iterative, so 100 000 nested brackets
    cost no recursion), and only then composed. Every refusal is a one-problem
    :class:`ConfigError` naming the line.
    """

    def refuse(message: str) -> ConfigError:
        return ConfigError([("", message)], source)

    if len(data) > YAML_MAX_BYTES:
        raise refuse(f"larger than {YAML_MAX_BYTES} bytes: not a configuration file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise refuse(f"not UTF-8: byte {data[err.start]:#04x} at offset {err.start}") from err
    depth = 0
    try:
        for event in yaml.parse(text, Loader=yaml.SafeLoader):
            if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None):
                raise refuse("YAML anchors and aliases (&name, *name) are not accepted"
                             + _yaml_position(event))
            if isinstance(event, yaml.CollectionStartEvent):
                depth += 1
                if depth > YAML_MAX_DEPTH:
                    raise refuse(f"nested deeper than {YAML_MAX_DEPTH} levels"
                                 + _yaml_position(event))
            elif isinstance(event, yaml.CollectionEndEvent):
                depth -= 1
            elif isinstance(event, yaml.ScalarEvent) and event.style is None:
                digits = sum(ch.isdigit() for ch in event.value[:YAML_MAX_DIGITS * 4])
                if digits > YAML_MAX_DIGITS and event.value.lstrip("+-")[:1].isdigit():
                    raise refuse(f"a number of more than {YAML_MAX_DIGITS} digits"
                                 + _yaml_position(event))
        return yaml.safe_load(text)
    except ConfigError:
        raise
    except yaml.YAMLError as err:
        raise refuse(f"not valid YAML: {' '.join(str(err).split())}") from err
    except (ValueError, RecursionError, MemoryError) as err:  # a construct PyYAML cannot take
        raise refuse(f"cannot read: {type(err).__name__}: {err}") from err


def read_yaml(path: str | Path) -> Any:
    """The YAML tree of a configuration file (:func:`parse_yaml`'s bounds; read at most one byte
    more than the size bound, so that /dev/zero ends too)."""
    p = Path(path)
    try:
        with open(p, "rb") as f:
            data = f.read(YAML_MAX_BYTES + 1)
    except OSError as err:
        raise ConfigError([("", f"cannot read: {err.strerror or err}")], str(p)) from err
    return parse_yaml(data, str(p))


def config_tree(path: str | Path | None = None) -> tuple[dict[str, Any], str]:
    """The parsed YAML tree of a configuration file (default: config/default.yaml)."""
    p = Path(path) if path is not None else DEFAULT_CONFIG
    data = read_yaml(p)
    if not isinstance(data, dict):
        raise ConfigError([("", "must be a mapping")], str(p))
    return data, str(p)


def merge_tree(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """A configuration overlay: ``over`` merged into ``base``; a ``tire`` section replaces whole
    (one tyre law never mixes with another's coefficients)."""
    return merge(base, over, replace=("tire",))


def overlaid_tree(
    path: str | Path | None, overlays: Sequence[str | Path] = ()
) -> tuple[dict[str, Any], str]:
    """A configuration file's tree with each overlay merged in turn (:func:`merge_tree`), and the
    base file's name."""
    tree, source = config_tree(path)
    for over in overlays:
        tree = merge_tree(tree, config_tree(over)[0])
    return tree, source


def load_config(path: str | Path, overlays: Sequence[str | Path] = ()) -> Config:
    """Load and validate a YAML configuration file with each overlay merged in turn
    (:func:`overlaid_tree`). Relative paths in it (``can.dbc``) are the base file's; an error
    in the merged tree names every file it came from (``base + overlay ...``)."""
    if not overlays:
        return parse_config(read_yaml(path), str(path))
    tree, source = overlaid_tree(path, overlays)
    try:
        return parse_config(tree, source)
    except ConfigError as err:
        raise ConfigError(err.errors, " + ".join([source, *map(str, overlays)])) from err


def to_dict(obj: Any) -> Any:
    """A plain tree of the effective configuration (what ``check-config`` prints), in the shape
    :func:`parse_config` reads: printed, loaded and printed again it is the same text."""
    if isinstance(obj, TireConfig):
        if obj.surface is not None and obj.front == obj.rear:
            return {"surface": obj.surface}
        if obj.front == obj.rear:
            return to_dict(obj.front)
        return {"front": to_dict(obj.front), "rear": to_dict(obj.rear)}
    if isinstance(obj, CanInputs):
        return {"wheel_speeds": _input_tree(obj.wheel_speeds, "speeds"),
                "wheel_loads": _input_tree(obj.wheel_loads, "loads"),
                "brake": None if obj.brake is None else _input_tree(obj.brake, "brake"),
                "acceleration": (None if obj.acceleration is None
                                 else _input_tree(obj.acceleration, "acceleration"))}
    if is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_dict(getattr(obj, f.name)) for f in fields(obj) if f.name != "source"}
    if isinstance(obj, tuple | list):
        return [to_dict(v) for v in obj]
    return obj


def _input_tree(ic: InputConfig, kind: str) -> dict[str, Any]:
    """One input's keys as its section takes them (a brake has one ``signal`` and a
    ``threshold``, an acceleration one ``signal``; only wheel speeds have a ``radius``)."""
    tree = {f.name: to_dict(getattr(ic, f.name)) for f in fields(ic)}
    if kind in ("brake", "acceleration"):
        tree["signal"] = ic.signals[0]
        del tree["signals"], tree["radius"]
        if kind == "acceleration":
            del tree["threshold"]
        return {"message": tree.pop("message"), "signal": tree.pop("signal"), **tree}
    del tree["threshold"]
    if kind != "speeds":
        del tree["radius"]
    return tree


DEFAULT_CONFIG = data_path("config/default.yaml")
