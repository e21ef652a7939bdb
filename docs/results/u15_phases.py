"""The grade stops' torque error per phase, in N m and as its share of the run's MAE % of peak:
the figures of docs/results.md "The uphill stop's rears, per phase".

    python docs/results/u15_phases.py [--seeds 7 8 11 21 31 41] [--scenario uphill-stop]
    python docs/results/u15_phases.py --per-seed
    python docs/results/u15_phases.py --overlay calibrated-lag --overlay wheel-speed-lag

Each run is ``evaluate``'s (the daemon's replay path, the established samples of
``metrics.established_mask``), with the overlays of ``docs/results/seeds_grade.sh``: docs/results/config
``calibrated``, ``tuning``, ``accelerometer`` and ``static-load`` on the default configuration,
the tyre law not matched to the scenario's surface. For the grade stop and its flat twin
(``flat-road.yaml``: ``grade: 0``) it prints, per phase of the established samples, each wheel's
mean signed error and mean |error| [N m], the phase's share of the run's established samples, and
the phase's contribution to the run's MAE in N m and in % of peak (the sums over the phases are
the run's figures),
and each wheel's peak |truth torque| [N m]. Phases by the truth: ``coast`` before the brake,
``onset`` the first second of braking, ``sustained`` until the truth's vx falls to 7 m/s,
``below 7`` until the last established sample.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from torque_observer.config import overlaid_tree
from torque_observer.evaluate import established_mask, make_config, run_scenario, scenario_overrides

REPO = Path(__file__).resolve().parents[2]
OVER = REPO / "docs" / "results" / "config"
PHASES = ("coast", "onset", "sustained", "below 7")


#: further docs/results/config overlays by name (``--overlay``), merged after seeds_grade.sh's
EXTRA: list[str] = []


def run(scenario: str, seed: int, flat: bool):
    tree, source = overlaid_tree(None, [OVER / f"{n}.yaml" for n in
                                        ("calibrated", "tuning", "accelerometer", "static-load",
                                         *EXTRA)])
    extra = {"grade": 0.0} if flat else None
    over = scenario_overrides(seed=seed, extra=extra)
    cfg = make_config(tree, source)
    return run_scenario(scenario, cfg, overrides=over)


def phases(r) -> tuple[np.ndarray, np.ndarray]:
    em = established_mask(r)
    brake = np.asarray(r.brake, dtype=bool)
    t_brake = float(r.t[np.argmax(brake)]) if brake.any() else np.inf
    v = r.ref_speed
    ph = np.full(len(r.t), -1)
    ph[r.t < t_brake] = 0
    ph[(r.t >= t_brake) & (r.t < t_brake + 1.0)] = 1
    ph[(r.t >= t_brake + 1.0) & (v >= 7.0)] = 2
    ph[(r.t >= t_brake + 1.0) & (v < 7.0)] = 3
    return em, ph


def table(scenario: str, seeds: list[int], per_seed: bool) -> None:
    for flat in (False, True):
        acc = {k: [] for k in ("mean", "mae", "share", "pct", "peak", "total", "nm")}
        for seed in seeds:
            r = run(scenario, seed, flat)
            em, ph = phases(r)
            err = r.torque - r.ref_torque
            peak = np.max(np.abs(r.ref_torque), axis=0)
            n = em.sum()
            mean = np.full((4, 4), np.nan)
            mae = np.full((4, 4), np.nan)
            share = np.zeros(4)
            pct = np.zeros((4, 4))
            for k in range(4):
                m = em & (ph == k)
                share[k] = m.sum() / n
                if m.any():
                    mean[k] = err[m].mean(axis=0)
                    mae[k] = np.abs(err[m]).mean(axis=0)
                    pct[k] = np.abs(err[m]).sum(axis=0) / n / peak * 100.0
            total = np.abs(err[em]).mean(axis=0) / peak * 100.0
            nm = pct * peak / 100.0
            for key, val in zip(acc, (mean, mae, share, pct, peak, total, nm), strict=True):
                acc[key].append(val)
            if per_seed:
                print(f"{scenario}{' flat' if flat else ''} seed {seed}: MAE % "
                      f"{' '.join(f'{x:.2f}' for x in total)}; peak "
                      f"{' '.join(f'{x:.0f}' for x in peak)} N m; below-7 mean "
                      f"{' '.join(f'{x:+.1f}' for x in mean[3])}")
        a = {k: np.nanmean(np.array(v), axis=0) for k, v in acc.items()}
        name = f"{scenario}{' (flat twin)' if flat else ''}, seeds {' '.join(map(str, seeds))}"
        print(f"\n{name}: MAE % of peak {' '.join(f'{x:.2f}' for x in a['total'])}; peak |truth| "
              f"{' '.join(f'{x:.0f}' for x in a['peak'])} N m")
        print("phase | share of samples | mean error FL FR RL RR [N m] | mean |error| [N m] | "
              "its part of the MAE [N m] | its part of the MAE % FL FR RL RR")
        for k, name in enumerate(PHASES):
            print(f"{name} | {a['share'][k]:.2f} | {' '.join(f'{x:+.1f}' for x in a['mean'][k])} | "
                  f"{' '.join(f'{x:.1f}' for x in a['mae'][k])} | "
                  f"{' '.join(f'{x:.2f}' for x in a['nm'][k])} | "
                  f"{' '.join(f'{x:.2f}' for x in a['pct'][k])}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="uphill-stop")
    ap.add_argument("--seeds", type=int, nargs="+", default=[7, 8, 11, 21, 31, 41])
    ap.add_argument("--per-seed", action="store_true")
    ap.add_argument("--overlay", action="append", default=[],
                    help="a further docs/results/config overlay by name (e.g. calibrated-lag)")
    a = ap.parse_args(argv)
    EXTRA.extend(a.overlay)
    table(a.scenario, a.seeds, a.per_seed)


if __name__ == "__main__":
    main()
