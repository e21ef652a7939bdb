"""The six seeds of ``seeds_grade.sh``: each grade stop's and flat twin's torque MAE (% of peak),
the mean of each axle's two wheels, averaged over the seeds (the worst seed's in brackets).

    python docs/results/seeds_sum.py OUTDIR [OUTDIR ...]
"""

from __future__ import annotations

import statistics
import sys
from pathlib import Path

SEEDS = (7, 8, 11, 21, 31, 41)


def maes(path: Path) -> dict[str, list[float]]:
    """Each run's established torque MAE (FL FR RL RR) from an evaluation's results.md."""
    out: dict[str, list[float]] = {}
    for line in path.read_text().splitlines():
        c = [x.strip() for x in line.split("|")]
        if len(c) > 8 and c[2] in ("fwd", "rwd", "awd"):
            out[c[1]] = [float(x) for x in c[6].split()]
    return out


def main(dirs: list[str]) -> None:
    for d in dirs:
        acc: dict[tuple[str, str], list[list[float]]] = {}
        for seed in SEEDS:
            for twin in ("grade", "flat"):
                for run, v in maes(Path(d, f"{seed}-{twin}", "results.md")).items():
                    acc.setdefault((run, twin), []).append(v)
        parts = []
        for (run, twin), vs in sorted(acc.items()):
            fr = [(v[0] + v[1]) / 2 for v in vs]
            rr = [(v[2] + v[3]) / 2 for v in vs]
            parts.append(f"{run} {twin}: F {statistics.mean(fr):.2f} (max {max(fr):.2f})"
                         f" R {statistics.mean(rr):.2f} (max {max(rr):.2f})")
        print(d, " | ".join(parts))


if __name__ == "__main__":
    main(sys.argv[1:])
