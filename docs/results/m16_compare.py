"""Two evaluate runs side by side (docs/results.md "An unannounced payload", 2026-12-18).

    python docs/results/m16_compare.py BEFORE_DIR AFTER_DIR

Reads each directory's results.md (the Summary and Confidence tables evaluate writes) and
prints, per scenario, the torque MAE (% of peak, FL FR RL RR), the speed error max / RMS, and
the confidence columns (beyond 2 sigma, RMS sigma / RMS error, mismatch flagged), before ->
after, and the sigma verdict of the after run (<= 5 % beyond 2 sigma and ratio <= 3 on both
axles).
"""

from __future__ import annotations

import sys
from pathlib import Path


def tables(path: Path) -> dict[str, dict[str, list[str]]]:
    """The rows of results.md's Summary and Confidence tables, by section and run."""
    out: dict[str, dict[str, list[str]]] = {}
    section = ""
    for line in path.read_text().splitlines():
        if line.startswith("## "):
            section = line[3:].strip()
            out[section] = {}
        elif line.startswith("| ") and section and not line.startswith("| run"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            if cells and not cells[0].startswith("-"):
                out[section].setdefault(cells[0], cells[1:])
    return out


def honest(conf: list[str]) -> bool:
    beyond = [float(x) for x in conf[0].split()]
    ratio = [float(x) for x in conf[1].split()]
    return max(beyond) <= 5.0 and max(ratio) <= 3.0


def main(before: str, after: str) -> None:
    b, a = tables(Path(before) / "results.md"), tables(Path(after) / "results.md")
    print(f"before {before} -> after {after}\n")
    print("| run | torque MAE % of peak (FL FR RL RR) | speed max / RMS [m/s] | beyond 2 sigma % "
          "(F R) | sigma/error (F R) | mismatch % | honest |")
    print("|---|---|---|---|---|---|---|")
    for run in a["Summary"]:
        sb, sa = b["Summary"].get(run), a["Summary"][run]
        cb, ca = b["Confidence"].get(run), a["Confidence"][run]
        if sb is None or cb is None:
            continue
        print(f"| {run} | {sb[4]} -> {sa[4]} | {sb[3]} -> {sa[3]} | {cb[0]} -> {ca[0]} | "
              f"{cb[1]} -> {ca[1]} | {cb[2]} -> {ca[2]} | {'yes' if honest(ca) else 'NO'} |")


if __name__ == "__main__":
    main(*sys.argv[1:3])
