"""The Confidence figures of ``s14_seeds.py`` for a change to ``observer/confidence.py`` alone,
without re-running the observer: its calls are recorded once and replayed.

Sigma changes nothing the observer's state carries (``confidence`` reads the state, the raw and
the published torques, and returns the sigma and its own running values), so the calls of one
run are the same whatever ``confidence.py`` says. This script runs each scenario and seed the
evaluation's way once (``s14_seeds.py``'s path: the installed observer, the daemon's replay path,
DBC decode, the simulator's truth), feeds the samples to the pure-Python sources as
``sigma_terms.py`` does and keeps every call of ``confidence`` (the state, raw and published
torques, and the running values where a reset restarts them) with the evaluation's errors and
scored mask, pickled under ``--states``. Later runs load those and call the current
``confidence.py`` source (pure Python) alone:

    python docs/results/s15_sigma.py --run lock-level balance-level [--scenario ...] \\
        [--seed committed 7 8 11 21 31 41] [--overlay FILE ...] --cache out/s14-cache \\
        --states out/s15-states [--json FILE] [--terms]

``--overlay``: more configuration after the run's (its name then carries the files' stems:
the recorded calls are per configuration). ``--terms``: per cell, each term's share of the
mean square sigma over the scored samples [%] (``confidence.PARTS``), front / rear. The
figures are those of ``s14_seeds.py --pure`` (the sigma clipped as the output frame clips it,
not rounded to its 0.5 N m steps). A change to anything but ``confidence.py`` needs the
recorded calls made again (delete ``--states``).
"""

from __future__ import annotations

import argparse
import pickle
from pathlib import Path

import numpy as np
import yaml
from s14_seeds import BASE, RUNS, SEEDS, R, cell, config, summarise, traffic
from sigma_terms import evaluated, replay_pure, sigma_top

from torque_observer import evaluate as ev
from torque_observer.compiled import load_pure
from torque_observer.metrics import scored_mask
from torque_observer.sim import list_scenarios


def configured(run: str, overlays: list[Path]):
    cfg = config(run)
    if not overlays:
        return cfg
    tree, src = ev.config_tree()
    for name in BASE + RUNS[run]:
        tree = ev.merge_tree(tree, ev.config_tree(R / f"{name}.yaml")[0])
    for p in overlays:
        with open(p, encoding="utf-8") as f:
            tree = ev.merge_tree(tree, yaml.safe_load(f) or {})
    return ev.make_config(tree, src)


def record(cfg, scenario: str, tr) -> dict:
    """One evaluated run's calls of ``confidence`` and what scores them."""
    samples, ticks, r, db = evaluated(cfg, scenario, tr)
    calls: list = []
    last: list = [None]

    def traced(confidence, p, s, c, torque, published):
        calls.append((s, None if c is last[0] else c, torque, published))
        res = confidence(p, s, c, torque, published)
        last[0] = res[0]
        return res

    replay_pure(cfg, samples, traced)
    return {"calls": calls, "ticks": ticks,
            "scored": scored_mask(r.t, r.valid, r.degraded),
            "err": np.abs(r.torque - r.ref_torque), "top": sigma_top(db)}


def params(cfg):
    """The observer's parameters of ``cfg`` (not pickled with the calls: compiled, they do not
    unpickle)."""
    return load_pure("observer.core").Observer(cfg).params


def replayed(rec: dict, p, conf, terms: bool) -> tuple[np.ndarray, np.ndarray | None]:
    """Per sample the sigma (front, rear) of ``conf.confidence`` over the recorded calls, and
    with ``terms`` the variance of each term (samples x 2 x PARTS)."""
    c = None
    sig = []
    parts_all = []
    for s, c0, torque, published in rec["calls"]:
        if c0 is not None:
            c = c0
        parts: list[float] | None = [] if terms else None
        c, sg, _ = conf.confidence(p, s, c, torque, published, parts)
        sig.append(sg)
        if terms:
            parts_all.append(parts)
    tp = None
    if terms:
        tp = np.array(parts_all).reshape(len(parts_all), 2, len(conf.PARTS))
    return np.array(sig), tp


def measure(rec: dict, p, conf, terms: bool) -> dict:
    sig, tp = replayed(rec, p, conf, terms)
    ticks = rec["ticks"]
    vm = rec["scored"]
    sigma = np.minimum(sig[ticks], rec["top"])
    err = rec["err"]
    out: dict = {"beyond": [], "ratio": []}
    for axle in range(2):
        e = err[vm][:, 2 * axle:2 * axle + 2]
        s = sigma[vm, axle][:, None]
        out["beyond"].append(100.0 * float(np.mean(e > 2.0 * s)))
        out["ratio"].append(float(np.sqrt(np.mean(s ** 2)) / np.sqrt(np.mean(e ** 2))))
    if tp is not None:
        v = tp[ticks][vm]  # scored samples x 2 x PARTS
        tot = v.sum(axis=2).sum(axis=0)
        out["terms"] = [[100.0 * float(x) for x in v[:, k, :].sum(axis=0) / tot[k]]
                        for k in range(2)]
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", nargs="+", default=["lock-level", "balance-level"],
                    choices=sorted(RUNS))
    ap.add_argument("--scenario", nargs="+", default=[n for n, _ in list_scenarios()])
    ap.add_argument("--seed", nargs="+", default=list(SEEDS))
    ap.add_argument("--overlay", nargs="+", type=Path, default=[])
    ap.add_argument("--cache", type=Path, help="keep the injector's traffic here")
    ap.add_argument("--states", type=Path, required=True, help="keep the recorded calls here")
    ap.add_argument("--json", type=Path, help="write the figures here too")
    ap.add_argument("--terms", action="store_true", help="each term's share of sigma^2")
    a = ap.parse_args(argv)
    conf = load_pure("observer.confidence")
    tag = "".join(f"+{p.stem}" for p in a.overlay)
    res: dict = {}
    print("sigma of the pure confidence.py over the recorded calls; beyond 2 sigma % front / "
          "rear; RMS sigma / RMS error front / rear\n")
    print("| run | scenario | " + " | ".join(f"seed {s}" for s in a.seed) + " |")
    print("|---|---|" + "---|" * len(a.seed))
    for run in a.run:
        name_run = run + tag
        cfg = configured(run, a.overlay)
        p = params(cfg)
        res[name_run] = {}
        for name in a.scenario:
            res[name_run][name] = {}
            for seed in a.seed:
                path = a.states / name_run / f"{name}-{seed}.pickle"
                if path.exists():
                    with open(path, "rb") as f:
                        rec = pickle.load(f)
                else:
                    rec = record(cfg, name, traffic(name, seed, a.cache))
                    path.parent.mkdir(parents=True, exist_ok=True)
                    with open(path, "wb") as f:
                        pickle.dump(rec, f, protocol=pickle.HIGHEST_PROTOCOL)
                res[name_run][name][seed] = measure(rec, p, conf, a.terms)
            print(f"| `{name_run}` | {name} | "
                  + " | ".join(cell(res[name_run][name][s]) for s in a.seed) + " |", flush=True)
            if a.terms:
                for seed in a.seed:
                    t = res[name_run][name][seed]["terms"]
                    print(f"    seed {seed} terms % " + " / ".join(
                        " ".join(f"{n} {x:.0f}" for n, x in zip(conf.PARTS, t[k], strict=True)
                                 if x >= 0.5) for k in range(2)))
    summarise(res, a.json, digits=2)


if __name__ == "__main__":
    main()
