#!/usr/bin/env python3
"""The rolling-radius adaptation against the simulator's true radii (docs/results.md).

Usage: .venv/bin/python tools/radius_adaptation.py [SCENARIO ...] [--overlay YAML ...]

Runs each scenario (default: worn-front-radius) through the daemon's replay path
(``evaluate.run_scenario``) with ``config/simulated-car.yaml`` plus the overlays, the observer
not told about the road, once with ``observer.radius_time`` 0 (off) and once with it from the
overlays (or ``--radius-time``). Prints per run the torque MAE of the established samples, % of
peak (FL FR RL RR), the speed error's maximum, and the front/rear rolling-radius ratio's error
against the truth (:func:`torque_observer.evaluate.radius_ratio_error`): at the first valid
estimate, after 5 and 10 s, at the end, and when it first stays within 0.2 %; the radius and
the front friction scales at the end.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from torque_observer.config import parse_config, read_yaml
from torque_observer.evaluate import Run, compute_metrics, radius_ratio_error, run_scenario
from torque_observer.merge import merge

REPO = Path(__file__).resolve().parents[1]
CAR = REPO / "config" / "simulated-car.yaml"
#: The ratio error [-] the issue asks for after 10 s of free rolling.
TARGET = 0.002


def settle_time(run: Run, err: np.ndarray, t0: float, target: float = TARGET) -> str:
    """From when [s after ``t0``] the ratio error stays within ``target``: "never", "always"."""
    ok = np.abs(err) <= target
    if not ok[-1]:
        return "never"
    bad = np.flatnonzero(~ok)
    return "always" if not len(bad) else f"{run.t[bad[-1] + 1] - t0:.2f}"


def report(name: str, run: Run) -> str:
    m = compute_metrics(run)
    err = radius_ratio_error(run)
    valid = np.flatnonzero(run.valid)
    t0 = run.t[valid[0]] if len(valid) else run.t[0]

    def at(dt: float) -> float:
        i = min(int(np.searchsorted(run.t, t0 + dt)), len(run.t) - 1)
        return 100.0 * float(err[i])

    torque = " ".join(f"{w.torque_pct:.2f}" for w in m.wheels)
    return (f"| {name} | {torque} | {m.speed_max:.3f} | {at(0.0):+.3f} | {at(5.0):+.3f} | "
            f"{at(10.0):+.3f} | {100.0 * float(err[-1]):+.3f} | "
            f"{settle_time(run, err, t0)} | {run.radius[-1, 0]:.5f} {run.radius[-1, 1]:.5f} | "
            f"{m.friction_end[0]:.3f} |"
            if run.radius is not None else f"| {name} | {torque} | {m.speed_max:.3f} |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenarios", nargs="*", default=["worn-front-radius"])
    ap.add_argument("--overlay", action="append", default=[], help="config overlay YAML")
    ap.add_argument("--radius-time", type=float, default=None,
                    help="observer.radius_time of the 'on' run [s] (default: the overlays')")
    a = ap.parse_args(argv)
    tree = read_yaml(CAR)
    for o in a.overlay:
        tree = merge(tree, read_yaml(o))
    on = tree if a.radius_time is None else merge(tree, {"observer": {
        "radius_time": a.radius_time}})
    off = merge(tree, {"observer": {"radius_time": 0.0}})
    print("| run | torque MAE, % of peak (FL FR RL RR) | speed err max [m/s] | ratio err at "
          "start, % | +5 s | +10 s | end | within 0.2 % from [s] | radius scales at the end "
          "(front rear) | front friction scale at the end |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for sc in a.scenarios:
        for label, t in (("off", off), ("on", on)):
            run = run_scenario(sc, parse_config(t, str(CAR)))
            print(report(f"{sc}, {label}", run), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
