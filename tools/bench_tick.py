#!/usr/bin/env python3
"""Benchmark the daemon: the cost of one tick, and its CPU share at 100 Hz and 1 kHz.

1. **Tick cost** (no bus): per observer cycle the daemon decodes one WheelSpeeds and one
   WheelLoads frame (and a BrakeStatus every other cycle), runs ``Observer.update`` once, and
   encodes five estimate frames with their E2E CRCs (plus the two status pages every 10th tick).
   Each part is timed over many cycles of a synthetic 6 m/s^2 stop; the median cycle is printed
   in microseconds.
2. **CPU share** (live): the daemon's :class:`Runtime` runs in the main thread on an in-process
   ``virtual`` bus while a sender thread paces input frames at the tick rate; the main thread's
   CPU time (``time.thread_time``, i.e. the daemon alone, not the sender) over the wall time is
   the share of one core. Overruns and the tick-time jitter are reported too.

Usage: ``.venv/bin/python tools/bench_tick.py [--duration 5] [--cycles 3000]``
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import math
import os
import platform
import resource
import statistics
import sys
import threading
import time

import can

from torque_observer.codec import InputEncoder, resolve
from torque_observer.config import DEFAULT_CONFIG, Config, load_config
from torque_observer.runtime import Core, Runtime


def with_rate(cfg: Config, rate: float, input_rate: float) -> Config:
    """``cfg`` at tick rate ``rate`` with the input cycle times set to ``1 / input_rate``."""
    can_cfg = cfg.can
    period = 1.0 / input_rate
    inputs = dataclasses.replace(
        can_cfg.inputs,
        wheel_speeds=dataclasses.replace(can_cfg.inputs.wheel_speeds, cycle_time=period),
        wheel_loads=dataclasses.replace(can_cfg.inputs.wheel_loads, cycle_time=period),
        brake=None if can_cfg.inputs.brake is None else dataclasses.replace(
            can_cfg.inputs.brake, cycle_time=2 * period),
    )
    return dataclasses.replace(
        cfg, observer=dataclasses.replace(cfg.observer, rate_hz=rate),
        can=dataclasses.replace(can_cfg, inputs=inputs),
    )


def synthetic(enc: InputEncoder, n: int, dt: float) -> list[list[can.Message]]:
    """Per cycle: frames of a smooth speed profile (20 +- 5 m/s, +-4 m/s^2; brake every 2nd)."""
    cycles = []
    for k in range(n):
        t = k * dt
        v = 20.0 + 5.0 * math.sin(2 * math.pi * t / 8.0)
        om = [v / 0.305 * (1 + 0.002 * math.sin(k + i)) for i in range(4)]
        frames = [enc.wheel_loads([4300, 4300, 2700, 2700], t),
                  enc.wheel_speeds(om, t + 1e-4)]
        if k % 2 == 0:
            frames.append(enc.brake_status(True, 40.0, t + 2e-4))
        cycles.append(frames)
    return cycles


def tick_cost(cfg: Config, n: int) -> dict[str, float]:
    """Median microseconds per cycle of decode+observe (on_frame) and encode (tick)."""
    core = Core(cfg, resolve(cfg))
    enc = InputEncoder()
    cycles = synthetic(enc, n, 0.01)
    specs = {st.spec.frame_id: st.spec for st in (core.speeds, core.loads, core.brake) if st}
    dec, obs, out, total = [], [], [], []
    pc = time.perf_counter_ns
    for k, frames in enumerate(cycles):
        t = k * 0.01
        a = pc()
        for f in frames:  # decode + checks, without feeding the observer
            specs[f.arbitration_id].decode(f.data)
        b = pc()
        for f in frames:  # the real path: decode again + observe
            core.on_frame(f, t + 2e-4)
        c = pc()
        core.tick(t + 0.005)
        d = pc()
        dec.append((b - a) / 1e3)
        obs.append(((c - b) - (b - a)) / 1e3)
        out.append((d - c) / 1e3)
        total.append((d - b) / 1e3)
    skip = n // 10  # warm-up
    return {k: statistics.median(v[skip:]) for k, v in
            (("decode", dec), ("observe", obs), ("encode", out), ("total", total))}


def cpu_share(cfg: Config, rate: float, duration: float) -> dict[str, float]:
    """Run the live loop for ``duration`` s with inputs at ``rate``; the daemon thread's CPU."""
    cfg = with_rate(cfg, rate, rate)
    channel = f"bench-{os.getpid()}-{rate:g}"
    rx = can.Bus(interface="virtual", channel=channel)
    tx = can.Bus(interface="virtual", channel=channel)
    sink = can.Bus(interface="virtual", channel=channel)  # keeps the estimates flowing somewhere
    dt = 1.0 / rate
    enc = InputEncoder()
    n = int(duration * rate) + int(rate)
    cycles = synthetic(enc, n, dt)
    stop = threading.Event()
    tick_times: list[float] = []

    def send() -> None:
        start = time.perf_counter() + dt / 2  # half a period off the ticks' phase
        for k, frames in enumerate(cycles):
            due = start + k * dt
            left = due - time.perf_counter()
            if left > 0 and stop.wait(left):
                return
            for f in frames:
                tx.send(f)
            while sink.recv(0) is not None:
                pass

    runtime = Runtime(Core(cfg, resolve(cfg)), rx, channel=channel,
                      on_tick=lambda core, t: tick_times.append(t))
    th = threading.Thread(target=send, daemon=True)
    th.start()
    cpu0, wall0 = time.thread_time(), time.perf_counter()
    ru0 = resource.getrusage(resource.RUSAGE_THREAD)
    runtime.run(duration=duration)
    ru1 = resource.getrusage(resource.RUSAGE_THREAD)
    cpu1, wall1 = time.thread_time(), time.perf_counter()
    stop.set()
    th.join()
    for bus in (rx, tx, sink):
        bus.shutdown()
    periods = [b - a for a, b in itertools.pairwise(tick_times)]
    jitter = statistics.pstdev(periods) if len(periods) > 2 else math.nan
    return {
        "rate": rate,
        "cpu_pct": 100 * (cpu1 - cpu0) / (wall1 - wall0),
        "rusage_pct": 100 * ((ru1.ru_utime + ru1.ru_stime) - (ru0.ru_utime + ru0.ru_stime))
        / (wall1 - wall0),
        "ticks": len(tick_times),
        "expected": duration * rate,
        "overruns": runtime.overruns,
        "samples": runtime.core.samples,
        "jitter_us": jitter * 1e6,
        "sent": runtime.sent,
        "tx_drops": runtime.core.stats.tx_drops,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=5.0, help="seconds per live run")
    ap.add_argument("--cycles", type=int, default=3000, help="cycles for the tick cost")
    ap.add_argument("--config", default=str(DEFAULT_CONFIG))
    args = ap.parse_args()
    cfg = load_config(args.config)
    print(f"# {platform.python_implementation()} {platform.python_version()}, "
          f"{platform.machine()}, {os.cpu_count()} CPUs, python-can {can.__version__}, "
          f"load average {os.getloadavg()[0]:.2f}")
    c = tick_cost(cfg, args.cycles)
    print(f"tick cost (median of {args.cycles} cycles, us): decode {c['decode']:.1f}  "
          f"observe {c['observe']:.1f}  encode {c['encode']:.1f}  total {c['total']:.1f}")
    print("live on a virtual bus (inputs at the tick rate; CPU of the daemon thread only):")
    for rate in (100.0, 1000.0):
        r = cpu_share(cfg, rate, args.duration)
        print(f"  {rate:6g} Hz: CPU {r['cpu_pct']:5.1f} % of one core "
              f"(getrusage {r['rusage_pct']:.1f} %), {r['ticks']} ticks of "
              f"{r['expected']:.0f}, {r['overruns']} overruns, tick jitter "
              f"{r['jitter_us']:.0f} us sd, {r['samples']} samples, {r['sent']} frames sent")
    print(f"# load average at the end {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
