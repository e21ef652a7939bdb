"""Is sigma honest off the committed seeds? The evaluation's Confidence figures per scenario and
seed: the share of the wheel errors beyond 2 sigma and RMS sigma / RMS error, front / rear.

The figures of docs/results.md "Sigma off the committed seeds" come from this script. Each
scenario and seed runs the evaluation's way (injector frames -> the daemon's replay path -> DBC
decode -> the simulator's truth, ``evaluate --no-match-surface``) with the installed observer and
the overlays of reproduce.sh step 12's runs:

    python docs/results/s14_seeds.py --run lock balance [--scenario downhill-stop ...] \\
        [--seed committed 7 8 11 21 31 41] [--pure] [--cache out/s14-cache] [--json FILE]

``committed`` is the scenario's own seed (the committed runs'). ``--pure``: the sigma is the
replay's of the observer's pure-Python sources (:func:`~torque_observer.compiled.load_pure`) fed
the samples the installed observer was fed, as ``sigma_terms.py`` replays them (the torques are
the installed observer's; a change to ``confidence.py`` is measured without a rebuild); its
sigma is the decoded one's within the DBC's 0.5 N m steps. ``--cache``: the injector's traffic
is kept there (pickled) per scenario and seed, so a second run simulates nothing.
Cells: beyond 2 sigma % front / rear; RMS sigma / RMS error front / rear; **bold** outside 5 %
or 1/3-3 (the issue's target).
"""

from __future__ import annotations

import argparse
import json
import pickle
from pathlib import Path

import numpy as np
from sigma_terms import evaluated, replay_pure, sigma_top

from torque_observer import evaluate as ev
from torque_observer.inject import generate
from torque_observer.metrics import scored_mask
from torque_observer.sim import list_scenarios, load_scenario

R = Path(__file__).resolve().parent / "config"
BASE = ("calibrated", "tuning")
#: reproduce.sh step 12's runs: their overlays after calibrated and tuning
RUNS = {
    "base": (),
    "balance-noax": ("brake-balance-calibrated",),
    "lock": ("accelerometer", "friction"),
    "balance": ("accelerometer", "friction", "brake-balance-calibrated"),
    "accel": ("accelerometer", "no-lock"),
    "both": ("accelerometer", "friction", "no-lock"),
    "lock-level": ("accelerometer", "friction", "static-load"),
    "balance-level": ("accelerometer", "friction", "brake-balance-calibrated", "static-load"),
}
SEEDS = ("committed", "7", "8", "11", "21", "31", "41")
#: the issue's targets: at most this share beyond 2 sigma [%], the ratio within 1/RATIO-RATIO
BEYOND = 5.0
RATIO = 3.0


def config(run: str):
    tree, src = ev.config_tree()
    for name in BASE + RUNS[run]:
        tree = ev.merge_tree(tree, ev.config_tree(R / f"{name}.yaml")[0])
    return ev.make_config(tree, src)


def traffic(scenario: str, seed: str, cache: Path | None):
    """The injector's traffic of ``scenario`` with ``seed`` (``committed``: its own)."""
    path = None if cache is None else cache / f"{scenario}-{seed}.pickle"
    if path is not None and path.exists():
        with open(path, "rb") as f:
            return pickle.load(f)
    over = {} if seed == "committed" else {"seed": int(seed)}
    tr = generate(load_scenario(scenario, over))
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "wb") as f:
            pickle.dump(tr, f)
    return tr


def pure_sigma(cfg, samples) -> np.ndarray:
    """Per sample, the sigma (front, rear) of the pure sources fed ``samples``."""
    sig: list = []

    def traced(confidence, p, s, c, torque, published):
        res = confidence(p, s, c, torque, published)
        sig.append(res[1])
        return res

    replay_pure(cfg, samples, traced)
    return np.array(sig)


def measure(cfg, scenario: str, tr, pure: bool, dump: bool = False) -> dict[str, list[float]]:
    """The Confidence figures of one run: beyond 2 sigma [%] and RMS sigma / RMS error, per axle
    (front, rear), over the evaluation's scored samples."""
    samples, ticks, r, db = evaluated(cfg, scenario, tr)
    vm = scored_mask(r.t, r.valid, r.degraded)
    sigma = r.sigma
    if pure:
        sigma = np.minimum(pure_sigma(cfg, samples)[ticks], sigma_top(db))
    err = np.abs(r.torque - r.ref_torque)
    if dump:
        for k in np.flatnonzero(vm):
            print(f"{r.t[k]:6.2f} " + " ".join(f"{x:7.1f}" for x in err[k]) + " | "
                  + " ".join(f"{x:6.1f}" for x in sigma[k]))
    beyond, ratio = [], []
    for axle in range(2):
        e = err[vm][:, 2 * axle:2 * axle + 2]
        s = sigma[vm, axle][:, None]
        beyond.append(100.0 * float(np.mean(e > 2.0 * s)))
        ratio.append(float(np.sqrt(np.mean(s ** 2)) / np.sqrt(np.mean(e ** 2))))
    return {"beyond": beyond, "ratio": ratio}


def cell(m: dict[str, list[float]]) -> str:
    b = [f"**{x:.1f}**" if x > BEYOND else f"{x:.1f}" for x in m["beyond"]]
    q = [f"**{x:.2f}**" if not 1.0 / RATIO <= x <= RATIO else f"{x:.2f}" for x in m["ratio"]]
    return f"{b[0]} / {b[1]}; {q[0]} / {q[1]}"


def summarise(res: dict, path: Path | None, digits: int = 1) -> None:
    """Print the largest share beyond 2 sigma, the ratios' range and the cells outside the
    targets over ``res[run][scenario][seed]``; write ``res`` as JSON to ``path`` if given."""
    cells = [(m, run, name, seed) for run, x in res.items() for name, y in x.items()
             for seed, m in y.items()]
    axle = ("front", "rear")
    worst = max((m["beyond"][k], f"{run} {name} seed {seed} {axle[k]}")
                for m, run, name, seed in cells for k in range(2))
    ratios = [(m["ratio"][k], f"{run} {name} seed {seed} {axle[k]}")
              for m, run, name, seed in cells for k in range(2)]
    n_ratio = sum(1 for r, _ in ratios if not 1.0 / RATIO <= r <= RATIO)
    n_beyond = sum(1 for m, *_ in cells for v in m["beyond"] if v > BEYOND)
    print(f"\nlargest beyond 2 sigma: {worst[0]:.{digits}f} % ({worst[1]}); ratio "
          f"{min(ratios)[0]:.2f} ({min(ratios)[1]}) - {max(ratios)[0]:.2f} ({max(ratios)[1]}); "
          f"cells outside the targets: {n_ratio} ratio, {n_beyond} beyond")
    if path:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(res, indent=1))


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", nargs="+", default=["lock", "balance"], choices=sorted(RUNS))
    ap.add_argument("--scenario", nargs="+", default=[n for n, _ in list_scenarios()])
    ap.add_argument("--seed", nargs="+", default=list(SEEDS))
    ap.add_argument("--pure", action="store_true", help="sigma from the pure sources' replay")
    ap.add_argument("--cache", type=Path, help="keep the injector's traffic here")
    ap.add_argument("--json", type=Path, help="write the figures here too")
    ap.add_argument("--dump", action="store_true", help="print each scored sample's errors "
                    "(FL FR RL RR) and sigmas (front rear) [N m]")
    a = ap.parse_args(argv)
    res: dict[str, dict[str, dict[str, dict[str, list[float]]]]] = {}
    print(f"sigma {'of the pure sources' if a.pure else 'decoded'}; beyond 2 sigma % front / "
          "rear; RMS sigma / RMS error front / rear\n")
    print("| run | scenario | " + " | ".join(f"seed {s}" for s in a.seed) + " |")
    print("|---|---|" + "---|" * len(a.seed))
    for run in a.run:
        cfg = config(run)
        res[run] = {}
        for name in a.scenario:
            res[run][name] = {}
            for seed in a.seed:
                tr = traffic(name, seed, a.cache)
                res[run][name][seed] = measure(cfg, name, tr, a.pure, a.dump)
            print(f"| `{run}` | {name} | "
                  + " | ".join(cell(res[run][name][s]) for s in a.seed) + " |", flush=True)
    summarise(res, a.json)


if __name__ == "__main__":
    main()
