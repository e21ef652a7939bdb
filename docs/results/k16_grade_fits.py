"""What a grade does to ``calibrate``'s tyre law and to ``calibrate --brake-balance``: the 8 %
stops against their flat twins (the same driver and seed on a level road), against the
simulator's truth. The table of docs/results.md "The level load share: is the road level?":

    python docs/results/k16_grade_fits.py

Per run: the injector's log and truth read as ``calibrate`` reads them (the default
configuration), :func:`~torque_observer.calibrate.fit` (as ``calibrate`` without flags) and
:func:`~torque_observer.calibrate_balance.fit_balance`. The law's error is the RMS over a fit's
samples of its ``mu`` at the measured slip against the truth's ``force / load`` of the tyre
(the simulator's, not the wheel equation's), on the run's own samples and on its twin's (the
graded run's law on the level run's slips and back: the same operating points for both laws);
the balance's against the scenario's brake gains.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from torque_observer.calibrate import (
    AXLE_OF,
    Fit,
    fit,
)
from torque_observer.calibrate_balance import fit_balance
from torque_observer.config import DEFAULT_CONFIG, load_config
from torque_observer.inject import generate
from torque_observer.model import WHEELS, friction_array
from torque_observer.sim import load_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
from c15_static_load import run_samples

RUNS = [(name, seed, over) for name, seed in (("uphill-stop", 7), ("downhill-stop", 8),
                                              ("uphill-stop", 11), ("downhill-stop", 11))
        for over in (None, {"grade": 0.0})]


def _law_error(law: Fit, run: tuple[Fit, np.ndarray]) -> float:
    """RMS of ``law``'s mu at ``run``'s used slips against ``run``'s truth mu."""
    r, mu_true = run
    err = np.concatenate([
        friction_array(r.slip[r.used[:, i], i], law.front if AXLE_OF[i] == 0 else law.rear)
        - mu_true[r.used[:, i], i] for i in range(4)])
    return float(np.sqrt(np.mean(err ** 2)))


def main() -> None:
    cfg = load_config(DEFAULT_CONFIG)
    print("| run | seed | road | law: front c1 c2 c3 / rear | R^2 | law - truth mu, RMS: own run "
          "| on the twin's | balance (sigma) | - gains |")
    print("|---|---|---|---|---|---|---|---|---|")
    done: list[Any] = []
    with tempfile.TemporaryDirectory() as tmp:
        rows: list[str] = []
        for name, seed, over in RUNS:
            sc = load_scenario(name, {"seed": seed, **(over or {})})
            s, truth = run_samples(cfg, generate(sc), Path(tmp), name)
            r = fit(s, cfg)
            tt = truth["time"]
            mu_true = np.column_stack([
                np.interp(s.t, tt, truth[f"force_{w}"]) / np.interp(s.t, tt, truth[f"load_{w}"])
                for w in WHEELS])
            done.append((r, mu_true))
            b = fit_balance(s, cfg, truth)
            gains = sc.vehicle.brakes.front_gain / (sc.vehicle.brakes.front_gain
                                                    + sc.vehicle.brakes.rear_gain)
            road = "level" if over else f"{100 * sc.vehicle.grade[0][1]:+g} %"
            law = (f"{r.front.c1:.4f} {r.front.c2:.2f} {r.front.c3:.4f} / "
                   f"{r.rear.c1:.4f} {r.rear.c2:.2f} {r.rear.c3:.4f}")
            rows.append(f"| {name} | {seed} | {road} | {law} | {r.r2:.4f} | {{}} | {{}} | "
                        f"{b.front_share:.4f} "
                        f"({b.sigma:.4f}) | {b.front_share - gains:+.5f} |")
            if over:  # the pair is done: each law on both runs
                for k in (0, 1):
                    own, twin = done[-2 + k], done[-1 - k]
                    print(rows[-2 + k].format(f"{_law_error(own[0], own):.4f}",
                                              f"{_law_error(own[0], twin):.4f}"), flush=True)


if __name__ == "__main__":
    main()
