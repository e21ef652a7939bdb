"""The 8 % stops' grade at the brake onset, against the simulator's truth: how the kinematics'
sum of grade and offset is split, per seed.

The figures of docs/results.md "Sigma off the committed seeds: the offset's split" come from
this script. Each stop and seed runs the daemon's replay path with one of
``s14_seeds.py``'s runs (default ``lock``: the accelerometer uncalibrated, no level load share);
the wheel-speed samples are fed to an :class:`~torque_observer.observer.Observer` up to ``--at``
[s] (before the brake onset at ~1.0 s), whose aided filter's state is read there:

    python docs/results/s14_split.py [--run lock] [--at 1.0] [--cache out/s14-cache]

Per stop and seed: the filter's sum ``gam + off`` and its offset ``off`` [m/s^2], the grade the
chassis row takes (:func:`~torque_observer.observer.aided.grade_force`), the sensor's offset
(``(ax - specific_force) / (1 + pitch gain)``, the mean over the 0.5 s before ``--at``), the
truth's grade ``specific_force - dvx/dt`` and the row's grade less it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from s14_seeds import RUNS, config, traffic

from torque_observer.observer import Observer
from torque_observer.observer.aided import grade_force
from torque_observer.replay import replay_samples

SEEDS = ("7", "8", "11", "21", "31", "41")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", default="lock", choices=sorted(RUNS))
    ap.add_argument("--at", type=float, default=1.0, help="[s] where the state is read")
    ap.add_argument("--cache", type=Path, help="keep the injector's traffic here")
    a = ap.parse_args(argv)
    cfg = config(a.run)
    print(f"run `{a.run}`, the filter at {a.at:g} s; [m/s^2]\n")
    print("| stop | seed | sum | filter's offset | row's grade | sensor's offset | truth's grade "
          "| row less truth |")
    print("|---|---|---|---|---|---|---|---|")
    for name in ("downhill-stop", "uphill-stop"):
        for seed in SEEDS:
            tr = traffic(name, seed, a.cache)
            tt = np.asarray(tr.truth["time"], dtype=float)
            sf = np.asarray(tr.truth["specific_force"], dtype=float)
            dv = np.asarray(tr.truth["dvx_dt"], dtype=float)
            obs = Observer(cfg)
            c = 1.0 / (1.0 + obs.params.vehicle.pitch_gain)
            off = []
            for s in replay_samples(cfg, tr.messages):
                obs.update(s.t, s.omega, s.load, s.brake, s.ax)
                if s.ax is not None and s.t > a.at - 0.5:
                    off.append((s.ax - float(np.interp(s.t, tt, sf))) * c)
                if s.t >= a.at:
                    break
            st = obs.state
            f = st.aid
            row = grade_force(obs.params.aid, f)
            truth = float(np.interp(st.t, tt, sf) - np.interp(st.t, tt, dv))
            print(f"| {name} | {seed} | {f.gam + f.off:+.3f} | {f.off:+.3f} | {row:+.3f} | "
                  f"{float(np.mean(off)):+.3f} | {truth:+.3f} | {row - truth:+.3f} |")


if __name__ == "__main__":
    main()
