"""1000 ``Observer.update`` calls on a profile where the loads' offset runs on every sample.

The cruising figures of docs/results.md "The loads' offset: a grade from the start" (its cost)
come from

    valgrind --tool=callgrind --toggle-collect=CPyPy_core___Observer___update \\
        .venv/bin/python docs/results/loads_cost.py cruise [docs/results/config/static-load.yaml]

``cruise``: free rolling at 20 m/s on the level (brake off), loads of the level front share
0.60 with 20 N noise, the accelerometer 0.1 m/s^2 with 0.05 of noise, at the bench's jittered
10 ms (tools/bench_observer.py); ``brake``: that bench's braking profile (no free rolling).
Further arguments are overlays on config/default.yaml. Prints whether the loads measured the
offset (``loaded``).
"""

from __future__ import annotations

import random
import sys

from torque_observer import load_config
from torque_observer.config import DEFAULT_CONFIG
from torque_observer.observer import Observer


def main() -> int:
    profile, overlays = sys.argv[1], sys.argv[2:]
    obs = Observer(load_config(DEFAULT_CONFIG, overlays))
    rng = random.Random(1)
    t = 0.0
    for k in range(1000):
        t += 0.01 + rng.uniform(-0.001, 0.001)
        if profile == "cruise":
            w = 20.0 / 0.305
            omega = (w, w, 0.999 * w, 0.999 * w)
            load = tuple(f + rng.gauss(0.0, 20.0) for f in (4120.0, 4120.0, 2747.0, 2747.0))
            ax = 0.1 + rng.gauss(0.0, 0.05)
            brake: bool | None = False
        else:
            w = max(27.0 - 0.06 * k, 5.0) / 0.305
            omega = (0.97 * w, 0.97 * w, 0.99 * w, 0.99 * w)
            load = (4900.0, 4900.0, 1950.0, 1950.0)
            ax = -6.2 + rng.gauss(0.0, 0.05)
            brake = None
        obs.update(t, omega, load, brake, ax)
    aid = obs.state.aid if obs.state is not None else None
    print("loaded", aid is not None and getattr(aid, "loaded", False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
