#!/usr/bin/env python3
"""Benchmark: the cost of one ``Observer.update`` in microseconds, on a jittered bus.

Usage: .venv/bin/python tools/bench_observer.py [--n 20000] [--drivetrain fwd awd rwd] [--pure]
                                                 [--accel] [--no-plain]

Feeds a braking-like sequence of plausible samples at 100 Hz whose sample periods jitter
(10 ms +- 1 ms, uniform, seeded), as on a real bus: no two periods are the same to the bit,
so nothing the observer could cache per period comes back. Prints the median and the 99th
percentile of single updates [us] (each update timed alone, over ``--batches`` fresh
observers), for each drivetrain, without and (``--accel``) with the accelerometer's reading
(the aided speed and grade, docs/design.md s.7). It times the installed observer
(mypyc-compiled unless installed with ``TORQUE_OBSERVER_PURE=1``, see ``setup.py``) and says
which; ``--pure`` also times the same sources loaded as plain Python
(``torque_observer.compiled.load_pure``).

This machine's speed varies by a factor of 2-3 from hour to hour (docs/observer.md), so beside
every figure it prints a reference timing taken just before it: a 100-iteration ``math.exp``
loop in plain Python (:func:`reference_us`). Compare figures by their ratio to it, or taken in
the same minutes. For a count that does not depend on the load, run it compiled under
``valgrind --tool=callgrind --toggle-collect=CPyPy_core___Observer___update`` with
``--batches 1`` (and ``--accel --no-plain`` for the aided updates alone): the instructions of
the updates alone, exactly; divide by ``--n``.
"""

from __future__ import annotations

import argparse
import dataclasses
import random
import statistics
import sys
import time
import timeit
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import torque_observer.observer.core as installed
from torque_observer import load_config
from torque_observer.compiled import GROUP, is_compiled, load_pure
from torque_observer.config import DEFAULT_CONFIG, Config

#: Sample period [s] and its jitter (uniform, +-) [s].
PERIOD, JITTER = 0.01, 0.001


def samples(
    n: int, seed: int = 1
) -> list[tuple[float, tuple[float, ...], tuple[float, ...], float]]:
    """``n`` braking samples (27 m/s down to 5 m/s, fronts slipping more) at jittered times."""
    rng = random.Random(seed)
    out = []
    v, t = 27.0, 0.0
    for _ in range(n):
        t += PERIOD + rng.uniform(-JITTER, JITTER)
        v = max(v - 0.06, 5.0)
        w = v / 0.305
        out.append((t, (0.97 * w, 0.97 * w, 0.99 * w, 0.99 * w),
                    (4900.0, 4900.0, 1950.0, 1950.0), -6.2 + rng.gauss(0.0, 0.05)))
    return out


def reference_us() -> float:
    """The machine's speed now [us]: a 100-iteration ``math.exp`` loop in plain Python, the best
    of 5 repeats of 200 loops (best: the least disturbed by other processes)."""
    timer = timeit.Timer("for _ in r: exp(x)", "from math import exp; r = range(100); x = 0.5")
    return min(timer.repeat(repeat=5, number=200)) / 200 * 1e6


def bench(observer: type, cfg: Config, data: list, batches: int, accel: bool) -> list[float]:
    """Cost [us] of every single update, over ``batches`` fresh observers."""
    clock = time.perf_counter_ns
    costs = []
    for _ in range(batches):
        obs = observer(cfg)
        update = obs.update
        for t, omega, load, ax in data:
            a = ax if accel else None
            t0 = clock()
            update(t, omega, load, None, a)
            costs.append((clock() - t0) * 1e-3)
    return costs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20000, help="updates per batch")
    ap.add_argument("--batches", type=int, default=5)
    ap.add_argument("--drivetrain", nargs="+", default=["fwd", "awd", "rwd"],
                    choices=["awd", "fwd", "rwd"])
    ap.add_argument("--accel", action="store_true",
                    help="also time the updates with the accelerometer's reading (aided)")
    ap.add_argument("--pure", action="store_true",
                    help="also time the sources as plain Python (after the installed modules)")
    ap.add_argument("--no-plain", action="store_true",
                    help="with --accel: time only the updates with the accelerometer")
    ap.add_argument("--overlay", action="append", default=[],
                    help="observer-config overlay YAML on config/default.yaml (repeatable)")
    args = ap.parse_args()
    base = load_config(DEFAULT_CONFIG, args.overlay)
    data = samples(args.n)
    compiled = all(is_compiled(sys.modules[m]) for m in GROUP if m in sys.modules)
    runs = [("compiled (mypyc)" if compiled else "pure Python", installed.Observer)]
    if args.pure:
        runs.append(("pure Python, --pure", load_pure("observer.core").Observer))
    print(f"{args.batches} x {args.n} updates, sample period {PERIOD * 1e3:g} ms "
          f"+- {JITTER * 1e3:g} ms (seeded)")
    for kind, observer in runs:
        for drivetrain in args.drivetrain:
            cfg = dataclasses.replace(
                base, vehicle=dataclasses.replace(base.vehicle, drivetrain=drivetrain)
            )
            accels = (True,) if args.no_plain else (False, True)
            for accel in accels if args.accel else (False,):
                ref = reference_us()
                costs = sorted(bench(observer, cfg, data, args.batches, accel))
                med = statistics.median(costs)
                p99 = costs[int(0.99 * (len(costs) - 1))]
                what = f"{drivetrain}, {kind}" + (", with ax" if accel else "")
                print(f"Observer.update ({what}): median {med:.1f} us, "
                      f"p99 {p99:.1f} us; {med * 100 / 1e4:.2f} % of a core at 100 Hz; "
                      f"reference {ref:.2f} us, median / reference {med / ref:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
