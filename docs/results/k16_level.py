"""``calibrate --static-load``'s level check on simulated runs: the grade the known torques'
force balance reads, the share and ``h/L`` biases it predicts, against the simulator's truth.

The tables of docs/results.md "The level load share: is the road level?" come from this script:

    python docs/results/k16_level.py            # every scenario tried, level and graded
    python docs/results/k16_level.py --seeds    # the level runs on seeds 1-10: false alarms
    python docs/results/k16_level.py --mass 1470  # the configured mass 5 % light of the car's

Per run: the injector's log and truth (as ``inject --log --truth`` writes them, the scenario's
sensor noise), read as ``calibrate`` reads them (the default configuration), and
:func:`~torque_observer.calibrate_static.fit_static_load` without its refusal
(``check_level=False``): the grade under the samples not accelerating and its range over the
fit (rise over run, %), the predicted share and ``h/L`` biases, the share's and ``h/L``'s actual
error against the scenario's car (``front_weight``, ``cg_height / wheelbase``), the force
balance's mass scale ``e`` (:func:`~torque_observer.calibrate_static.road_grade`), and whether
the check refuses the run; and the accelerometer's offset drift over the run (the range of the
1 s means of its reading less the truth's specific force: what the accelerometer would have to
tell a grade change from; the check does not read the accelerometer).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from torque_observer.calibrate_static import fit_static_load
from torque_observer.config import DEFAULT_CONFIG, load_config, parse_config
from torque_observer.errors import CalibrationError
from torque_observer.inject import generate
from torque_observer.sim import load_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
from c15_static_load import run_samples

#: the level runs of docs/results/c15_static_load.py (the wet mixed drive's rise included)
LEVEL = [("brake-release", None, None), ("brake-release", 7, None), ("brake-release", 21, None),
         ("nominal-braking", None, None), ("low-speed-stop", None, None),
         ("full-acceleration", None, None), ("wet-mixed-drive", None, None)]
#: the grade stops on six seeds, their flat twins, and brake-release on other roads
GRADED = [*((s, seed, None) for seed in (7, 8, 11, 21, 31, 41)
            for s in ("uphill-stop", "downhill-stop")),
          ("uphill-stop", 7, {"grade": 0.0}), ("downhill-stop", 8, {"grade": 0.0}),
          *(("brake-release", None, {"grade": g}) for g in (0.003, 0.005, -0.01, 0.02)),
          ("nominal-braking", None, {"grade": 0.03}), ("low-speed-stop", None, {"grade": -0.03}),
          ("brake-release", None, {"grade": [[0, 0.0], [60, 0.0], [100, 0.03]]}),
          ("brake-release", None, {"grade": [[0, 0.03], [60, 0.03], [100, 0.0]]})]
SEEDS = range(1, 11)


def row(cfg: Any, name: str, seed: int | None, over: dict[str, Any] | None, tmp: Path) -> str:
    o = dict(over or {})
    if seed is not None:
        o["seed"] = seed
    sc = load_scenario(name, o or None)
    traffic = generate(sc)
    s, truth = run_samples(cfg, traffic, tmp, name)
    ch = sc.vehicle.chassis
    road = "" if over is None else f" grade {over['grade']}"
    try:
        r = fit_static_load(s, cfg, truth, check_level=False)
    except CalibrationError as err:
        cell = str(err).replace("|", "\\|")  # inside a table's cell
        return f"| {name}{road} | {sc.seed} | refused before: {cell} |"
    ratio = ch.cg_height / ch.wheelbase
    why = r.level_error()
    # the accelerometer's offset (its reading less the truth's specific force), 1 s means: how
    # far it drifts over the run, what a grade change would have to beat (not used by the check)
    acc = traffic.samples["Acceleration"]
    off = acc["LongitudinalAcceleration"] - np.interp(acc["sample_time"], truth["time"],
                                                       truth["specific_force"])
    k = max(1, round(1.0 / float(np.median(np.diff(acc["sample_time"])))))
    mean = np.convolve(off, np.ones(k) / k, mode="valid")
    return (f"| {name}{road} | {sc.seed} | {r.n_grade} | {100 * r.grade:+.2f} | "
            f"{100 * r.grade_range[0]:+.2f} to {100 * r.grade_range[1]:+.2f} | "
            f"{r.grade_share:+.4f} | {r.front_share - ch.front_weight:+.4f} | "
            f"{r.transfer_bias_pct:+.1f} | {100 * (r.transfer / ratio - 1):+.1f} | "
            f"{100 * r.grade_scale:+.1f} | {float(mean.max() - mean.min()):.3f} | "
            f"{'refused' if why else 'passes'} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", action="store_true", help="the level runs on seeds 1-10")
    ap.add_argument("--mass", type=float, help="the configured vehicle.mass [kg]")
    args = ap.parse_args()
    cfg = load_config(DEFAULT_CONFIG)
    if args.mass is not None:
        import yaml

        tree = yaml.safe_load(DEFAULT_CONFIG.read_text(encoding="utf-8"))
        tree["vehicle"]["mass"] = args.mass
        cfg = parse_config(tree, f"{DEFAULT_CONFIG} with vehicle.mass {args.mass:g}")
    runs = ([(n, seed, None) for n, _, _ in LEVEL[3:] for seed in SEEDS]
            + [("brake-release", seed, None) for seed in SEEDS]
            # the two stops' flat twins are one run (the same driver and speed) on each seed
            + [("uphill-stop", seed, {"grade": 0.0}) for seed in SEEDS]
            ) if args.seeds else LEVEL + GRADED
    print("| run | seed | samples read | grade under the quiet samples, % | over the fit, % | "
          "share bias, predicted | share - truth | h/L bias, predicted % | h/L - truth % | "
          "mass scale e % | ax offset's drift, m/s^2 | check |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, seed, over in runs:
            print(row(cfg, name, seed, over, Path(tmp)), flush=True)


if __name__ == "__main__":
    main()
