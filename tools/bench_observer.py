#!/usr/bin/env python3
"""Benchmark: the cost of one ``Observer.update`` in microseconds.

Usage: .venv/bin/python tools/bench_observer.py [--n 20000] [--drivetrain fwd] [--pure]

Feeds a braking-like sequence of plausible samples at 100 Hz (the work per update does not
depend on the data beyond a Newton iteration or two) and prints the median, best and worst
over repeated batches, plus the share of one core this costs at 100 Hz and 1 kHz. It times the
installed ``torque_observer.observer`` (mypyc-compiled unless installed with
``TORQUE_OBSERVER_PURE=1``, see ``setup.py``) and says which; ``--pure`` also times the same
source file loaded as plain Python.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import torque_observer.observer as installed
from torque_observer import load_config
from torque_observer.config import DEFAULT_CONFIG, Config


def pure_observer() -> type:
    """``Observer`` of ``observer.py`` executed as plain Python (not the compiled extension)."""
    name = "torque_observer._pure_observer"
    path = Path(installed.__file__).with_name("observer.py")
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod.Observer


def bench(observer: type, cfg: Config, samples: list, batches: int) -> list[float]:
    """Per-update cost [us] of each batch: a fresh observer fed every sample."""
    per_update = []
    for _ in range(batches):
        obs = observer(cfg)
        t0 = time.perf_counter()
        for t, omega, load in samples:
            obs.update(t, omega, load)
        per_update.append((time.perf_counter() - t0) / len(samples) * 1e6)
    return per_update


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20000, help="updates per batch")
    ap.add_argument("--batches", type=int, default=7)
    ap.add_argument("--drivetrain", default="fwd", choices=["awd", "fwd", "rwd"])
    ap.add_argument("--pure", action="store_true",
                    help="also time observer.py as plain Python (after the installed module)")
    args = ap.parse_args()
    cfg = load_config(DEFAULT_CONFIG)
    cfg = dataclasses.replace(
        cfg, vehicle=dataclasses.replace(cfg.vehicle, drivetrain=args.drivetrain)
    )
    samples = []
    v = 27.0
    for k in range(args.n):
        v = max(v - 0.06, 5.0)
        w = v / 0.305
        samples.append((0.01 * k, (0.97 * w, 0.97 * w, 0.99 * w, 0.99 * w),
                        (4900.0, 4900.0, 1950.0, 1950.0)))
    compiled = not installed.__file__.endswith(".py")
    runs = [("compiled (mypyc)" if compiled else "pure Python", installed.Observer)]
    if args.pure:
        runs.append(("pure Python, --pure", pure_observer()))
    for kind, observer in runs:
        per_update = bench(observer, cfg, samples, args.batches)
        med = statistics.median(per_update)
        print(f"Observer.update ({args.drivetrain}, {kind}): median {med:.1f} us, "
              f"best {min(per_update):.1f} us, worst {max(per_update):.1f} us "
              f"over {args.batches} x {args.n} updates")
        print(f"  CPU share of one core: {med * 100 / 1e4:.2f} % at 100 Hz, "
              f"{med * 1000 / 1e4:.2f} % at 1 kHz")
    return 0


if __name__ == "__main__":
    sys.exit(main())
