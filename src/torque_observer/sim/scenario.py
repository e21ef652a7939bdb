"""Scenario files (``config/scenarios/NAME.yaml``), validated once with key paths.

A scenario names a manoeuvre (driver), the road (surface, per-axle friction scale in the truth,
grade), the truth's per-axle tyre radius scale (worn or new treads), overrides of the default
car, the sensor models and the frame timing, the seed and the duration.
Every problem in a file is reported in one :class:`~torque_observer.errors.ScenarioError` whose
``errors`` list holds ``(key_path, message)`` pairs, as the observer's configuration does.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import yaml

from ..errors import ScenarioError
from ..merge import merge
from ..resources import data_path
from ..validate import Reader
from .driver import DecelerationDriver, Driver, ScriptDriver, ThrottleDriver
from .params import (
    BrakeParams,
    ChassisParams,
    G,
    PowertrainParams,
    TyreParams,
    VehicleParams,
)
from .tyre import SURFACES

SCENARIO_DIR = data_path("config/scenarios")
DRIVERS = ("deceleration", "throttle", "script")


@dataclass(frozen=True)
class WheelSpeedSensor:
    """Toothed wheel with edge-period timing (ABS sensor), then additive noise."""

    enabled: bool = True
    teeth: int = 48  #: teeth per revolution
    timer_resolution: float = 1e-6  #: edge time-stamp resolution [s]
    pitch_error: float = 0.001  #: standard deviation of each tooth's pitch, relative [-]
    min_speed: float = 1.5  #: below this the sensor reads 0 [rad/s]
    window: float = 0.005  #: edges within this window before the sample are averaged [s]
    noise: float = 0.0  #: additive Gaussian noise, standard deviation [rad/s]


@dataclass(frozen=True)
class LoadSensor:
    """Wheel-bearing load sensor: the tyre's vertical load plus Gaussian noise."""

    enabled: bool = True
    noise: float = 20.0  #: standard deviation [N]


@dataclass(frozen=True)
class Accelerometer:
    """The ESC's longitudinal accelerometer: the body's specific force along its x axis, plus a
    slowly varying offset and Gaussian noise (the frame quantises it to the DBC's resolution).

    The offset is ``b + A sin(2 pi t / offset_period + phi)`` with ``b``, ``phi`` drawn per seed
    and ``|b| + A = offset``: never more than ``offset`` in magnitude.
    """

    enabled: bool = True  #: false: the exact specific force (no offset, no noise)
    noise: float = 0.02  #: standard deviation [m/s^2]
    offset: float = 0.2  #: the offset's largest magnitude [m/s^2] (at most 0.3)
    offset_period: float = 120.0  #: [s] period of its slow variation


@dataclass(frozen=True)
class FrameTiming:
    """Frame timing on the bus: jitter, drops, and the latency from sampling to sending."""

    enabled: bool = True
    jitter: float = 1e-4  #: standard deviation of the send-time jitter [s] (clipped at T/4)
    drop_rate: float = 0.001  #: probability that a frame is lost [-]
    latency: float = 0.001  #: sample time = frame timestamp - latency [s]
    #: message name -> cycle time [s], overriding the DBC's GenMsgCycleTime
    cycle_times: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class SensorParams:
    wheel_speed: WheelSpeedSensor = field(default_factory=WheelSpeedSensor)
    load: LoadSensor = field(default_factory=LoadSensor)
    frames: FrameTiming = field(default_factory=FrameTiming)
    accelerometer: Accelerometer = field(default_factory=Accelerometer)


@dataclass(frozen=True)
class DriverSpec:
    """Which driver model, and its parameters (see :mod:`.driver`)."""

    type: str = "deceleration"
    target: float = 6.0  #: deceleration [m/s^2] (deceleration)
    start: float = 1.0  #: [s] (deceleration, throttle)
    ramp: float = 0.3  #: [s] (deceleration)
    kp: float = 8.0  #: (deceleration)
    ki: float = 60.0  #: (deceleration)
    hold_pedal: float = 120.0  #: [N] pedal held once stopped (deceleration)
    throttle: float = 1.0  #: [0..1] (throttle)
    pedal_profile: tuple[tuple[float, float], ...] = ()  #: (t [s], pedal [N]) (script)
    throttle_profile: tuple[tuple[float, float], ...] = ()  #: (t [s], throttle) (script)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. ``raw`` is the parsed YAML (overrides merge into it)."""

    name: str
    description: str
    duration: float  #: [s]
    seed: int
    initial_speed: float  #: [m/s]
    vehicle: VehicleParams
    driver: DriverSpec
    sensors: SensorParams
    truth_rate: float = 1000.0  #: [Hz]
    source: str | None = None
    raw: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def driver_model(self) -> Driver:
        """A fresh driver (drivers hold controller state)."""
        d = self.driver
        if d.type == "deceleration":
            v = self.vehicle
            br = v.brakes
            load = v.chassis.mass * G / 4
            radius = v.tyre.free_radius - 0.8 * load / v.tyre.vertical_stiffness
            # pedal force per m/s^2 from the nominal brake gains (feed-forward)
            ff = v.chassis.mass * radius / (2 * (br.front_gain + br.rear_gain) * br.pedal_gain)
            return DecelerationDriver(
                target=d.target, start=d.start, ramp=d.ramp, feedforward=ff, kp=d.kp, ki=d.ki,
                hold_pedal=d.hold_pedal, preload=br.pedal_preload,
                resist0=v.tyre.rolling_resistance * G,
                resist2=0.5 * v.chassis.air_density * v.chassis.cda / v.chassis.mass,
            )
        if d.type == "throttle":
            return ThrottleDriver(throttle=d.throttle, start=d.start)
        return ScriptDriver(pedal=d.pedal_profile, throttle=d.throttle_profile)


# ---------------------------------------------------------------------------------- parsing

#: field name -> (lower bound kind, value) for the numeric parameters; default: > 0
_GE0 = {
    "pitch_error", "noise", "jitter", "drop_rate", "latency", "rolling_resistance",
    "low_speed_damping", "carcass_damping", "min_speed", "pedal_preload", "engage_time",
    "release_time", "efficiency", "engine_inertia", "tcs_slip", "offset",
}
#: The largest accelerometer offset a scenario may give [m/s^2] (an ESC sensor's, after its
#: own zero-point calibration)
MAX_ACCEL_OFFSET = 0.3
#: The most a scenario's per-axle free-radius scale may depart from 1 [-] (a worn tread is ~2 %,
#: a tyre of another size up to ~5 %)
MAX_RADIUS_SCALE = 0.1
#: The steepest road grade a scenario may give, rise over run [-] (30 %: beyond public roads)
MAX_GRADE = 0.3


def _read_fields(r: Reader, default: Any, skip: tuple[str, ...] = ()) -> Any:
    """Read every scalar field of dataclass instance ``default`` that the mapping gives."""
    values: dict[str, Any] = {}
    for f in fields(default):
        if f.name in skip or not r.has(f.name):
            continue
        d = getattr(default, f.name)
        name = f.name
        if isinstance(d, bool):
            values[name] = r.boolean(name)
        elif isinstance(d, int):
            v = r.raw(name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                r.error(name, f"must be a positive integer, got {v!r}")
            else:
                values[name] = v
        elif isinstance(d, float):
            if name in _GE0:
                values[name] = r.number(name, ge=0)
            else:
                values[name] = r.number(name, gt=0)
        elif isinstance(d, str):
            values[name] = r.string(name)
        elif isinstance(d, tuple) and d and isinstance(d[0], float):
            values[name] = tuple(r.numbers4(name, gt=0))
    return replace(default, **values) if values else default


def _read_points(
    r: Reader, name: str, lo: float, hi: float, axis: str = "time"
) -> tuple[tuple[float, float], ...]:
    """A list of ``[axis, value]`` points (``axis``: what the first of each is, for messages)."""
    raw = r.raw(name, [])
    if not isinstance(raw, list):
        r.error(name, f"must be a list of [{axis}, value] pairs")
        return ()
    out: list[tuple[float, float]] = []
    last = -math.inf
    for i, pt in enumerate(raw):
        key = f"{name}[{i}]"
        if (not isinstance(pt, list | tuple) or len(pt) != 2
                or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in pt)):
            r.error(key, f"must be [{axis}, value], got {pt!r}")
            continue
        t, v = float(pt[0]), float(pt[1])
        if not (math.isfinite(t) and math.isfinite(v)):
            r.error(key, "must be finite")
            continue
        if t < last:
            r.error(key, f"{axis}s must not decrease ({t:g} after {last:g})")
        if not lo <= v <= hi:
            r.error(key, f"value must be within [{lo:g}, {hi:g}], got {v:g}")
        last = t
        out.append((t, v))
    return tuple(out)


def _read_driver(r: Reader) -> DriverSpec:
    d = DriverSpec()
    kind = r.choice("type", DRIVERS, "deceleration") or d.type
    spec = replace(d, type=kind)
    if kind == "deceleration":
        spec = replace(
            spec,
            target=r.number("target", d.target, gt=0, le=15),
            start=r.number("start", d.start, ge=0),
            ramp=r.number("ramp", d.ramp, ge=0, le=10),
            kp=r.number("kp", d.kp, ge=0),
            ki=r.number("ki", d.ki, ge=0),
            hold_pedal=r.number("hold_pedal", d.hold_pedal, ge=0, le=1000),
        )
    elif kind == "throttle":
        spec = replace(
            spec,
            throttle=r.number("throttle", d.throttle, gt=0, le=1),
            start=r.number("start", 0.5, ge=0),
        )
    elif kind == "script":
        spec = replace(
            spec,
            pedal_profile=_read_points(r, "pedal", 0.0, 1000.0),
            throttle_profile=_read_points(r, "throttle", 0.0, 1.0),
        )
    r.finish()
    return spec


def _read_frames(r: Reader) -> FrameTiming:
    ft = _read_fields(r, FrameTiming(), skip=("cycle_times",))
    if ft.drop_rate >= 0.5:
        r.error("drop_rate", f"must be < 0.5, got {ft.drop_rate:g}")
    cyc = r.sub("cycle_times")
    items: list[tuple[str, float]] = []
    for name in list(cyc.data):
        items.append((str(name), cyc.number(str(name), gt=1e-4, le=10.0)))
    cyc.finish()
    r.finish()
    return replace(ft, cycle_times=tuple(items))


def _read_sensors(r: Reader) -> SensorParams:
    ws_r = r.sub("wheel_speed")
    ws = _read_fields(ws_r, WheelSpeedSensor())
    ws_r.finish()
    ld_r = r.sub("load")
    ld = _read_fields(ld_r, LoadSensor())
    ld_r.finish()
    fr = _read_frames(r.sub("frames"))
    ac_r = r.sub("accelerometer")
    ac = _read_fields(ac_r, Accelerometer())
    if ac.offset > MAX_ACCEL_OFFSET:
        ac_r.error("offset", f"must be <= {MAX_ACCEL_OFFSET:g} m/s^2, got {ac.offset:g}")
    ac_r.finish()
    r.finish()
    return SensorParams(wheel_speed=ws, load=ld, frames=fr, accelerometer=ac)


def _read_grade(r: Reader) -> tuple[tuple[float, float], ...]:
    """``grade``: one number (a constant grade) or ``[[distance m, grade], ...]``, rise over
    run, uphill positive, within +-:data:`MAX_GRADE`; the distances must start at 0 or later."""
    if not r.has("grade"):
        return ()
    raw = r.raw("grade")
    if isinstance(raw, int | float) and not isinstance(raw, bool):
        g = r.number("grade", ge=-MAX_GRADE, le=MAX_GRADE)
        return ((0.0, g),) if math.isfinite(g) else ()
    if not isinstance(raw, list) or not raw:
        r.error("grade", "must be a number (rise over run) or a non-empty list of "
                f"[distance, grade] pairs, got {raw!r}")
        return ()
    points = _read_points(r, "grade", -MAX_GRADE, MAX_GRADE, axis="distance")
    if points and points[0][0] < 0:
        r.error("grade[0]", f"distances start at 0 m or later, got {points[0][0]:g}")
    return points


def parse_scenario(data: Any, name: str = "scenario", source: str | None = None) -> Scenario:
    """Validate a parsed YAML tree; raise :class:`ScenarioError` listing every problem."""
    errors: list[tuple[str, str]] = []
    root = Reader(data, "", errors)
    description = root.string("description")
    duration = root.number("duration", gt=0, le=300)
    seed_raw = root.raw("seed", 0)
    seed = 0
    if isinstance(seed_raw, bool) or not isinstance(seed_raw, int) or seed_raw < 0:
        root.error("seed", f"must be a non-negative integer, got {seed_raw!r}")
    else:
        seed = seed_raw
    initial_speed = root.number("initial_speed", 0.0, ge=0, le=100)
    truth_rate = root.number("truth_rate", 1000.0, gt=0, le=1000)
    if math.isfinite(truth_rate) and abs(1000.0 / truth_rate - round(1000.0 / truth_rate)) > 1e-9:
        root.error("truth_rate", f"must divide 1000 Hz, got {truth_rate:g}")
    surface = root.choice("surface", tuple(SURFACES), "dry_asphalt") or "dry_asphalt"
    mf_r = root.sub("magic_formula")
    mf_default = SURFACES[surface]
    magic = _read_fields(mf_r, mf_default, skip=("e", "p_d2", "p_k2", "p_k3"))
    signed = {k: mf_r.number(k, lt=1.0 if k == "e" else None, ge=-10.0, le=10.0)
              for k in ("e", "p_d2", "p_k2", "p_k3") if mf_r.has(k)}
    magic = replace(magic, **signed)
    mf_r.finish()
    fs = root.sub("friction_scale")
    scale = (fs.number("front", 1.0, gt=0, le=2), fs.number("rear", 1.0, gt=0, le=2))
    fs.finish()
    rs = root.sub("radius_scale")
    lo, hi = 1.0 - MAX_RADIUS_SCALE, 1.0 + MAX_RADIUS_SCALE
    radius = (rs.number("front", 1.0, ge=lo, le=hi), rs.number("rear", 1.0, ge=lo, le=hi))
    rs.finish()
    grade = _read_grade(root)

    ch_r = root.sub("chassis")
    chassis = _read_fields(ch_r, ChassisParams())
    if not 0.05 < chassis.front_weight < 0.95:
        ch_r.error("front_weight", f"must be within (0.05, 0.95), got {chassis.front_weight:g}")
    ch_r.finish()
    ty_r = root.sub("tyre")
    tyre = _read_fields(ty_r, TyreParams())
    ty_r.finish()
    br_r = root.sub("brakes")
    brakes = _read_fields(br_r, BrakeParams())
    br_r.finish()
    pt_r = root.sub("powertrain")
    ptd = PowertrainParams()
    drivetrain = pt_r.choice("drivetrain", ("fwd", "rwd", "awd"), ptd.drivetrain) or ptd.drivetrain
    powertrain = replace(
        _read_fields(pt_r, ptd, skip=("drivetrain", "efficiency", "gears", "torque_curve")),
        drivetrain=drivetrain,
    )
    if pt_r.has("torque_curve"):
        curve = _read_points(pt_r, "torque_curve", 0.0, 5000.0)  # (rpm, N m)
        if len(curve) < 2:
            pt_r.error("torque_curve", "needs at least two [rpm, N m] points")
        else:
            powertrain = replace(powertrain, torque_curve=curve)
    if pt_r.has("efficiency"):
        powertrain = replace(powertrain, efficiency=pt_r.number("efficiency", gt=0, le=1))
    if pt_r.has("gears"):
        gears = pt_r.raw("gears")
        if (not isinstance(gears, list) or not gears
                or not all(isinstance(g, int | float) and not isinstance(g, bool) and g > 0
                           for g in gears)):
            pt_r.error("gears", f"must be a non-empty list of positive ratios, got {gears!r}")
        else:
            powertrain = replace(powertrain, gears=tuple(float(g) for g in gears))
    pt_r.finish()
    driver = _read_driver(root.sub("driver", required=True))
    sensors = _read_sensors(root.sub("sensors"))
    root.finish()
    if errors:
        raise ScenarioError(errors, source)
    vehicle = VehicleParams(
        chassis=chassis, tyre=tyre, brakes=brakes, powertrain=powertrain, surface=surface,
        friction_scale=scale, radius_scale=radius,
        magic_formula=magic if magic != mf_default else None, grade=grade,
    )
    return Scenario(
        name=name, description=description, duration=duration, seed=seed,
        initial_speed=initial_speed, vehicle=vehicle, driver=driver, sensors=sensors,
        truth_rate=truth_rate, source=source, raw=copy.deepcopy(data),
    )


def _resolve(name_or_path: str | Path) -> Path:
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists() or "/" in str(name_or_path):
        return p
    return SCENARIO_DIR / f"{name_or_path}.yaml"


def load_scenario(
    name_or_path: str | Path, overrides: Mapping[str, Any] | None = None
) -> Scenario:
    """A scenario by name (``config/scenarios/NAME.yaml``) or path, validated.

    ``overrides`` is merged into the YAML tree before validation (nested mappings merge), e.g.
    ``{"sensors": {"wheel_speed": {"noise": 0.05}}, "seed": 3}``.
    """
    path = _resolve(name_or_path)
    if not path.is_file():
        known = ", ".join(n for n, _ in list_scenarios())
        raise ScenarioError([("", f"no such scenario (known: {known})")], str(path))
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as err:
        raise ScenarioError([("", f"cannot read: {err}")], str(path)) from err
    if overrides:
        data = merge(data if isinstance(data, Mapping) else None, overrides)
    return parse_scenario(data, name=path.stem, source=str(path))


def list_scenarios(directory: Path | None = None) -> list[tuple[str, str]]:
    """``(name, description)`` of every scenario file, sorted by name."""
    out = []
    for p in sorted((directory or SCENARIO_DIR).glob("*.yaml")):
        try:
            data = yaml.safe_load(p.read_text(encoding="utf-8"))
        except (OSError, yaml.YAMLError):
            data = None
        desc = data.get("description", "") if isinstance(data, Mapping) else ""
        out.append((p.stem, str(desc) if desc else "(invalid file)"))
    return out
