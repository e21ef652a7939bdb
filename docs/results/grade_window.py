"""Does sigma cover the 8 % stops' start, while the grade is learnt? Per seed, the share of the
front and rear wheel errors beyond 2 sigma over the valid samples of the first seconds.

The figures of docs/results.md "Sigma with a margin" (the grade stops' start) come from this
script: each scenario and seed runs the evaluation's way (``evaluate.run_scenario``: injector
frames, the daemon's replay path, DBC decode, the simulator's truth) with the installed
observer and the overlays' configuration, the observer not told about the road.

    python docs/results/grade_window.py --overlay docs/results/config/calibrated.yaml \\
        --overlay docs/results/config/tuning.yaml --overlay docs/results/config/accelerometer.yaml \\
        [--overlay docs/results/config/static-load.yaml] [--seed 7 8 11 21 31 41] [--until 1.5]
"""

from __future__ import annotations

import argparse

import numpy as np

from torque_observer import evaluate as ev
from sigma_terms import config


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--overlay", action="append", default=[], help="observer-config overlay YAML")
    ap.add_argument("--seed", type=int, nargs="+", default=[7, 8, 11, 21, 31, 41])
    ap.add_argument("--until", type=float, default=1.5, help="[s] the window's end")
    ap.add_argument("--scenario", nargs="+", default=["uphill-stop", "downhill-stop"])
    a = ap.parse_args(argv)
    cfg = config(a.overlay)
    print(f"overlays {a.overlay or '-'}; valid samples up to {a.until:g} s; wheel errors beyond "
          "2 sigma, % front / rear; largest front error [N m]\n")
    print("| scenario | " + " | ".join(f"seed {s}" for s in a.seed) + " | all seeds |")
    print("|---|" + "---|" * (len(a.seed) + 1))
    for name in a.scenario:
        cells = []
        count = np.zeros(3)
        for seed in a.seed:
            r = ev.run_scenario(name, cfg, overrides={"seed": seed})
            k = r.valid & (r.t <= a.until)
            err = np.abs(r.torque - r.ref_torque)[k]
            sig = r.sigma[k]
            front = err[:, :2] > 2.0 * sig[:, :1]
            rear = err[:, 2:] > 2.0 * sig[:, 1:]
            count += (front.sum(), rear.sum(), front.size)
            cells.append(f"{100 * front.mean():.1f} / {100 * rear.mean():.1f}; "
                         f"{err[:, :2].max():.0f}")
        cells.append(f"{100 * count[0] / count[2]:.1f} / {100 * count[1] / count[2]:.1f}")
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
