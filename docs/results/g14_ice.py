"""The icy road with the friction scale and the level share, window by window against the
simulator's truth (docs/results.md "The coasting's force balance", the icy road's regression).

    python docs/results/g14_ice.py [--before] [--cap-scale K] [--scenario icy-road]

Runs the pure sources (``compiled.load_pure``) on the car of ``g14_full.sh``'s ``lock`` line
with the level share (``calibrated``, ``tuning``, ``accelerometer``, ``friction``,
``static-load``). Per window: the mean torque error (est - truth at each sample, N m, FL FR RL
RR), the filter's offset ``off`` against the sensor's ``(ax - specific_force) / (1 +
pitch_gain)``, the lock's friction ceiling ``cap`` at the window's end, and the truth's mean
friction ``|sum Fx| / sum Fz``. ``--before``: the balance never reads the offset while coasting
(``aided._coasting`` patched to False: the code before that change; the free wheels' slip
stays, which alone moves nothing here). ``--cap-scale K``: every ceiling the lock measures
times K (``aided._lock`` wrapped).
"""

from __future__ import annotations

import argparse
import itertools
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import g14_coast as gc

from torque_observer.compiled import load_pure
from torque_observer.config import parse_config, read_yaml
from torque_observer.inject import generate
from torque_observer.merge import merge
from torque_observer.replay import replay_samples
from torque_observer.sim import load_scenario

WINDOWS = (0.0, 1.2, 4.2, 5.05, 6.55, 8.2, 11.0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="icy-road")
    ap.add_argument("--before", action="store_true")
    ap.add_argument("--cap-scale", type=float, default=1.0)
    ns = ap.parse_args()
    pure = load_pure("observer")
    aided = sys.modules[pure.__name__.rsplit(".", 1)[0] + ".observer.aided"]
    if ns.before:
        aided._coasting = lambda *args: False
    k = ns.cap_scale
    if k != 1.0:
        lock = aided._lock

        def scaled(m, a, cap, *rest):  # type: ignore[no-untyped-def]
            return lock(m, a, cap / k, *rest) * k
        aided._lock = scaled
    tree = read_yaml(gc.CAR)
    for n in ("calibrated", "tuning", "accelerometer", "friction", "static-load"):
        tree = merge(tree, read_yaml(gc.OVERLAYS / f"{n}.yaml"))
    cfg = parse_config(tree, str(gc.CAR))
    tr = generate(load_scenario(ns.scenario, None))
    truth = tr.truth
    tt = np.asarray(truth["time"], float)

    def at(key: str, t: float) -> float:
        return float(np.interp(t, tt, np.asarray(truth[key], float)))

    obs = pure.Observer(cfg)
    c = 1.0 / (1.0 + obs.params.vehicle.pitch_gain)
    rows = []
    for s in replay_samples(cfg, tr.messages):
        e = obs.update(s.t, s.omega, s.load, s.brake, s.ax)
        ad = obs.state.aid
        if ad is None or e is None or e.degraded:
            continue
        ft = [at(f"force_{w}", s.t) for w in gc.WHEELS]
        fz = [at(f"load_{w}", s.t) for w in gc.WHEELS]
        terr = [e.torque[i] - at(f"torque_{w}", s.t) for i, w in enumerate(gc.WHEELS)]
        rows.append((s.t, *terr, (s.ax - at("specific_force", s.t)) * c, ad.off, ad.cap,
                     abs(sum(ft)) / sum(fz)))
    r = np.array(rows)
    print("| window [s] | mean torque error FL FR RL RR [N m] | off, sensor's [m/s^2] "
          "| ceiling at the end, true mean friction [-] |")
    for a, b in itertools.pairwise(WINDOWS):
        w = r[(r[:, 0] >= a) & (r[:, 0] < b)]
        x = w.mean(0)
        print(f"| {a:g}-{b:g} | {' '.join(f'{v:+.1f}' for v in x[1:5])} | {x[6]:+.3f}, "
              f"{x[5]:+.3f} | {w[-1, 7]:.4f}, {x[8]:.4f} |")


if __name__ == "__main__":
    main()
