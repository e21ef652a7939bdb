"""``torque-observer demo [--scenario NAME] [--speed X]``: the daemon against the simulator, live.

With no ``-i``/``-c`` it opens an in-process python-can ``virtual`` bus: the injector
(:func:`torque_observer.inject.send_realtime`) sends the scenario's frames from a thread, the
daemon's own :class:`~torque_observer.runtime.Runtime` runs in the main thread on the same bus,
and a line every half second of scenario time shows the estimates beside the simulator's truth.
A summary of the errors follows; the demo ends by itself after the scenario.

Clock: at ``--speed 1`` the frames carry the bus's receive time, as on a real bus. Any other
speed time-lapses the scenario: the frames then keep their scenario timestamps and the daemon's
clock runs ``X`` times faster, so the observer still integrates in scenario time.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TextIO

import can
import numpy as np

from ..canconfig import WHEELS
from ..codec import Published, resolve
from ..config import DEFAULT_CONFIG, Config, load_config
from ..errors import BusError
from ..runtime import Core, Runtime, install_signal_handlers, restore_signal_handlers

#: Torque errors are averaged where the truth |torque| of that wheel is at least this share of its
#: peak (braking established), over valid, non-degraded estimates outside the torque transients
#: (:func:`torque_observer.evaluate.transient_mask`: the end of the pedal ramp is not established).
ESTABLISHED = 0.9


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", default="nominal-braking", help="simulator scenario "
                   "(see: torque-observer inject --list)")
    p.add_argument("--speed", type=float, default=1.0, help="time-lapse factor (1 = real time)")
    p.add_argument("--config", default=str(DEFAULT_CONFIG), help="YAML configuration")
    p.add_argument("-i", "--interface", help="use this python-can interface instead of an "
                   "in-process virtual bus (e.g. socketcan)")
    p.add_argument("-c", "--channel", help="channel for -i (e.g. vcan0)")
    p.add_argument("--every", type=float, default=0.5, help="seconds of scenario time per line")


@dataclass
class LiveRun:
    """What a live run recorded: one row per tick (scenario time, published values)."""

    ticks: list[tuple[float, Published]] = field(default_factory=list)
    injector: Any = None
    core: Core | None = None
    overruns: int = 0


def run_live(
    cfg: Config,
    traffic: Any,
    *,
    speed: float = 1.0,
    interface: str = "virtual",
    channel: str | None = None,
    on_tick: Callable[[float, Published], None] | None = None,
    stop: threading.Event | None = None,
) -> LiveRun:
    """Inject ``traffic`` in real time (or ``speed`` x) and run the daemon on the same bus."""
    from ..inject import send_realtime

    channel = channel or f"torque-observer-demo-{os.getpid()}-{time.monotonic_ns()}"
    sim_clock = speed != 1.0
    kwargs: dict[str, Any] = {"interface": interface, "channel": channel}
    if interface == "virtual" and sim_clock:
        kwargs["preserve_timestamps"] = True
    try:
        tx = can.Bus(**kwargs)
    except (OSError, can.CanError, ValueError) as err:
        raise BusError(f"cannot open CAN {interface} channel {channel}: {err}") from err
    mapping = resolve(cfg)
    rx_kwargs: dict[str, Any] = {"interface": interface, "channel": channel}
    if interface == "socketcan":
        rx_kwargs["can_filters"] = mapping.can_filters()
    try:
        rx = can.Bus(**rx_kwargs)
    except (OSError, can.CanError, ValueError) as err:
        tx.shutdown()
        raise BusError(f"cannot open CAN {interface} channel {channel}: {err}") from err
    run = LiveRun()
    done = threading.Event()
    result: dict[str, Any] = {}
    origin = time.monotonic_ns() + 5_000_000  # send_realtime starts 5 ms after it is called

    def clock() -> int:
        return int(origin + (time.monotonic_ns() - origin) * speed)

    def scenario_time(t: float) -> float:
        return t - origin / 1e9 if sim_clock else (t - origin / 1e9) * speed

    def inject() -> None:
        try:
            result["stats"] = send_realtime(tx, traffic, stop=stop, speed=speed)
        finally:
            done.set()

    core = Core(cfg, mapping)
    if sim_clock:
        core.clock.tolerance = 0.5 * speed + 0.5  # timestamps are scenario time, not bus time

    def tick(c: Core, t: float) -> None:
        if c.last is None:
            return
        ts = scenario_time(t)
        run.ticks.append((ts, c.last))
        if on_tick is not None:
            on_tick(ts, c.last)
        if done.is_set() or ts >= traffic.duration or (stop is not None and stop.is_set()):
            runtime.stop()

    runtime = Runtime(core, rx, channel=channel, clock=clock if sim_clock else time.monotonic_ns,
                      on_tick=tick)
    thread = threading.Thread(target=inject, name="injector", daemon=True)
    thread.start()
    try:
        # the runtime's duration is on its own clock, which runs ``speed`` x in time-lapse
        runtime.run(duration=(traffic.duration / speed + 2.0) * (speed if sim_clock else 1.0))
    finally:
        if stop is not None:
            stop.set()
        thread.join(timeout=5.0)
        rx.shutdown()
        tx.shutdown()
    run.injector = result.get("stats")
    run.core = core
    run.overruns = runtime.overruns
    return run


def errors_vs_truth(ticks: list[tuple[float, Published]], truth: dict[str, np.ndarray],
                    ) -> dict[str, float]:
    """Speed and torque errors of the published estimates against the truth.

    ``speed_mae``, ``speed_max`` [m/s] over valid non-degraded ticks; ``torque_mae_<W>`` [N m] and
    ``torque_pct_<W>`` (of that wheel's peak) once braking is established (:data:`ESTABLISHED`);
    ``torque_pct`` the worst wheel, ``torque_pct_of_peak`` the worst MAE over the overall peak.
    """
    from ..evaluate import transient_mask

    t = np.array([ts for ts, _ in ticks])
    ok = np.array([p.valid and not p.degraded for _, p in ticks])
    out: dict[str, float] = {"valid": float(np.mean([p.valid for _, p in ticks])) if ticks else 0}
    if not ok.any():
        return out
    vx = np.interp(t, truth["time"], truth["vx"])
    sp = np.array([p.speed for _, p in ticks])
    out["speed_mae"] = float(np.mean(np.abs(sp - vx)[ok]))
    out["speed_max"] = float(np.max(np.abs(sp - vx)[ok]))
    overall = max(float(np.max(np.abs(truth[f"torque_{w}"]))) for w in WHEELS)
    steady = ok & ~transient_mask(
        t, truth["time"], np.column_stack([truth[f"torque_{w}"] for w in WHEELS]))
    worst, worst_abs = 0.0, 0.0
    for i, w in enumerate(WHEELS):
        tt = np.interp(t, truth["time"], truth[f"torque_{w}"])
        peak = float(np.max(np.abs(truth[f"torque_{w}"])))
        est = steady & (np.abs(tt) >= ESTABLISHED * peak) if peak > 0 else ok & False
        if not est.any():
            continue
        tq = np.array([p.torque[i] for _, p in ticks])
        mae = float(np.mean(np.abs(tq - tt)[est]))
        out[f"torque_mae_{w}"] = mae
        out[f"torque_pct_{w}"] = 100 * mae / peak
        worst = max(worst, 100 * mae / peak)
        worst_abs = max(worst_abs, mae)
    out["torque_pct"] = worst
    out["torque_pct_of_peak"] = 100 * worst_abs / overall if overall > 0 else math.nan
    return out


def _line(ts: float, p: Published, truth: dict[str, np.ndarray]) -> str:
    def at(k: str) -> float:
        return float(np.interp(ts, truth["time"], truth[k]))

    tq = " ".join(f"{p.torque[i]:6.0f}/{at(f'torque_{w}'):<6.0f}" for i, w in enumerate(WHEELS))
    flag = "valid" if p.valid else "INVALID"
    if p.valid and p.degraded:
        flag = "degraded"
    return f"{ts:5.1f} {p.speed:6.2f}/{at('vx'):<6.2f} {tq} {flag}"


def run(args: argparse.Namespace) -> int:
    from ..inject import generate
    from ..sim import load_scenario

    cfg = load_config(args.config)
    if not args.speed > 0 or not math.isfinite(args.speed):
        print("torque-observer demo: --speed must be > 0", file=sys.stderr)
        return 2
    out: TextIO = sys.stdout
    scenario = load_scenario(args.scenario)
    print(f"simulating {args.scenario}: {scenario.description}", file=out, flush=True)
    traffic = generate(scenario)
    where = (f"{args.interface} {args.channel}" if args.interface
             else "an in-process virtual CAN bus")
    print(f"{len(traffic.messages)} frames over {traffic.duration:g} s on {where}, at "
          f"{args.speed:g}x; estimate/truth:", file=out, flush=True)
    print(f"{'t/s':>5} {'speed m/s':^13} " + " ".join(f"{f'T_{w} N m':^13}" for w in WHEELS),
          file=out)
    next_line = [0.0]

    def show(ts: float, p: Published) -> None:
        if ts + 1e-9 >= next_line[0]:
            print(_line(ts, p, traffic.truth), file=out, flush=True)
            next_line[0] += args.every

    stop = threading.Event()
    previous = install_signal_handlers(lambda *_: stop.set())
    try:
        live = run_live(cfg, traffic, speed=args.speed, interface=args.interface or "virtual",
                        channel=args.channel, on_tick=show, stop=stop)
    finally:
        restore_signal_handlers(previous)
    e = errors_vs_truth(live.ticks, traffic.truth)
    print(f"\nsummary ({len(live.ticks)} ticks, {100 * e['valid']:.0f} % valid, "
          f"{live.overruns} overruns):", file=out)
    if "speed_mae" in e:
        print(f"  speed error: mean {e['speed_mae']:.3f} m/s, max {e['speed_max']:.3f} m/s "
              "(valid, not degraded)", file=out)
    for w in WHEELS:
        if f"torque_mae_{w}" in e:
            print(f"  torque {w}: mean abs error {e[f'torque_mae_{w}']:6.1f} N m = "
                  f"{e[f'torque_pct_{w}']:.2f} % of its peak, braking established", file=out)
    if live.core is not None:
        print("  " + live.core.status_line(0.0, live.overruns).split("; ", 1)[-1], file=out)
    return 0
