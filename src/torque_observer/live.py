"""The daemon live against the simulator: the injector and the daemon's loop on one bus.

:func:`run_live` is what ``torque-observer demo`` and the end-to-end tests run: the injector
(:func:`torque_observer.inject.send_realtime`) sends a scenario's frames from a thread, and the
daemon's own :class:`~torque_observer.runtime.Runtime` runs in the calling thread on the same bus
(by default an in-process python-can ``virtual`` bus). Its accuracy is scored by
:mod:`torque_observer.metrics` like every other figure (:func:`tick_rows`).

Clock: at ``speed`` 1 the frames carry the bus's receive time, as on a real bus. Any other speed
time-lapses the scenario: the frames then keep their scenario timestamps and the daemon's clock
runs ``speed`` times faster, so the observer still integrates in scenario time.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from .canconfig import WHEELS
from .codec import Published, resolve
from .config import Config
from .runtime import Core, Runtime, open_bus


@dataclass
class LiveRun:
    """What a live run recorded: one row per tick (scenario time [s], published values)."""

    ticks: list[tuple[float, Published]] = field(default_factory=list)
    injector: Any = None  #: the injector's :class:`~torque_observer.inject.SendStats`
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
    """Inject ``traffic`` in real time (or ``speed`` x) and run the daemon on the same bus.

    ``traffic``: an :class:`~torque_observer.inject.Traffic` (its ``messages``, timestamps from
    0, and ``duration`` [s]). Raises :class:`~torque_observer.errors.BusError` when a bus cannot
    be opened.
    """
    from .inject import send_realtime

    channel = channel or f"torque-observer-demo-{os.getpid()}-{time.monotonic_ns()}"
    sim_clock = speed != 1.0
    options: dict[str, Any] = {}
    if interface == "virtual" and sim_clock:
        options["preserve_timestamps"] = True
    mapping = resolve(cfg)
    tx = open_bus(interface, channel, **options)
    try:
        rx = open_bus(interface, channel, mapping)
    except BaseException:
        tx.shutdown()
        raise
    run = LiveRun()
    done = threading.Event()
    result: dict[str, Any] = {}
    # the injector's schedule and the scenario clock from one instant, 5 ms ahead: timed from
    # the injector thread's own start instead, a thread that starts late under load would shift
    # every frame against the scenario clock, and the scores by that shift times the deceleration
    start = time.perf_counter() + 0.005
    origin = time.monotonic_ns() + 5_000_000

    def clock() -> int:
        return int(origin + (time.monotonic_ns() - origin) * speed)

    def scenario_time(t: float) -> float:
        return t - origin / 1e9 if sim_clock else (t - origin / 1e9) * speed

    def inject() -> None:
        try:
            result["stats"] = send_realtime(tx, traffic, stop=stop, speed=speed, start=start)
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


def tick_rows(ticks: Sequence[tuple[float, Published]]) -> list[dict[str, Any]]:
    """Ticks as estimate rows (the shape :func:`torque_observer.metrics.accuracy` scores)."""
    rows = []
    for ts, p in ticks:
        row: dict[str, Any] = {"time": ts, "valid": p.valid, "degraded": p.degraded,
                               "speed": p.speed}
        for i, w in enumerate(WHEELS):
            row[f"torque_{w}"] = p.torque[i]
            row[f"force_{w}"] = p.force[i]
        rows.append(row)
    return rows
