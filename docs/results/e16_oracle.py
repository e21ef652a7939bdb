"""Oracle experiments on the uphill stop against its pedal twin: which of the chassis row's
errors (its speed, the grade it takes) makes the uphill stop's extra torque error, per phase.
The figures of docs/results.md "The uphill stop's end and coast, traced with oracles".

    PYTHONPATH=<a copy of src without the .so files> \
        python docs/results/e16_oracle.py [--oracle none speed grade ...] [--seeds 7 8 ...] \
        [--timeline] [--overlay NAME|PATH.yaml ...] [--sim sensors.wheel_speed.teeth=96 ...]

(the copy: ``cp -r src/torque_observer COPY/src/``, delete its ``*.so``, and link ``config`` and
``dbc`` beside ``COPY/src``: the configuration's defaults are read from there.)

Runs on the PURE sources (the oracles patch :mod:`torque_observer.observer.core`'s
``speed_step``; a compiled core would not see the patch: the script refuses). The car and
overlays are ``l15_pedal_twin.py``'s with ``friction brake-balance-calibrated
static-load-calibrated`` (``balance-level``'s configuration). Oracles, each at every step of
the chassis row (``speed_step``), with the truth at the step's time:

* ``none``: the observer as it is (the pedal twin figures of l15_pedal_twin.py to the digit);
* ``grade``: the grade the chassis row takes is the truth's ``g sin(grade)`` (its force
  balance: ``(sum F_true - drag) / M - dvx/dt``), the rest as it is;
* ``speed``: the chassis row's speed is the truth's ``vx`` (the law's forces at it);
* ``speed-below7``, ``grade-below7``, ``speed-coast``, ``grade-coast``: the same only in
  that phase (u15_phases.py's phases, by the truth);
* ``grade-start``, ``grade-late``: the grade oracle in the coast before :data:`START` (0.5 s:
  the loads have measured the offset by ~0.45 s), and after it until the brake;
* ``bias0``: the driven axle's share of the loop's bias 0 in the chassis row.

Per road (the uphill stop, its pedal twin), the six seeds' means per phase: the share of the
established samples, the mean |torque error| [N m] fronts / rears, the phase's part of the run's
MAE [N m] (sum over the phase / all established samples: l15_pedal_twin.py's), and, with the
oracle ``none``, the chassis row's speed error [mm/s], the grade it takes less the truth's
[m/s^2], the loop's bias [N], and the slip error as torque [N m] (mean signed, fronts / rears):
``Rl (F_law(observer's surface speed, observer's vx) - F_law(true surface speed, true vx))``,
split into its speed part (the law at the observer's surface speed, its vx less the truth's)
and the readings' part (the rest: the wheel speeds' noise, lag and the model's radius).
``--timeline``: per 0.1 s of the coast, the grade the row takes less the truth's, its speed
error, the mean |torque error|, the filter's grade less the truth's and its offset less the
sensor's (over ``1 + pitch_gain``), the share of samples with the loads' offset taken
(``loaded``) and the grade's confirmation. ``--sim``: scenario overrides on both roads (the
same pedal: the driver sees the truth), e.g. ``sensors.accelerometer.offset=0`` or
``sensors.wheel_speed.enabled=false`` (the true wheel speeds); ``--overlay`` replaces the
three overlays above (each a docs/results/config name or a path ending in ``.yaml``).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np
import yaml

from torque_observer import compiled
from torque_observer.config import overlaid_tree
from torque_observer.evaluate import make_config, run_scenario, scenario_overrides
from torque_observer.inject import generate
from torque_observer.model import burckhardt, slip_scale
from torque_observer.observer import chassis, core
from torque_observer.sim import load_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
from l15_pedal_twin import BASE, OVER, pedal_of
from u15_phases import PHASES, phases

WHEELS = ("FL", "FR", "RL", "RR")
OVERLAYS = ("friction", "brake-balance-calibrated", "static-load-calibrated")
ORIG = core.speed_step
ORIG_GRADE = core.grade_force
ORIG_AIDED = core.aided_step
#: the step's grade_force inputs and its accelerometer reading, for the step's log
LAST: dict[str, tuple] = {}


class Truth:
    """The truth at a time, and the oracle's switch."""

    def __init__(self, truth: dict, mode: str, m) -> None:
        self.c = {k: np.asarray(v, dtype=float) for k, v in truth.items()}
        c = self.c
        self.t = c["time"]
        fsum = sum(c[f"force_{w}"] for w in WHEELS)
        self.gam = (fsum - m.drag_k * c["vx"] * np.abs(c["vx"])) / m.mass - c["dvx_dt"]
        self.t_brake = float(self.t[np.argmax(c["brake"] > 0.5)])
        self.mode = mode
        self.log: list[tuple] = []

    def at(self, key: str, t: float) -> float:
        arr = self.gam if key == "gam" else self.c[key]
        return float(np.interp(t, self.t, arr))

    def phase(self, t: float) -> int:
        if t < self.t_brake:
            return 0
        if t < self.t_brake + 1.0:
            return 1
        return 2 if self.at("vx", t) >= 7.0 else 3

    def on(self, kind: str, t: float) -> bool:
        if self.mode == kind:
            return True
        if self.mode == f"{kind}-below7":
            return self.phase(t) == 3
        if self.mode == f"{kind}-coast":
            return self.phase(t) == 0
        if self.mode == f"{kind}-start":
            return t < START
        if self.mode == f"{kind}-late":
            return START <= t < self.t_brake
        return False


TRUTH: list[Truth] = []
PITCH: list[float] = []  #: the configuration's pitch gain
#: ``-start`` oracles act before this time [s], ``-late`` ones after it, until the brake
START = 0.5
#: --timeline's windows of the coast [s]
WINDOWS = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)


def speed_step(m, s, h, loop, wr, fz, driven, share, scale=(1.0, 1.0), gam=0.0, cap=float("inf")):
    tr = TRUTH[0]
    t = s.t + h
    if tr.on("grade", t):
        gam = tr.at("gam", t)
    if tr.mode == "bias0":
        share = 0.0
    vx, forces, dfdvs = ORIG(m, s, h, loop, wr, fz, driven, share, scale, gam, cap)
    if tr.on("speed", t):
        vx = tr.at("vx", t)
        chassis._forces(m, vx, wr, fz, driven, share, forces, dfdvs, scale, cap)
    tr.log.append((t, vx, gam, share, tuple(wr), tuple(fz), tuple(scale), cap,
                   LAST.pop("grade", None), LAST.pop("ax", None)))
    return vx, forces, dfdvs


def grade_force(a, s):
    out = ORIG_GRADE(a, s)
    LAST["grade"] = (s.gam, s.off, s.loaded, s.confirm, out)
    return out


def aided_step(m, a, prev, t, h, ax, *rest):
    LAST["ax"] = (ax,)
    return ORIG_AIDED(m, a, prev, t, h, ax, *rest)


def _mu(m, i: int, vx: float, wr: float, k: float, cap: float) -> float:
    inv, _ = slip_scale(vx, m.v_floor)
    mu, _ = burckhardt((wr - vx) * inv, m.c1[i], m.c2[i], m.c3[i])
    mu *= k
    return max(-cap, min(cap, mu))


def diag(tr: Truth, r, m) -> np.ndarray:
    """Per established sample of the run: phase, speed error [m/s], grade error [m/s^2], bias
    share [N], slip error as torque: total, speed part, per wheel [N m]."""
    em, ph = phases(r)
    times = np.array([x[0] for x in tr.log])
    out = []
    for k in np.nonzero(em)[0]:
        j = int(np.argmin(np.abs(times - r.t[k])))
        t, vx, gam, share, wr, fz, scale, cap = tr.log[j][:8]
        v = tr.at("vx", t)
        tot, spd = [], []
        for i, w in enumerate(WHEELS):
            kk = scale[0] if i < 2 else scale[1]
            fz_t = tr.at(f"load_{w}", t)
            wr_t = tr.at(f"omega_{w}", t) * tr.at(f"rolling_radius_{w}", t)
            rl = m.r0 - fz[i] / m.kz
            f_obs = _mu(m, i, vx, wr[i], kk, cap) * fz[i]
            f_vt = _mu(m, i, v, wr[i], kk, cap) * fz[i]
            f_tt = _mu(m, i, v, wr_t, kk, cap) * fz_t
            tot.append(rl * (f_obs - f_tt))
            spd.append(rl * (f_obs - f_vt))
        out.append((ph[k], vx - v, gam - tr.at("gam", t), share, *tot, *spd))
    return np.array(out)


def timeline(tr: Truth, r) -> np.ndarray:
    """Per window of :data:`WINDOWS` (established samples): the grade the row takes less the
    truth's [m/s^2], its speed less the truth's [mm/s], mean |torque error| fronts, rears."""
    em, _ = phases(r)
    times = np.array([x[0] for x in tr.log])
    e = np.abs(r.torque - r.ref_torque)
    out = np.full((len(WINDOWS) - 1, 9), np.nan)
    pg = PITCH[0]
    for k in range(len(WINDOWS) - 1):
        sel = em & (r.t >= WINDOWS[k]) & (r.t < WINDOWS[k + 1]) & (r.t < tr.t_brake)
        if not sel.any():
            continue
        js = [int(np.argmin(np.abs(times - t))) for t in r.t[sel]]
        g = [tr.log[j][2] - tr.at("gam", tr.log[j][0]) for j in js]
        v = [tr.log[j][1] - tr.at("vx", tr.log[j][0]) for j in js]
        f = [tr.log[j] for j in js if tr.log[j][8] is not None and tr.log[j][9] is not None]
        # the filter's grade less the truth's, its offset less the sensor's (over 1 + pitch
        # gain), the row's grade less the filter's sum, the share of samples loaded
        fg = [x[8][0] - tr.at("gam", x[0]) for x in f]
        fo = [x[8][1] - (x[9][0] - tr.at("specific_force", x[0])) / (1.0 + pg) for x in f]
        fr = [x[8][4] - x[8][0] - x[8][1] for x in f]
        fl = [float(x[8][2]) for x in f]
        fc = [x[8][3] for x in f]
        out[k] = (np.mean(g), 1e3 * np.mean(v), e[sel, :2].mean(), e[sel, 2:].mean(),
                  np.mean(fg), np.mean(fo), np.mean(fr), np.mean(fl), np.mean(fc))
    return out


def errors(r) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per phase: share of the established samples, mean |error| (fronts, rears), part of the
    MAE (fronts, rears) [N m]."""
    em, ph = phases(r)
    e = np.abs(r.torque - r.ref_torque)
    n = em.sum()
    share, mae, part = np.zeros(4), np.zeros((4, 2)), np.zeros((4, 2))
    for k in range(4):
        sel = em & (ph == k)
        share[k] = sel.sum() / n
        x = e[sel]
        mae[k] = (x[:, :2].mean(), x[:, 2:].mean())
        part[k] = (x[:, :2].sum() / n / 2, x[:, 2:].sum() / n / 2)
    tot = e[em]
    return share, mae, part, np.array([tot[:, :2].mean(), tot[:, 2:].mean()])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[7, 8, 11, 21, 31, 41])
    ap.add_argument("--oracle", nargs="+", default=["none"])
    ap.add_argument("--scenario", default="uphill-stop")
    ap.add_argument("--overlay", nargs="*", default=list(OVERLAYS),
                    help="docs/results/config overlays by name, or paths ending in .yaml")
    ap.add_argument("--sim", nargs="*", default=[], metavar="PATH=VALUE",
                    help="scenario overrides on both roads, e.g. sensors.accelerometer.offset=0")
    ap.add_argument("--timeline", action="store_true",
                    help="also, per 0.1 s of the coast: the grade error, the speed error and "
                    "the mean |torque error|")
    a = ap.parse_args(argv)
    if compiled.is_compiled(core):
        sys.exit("e16_oracle.py patches the pure core: run it with PYTHONPATH on a copy of src "
                 "without the compiled extensions")
    core.speed_step = speed_step
    core.grade_force = grade_force
    core.aided_step = aided_step
    tree, source = overlaid_tree(None, [Path(n) if n.endswith(".yaml") else OVER / f"{n}.yaml"
                                        for n in (*BASE, *a.overlay)])
    cfg = make_config(tree, source)
    m = cfg.observer_params().vehicle
    PITCH[:] = [m.pitch_gain]
    sim: dict = {}
    for item in a.sim:
        path, value = item.split("=", 1)
        *head, last = path.split(".")
        node = sim
        for key in head:
            node = node.setdefault(key, {})
        node[last] = yaml.safe_load(value)
    runs = {}
    for seed in a.seeds:
        traffic, log = pedal_of(a.scenario, seed, sim)
        flat = load_scenario(a.scenario, scenario_overrides(seed=seed, extra={**sim,
                                                                              "grade": 0.0}))
        spec = dataclasses.replace(flat.driver, type="script", pedal_profile=tuple(log),
                                   throttle_profile=())
        twin = generate(dataclasses.replace(flat, driver=spec))
        runs[seed] = (("grade", traffic), ("pedal twin", twin))
    for mode in a.oracle:
        acc: dict[str, list] = {}
        for seed in a.seeds:
            for road, traffic in runs[seed]:
                tr = Truth(traffic.truth, mode, m)
                TRUTH[:] = [tr]
                r = run_scenario(a.scenario, cfg, traffic=traffic)
                d = diag(tr, r, m)
                dm = np.full((4, 11), np.nan)
                for k in range(4):
                    x = d[d[:, 0] == k]
                    if len(x):
                        dm[k] = (1e3 * x[:, 1].mean(), x[:, 2].mean(), x[:, 3].mean(),
                                 x[:, 4:6].mean(), x[:, 6:8].mean(), x[:, 8:10].mean(),
                                 x[:, 10:12].mean(), x[:, 4:6].mean() - x[:, 8:10].mean(),
                                 x[:, 6:8].mean() - x[:, 10:12].mean(),
                                 1e3 * np.abs(x[:, 1]).mean(), np.abs(x[:, 2]).mean())
                acc.setdefault(road, []).append((errors(r), dm, timeline(tr, r)))
        print(f"\noracle {mode}; {a.scenario}; overlays {' '.join(a.overlay)}; sim {sim}; "
              f"seeds {' '.join(map(str, a.seeds))}")
        for road, rows in acc.items():
            share = np.mean([x[0][0] for x in rows], axis=0)
            mae = np.mean([x[0][1] for x in rows], axis=0)
            part = np.mean([x[0][2] for x in rows], axis=0)
            tot = np.mean([x[0][3] for x in rows], axis=0)
            dm = np.nanmean(np.array([x[1] for x in rows]), axis=0)
            print(f"{road}: MAE {tot[0]:.2f} / {tot[1]:.2f} N m")
            print("  phase | share | mean |e| F / R | part of MAE F / R | vx err [mm/s] "
                  "(|.|) | grade err [m/s^2] (|.|) | bias share [N] | slip err as torque F / R "
                  "| its speed part F / R | readings' part F / R [N m]")
            for k, name in enumerate(PHASES):
                print(f"  {name} | {share[k]:.3f} | {mae[k, 0]:.2f} / {mae[k, 1]:.2f} | "
                      f"{part[k, 0]:.2f} / {part[k, 1]:.2f} | {dm[k, 0]:+.1f} ({dm[k, 9]:.1f}) | "
                      f"{dm[k, 1]:+.3f} ({dm[k, 10]:.3f}) | {dm[k, 2]:+.0f} | "
                      f"{dm[k, 3]:+.1f} / {dm[k, 4]:+.1f} | {dm[k, 5]:+.1f} / {dm[k, 6]:+.1f} | "
                      f"{dm[k, 7]:+.1f} / {dm[k, 8]:+.1f}")
            if a.timeline:
                tl = np.nanmean(np.array([x[2] for x in rows]), axis=0)
                print("  coast window [s] | row's grade err [m/s^2] | vx err [mm/s] | mean |e| F "
                      "/ R | filter's gam err | filter's off err | row's grade - (gam + off) | "
                      "loaded | confirm [s]")
                for k in range(len(WINDOWS) - 1):
                    x = tl[k]
                    print(f"    {WINDOWS[k]:.1f}-{WINDOWS[k + 1]:.1f} | {x[0]:+.3f} | "
                          f"{x[1]:+.1f} | {x[2]:.2f} / {x[3]:.2f} | {x[4]:+.3f} | {x[5]:+.3f} | "
                          f"{x[6]:+.3f} | {x[7]:.2f} | {x[8]:.2f}")


if __name__ == "__main__":
    main()
