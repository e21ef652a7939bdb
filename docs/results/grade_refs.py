"""The 8 % stops' start and brake onset, against the simulator's truth: the figures of
docs/results.md "The loop's first references: into the speed only".

    python docs/results/grade_refs.py window uphill-stop --seed 8
    python docs/results/grade_refs.py onset
    python docs/results/grade_refs.py sum downhill-stop [--flat]
    python docs/results/grade_refs.py rears uphill-stop [--flat]
    python docs/results/grade_refs.py refs uphill-stop [--flat]
    python docs/results/grade_refs.py braking downhill-stop [--flat]

The car is ``config/simulated-car.yaml`` with docs/results/config/ ``calibrated``, ``tuning``,
``accelerometer`` and ``static-load`` (the level share) merged; each wheel-speed sample of the
daemon's replay path is fed to an :class:`~torque_observer.observer.Observer` whose state is
read after it (as ``grade_start.py`` does).

``window``: over the valid samples of 0.2-0.9 s, the largest front torque errors [N m], the mean
FL error, the mean front sigma, how many samples lie beyond 2 sigma (the larger front error;
and its largest ratio to sigma) and how many have the mismatch flag up. ``onset``: on the six
seeds of "The grade stops against their flat twins", the kinematics' sum's 1 sigma and the
grade the chassis row holds at the brake onset, against the truth's
``specific_force - dvx/dt``. ``sum``: the mean over 0.6-1.0 s
(coasting, the loads' offset known) of the filter's sum, grade and offset, against the truth's
``ax / (1 + pitch gain) - dvx/dt`` and the sensor's offset ``(ax - specific_force) / (1 + pitch
gain)``. ``rears``: per window of the run, the rear wheels' mean and mean absolute torque
error [N m] over the valid samples, the chassis row's speed error [m/s] and RL's true torque.
``refs``: over 0.3-1.0 s (coasting), the slope of the rear wheels' surface speed (the loop's
and the filter's reference) less the truth's ``vx`` [m/s^2], and the same with the truth's
rolling radii: what the references' drift adds to the kinematics' sum. ``braking``: each
wheel's mean torque error [N m] over the valid samples of 1.2-4.0 s (the braking).
"""

from __future__ import annotations

import argparse
from itertools import pairwise
from pathlib import Path

import numpy as np

from torque_observer.config import parse_config, read_yaml
from torque_observer.inject import generate
from torque_observer.merge import merge
from torque_observer.observer import Observer
from torque_observer.observer.aided import grade_force
from torque_observer.replay import replay_samples
from torque_observer.sim import load_scenario

REPO = Path(__file__).resolve().parents[2]
CAR = REPO / "config" / "simulated-car.yaml"
OVERLAYS = REPO / "docs" / "results" / "config"
SEEDS = (7, 8, 11, 21, 31, 41)


def _run(scenario: str, over: dict[str, object] | None):
    tree = read_yaml(CAR)
    for name in ("calibrated", "tuning", "accelerometer", "static-load"):
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    cfg = parse_config(tree, str(CAR))
    traffic = generate(load_scenario(scenario, over or None))
    obs = Observer(cfg)
    truth = traffic.truth
    tt = np.asarray(truth["time"], dtype=float)

    def at(key: str, t: float) -> float:
        return float(np.interp(t, tt, np.asarray(truth[key], dtype=float)))

    for s in replay_samples(cfg, traffic.messages):
        est = obs.update(s.t, s.omega, s.load, s.brake, s.ax)
        yield s, est, obs, at


def window(scenario: str, seed: int | None) -> None:
    rows = []
    for s, est, _, at in _run(scenario, None if seed is None else {"seed": seed}):
        if s.t > 0.9:
            break
        if s.t >= 0.2 and not est.degraded:
            err = [abs(est.torque[i] - at(f"torque_{w}", s.t)) for i, w in ((0, "FL"), (1, "FR"))]
            rows.append((err[0], err[1], est.sigma[0], est.mismatch))
    fl, fr, sig = (np.array([r[k] for r in rows]) for k in range(3))
    beyond = int(np.sum(np.maximum(fl, fr) > 2.0 * sig))
    print(f"{scenario} seed {seed}: {len(rows)} valid samples in 0.2-0.9 s; max front error "
          f"{fl.max():.0f} {fr.max():.0f} N m; mean FL error {fl.mean():.0f}; mean front sigma "
          f"{sig.mean():.0f}; beyond 2 sigma {beyond} (error / sigma at most "
          f"{float(np.max(np.maximum(fl, fr) / sig)):.2f}); mismatch up {sum(r[3] for r in rows)}")


def onset() -> None:
    for scenario in ("uphill-stop", "downhill-stop"):
        for seed in SEEDS:
            prev = None
            for s, _, obs, at in _run(scenario, {"seed": seed}):
                aid = obs.state.aid
                if s.brake and prev is not None:
                    g = at("specific_force", s.t) - at("dvx_dt", s.t)
                    print(f"{scenario} seed {seed}: brake at {s.t:.2f} s, the sum's 1 sigma "
                          f"{prev[0] ** 0.5:.3f}, the row's grade {prev[1]:+.3f}, truth "
                          f"{g:+.3f}, error {prev[1] - g:+.3f} m/s^2")
                    break
                if aid is not None:
                    prev = (aid.k_ss, grade_force(obs.params.aid, aid))


def mean_sum(scenario: str, flat: bool) -> None:
    acc = []
    for s, _, obs, at in _run(scenario, {"grade": 0.0} if flat else None):
        aid = obs.state.aid
        if aid is not None and 0.6 <= s.t <= 1.0:
            c = 1.0 / (1.0 + obs.params.vehicle.pitch_gain)
            dv, sf = at("dvx_dt", s.t), at("specific_force", s.t)
            acc.append((aid.gam + aid.off, aid.gam, aid.off, s.ax * c - dv, (s.ax - sf) * c))
    m = np.mean(np.array(acc), axis=0)
    print(f"{scenario}{' (flat)' if flat else ''}, 0.6-1.0 s: filter sum {m[0]:+.3f}, grade "
          f"{m[1]:+.3f}, offset {m[2]:+.3f}; truth sum {m[3]:+.3f}, sensor offset {m[4]:+.3f}")


def rears(scenario: str, flat: bool) -> None:
    rows = []
    for s, est, obs, at in _run(scenario, {"grade": 0.0} if flat else None):
        if not est.degraded:
            rows.append((s.t, est.torque[2] - at("torque_RL", s.t),
                         est.torque[3] - at("torque_RR", s.t), obs.state.vx - at("vx", s.t),
                         at("torque_RL", s.t)))
    a = np.array(rows)
    print(f"{scenario}{' (flat)' if flat else ''}: window | mean error RL RR | mean |error| "
          "RL RR [N m] | speed error [m/s] | RL truth [N m]")
    edges = (0.0, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0)
    for t0, t1 in pairwise(edges):
        m = (a[:, 0] >= t0) & (a[:, 0] < t1)
        if m.any():
            print(f"{t0:.1f}-{t1:.1f} s | {a[m, 1].mean():+.1f} {a[m, 2].mean():+.1f} | "
                  f"{np.abs(a[m, 1]).mean():.1f} {np.abs(a[m, 2]).mean():.1f} | "
                  f"{a[m, 3].mean():+.4f} | {a[m, 4].mean():+.1f}")


def refs(scenario: str, flat: bool) -> None:
    from torque_observer.observer.core import _radii

    rows = []
    for s, _, obs, at in _run(scenario, {"grade": 0.0} if flat else None):
        if 0.3 <= s.t <= 1.0:
            _, wr = _radii(obs.params.vehicle, obs.state.radius, tuple(s.omega), list(s.load))
            r = 0.5 * (at("rolling_radius_RL", s.t) + at("rolling_radius_RR", s.t))
            v = at("vx", s.t)
            rows.append((s.t, 0.5 * (wr[2] + wr[3]) - v, 0.5 * (s.omega[2] + s.omega[3]) * r - v))
    a = np.array(rows)
    k = [float(np.polyfit(a[:, 0], a[:, i], 1)[0]) for i in (1, 2)]
    print(f"{scenario}{' (flat)' if flat else ''}, 0.3-1.0 s: the rears' reference less vx "
          f"drifts {k[0]:+.4f} m/s^2 ({k[1]:+.4f} with the true rolling radii)")


def braking(scenario: str, flat: bool) -> None:
    rows = []
    for s, est, _, at in _run(scenario, {"grade": 0.0} if flat else None):
        if 1.2 <= s.t <= 4.0 and not est.degraded:
            rows.append([est.torque[i] - at(f"torque_{w}", s.t)
                         for i, w in enumerate(("FL", "FR", "RL", "RR"))])
    m = np.mean(np.array(rows), axis=0)
    print(f"{scenario}{' (flat)' if flat else ''}, 1.2-4.0 s: mean torque error "
          f"{' '.join(f'{x:+.1f}' for x in m)} N m")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("window", "onset", "sum", "rears", "refs", "braking"))
    ap.add_argument("scenario", nargs="?", default="uphill-stop")
    ap.add_argument("--seed", type=int, default=None)
    ap.add_argument("--flat", action="store_true", help="the scenario on a level road")
    a = ap.parse_args(argv)
    if a.what == "window":
        window(a.scenario, a.seed)
    elif a.what == "onset":
        onset()
    elif a.what == "sum":
        mean_sum(a.scenario, a.flat)
    elif a.what == "rears":
        rears(a.scenario, a.flat)
    elif a.what == "refs":
        refs(a.scenario, a.flat)
    else:
        braking(a.scenario, a.flat)


if __name__ == "__main__":
    main()
