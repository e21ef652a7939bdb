#!/usr/bin/env python3
"""Benchmark: the cost of one ``Observer.update`` in microseconds.

Usage: .venv/bin/python tools/bench_observer.py [--n 20000] [--drivetrain fwd]

Feeds a braking-like sequence of plausible samples at 100 Hz (the work per update does not
depend on the data beyond a Newton iteration or two) and prints the median and 99th percentile
over repeated batches, plus the share of one core this costs at 100 Hz and 1 kHz.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from torque_observer import Observer, load_config
from torque_observer.config import DEFAULT_CONFIG


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20000, help="updates per batch")
    ap.add_argument("--batches", type=int, default=7)
    ap.add_argument("--drivetrain", default="fwd", choices=["awd", "fwd", "rwd"])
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
    per_update = []
    for _ in range(args.batches):
        obs = Observer(cfg)
        t0 = time.perf_counter()
        for t, omega, load in samples:
            obs.update(t, omega, load)
        per_update.append((time.perf_counter() - t0) / args.n * 1e6)
    med = statistics.median(per_update)
    print(f"Observer.update ({args.drivetrain}): median {med:.1f} us, "
          f"best {min(per_update):.1f} us, worst {max(per_update):.1f} us "
          f"over {args.batches} x {args.n} updates")
    print(f"CPU share of one core: {med * 100 / 1e4:.2f} % at 100 Hz, "
          f"{med * 1000 / 1e4:.2f} % at 1 kHz")
    return 0


if __name__ == "__main__":
    sys.exit(main())
