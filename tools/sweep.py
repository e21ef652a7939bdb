#!/usr/bin/env python3
"""Sweep: observer theta x wheel-speed noise x bus rate, through the replay path vs the truth.

Usage::

    .venv/bin/python tools/sweep.py -o docs/results/sweep \\
        --overlay docs/results/config/calibrated.yaml --overlay docs/results/config/tuning.yaml

For every (scenario, noise, rate) the scenario's traffic is generated once (the wheel-speed and
load frames at ``rate`` Hz, the sensors' additive wheel-speed noise overridden) and replayed through
the daemon's code with every theta (``observer.rate_hz`` = the bus rate). Noise levels: ``ideal``
(sensor models, jitter and drops off: only the DBC's quantisation), then the scenario's own toothed
wheel (48 teeth, pitch error, 5 ms window) plus additive Gaussian noise of 0, 0.05 and 0.2 rad/s.
The metrics are those of :mod:`torque_observer.evaluate`: the worst wheel's established
torque MAE (% of its peak), the same over all valid samples (torque steps included:
this is where a low theta is slow), and the speed error.

Writes ``sweep.png`` (torque error vs theta, one line per noise level, one panel per bus rate;
top row established, bottom row including transients), ``sweep.md`` (tables and the recommended
theta) and ``sweep.json``. Runs on 2 worker processes (``--jobs``): 192 runs, about 6 minutes
on this 2-core machine while other work shares it.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import multiprocessing as mp
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from torque_observer.evaluate import (
    _rel,
    compute_metrics,
    config_tree,
    make_config,
    merge_tree,
    run_scenario,
    scenario_overrides,
)

THETAS = (50.0, 100.0, 200.0, 400.0, 700.0, 2000.0)
RATES = (50.0, 100.0, 200.0, 1000.0)
NOISES: tuple[str | float, ...] = ("ideal", 0.0, 0.05, 0.2)
SCENARIOS = ("nominal-braking", "brake-release")
IDEAL = {"sensors": {"wheel_speed": {"enabled": False}, "load": {"enabled": False},
                     "frames": {"enabled": False}}}


def _unit(job: tuple[str, str | float, float, tuple[float, ...], dict[str, Any], str]
          ) -> list[dict[str, Any]]:
    from torque_observer.inject import generate
    from torque_observer.sim import load_scenario

    logging.disable(logging.WARNING)
    scenario, noise, rate, thetas, tree, source = job
    if noise == "ideal":
        over = scenario_overrides(rate=rate, extra=IDEAL)
    else:
        over = scenario_overrides(rate=rate, noise=float(noise))
    traffic = generate(load_scenario(scenario, over))
    out = []
    for th in thetas:
        cfg = make_config(tree, source, theta=th, rate=rate)
        m = compute_metrics(run_scenario(scenario, cfg, traffic=traffic))
        worst_all = max(
            100.0 * w.torque_mae_all / w.peak_torque for w in m.wheels if w.peak_torque >= 50.0)
        out.append({
            "scenario": scenario, "noise": noise, "rate": rate, "theta": th,
            "worst_pct": m.worst_torque_pct, "worst_pct_all": worst_all,
            "speed_max": m.speed_max, "speed_rms": m.speed_rms, "converge": m.converge,
            "pct": [w.torque_pct for w in m.wheels],
        })
    return out


def _label(noise: str | float) -> str:
    return "ideal (DBC quantisation only)" if noise == "ideal" else \
        f"toothed wheel + {float(noise):g} rad/s"


def plot(rows: list[dict[str, Any]], path: Path, scenarios: tuple[str, ...]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rates = sorted({r["rate"] for r in rows})
    noises = list(dict.fromkeys(r["noise"] for r in rows))
    fig, ax = plt.subplots(2, len(rates), figsize=(4 * len(rates), 7), sharex=True,
                           squeeze=False)
    for j, rate in enumerate(rates):
        for noise in noises:
            sel = [r for r in rows if r["rate"] == rate and r["noise"] == noise]
            thetas = sorted({r["theta"] for r in sel})
            for row, key in ((0, "worst_pct"), (1, "worst_pct_all")):
                ys = [sum(r[key] for r in sel if r["theta"] == th)
                      / max(1, sum(1 for r in sel if r["theta"] == th)) for th in thetas]
                ax[row, j].plot(thetas, ys, "o-", ms=3, label=_label(noise))
        ax[0, j].set_title(f"{rate:g} Hz", fontsize=9)
        for row in (0, 1):
            ax[row, j].set_xscale("log")
            ax[row, j].set_yscale("log")
            ax[row, j].grid(True, which="both", alpha=0.3)
            ax[row, j].axhline(1.0, color="k", lw=0.6, ls=":")
        ax[1, j].set_xlabel("theta [1/s]")
    ax[0, 0].set_ylabel("worst wheel torque MAE, established [% of peak]", fontsize=8)
    ax[1, 0].set_ylabel("worst wheel torque MAE, incl. transients [% of peak]", fontsize=8)
    ax[0, 0].legend(fontsize=7)
    fig.suptitle("torque error vs theta (mean over " + ", ".join(scenarios) + ")", fontsize=10)
    fig.tight_layout()
    fig.savefig(str(path), dpi=80)
    plt.close(fig)


def _mean(rows: list[dict[str, Any]], key: str, **sel: Any) -> float:
    vals = [r[key] for r in rows if all(r[k] == v for k, v in sel.items())]
    vals = [v for v in vals if math.isfinite(v)]
    return sum(vals) / len(vals) if vals else math.nan


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", default="build/sweep", help="output folder")
    ap.add_argument("--config", help="observer configuration (default: config/default.yaml)")
    ap.add_argument("--overlay", action="append", default=[], help="YAML merged into it")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--quick", action="store_true",
                    help="nominal-braking only, 100 Hz only, 3 thetas (a smoke test)")
    ap.add_argument("--recommend-noise", default="0.0",
                    help="noise level the recommendation is made for (default 0.0: the toothed "
                         "wheel alone)")
    args = ap.parse_args(argv)

    tree, source = config_tree(args.config)
    for p in args.overlay:
        tree = merge_tree(tree, config_tree(p)[0])
    scenarios, rates, thetas, noises = SCENARIOS, RATES, THETAS, NOISES
    if args.quick:
        scenarios, rates, thetas, noises = ("nominal-braking",), (100.0,), (100.0, 700.0), \
            ("ideal", 0.0)
    jobs = [(sc, n, r, thetas, tree, source) for sc in scenarios for n in noises for r in rates]
    # the 1 kHz units are the slowest: start them first
    jobs.sort(key=lambda j: -j[2])
    t0 = time.monotonic()
    if args.jobs > 1:
        with mp.get_context("fork").Pool(args.jobs) as pool:
            parts = pool.map(_unit, jobs, chunksize=1)
    else:
        parts = [_unit(j) for j in jobs]
    rows = [r for part in parts for r in part]
    elapsed = time.monotonic() - t0

    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    plot(rows, out / "sweep.png", scenarios)
    (out / "sweep.json").write_text(json.dumps(rows, indent=1), encoding="utf-8")

    rec_noise: str | float = "ideal" if args.recommend_noise == "ideal" else float(
        args.recommend_noise)
    lines = ["# Sweep: theta x wheel-speed noise x bus rate\n",
             f"Scenarios: {', '.join(scenarios)} (full length, their own seeds); configuration "
             f"`{_rel(source)}` + {', '.join(f'`{p}`' for p in args.overlay) or 'no overlay'}; "
             f"{len(rows)} runs in {elapsed:.0f} s on {args.jobs} processes.\n",
             "Worst wheel's torque MAE in % of its peak, mean over the scenarios: established / "
             "including transients. Speed: the largest max speed error over the scenarios.\n"]
    for rate in rates:
        lines.append(f"\n## {rate:g} Hz\n")
        lines.append("| noise | " + " | ".join(f"theta {t:g}" for t in thetas) + " |")
        lines.append("|---|" + "---|" * len(thetas))
        for n in noises:
            cells = []
            for th in thetas:
                e = _mean(rows, "worst_pct", rate=rate, noise=n, theta=th)
                a = _mean(rows, "worst_pct_all", rate=rate, noise=n, theta=th)
                sp = max(r["speed_max"] for r in rows
                         if r["rate"] == rate and r["noise"] == n and r["theta"] == th)
                cells.append(f"{e:.2f} / {a:.2f} ({sp:.3f} m/s)")
            lines.append(f"| {_label(n)} | " + " | ".join(cells) + " |")
    lines.append("\n## Recommendation\n")
    for rate in rates:
        best = min(thetas, key=lambda th: _mean(rows, "worst_pct_all", rate=rate,
                                               noise=rec_noise, theta=th))
        e = _mean(rows, "worst_pct", rate=rate, noise=rec_noise, theta=best)
        a = _mean(rows, "worst_pct_all", rate=rate, noise=rec_noise, theta=best)
        lines.append(f"- {rate:g} Hz, {_label(rec_noise)}: theta = {best:g} 1/s minimises the "
                     f"error including transients ({a:.2f} %; established {e:.2f} %)")
    (out / "sweep.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))
    print(f"-> {out}/sweep.png, sweep.md, sweep.json ({elapsed:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
