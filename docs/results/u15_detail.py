"""Two details of docs/results.md "The uphill stop's rears, per phase", against the simulator's
truth, on the six seeds 7 8 11 21 31 41 (means over the seeds):

    python docs/results/u15_detail.py truth    # the driver's brake torque after the onset
    python docs/results/u15_detail.py start    # the chassis row's speed while the grade arrives
    python docs/results/u15_detail.py rates    # the truth's torque rate over the onset's samples
    python docs/results/u15_detail.py windows  # the rears' error per window (u15_terms.py's terms)

``truth``: for the uphill stop, its flat twin and the downhill stop, per window after the brake
onset, the truth's RL torque [N m] and its rate [N m/s], RL's load [N] and slip [%], and the
calibrated law (docs/results/config/calibrated.yaml, rear) at the truth's slip less the
simulator's contact force [N]. ``start``: for the uphill stop and its twin, every 0.05 s of the
first second, the chassis row's and the aided filter's speed less the truth's [mm/s], the grade
the chassis row takes less the truth's ``specific_force - dvx/dt`` [m/s^2], the loop's bias [N]
and RL's torque error [N m] (the observer fed as ``grade_refs.py`` does). ``rates``: the truth's
torque rate [N m/s] over the established samples of ``u15_phases.py``'s onset, RL and FL, each
road. ``windows``: per window of the coasting (0.1 s) and after the brake onset, the rears' mean
error, ``speed + meas + radius`` (coasting) or ``speed + meas`` and ``law`` (braking), and
``output + rest`` of ``u15_terms.py`` [N m], each road.
"""

from __future__ import annotations

import sys
from itertools import pairwise

import numpy as np
from grade_refs import _run

from torque_observer.inject import generate
from torque_observer.model import burckhardt
from torque_observer.observer.aided import grade_force
from torque_observer.sim import load_scenario

SEEDS = (7, 8, 11, 21, 31, 41)
REAR = (1.46739, 14.0284, 0.51350)  # calibrated.yaml's rear law
ROADS = (("uphill-stop", {}), ("uphill-stop", {"grade": 0.0}), ("downhill-stop", {}))
BINS = ((0.25, 0.5), (0.5, 0.75), (0.75, 1.0), (1.0, 1.5), (1.5, 2.0), (2.0, 2.5))


def truth() -> None:
    for sc, over in ROADS:
        acc = []
        for seed in SEEDS:
            tr = generate(load_scenario(sc, {"seed": seed, **over})).truth
            t = np.asarray(tr["time"])
            b = t[np.argmax(np.asarray(tr["brake"]) > 0.5)]
            tq = np.asarray(tr["torque_RL"])
            v = np.asarray(tr["vx"])
            fz = np.asarray(tr["load_RL"])
            fx = np.asarray(tr["force_RL"])
            s = (np.asarray(tr["omega_RL"]) * np.asarray(tr["rolling_radius_RL"]) - v) / v
            law = np.array([burckhardt(x, *REAR)[0] for x in s]) * fz
            rate = np.gradient(tq, t)
            row = []
            for a0, a1 in BINS:
                m = (t >= b + a0) & (t < b + a1)
                row.append((tq[m].mean(), rate[m].mean(), fz[m].mean(), 100 * s[m].mean(),
                            (law - fx)[m].mean()))
            acc.append(row)
        a = np.mean(np.array(acc), axis=0)
        print(f"{sc}{' (flat twin)' if over else ''}: s after the onset | T_RL [N m] | dT/dt "
              "[N m/s] | Fz_RL [N] | slip [%] | law at the true slip - F_true [N]")
        for (a0, a1), x in zip(BINS, a, strict=True):
            print(f"  {a0:.2f}-{a1:.2f} | {x[0]:.0f} | {x[1]:+.0f} | {x[2]:.0f} | {x[3]:.2f} | "
                  f"{x[4]:+.1f}")


def start() -> None:
    for sc, over in ROADS[:2]:
        acc: dict[float, list[tuple[float, ...]]] = {}
        for seed in SEEDS:
            for s, est, obs, at in _run(sc, {"seed": seed, **over}):
                if s.t > 1.0:
                    break
                st = obs.state
                a = st.aid
                if a is None or s.t < 0.1:
                    continue
                g = at("specific_force", s.t) - at("dvx_dt", s.t)
                acc.setdefault(round(int(s.t * 20) / 20, 2), []).append((
                    st.vx - at("vx", s.t), a.vx - at("vx", s.t),
                    grade_force(obs.params.aid, a) - g, st.loop.bias,
                    est.torque[2] - at("torque_RL", s.t)))
        print(f"{sc}{' (flat twin)' if over else ''}: t [s] | row vx - truth [mm/s] | filter vx - "
              "truth [mm/s] | row's grade - truth [m/s^2] | bias [N] | RL error [N m]")
        for k in sorted(acc):
            x = np.mean(np.array(acc[k]), axis=0)
            print(f"  {k:.2f} | {1000 * x[0]:+.1f} | {1000 * x[1]:+.1f} | {x[2]:+.3f} | "
                  f"{x[3]:+.0f} | {x[4]:+.1f}")


def rates() -> None:
    from u15_phases import phases, run

    for sc, over in ROADS:
        acc = []
        for seed in SEEDS:
            r = run(sc, seed, bool(over))
            em, ph = phases(r)
            d = np.gradient(r.ref_torque, r.t, axis=0)
            m = em & (ph == 1)
            acc.append((d[m, 2].mean(), d[m, 0].mean()))
        x = np.mean(np.array(acc), axis=0)
        print(f"{sc}{' (flat twin)' if over else ''}: the onset's established samples, truth "
              f"dT/dt RL {x[0]:+.0f}, FL {x[1]:+.0f} N m/s")


def windows() -> None:
    from u15_terms import one

    coast = (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
    after = (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5)
    for sc, over in ROADS:
        acc: dict[tuple[str, float], list[tuple[float, ...]]] = {}
        for seed in SEEDS:
            rows, em, ph = one(sc, seed, bool(over))
            t = np.arange(len(rows)) * 0.01  # the 100 Hz samples from the first
            tb = t - t[np.argmax(ph > 0)]
            for kind, edges, tt, sel in (("coast", coast, t, ph == 0),
                                         ("after onset", after, tb, ph > 0)):
                for a0, a1 in pairwise(edges):
                    m = em & sel & (tt >= a0) & (tt < a1)
                    if m.any():
                        r = rows[m][:, 2:4, :]
                        acc.setdefault((kind, a0), []).append((
                            r[:, :, 0].mean(), r[:, :, 1:3].sum(axis=2).mean(),
                            r[:, :, 3].mean(), r[:, :, 4].mean(),
                            r[:, :, 7:9].sum(axis=2).mean()))
        print(f"{sc}{' (flat twin)' if over else ''}: window [s] | rears' mean error | "
              "speed + meas | radius | law | output + rest [N m]")
        for (kind, a0), v in acc.items():
            x = np.mean(np.array(v), axis=0)
            print(f"  {kind} {a0:.2f} | " + " | ".join(f"{y:+.1f}" for y in x))


if __name__ == "__main__":
    modes = {"truth": truth, "start": start, "rates": rates, "windows": windows}
    modes[sys.argv[1] if len(sys.argv) > 1 else "truth"]()
