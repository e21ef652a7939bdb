"""Before -> after of the Confidence figures of two ``--json`` files of ``s14_seeds.py`` or
``s15_sigma.py``: per run and scenario, the seeds whose cell moved at the printed precision.

    python docs/results/s15_table.py BEFORE.json AFTER.json [--all]

Cells as ``s14_seeds.py`` prints them: beyond 2 sigma % front / rear; RMS sigma / RMS error
front / rear; **bold** outside 5 % or 1/3-3 (issue 12's targets). A row per run and scenario
with a moved cell, the unmoved seeds ``=``; ``--all``: every row. Then per run the largest
share beyond 2 sigma and the ratios' range, before and after.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from s14_seeds import BEYOND, RATIO, cell


def span(res: dict) -> str:
    """The largest share beyond 2 sigma and the ratios' range over one run's cells."""
    cells = [m for y in res.values() for m in y.values()]
    b = max(v for m in cells for v in m["beyond"])
    r = [v for m in cells for v in m["ratio"]]
    out = sum(1 for m in cells for v in m["beyond"] if v > BEYOND) + sum(
        1 for v in r if not 1.0 / RATIO <= v <= RATIO)
    return f"{b:.2f} %, {min(r):.2f}-{max(r):.2f} ({out} outside)"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--all", action="store_true", help="every row, moved or not")
    a = ap.parse_args(argv)
    old = json.loads(a.before.read_text())
    new = json.loads(a.after.read_text())
    seeds = list(next(iter(next(iter(new.values())).values())))
    print("| run | scenario | " + " | ".join(f"seed {s}" for s in seeds) + " |")
    print("|---|---|" + "---|" * len(seeds))
    for run, x in new.items():
        for name, y in x.items():
            row = []
            for seed in seeds:
                c0, c1 = cell(old[run][name][seed]), cell(y[seed])
                row.append("=" if c0 == c1 else f"{c0} -> {c1}")
            if a.all or any(c != "=" for c in row):
                print(f"| `{run}` | {name} | " + " | ".join(row) + " |")
    print("\n| run | largest beyond 2 sigma, ratios (cells outside), before | after |")
    print("|---|---|---|")
    for run in new:
        print(f"| `{run}` | {span(old[run])} | {span(new[run])} |")


if __name__ == "__main__":
    main()
