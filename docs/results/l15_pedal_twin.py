"""The 8 % grade stops against two level-road twins: the usual one (the same driver, who holds
the same deceleration target: the brakes do more or less than on the grade) and a pedal twin
that replays the grade stop's own brake pedal, sample for sample, on a level road (the same
brake torques, another road). The pedal twin asks only "does the grade hurt the observer?";
the driver's answer to the grade is the same in both runs.

    python docs/results/l15_pedal_twin.py [--seeds 7 8 11 21 31 41] [--overlay NAME ...]

The configuration is docs/results/seeds_grade.sh's (calibrated law, tuning, accelerometer, the
level load share), plus further docs/results/config overlays by name. Prints, per scenario and
road, the six seeds' means of each axle's torque MAE over established samples in N m and in %
of the run's own peak |truth torque| (the pedal twin's peak is the grade stop's: the same
torques), and each phase's part of the MAE in N m.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

from torque_observer.config import overlaid_tree
from torque_observer.evaluate import make_config, run_scenario, scenario_overrides
from torque_observer.inject import generate
from torque_observer.sim import driver as drv
from torque_observer.sim import load_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
from u15_phases import PHASES, phases  # noqa: E402 (the phases of "The uphill stop's rears")

REPO = Path(__file__).resolve().parents[2]
OVER = REPO / "docs" / "results" / "config"
BASE = ("calibrated", "tuning", "accelerometer", "static-load")


def axle_errors(r) -> list[float]:
    """Fronts' and rears' mean MAE [N m] and mean % of each wheel's peak |truth|, then each
    phase's part of the fronts' and the rears' MAE [N m] (u15_phases.py's phases: the coast
    before the brake, its first second, the rest above 7 m/s, below 7 m/s)."""
    em, ph = phases(r)
    e = np.abs(r.torque - r.ref_torque)
    err = e[em].mean(axis=0)
    peak = np.max(np.abs(r.ref_torque), axis=0)
    pct = err / peak * 100.0
    out = [float(err[:2].mean()), float(err[2:].mean()), float(pct[:2].mean()),
           float(pct[2:].mean())]
    n = em.sum()
    for k in range(4):
        part = e[em & (ph == k)].sum(axis=0) / n
        out += [float(part[:2].mean()), float(part[2:].mean())]
    return out


def pedal_of(scenario: str, seed: int, extra: dict | None = None
             ) -> tuple[object, list[tuple[float, float]]]:
    """The grade stop's traffic and its driver's pedal force [N] at every simulation step;
    ``extra`` further scenario overrides (e16_oracle.py: other sensors)."""
    log: list[tuple[float, float]] = []
    orig = drv.DecelerationDriver.control

    def control(self, t, vx, ax, dt):  # noqa: ANN001, ANN202 (the driver's own signature)
        out = orig(self, t, vx, ax, dt)
        if not log or t > log[-1][0]:
            log.append((float(t), float(out[0])))
        return out

    drv.DecelerationDriver.control = control  # type: ignore[method-assign]
    try:
        traffic = generate(load_scenario(scenario, scenario_overrides(seed=seed, extra=extra)))
    finally:
        drv.DecelerationDriver.control = orig  # type: ignore[method-assign]
    return traffic, log


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[7, 8, 11, 21, 31, 41])
    ap.add_argument("--overlay", nargs="*", default=[], help="docs/results/config names")
    ap.add_argument("--scenarios", nargs="+", default=["uphill-stop", "downhill-stop"])
    a = ap.parse_args(argv)
    tree, source = overlaid_tree(None, [OVER / f"{n}.yaml" for n in (*BASE, *a.overlay)])
    cfg = make_config(tree, source)
    print(f"overlays: {' '.join((*BASE, *a.overlay))}; seeds {' '.join(map(str, a.seeds))}")
    print("scenario | road | fronts MAE [N m] | rears MAE [N m] | fronts % of peak | rears % | "
          + " | ".join(f"{p}: fronts, rears [N m]" for p in PHASES))
    for scenario in a.scenarios:
        acc: dict[str, list[tuple[float, float, float, float]]] = {}
        for seed in a.seeds:
            traffic, log = pedal_of(scenario, seed)
            acc.setdefault("grade", []).append(axle_errors(run_scenario(
                scenario, cfg, traffic=traffic)))
            acc.setdefault("level twin (same driver)", []).append(axle_errors(run_scenario(
                scenario, cfg, overrides=scenario_overrides(seed=seed, extra={"grade": 0.0}))))
            flat = load_scenario(scenario, scenario_overrides(seed=seed, extra={"grade": 0.0}))
            spec = dataclasses.replace(flat.driver, type="script", pedal_profile=tuple(log),
                                       throttle_profile=())
            twin = generate(dataclasses.replace(flat, driver=spec))
            acc.setdefault("pedal twin (same pedal)", []).append(axle_errors(run_scenario(
                scenario, cfg, traffic=twin)))
        for road, rows in acc.items():
            m = np.mean(np.array(rows), axis=0)
            print(f"{scenario} | {road} | {m[0]:.2f} | {m[1]:.2f} | {m[2]:.2f} | {m[3]:.2f} | "
                  + " | ".join(f"{m[4 + 2 * k]:.2f} {m[5 + 2 * k]:.2f}" for k in range(4)))


if __name__ == "__main__":
    main()
