"""The six-seed grade stops in N m beside % of each run's peak: the figures of docs/results.md
"The uphill stop's rears, per phase".

    python docs/results/u15_nm.py OUTDIR [OUTDIR ...]

OUTDIR is what ``docs/results/seeds_grade.sh`` writes (``SEED-grade``, ``SEED-flat`` for seeds 7 8
11 21 31 41, each with ``metrics.json``). Per scenario and road, the means over the six seeds of
the torque MAE [N m] and of each wheel's peak |truth torque| [N m], front (FL FR) and rear (RL RR),
the usual % of the run's own peak, and the MAE as % of the flat twin's peak (the same N m on one
scale for the three roads).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

SEEDS = (7, 8, 11, 21, 31, 41)


def main(argv: list[str]) -> None:
    for d in argv:
        acc: dict[tuple[str, str], list[tuple[float, float, float, float, float, float]]] = {}
        for seed in SEEDS:
            for road in ("grade", "flat"):
                for m in json.loads((Path(d) / f"{seed}-{road}" / "metrics.json").read_text()):
                    w = m["wheels"]
                    f = [(w[k]["torque_mae"], w[k]["peak_torque"], w[k]["torque_pct"])
                         for k in ("FL", "FR", "RL", "RR")]
                    acc.setdefault((m["scenario"], road), []).append(tuple(
                        0.5 * (f[a][c] + f[a + 1][c]) for a in (0, 2) for c in range(3)))
        print(d)
        print("scenario | road | fronts MAE [N m], peak [N m], % | rears MAE, peak, % | "
              "% of the twin's peak, fronts, rears")
        for (sc, road), rows in sorted(acc.items()):
            mean = [sum(r[k] for r in rows) / len(rows) for k in range(6)]
            twin = acc[(sc, "flat")]
            pf = sum(r[1] for r in twin) / len(twin)
            pr = sum(r[4] for r in twin) / len(twin)
            print(f"{sc} | {road} | {mean[0]:.2f} {mean[1]:.0f} {mean[2]:.2f} | {mean[3]:.2f} "
                  f"{mean[4]:.0f} {mean[5]:.2f} | {100 * mean[0] / pf:.2f} "
                  f"{100 * mean[3] / pr:.2f}")


if __name__ == "__main__":
    main(sys.argv[1:])
