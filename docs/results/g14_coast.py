"""The aided filter's force-balance row in the coasting, term by term against the simulator's
truth: the figures of docs/results.md "The coasting force: the law at the free-rolling slip".

    python docs/results/g14_coast.py terms downhill-stop [--flat] [--seed N] [--t0 0.3 --t1 1.0]
    python docs/results/g14_coast.py seeds

``seeds``: on the six seeds of "The grade stops against their flat twins" (7 8 11 21 31 41), the
uphill and downhill stops and the uphill's flat twin: the filter's sum of grade and offset
less the truth's ``ax / (1 + pitch_gain) - dvx/dt`` and its offset less the sensor's
``(ax - specific_force) / (1 + pitch_gain)``, means over the coasting's 0.6-1.0 s, and the
grade the chassis row holds at the brake's onset less the truth's ``specific_force - dvx/dt``
[m/s^2].

The car and its overlays are those of ``grade_refs.py`` (``calibrated``, ``tuning``,
``accelerometer``, ``static-load``). Over the coasting window (0.3-1.0 s: every wheel free, the
brake off) each wheel-speed sample is fed to the observer; beside it, the row's terms at the
*truth's* speed ``vx``, each as a mean force [N] of the four wheels:

* ``true sum Fx``: the tyres' contact forces of the simulator;
* ``law (observer)``: the observer's law (its friction scales, no ceiling) at the truth's
  speed, from the measured wheel speeds times the observer's rolling radii (what the row
  evaluates, but at the right speed);
* ``law (true omega)``, ``law (true radii)``: the same from the truth's wheel speeds, then with
  the simulator's rolling radii too (the radius's share of the law's error);
* ``measured``: ``M ((ax - offset) / (1 + pitch_gain) - sensor offset) + F_aero(vx)`` with the
  sensor's true offset: the force the accelerometer gives the row, against ``true sum Fx``
  (the pitch model's and the mass's share);
* ``row residual``: the row's ``r`` at the truth's speed with the loads' offset the filter holds.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from torque_observer.config import parse_config, read_yaml
from torque_observer.inject import generate
from torque_observer.merge import merge
from torque_observer.model import burckhardt, rolling_radius, slip_scale
from torque_observer.observer import Observer
from torque_observer.observer.core import _radii
from torque_observer.replay import replay_samples
from torque_observer.sim import load_scenario

REPO = Path(__file__).resolve().parents[2]
CAR = REPO / "config" / "simulated-car.yaml"
OVERLAYS = REPO / "docs" / "results" / "config"
WHEELS = ("FL", "FR", "RL", "RR")
SEEDS = (7, 8, 11, 21, 31, 41)


def _law(m, vx: float, wr, fz, scale) -> float:
    inv, _ = slip_scale(vx, m.v_floor)
    total = 0.0
    for i in range(4):
        mu, _ = burckhardt((wr[i] - vx) * inv, m.c1[i], m.c2[i], m.c3[i])
        total += mu * (scale[0] if i < 2 else scale[1]) * fz[i]
    return total


def terms(scenario: str, flat: bool, seed: int | None, t0: float, t1: float,
          overlays: tuple[str, ...]) -> None:
    tree = read_yaml(CAR)
    for name in ("calibrated", "tuning", "accelerometer", "static-load", *overlays):
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    cfg = parse_config(tree, str(CAR))
    over: dict[str, object] = {}
    if flat:
        over["grade"] = 0.0
    if seed is not None:
        over["seed"] = seed
    traffic = generate(load_scenario(scenario, over or None))
    truth = traffic.truth
    tt = np.asarray(truth["time"], dtype=float)

    def at(key: str, t: float) -> float:
        return float(np.interp(t, tt, np.asarray(truth[key], dtype=float)))

    obs = Observer(cfg)
    m, a = obs.params.vehicle, obs.params.aid
    c = 1.0 / (1.0 + m.pitch_gain)
    rows = []
    for s in replay_samples(cfg, traffic.messages):
        obs.update(s.t, s.omega, s.load, s.brake, s.ax)
        st = obs.state
        if st is None or st.aid is None or not t0 <= s.t <= t1:
            continue
        v = at("vx", s.t)
        fz = tuple(float(x) for x in s.load)
        _, wr = _radii(m, st.radius, tuple(s.omega), list(fz))
        om_t = [at(f"omega_{w}", s.t) for w in WHEELS]
        fz_t = [at(f"load_{w}", s.t) for w in WHEELS]
        wr_t = [om_t[i] * rolling_radius(m.r0 * (st.radius[0] if i < 2 else st.radius[1]),
                                         fz_t[i], m.kz, m.rr_factor) for i in range(4)]
        wr_r = [om_t[i] * at(f"rolling_radius_{w}", s.t) for i, w in enumerate(WHEELS)]
        sfx = sum(at(f"force_{w}", s.t) for w in WHEELS)
        sensor = (s.ax - at("specific_force", s.t)) * c  # the sensor's offset and noise
        drag = m.drag_k * v * abs(v)
        meas = m.mass * ((s.ax - a.offset) * c - sensor) + drag
        law = _law(m, v, wr, fz, st.scale)
        resid = m.mass * (s.ax - a.offset - st.aid.off_l) * c + drag - law
        rows.append((sfx, law, _law(m, v, wr_t, fz_t, st.scale),
                     _law(m, v, wr_r, fz_t, st.scale), meas, resid,
                     at("dvx_dt", s.t), st.aid.gam + st.aid.off))
    r = np.mean(np.array(rows), axis=0)
    tag = f"{scenario}{' (flat)' if flat else ''}{'' if seed is None else f' seed {seed}'}"
    print(f"{tag}, {t0:.1f}-{t1:.1f} s (dvx/dt {r[6]:+.3f} m/s^2): true sum Fx {r[0]:+.1f} N; "
          f"law (observer) {r[1]:+.1f}, law (true omega) {r[2]:+.1f}, law (true radii) "
          f"{r[3]:+.1f}; measured {r[4]:+.1f}; row residual {r[5]:+.1f} N "
          f"({r[5] / m.mass:+.4f} m/s^2)")


def seeds() -> None:
    from torque_observer.observer.aided import grade_force

    tree = read_yaml(CAR)
    for name in ("calibrated", "tuning", "accelerometer", "static-load"):
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    cfg = parse_config(tree, str(CAR))
    for scenario, flat in (("uphill-stop", False), ("downhill-stop", False), ("uphill-stop", True)):
        rows = []
        for seed in SEEDS:
            over: dict[str, object] = {"seed": seed}
            if flat:
                over["grade"] = 0.0
            traffic = generate(load_scenario(scenario, over))
            truth = traffic.truth
            tt = np.asarray(truth["time"], dtype=float)

            def at(key: str, t: float, truth=truth, tt=tt) -> float:
                return float(np.interp(t, tt, np.asarray(truth[key], dtype=float)))

            obs = Observer(cfg)
            c = 1.0 / (1.0 + obs.params.vehicle.pitch_gain)
            acc, prev, onset = [], math.nan, math.nan
            for s in replay_samples(cfg, traffic.messages):
                obs.update(s.t, s.omega, s.load, s.brake, s.ax)
                aid = obs.state.aid if obs.state is not None else None
                if aid is None:
                    continue
                if s.brake:
                    onset = prev - (at("specific_force", s.t) - at("dvx_dt", s.t))
                    break
                if 0.6 <= s.t <= 1.0:
                    acc.append((aid.gam + aid.off - (s.ax * c - at("dvx_dt", s.t)),
                                aid.off - (s.ax - at("specific_force", s.t)) * c))
                prev = grade_force(obs.params.aid, aid)
            mm = np.mean(np.array(acc), axis=0)
            rows.append((mm[0], mm[1], onset))
        r = np.array(rows)
        print(f"{scenario}{' (flat)' if flat else ''}, seeds {' '.join(map(str, SEEDS))}: sum "
              + " ".join(f"{x:+.3f}" for x in r[:, 0]) + "; offset "
              + " ".join(f"{x:+.3f}" for x in r[:, 1]) + "; grade at the onset "
              + " ".join(f"{x:+.3f}" for x in r[:, 2]))


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("terms", "seeds"))
    ap.add_argument("scenario", nargs="?", default="downhill-stop")
    ap.add_argument("--flat", action="store_true", help="the scenario on a level road")
    ap.add_argument("--seed", type=int, default=None)
    ap.add_argument("--t0", type=float, default=0.3)
    ap.add_argument("--t1", type=float, default=1.0)
    ap.add_argument("--overlay", action="append", default=[],
                    help="a further docs/results/config overlay by name")
    x = ap.parse_args(argv)
    if x.what == "seeds":
        seeds()
    else:
        terms(x.scenario, x.flat, x.seed, x.t0, x.t1, tuple(x.overlay))


if __name__ == "__main__":
    main()
