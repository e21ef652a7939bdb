"""The traffic injector: simulator -> sensors -> DBC-encoded frames -> a bus or a log, + truth.

>>> from torque_observer.sim import load_scenario
>>> from torque_observer.inject import generate, write_log, write_truth_csv
>>> traffic = generate(load_scenario("nominal-braking"))        # doctest: +SKIP
>>> write_log(traffic, "nominal.log"); write_truth_csv(traffic, "truth.csv")  # doctest: +SKIP

Input frames (``WheelSpeeds``, ``WheelLoads``, and ``BrakeStatus`` and ``Acceleration`` when the
DBC has them) are encoded
from ``dbc/torque_observer.dbc`` at the DBC's ``GenMsgCycleTime`` (a scenario may override it) by
the daemon's own :class:`~torque_observer.codec.InputEncoder`: values clamped to each signal's
range and rounded to its resolution, and the alive counter and AUTOSAR E2E Profile 2 CRC on the
messages the daemon checks (:func:`~torque_observer.codec.e2e_data_id`). A frame's sensor values
are sampled at its timestamp minus the configured latency. Timestamps are simulation time in
seconds from 0.0.

Only :func:`send_realtime` touches a bus and a clock; everything else is a pure function of the
scenario and the seed (the same inputs give byte-identical logs).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import logging
import math
import statistics
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import can
import numpy as np

from .busio import FrameIO
from .canconfig import PROJECT_DBC
from .codec import InputEncoder, load_dbc
from .errors import DbcError, FileError, ScenarioError
from .files import atomic_output, log_writer, write_text
from .model import WHEELS
from .sim.scenario import Scenario
from .sim.sensors import (
    measure_acceleration,
    measure_brake,
    measure_loads,
    measure_wheel_speeds,
    specific_force,
)
from .sim.vehicle import SimResult, rolling_radii, simulate

log = logging.getLogger(__name__)

DEFAULT_DBC = PROJECT_DBC  #: the project's DBC (one definition: canconfig)

#: The truth CSV's required columns, in order (``brake`` and :data:`AX_COLUMNS` follow them).
TRUTH_COLUMNS: tuple[str, ...] = (
    "time", "vx",
    *(f"omega_{w}" for w in WHEELS), *(f"load_{w}" for w in WHEELS),
    *(f"torque_{w}" for w in WHEELS), *(f"force_{w}" for w in WHEELS),
)
#: The truth of the accelerometer [m/s^2]: the car's ``dvx/dt`` and the specific force along the
#: body's x axis that an ideal sensor reads (no offset, no noise; docs/design.md, "The
#: accelerometer's sign convention").
AX_COLUMNS: tuple[str, ...] = ("dvx_dt", "specific_force")
#: The input messages the injector sends when the DBC has them (the first two it requires).
INPUT_MESSAGES = ("WheelSpeeds", "WheelLoads", "BrakeStatus", "Acceleration")
#: Per-message phase offsets inside a cycle [s] so the inputs do not all share one instant.
_PHASE = {"WheelSpeeds": 0.0, "WheelLoads": 0.0003, "BrakeStatus": 0.0006, "Acceleration": 0.0009}


@dataclass
class Traffic:
    """A generated run: the frames, the truth table and the sensor samples behind the frames.

    ``messages``: sorted :class:`can.Message` list (timestamps in s from 0.0, 11-bit IDs).
    ``truth``: column name -> array at ``truth_rate`` (see :data:`TRUTH_COLUMNS`, plus ``brake``).
    ``samples``: message name -> dict of arrays (``frame_time``, ``sample_time``, ``sent`` and the
    physical signal values before quantisation) for evaluation and tests.
    """

    scenario: Scenario
    seed: int
    messages: list[can.Message]
    truth: dict[str, np.ndarray]
    duration: float
    sim: SimResult
    samples: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    cycle_times: dict[str, float] = field(default_factory=dict)


def _schedule(
    duration: float, period: float, phase: float, timing: Any, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Frame timestamps and the sent mask for one message."""
    n = math.floor((duration - phase) / period + 1e-9) + 1
    t = phase + period * np.arange(max(n, 0))
    jit_rng, drop_rng = rng.spawn(2)
    if timing.enabled and timing.jitter > 0:
        t = t + np.clip(jit_rng.normal(0.0, timing.jitter, len(t)), -period / 4, period / 4)
    t = np.clip(t, timing.latency, None)
    if timing.enabled and timing.drop_rate > 0:
        sent = drop_rng.random(len(t)) >= timing.drop_rate
    else:
        sent = np.ones(len(t), dtype=bool)
    return t, sent


def generate(sc: Scenario, seed: int | None = None, *, dbc: str | Path | None = None) -> Traffic:
    """Run the scenario's simulation and encode its input traffic. ``seed`` None: the scenario's."""
    seed = sc.seed if seed is None else int(seed)
    if seed < 0:
        raise ScenarioError(f"seed must be >= 0, got {seed}")
    dbc_path = Path(dbc) if dbc is not None else DEFAULT_DBC
    db = load_dbc(dbc_path, "the injector's DBC")
    enc = InputEncoder(db)
    names = [n for n in INPUT_MESSAGES if n in {m.name for m in db.messages}]
    for required in ("WheelSpeeds", "WheelLoads"):
        if required not in names:
            raise DbcError(f"{dbc_path}: the DBC has no {required} message")

    sim = simulate(sc.vehicle, sc.driver_model(), sc.duration, sc.initial_speed)
    # one stream per sensor and per message; a stream added later is spawned after the others
    # (a SeedSequence's first children do not depend on how many it spawns), so adding the
    # accelerometer changed none of the existing noise
    ss = np.random.SeedSequence(seed)
    rng_ws, rng_load, rng_frames, rng_accel = (np.random.default_rng(s) for s in ss.spawn(4))
    frame_rngs = dict(zip(INPUT_MESSAGES, rng_frames.spawn(4), strict=True))
    timing = sc.sensors.frames
    overrides = dict(timing.cycle_times)
    unknown = sorted(set(overrides) - set(names))
    if unknown:
        raise ScenarioError(f"sensors.frames.cycle_times: unknown input message(s) {unknown}")

    frames: list[tuple[float, int, bytes]] = []
    samples: dict[str, dict[str, np.ndarray]] = {}
    cycle_times: dict[str, float] = {}
    latency = timing.latency
    for name in names:
        msg = db.get_message_by_name(name)
        period = overrides.get(name) or (msg.cycle_time or 0) / 1000.0
        if period <= 0:
            raise DbcError(f"{dbc_path}: {name} has no GenMsgCycleTime; set "
                           f"sensors.frames.cycle_times.{name} in the scenario")
        cycle_times[name] = period
        ft, sent = _schedule(sc.duration, period, latency + _PHASE[name], timing, frame_rngs[name])
        st = np.clip(ft - latency, 0.0, sc.duration)
        values: dict[str, np.ndarray] = {}
        if name == "WheelSpeeds":
            ws = measure_wheel_speeds(sim, st, sc.sensors.wheel_speed, rng_ws)
            for w in range(4):
                values[f"WheelSpeed_{WHEELS[w]}"] = ws[:, w]
        elif name == "WheelLoads":
            ld = measure_loads(sim, st, sc.sensors.load, rng_load)
            for w in range(4):
                values[f"WheelLoad_{WHEELS[w]}"] = ld[:, w]
        elif name == "Acceleration":
            values["LongitudinalAcceleration"] = measure_acceleration(
                sim, st, sc.sensors.accelerometer, rng_accel)
        else:
            pedal, pressure = measure_brake(sim, st, sc.vehicle.brakes.pedal_preload)
            values = {"BrakePedalActive": pedal, "ABSActive": np.zeros(len(st)),
                      "BrakePressure": pressure}
        own = enc.own_signals(name)
        missing = [s.name for s in msg.signals if s.name not in values and s.name not in own]
        if missing:
            raise DbcError(f"{dbc_path}: {name} has signals the injector cannot fill: {missing}")
        for k in range(len(ft)):
            data = enc.encode(name, {s: v[k] for s, v in values.items()})
            if sent[k]:
                frames.append((float(ft[k]), msg.frame_id, data))
        samples[name] = {"frame_time": ft, "sample_time": st, "sent": sent, **values}

    frames.sort(key=lambda f: (f[0], f[1]))
    messages = [
        can.Message(timestamp=t, arbitration_id=fid, is_extended_id=False, data=data)
        for t, fid, data in frames
    ]
    return Traffic(
        scenario=sc, seed=seed, messages=messages, truth=_truth(sim, sc.truth_rate),
        duration=sc.duration, sim=sim, samples=samples, cycle_times=cycle_times,
    )


def with_foreign(traffic: Traffic, share: float, seed: int = 0, *, ids: int = 60,
                 dbc: str | Path | None = None) -> Traffic:
    """``traffic`` with foreign frames interleaved until they are ``share`` of all frames.

    A car's full bus carries mostly frames the observer does not use (docs/design.md s.3). The
    foreign frames: ``ids`` IDs (every sixth extended) that no message of ``dbc`` (the
    project's) uses, each sent at its own fixed period with 8 random bytes over the span of the
    input frames; timestamps rounded to the microsecond (as candump's text keeps them). The
    merge is stable: an input frame stays before a foreign one of the same time. A pure
    function of its arguments.
    """
    if not 0.0 <= share < 1.0:
        raise ScenarioError(f"foreign share must be in [0, 1), got {share!r}")
    own = traffic.messages
    n_foreign = round(len(own) * share / (1.0 - share))
    if n_foreign == 0 or not own:
        return traffic
    db = load_dbc(Path(dbc) if dbc is not None else DEFAULT_DBC, "the injector's DBC")
    used = {(int(m.frame_id), bool(m.is_extended_frame)) for m in db.messages}
    rng = np.random.default_rng(seed)
    chosen: list[tuple[int, bool]] = []
    while len(chosen) < ids:
        ext = len(chosen) % 6 == 5
        key = (int(rng.integers(0, 0x1FFFFFFF if ext else 0x7FF)), ext)
        if key not in used and key not in chosen:
            chosen.append(key)
    weights = rng.uniform(1.0, 10.0, ids)  # relative rates of the IDs
    counts = np.maximum(1, np.round(weights / weights.sum() * n_foreign)).astype(int)
    t0, t1 = own[0].timestamp, own[-1].timestamp
    foreign: list[can.Message] = []
    for (fid, ext), n in zip(chosen, counts, strict=True):
        period = (t1 - t0) / n
        times = t0 + rng.uniform(0.0, period) + period * np.arange(n)
        data = rng.integers(0, 256, (n, 8), dtype=np.uint8)
        foreign += [can.Message(timestamp=round(float(t), 6), arbitration_id=fid,
                                is_extended_id=ext, data=bytes(d))
                    for t, d in zip(times, data, strict=True)]
    merged = sorted([*own, *foreign], key=lambda m: m.timestamp)
    return dataclasses.replace(traffic, messages=merged)


def _truth(sim: SimResult, rate: float) -> dict[str, np.ndarray]:
    step = max(1, round((1.0 / rate) / (sim.time[1] - sim.time[0]))) if len(sim.time) > 1 else 1
    sl = slice(None, None, step)
    truth: dict[str, np.ndarray] = {"time": np.round(sim.time[sl], 9), "vx": sim.vx[sl]}
    for key, arr in (("omega", sim.omega), ("load", sim.load), ("torque", sim.torque),
                     ("force", sim.force)):
        for w in range(4):
            truth[f"{key}_{WHEELS[w]}"] = arr[sl, w]
    radii = rolling_radii(sim.params, sim.load)
    for w in range(4):
        truth[f"rolling_radius_{WHEELS[w]}"] = radii[sl, w]
    truth["brake"] = sim.brake[sl]
    truth["dvx_dt"] = sim.ax[sl]
    truth["specific_force"] = specific_force(sim)[sl]
    return truth


def write_truth_csv(traffic: Traffic, path: str | Path) -> None:
    """The truth table as CSV: :data:`TRUTH_COLUMNS`, ``brake`` (0/1), then :data:`AX_COLUMNS`;
    SI units, one row a sample."""
    cols = [*TRUTH_COLUMNS, "brake", *AX_COLUMNS]
    data = np.column_stack([traffic.truth[c] for c in cols])
    nb = len(TRUTH_COLUMNS)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for row in data:
        w.writerow([f"{row[0]:.6f}", *(f"{v:.9g}" for v in row[1:nb]), f"{int(row[nb])}",
                    *(f"{v:.9g}" for v in row[nb + 1:])])
    write_text(path, buf.getvalue())


def write_log(traffic: Traffic, path: str | Path, start_time: float = 0.0) -> None:
    """Write the frames to a python-can log (format by suffix: .log, .asc, .blf, .csv, .trc ...)
    through :func:`~torque_observer.files.atomic_output` (a failure leaves no partial file)."""
    with atomic_output(path, log=True) as tmp:
        logger = log_writer(tmp)
        try:
            for m in traffic.messages:
                logger.on_message_received(can.Message(
                    timestamp=start_time + m.timestamp, arbitration_id=m.arbitration_id,
                    is_extended_id=m.is_extended_id, dlc=m.dlc, data=m.data, channel=m.channel,
                ))
        finally:
            logger.stop()


@dataclass
class SendStats:
    """Outcome of :func:`send_realtime`: counts and the send-time error against the schedule."""

    sent: int = 0
    errors: int = 0
    late: int = 0  #: frames sent more than 1 ms after their deadline
    stopped: bool = False
    mean_error: float = 0.0  #: mean (send time - deadline) [s]
    max_error: float = 0.0  #: [s]
    p99_error: float = 0.0  #: [s]


def send_realtime(
    bus: can.BusABC,
    traffic: Traffic,
    *,
    stop: threading.Event | None = None,
    speed: float = 1.0,
    start: float | None = None,
) -> SendStats:
    """Send the frames on ``bus`` at their timestamps / ``speed`` on absolute monotonic deadlines.

    Deadlines are ``start + timestamp / speed`` from one ``time.perf_counter()`` origin, so the
    pacing does not drift; a late frame is sent at once and counted. ``start`` [s, on
    ``time.perf_counter()``]: that origin, for a caller that times the run from the same
    instant (a thread may start late: its first frames are then late, and counted); default
    5 ms from the call. Send errors (:class:`can.CanError`, e.g. ENOBUFS) are counted and the
    frame is dropped. ``stop`` ends the run early.
    """
    if not speed > 0 or not math.isfinite(speed):
        raise ScenarioError(f"speed must be a positive real-time factor, got {speed!r}")
    stats = SendStats()
    out = FrameIO(bus)  # lean on SocketCAN, as the daemon's
    errs: list[float] = []
    if start is None:
        start = time.perf_counter() + 0.005
    for m in traffic.messages:
        due = start + m.timestamp / speed
        while True:
            left = due - time.perf_counter()
            if left <= 0:
                break
            if stop is not None:
                if stop.wait(min(left, 0.05)):
                    break
            else:
                time.sleep(left)
        if stop is not None and stop.is_set():
            stats.stopped = True
            break
        try:
            out.send(m)
            stats.sent += 1
        except can.CanError as err:
            stats.errors += 1
            if stats.errors <= 3:
                log.warning("send failed: %s", err)
        e = time.perf_counter() - due
        errs.append(e)
        if e > 1e-3:
            stats.late += 1
    if errs:
        stats.mean_error = statistics.fmean(errs)
        stats.max_error = max(errs)
        stats.p99_error = float(np.percentile(errs, 99))
    return stats


def plot_truth(traffic: Traffic, path: str | Path) -> None:
    """A PNG of the truth: speed, wheel speeds x radius, loads, torques and forces per wheel."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tr = traffic.truth
    t = tr["time"]
    fig, axes = plt.subplots(5, 1, figsize=(10, 13), sharex=True)
    axes[0].plot(t, tr["vx"], "k", label="vx")
    axes[0].set_ylabel("speed [m/s]")
    for w in WHEELS:
        axes[1].plot(t, tr[f"omega_{w}"], label=w)
        axes[2].plot(t, tr[f"load_{w}"], label=w)
        axes[3].plot(t, tr[f"torque_{w}"], label=w)
        axes[4].plot(t, tr[f"force_{w}"], label=w)
    for ax, lab in zip(axes[1:], ("wheel speed [rad/s]", "load Fz [N]", "torque [N m]",
                                  "force Fx [N]"), strict=True):
        ax.set_ylabel(lab)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", ncol=4, fontsize=8)
    axes[-1].set_xlabel("time [s]")
    sc = traffic.scenario
    fig.suptitle(f"{sc.name} (seed {traffic.seed}): {sc.description}", fontsize=10)
    fig.tight_layout()
    try:
        with atomic_output(path) as tmp:
            fig.savefig(str(tmp), dpi=90, format=Path(path).suffix.lstrip(".") or "png")
    except ValueError as err:  # matplotlib: an image format it cannot write
        raise FileError(f"{path}: {err}") from err
    finally:
        plt.close(fig)
