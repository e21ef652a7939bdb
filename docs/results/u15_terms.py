"""Each wheel's torque error term by term against the simulator's truth, per phase of the grade
stops and their flat twins: the figures of docs/results.md "The uphill stop's rears, per phase".

    python docs/results/u15_terms.py [--scenario uphill-stop] [--seeds 7 8 11 21 31 41] [--flat]
    python docs/results/u15_terms.py --overlay calibrated-lag --overlay wheel-speed-lag

The car and overlays are ``seeds_grade.sh``'s (default configuration with docs/results/config
``calibrated``, ``tuning``, ``accelerometer``, ``static-load``). Each wheel-speed sample of the
daemon's replay path goes to an :class:`~torque_observer.observer.Observer`; over its established
samples (``metrics.established_mask`` on the observer's own valid/degraded flags) the error of
the published torque ``T - T_true`` is split, in N m, as

* ``speed``: ``Rl (F - F(vx_true))``: the observer's force less its law at the truth's speed (same
  wheel speeds, loads, radii and scales): the chassis row's speed error through the law's slope;
* ``meas``: the law at the truth's speed from the measured wheel speeds and loads less from the
  truth's (the readings' noise, lag and quantisation);
* ``radius``: the law from the truth's wheel speeds with the model's rolling radius less with the
  simulator's;
* ``law``: the law at the truth's slip (wheel speed, load, rolling radius) less the simulator's
  contact force (Magic Formula with relaxation);
* ``lever``: ``(Rl - Rl_true) F_true``; ``Mrr``: the model's rolling moment less the simulator's;
* ``output``: the published torque less the observer's raw ``Iw tau`` (the output smoother and
  the undriven wheels' braking-only clip);
* ``rest``: the error less all of the above: the high-gain rows' ``Iw domega/dt`` (their lag
  behind a changing torque, the readings' noise).

Phases: ``coast`` before the brake, ``onset`` its first second, ``sustained`` until the truth's
vx falls to 7 m/s, ``below 7`` the rest of the established samples.
"""

from __future__ import annotations

import argparse

import numpy as np
import u15_phases
from u15_phases import OVER, PHASES

from torque_observer.config import overlaid_tree, parse_config
from torque_observer.inject import generate
from torque_observer.metrics import established_mask
from torque_observer.model import burckhardt, rolling_moment, slip_scale
from torque_observer.observer import Observer
from torque_observer.observer.core import _radii
from torque_observer.observer.smoother import raw_torques
from torque_observer.replay import replay_samples
from torque_observer.sim import load_scenario

WHEELS = ("FL", "FR", "RL", "RR")
TERMS = ("speed", "meas", "radius", "law", "lever", "Mrr", "output", "rest")
SIM_R0, SIM_KZ, SIM_FR = 0.31, 200_000.0, 0.012  # torque_observer.sim.params defaults


def _mu(m, i: int, vx: float, wr: float, k: float) -> float:
    inv, _ = slip_scale(vx, m.v_floor)
    mu, _ = burckhardt((wr - vx) * inv, m.c1[i], m.c2[i], m.c3[i])
    return mu * k


def one(scenario: str, seed: int, flat: bool, traffic=None, times: list | None = None
        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The terms per sample, the established mask and the phases; ``traffic`` a generated run
    to replay instead of the scenario's (e16_terms.py: the pedal twin), ``times`` a list the
    sample times [s] are appended to."""
    tree, source = overlaid_tree(None, [OVER / f"{n}.yaml" for n in
                                        ("calibrated", "tuning", "accelerometer", "static-load",
                                         *u15_phases.EXTRA)])
    cfg = parse_config(tree, source)
    if traffic is None:
        traffic = generate(load_scenario(scenario, {"seed": seed,
                                                    **({"grade": 0.0} if flat else {})}))
    truth = traffic.truth
    col = {k: np.asarray(v, dtype=float) for k, v in truth.items()}
    tt = col["time"]
    obs = Observer(cfg)
    m = obs.params.vehicle
    ts, valid, degr, rows = [], [], [], []
    for s in replay_samples(cfg, traffic.messages):
        est = obs.update(s.t, s.omega, s.load, s.brake, s.ax)
        st = obs.state
        t = s.t

        def at(key: str, t: float = t) -> float:
            return float(np.interp(t, tt, col[key]))

        v = at("vx")
        fz = tuple(float(x) for x in s.load)
        rl, wr = _radii(m, st.radius, tuple(s.omega), list(fz))
        om_t = [at(f"omega_{w}") for w in WHEELS]
        fz_t = [at(f"load_{w}") for w in WHEELS]
        _, wr_t = _radii(m, st.radius, tuple(om_t), list(fz_t))
        raw = raw_torques(obs.params, st)
        row = []
        for i, w in enumerate(WHEELS):
            k = st.scale[0] if i < 2 else st.scale[1]
            f_t = at(f"force_{w}")
            rl_t = SIM_R0 - fz_t[i] / SIM_KZ
            f_vt = _mu(m, i, v, wr[i], k) * fz[i]
            f_tt = _mu(m, i, v, wr_t[i], k) * fz_t[i]
            f_tr = _mu(m, i, v, om_t[i] * at(f"rolling_radius_{w}"), k) * fz_t[i]
            err = est.torque[i] - at(f"torque_{w}")
            terms = [rl[i] * (st.force[i] - f_vt), rl[i] * (f_vt - f_tt), rl[i] * (f_tt - f_tr),
                     rl[i] * (f_tr - f_t), (rl[i] - rl_t) * f_t,
                     rolling_moment(s.omega[i], fz[i], rl[i], m.f_r)
                     - rolling_moment(om_t[i], fz_t[i], rl_t, SIM_FR),
                     est.torque[i] - raw[i]]
            row.append([err, *terms, err - sum(terms)])
        ts.append(t)
        valid.append(True)
        degr.append(est.degraded)
        rows.append(row)
    t = np.array(ts)
    if times is not None:
        times.extend(ts)
    em = established_mask(t, np.array(valid), np.array(degr), truth)
    brake = np.interp(t, tt, col["brake"]) > 0.5
    t_b = float(t[np.argmax(brake)])
    v = np.interp(t, tt, col["vx"])
    ph = np.where(t < t_b, 0, np.where(t < t_b + 1.0, 1, np.where(v >= 7.0, 2, 3)))
    return np.array(rows), em, ph


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="uphill-stop")
    ap.add_argument("--seeds", type=int, nargs="+", default=[7, 8, 11, 21, 31, 41])
    ap.add_argument("--flat", action="store_true")
    ap.add_argument("--wheels", default="RL,RR")
    ap.add_argument("--overlay", action="append", default=[],
                    help="a further docs/results/config overlay by name (e.g. calibrated-lag)")
    a = ap.parse_args(argv)
    u15_phases.EXTRA.extend(a.overlay)
    wheels = [WHEELS.index(w) for w in a.wheels.split(",")]
    acc = np.zeros((4, len(wheels), 1 + len(TERMS)))
    mabs = np.zeros((4, len(wheels)))
    for seed in a.seeds:
        rows, em, ph = one(a.scenario, seed, a.flat)
        for k in range(4):
            sel = rows[em & (ph == k)][:, wheels, :]
            acc[k] += sel.mean(axis=0) / len(a.seeds)
            mabs[k] += np.abs(sel[:, :, 0]).mean(axis=0) / len(a.seeds)
    print(f"{a.scenario}{' (flat twin)' if a.flat else ''}, seeds {' '.join(map(str, a.seeds))}, "
          f"wheels {a.wheels}: mean over the phase [N m]")
    print("phase | mean |error| | mean error | " + " | ".join(TERMS))
    for k, name in enumerate(PHASES):
        cells = [" ".join(f"{acc[k, j, c]:+.1f}" for j in range(len(wheels)))
                 for c in range(1 + len(TERMS))]
        print(f"{name} | {' '.join(f'{x:.1f}' for x in mabs[k])} | " + " | ".join(cells))


if __name__ == "__main__":
    main()
