"""What the brake balance costs on the stops whose split the law already had right, per phase.

The figures of docs/results.md "The brake balance's cost on the right law, per phase" come from

    python docs/results/balance_cost.py
    python docs/results/balance_cost.py --split nominal-braking   # the balance's own split

The car is ``config/simulated-car.yaml`` with the overlays of the ``lock`` run
(docs/results/config/accelerometer.yaml, friction.yaml), and the same with the calibrated
balance (brake-balance-calibrated.yaml); each scenario runs through the daemon's replay path
(:func:`torque_observer.evaluate.run_scenario`), scored on its established samples against the
simulator's truth. Phases, from the truth's brake flag: before the brake, the first 0.2 s of it
(the balance's ``BRAKE_DELAY``: it does not act), then 0.2-1.0 s, 1.0-2.0 s and the rest of the
stop. Per phase and axle: the mean torque error (est - truth) [N m] and the MAE [N m] over the
two wheels, for both runs, the front share of the truth's and the estimated torques (of the
phase's sums), the four wheels' summed error, and the friction scales at the phase's end (the
balance run).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from torque_observer.config import parse_config, read_yaml
from torque_observer.evaluate import established_mask, run_scenario
from torque_observer.merge import merge

REPO = Path(__file__).resolve().parents[2]
CAR = REPO / "config" / "simulated-car.yaml"
OVER = REPO / "docs" / "results" / "config"
SCENARIOS = ("nominal-braking", "wet-road", "uphill-stop", "downhill-stop", "brake-release")


def config(*names: str):
    tree = read_yaml(CAR)
    for name in names:
        tree = merge(tree, read_yaml(OVER / f"{name}.yaml"))
    return parse_config(tree, str(CAR))


def phases(run) -> list[tuple[str, np.ndarray]]:
    t = run.t
    on = run.brake.astype(bool)
    if not on.any():
        return [("all", np.ones(len(t), dtype=bool))]
    t0 = float(t[np.argmax(on)])
    off = np.nonzero(on)[0][-1]
    t1 = float(t[off])
    return [("before", t < t0), ("0-0.2 s", (t >= t0) & (t < t0 + 0.2)),
            ("0.2-1 s", (t >= t0 + 0.2) & (t < t0 + 1.0)),
            ("1-2 s", (t >= t0 + 1.0) & (t < t0 + 2.0)),
            ("2 s-", (t >= t0 + 2.0) & (t <= t1)), ("after", t > t1)]


def split(scenario: str, smoothing: float | None = None) -> None:
    """``--split``: the balance's own split (``State.split``, the front share of ``Iw tau`` in
    the state before each step less the balance: what it adapts on) against the published
    torques' front share less the truth's, per second of the stop; the replay's samples fed to
    an :class:`~torque_observer.observer.Observer` (``smoothing`` [s]: the output smoother's
    time constant instead of the configured)."""
    from torque_observer.inject import generate
    from torque_observer.observer import Observer
    from torque_observer.replay import replay_samples
    from torque_observer.sim import load_scenario

    cfg = config("accelerometer", "friction", "brake-balance-calibrated")
    if smoothing is not None:
        tree = read_yaml(CAR)
        for name in ("accelerometer", "friction", "brake-balance-calibrated"):
            tree = merge(tree, read_yaml(OVER / f"{name}.yaml"))
        cfg = parse_config(merge(tree, {"observer": {"smoothing": smoothing}}), str(CAR))
    traffic = generate(load_scenario(scenario))
    samples = replay_samples(cfg, traffic.messages)
    obs = Observer(cfg)
    rows = []
    for smp in samples:
        e = obs.update(smp.t, smp.omega, smp.load, smp.brake, smp.ax)
        rows.append((smp.t, obs.state.split, *e.torque))
    a = np.array(rows)
    t, dev, tq = a[:, 0], a[:, 1], a[:, 2:6]
    tt = np.asarray(traffic.truth["time"], dtype=float)
    ref = np.column_stack([np.interp(t, tt, traffic.truth[f"torque_{w}"])
                           for w in ("FL", "FR", "RL", "RR")])
    on = np.nonzero(np.isfinite(dev))[0]
    print(f"\n{scenario} (smoothing {cfg.observer.smoothing:g} s): per second, the balance's "
          "own split (mean), the published share less the truth's (of the sums)")
    print("| window [s] | samples it holds | its split | published less truth |")
    print("|---|---|---|---|")
    edges = np.arange(math.floor(t[on[0]]), t[on[-1]] + 1.0, 1.0)
    for lo in edges:
        k = (t >= lo) & (t < lo + 1.0) & np.isfinite(dev)
        if not k.any():
            continue
        share = (tq[k, 0] + tq[k, 1]).sum() / tq[k].sum()
        truth = (ref[k, 0] + ref[k, 1]).sum() / ref[k].sum()
        print(f"| {lo:.0f}-{lo + 1:.0f} | {int(k.sum())} | {dev[k].mean():+.5f} | "
              f"{share - truth:+.5f} |")


def main(argv: list[str]) -> int:
    if "--split" in argv:
        for sc in [a for a in argv if not a.startswith("--")] or ["nominal-braking"]:
            split(sc)
            split(sc, smoothing=0.0)
        return 0
    names = ["accelerometer", "friction"]
    runs = {"lock": config(*names), "balance": config(*names, "brake-balance-calibrated")}
    for sc in [a for a in argv if not a.startswith("--")] or SCENARIOS:
        res = {k: run_scenario(sc, c) for k, c in runs.items()}
        print(f"\n{sc}: per phase; the front share of the torques (of the phase's sums; the "
              "truth's, then the estimate's, lock -> balance); the four wheels' summed error "
              "[N m]; per wheel, front / rear: mean error and MAE [N m], lock -> balance; "
              "scales at the end (balance)")
        print("| phase | n | truth share | est share | summed error | mean error front | "
              "mean error rear | MAE front | MAE rear | scales (front rear) |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        base = res["lock"]
        est = established_mask(base)
        for name, m in phases(base):
            k = m & est
            if not k.any() or name == "before":
                continue
            tr = base.ref_torque[k]
            cells = [f"{(tr[:, 0] + tr[:, 1]).sum() / tr.sum():.4f}"]
            sh = [float((r.torque[k][:, 0] + r.torque[k][:, 1]).sum() / r.torque[k].sum())
                  for r in res.values()]
            cells.append(f"{sh[0]:.4f} -> {sh[1]:.4f}")
            tot = [float((r.torque - r.ref_torque)[k].sum(axis=1).mean()) for r in res.values()]
            cells.append(f"{tot[0]:+.1f} -> {tot[1]:+.1f}")
            for stat in ("mean", "mae"):
                for ax in ((0, 1), (2, 3)):
                    v = []
                    for r in res.values():
                        e = (r.torque - r.ref_torque)[k][:, ax]
                        v.append(float(e.mean() if stat == "mean" else np.abs(e).mean()))
                    cells.append(f"{v[0]:+.1f} -> {v[1]:+.1f}" if stat == "mean"
                                 else f"{v[0]:.1f} -> {v[1]:.1f}")
            bal = res["balance"]
            last = np.nonzero(k)[0][-1]
            fr = bal.friction[last] if bal.friction is not None else (np.nan, np.nan)
            print(f"| {name} | {int(k.sum())} | {' | '.join(cells)} | {fr[0]:.3f} {fr[1]:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
