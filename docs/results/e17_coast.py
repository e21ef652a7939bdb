"""The uphill stop against its pedal twin with both ideal sensors: what is left of the coast's
gap, traced. The figures of docs/results.md "The uphill stop with both ideal sensors: the wheel
speeds' quantum and the loop's start (2026-12-18)".

    PYTHONPATH=<a copy of src without the .so files> \
        python docs/results/e17_coast.py [--mode none nohold early filter-sum gam-freeze] \
        [--unquantised] [--real] [--seeds 7 8 ...]

(the copy as for e16_oracle.py: ``cp -r src/torque_observer COPY/src/``, delete its ``*.so``,
link ``config`` and ``dbc`` beside ``COPY/src``.) The runs are e16_oracle.py's: the uphill stop
and its pedal twin (l15_pedal_twin.py's, ``friction brake-balance-calibrated
static-load-calibrated``), here by default with both ideal sensors (the true wheel speeds,
``sensors.wheel_speed.enabled=false``, and a calibrated accelerometer: offset 0,
``e16-offset-calibrated.yaml``); ``--real``: the simulated sensors instead.

``--unquantised``: the wheel speeds the observer decodes are replaced, frame by frame, by the
values the injector encoded before the DBC's 0.03 rad/s quantum (``Traffic.samples``, matched
by the frame's timestamp; the patch is on :meth:`torque_observer.inputs.InputState.read`). The
rest of the daemon's replay path is unchanged.

``--mode`` patches :func:`torque_observer.observer.aided.grade_settling` as ``core`` calls it
(the loop's bias hold at a start on a grade), or the chassis row's grade:

* ``none``: the observer as it is;
* ``nohold``: no hold (the bias learns from the first references);
* ``early``: the hold ends on the filter's own sum of grade and offset (``p_gg + 2 p_gb + p_bb``)
  within ``CONFIRM_LEVEL grade_band``, and the loads' part of it only while the offset's sigma
  is beyond ``grade_band`` (a calibrated offset: never);
* ``early-band``: as ``early``, the filter's sum within ``grade_band`` (not twice it);
* ``filter-sum``: the filter's sum instead of the kinematics' ``k_ss``, the loads' part as it is;
* ``gam-freeze``: the chassis row's grade held at its value at 0.5 s from then on;
* ``bias-oracle``: where the hold ends, the loop's bias is set to the pedal twin's mean bias
  from 0.4 s to the brake (the twin runs first; an oracle: the driven axle's law error that
  the twin's loop has learnt by then).

``--timeline``: also per 0.05 s of the coast from 0.3 s, the six seeds' mean loop bias [N] and
mean signed torque error of the fronts [N m].

Prints per road the six seeds' means: the MAE [N m] fronts / rears, each phase's part of it and
its mean |error| (u15_phases.py's phases), and the standard deviation of the loop's bias [N] from
0.5 s to the brake.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

from torque_observer import compiled
from torque_observer import inputs as inputs_mod
from torque_observer.config import overlaid_tree
from torque_observer.evaluate import make_config, run_scenario, scenario_overrides
from torque_observer.inject import generate
from torque_observer.observer import core
from torque_observer.sim import load_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
from l15_pedal_twin import BASE, OVER, pedal_of
from u15_phases import PHASES, phases

WHEELS = ("FL", "FR", "RL", "RR")
OVERLAYS = ("friction", "brake-balance-calibrated", "static-load-calibrated")
#: --timeline's windows of the coast [s] (0.05 s each)
WINDOWS = tuple(0.3 + 0.05 * k for k in range(14))
IDEAL = {"sensors": {"accelerometer": {"offset": 0}, "wheel_speed": {"enabled": False}}}
ORIG_SETTLING = core.grade_settling
ORIG_SPEED = core.speed_step
ORIG_STEP = core.step
ORIG_READ = inputs_mod.InputState.read
ORIG_START = core.start


def start(a, vx, t):
    if RUN["mode"] == "start-truth":
        tr = RUN["truth"]
        vx = float(np.interp(t, tr["time"], tr["vx"]))
    return ORIG_START(a, vx, t)
#: the run's switches: the mode, the exact wheel speeds by frame time, the bias log
RUN: dict = {"mode": "none", "exact": {}, "unq": False, "bias": [], "gam": None, "hits": 0,
             "held": False, "twin_bias": None}


def grade_settling(a, s, gam):
    mode = RUN["mode"]
    if mode == "nohold":
        return False
    if mode in ("early", "early-band", "filter-sum"):
        if -a.grade_band <= gam <= a.grade_band:
            return False
        loads = a.loads and not s.loaded and s.t_ref - s.t0 < 1.3  # LOAD_TIME + 2 LOAD_WINDOW
        if loads and (mode == "filter-sum" or s.p_bb > a.grade_band ** 2):
            return True
        lev = (1.0 if mode == "early-band" else 2.0) * a.grade_band
        return s.p_gg + 2.0 * s.p_gb + s.p_bb > lev * lev
    held = ORIG_SETTLING(a, s, gam)
    RUN["now"] = held
    return held


def speed_step(m, s, h, loop, wr, fz, driven, share, scale=(1.0, 1.0), gam=0.0,
               cap=math.inf):
    if RUN["mode"] == "gam-freeze":
        if s.t + h < 0.5 or RUN["gam"] is None:
            RUN["gam"] = gam
        else:
            gam = RUN["gam"]
    return ORIG_SPEED(m, s, h, loop, wr, fz, driven, share, scale, gam, cap)


def step(p, s, t, *args):
    RUN["now"] = None
    new, free = ORIG_STEP(p, s, t, *args)
    if RUN["mode"] == "bias-fixed" and RUN["road"] == "uphill" and 0.15 <= t < 1.0:
        new = new._replace(loop=new.loop._replace(bias=RUN["twin_bias"], bias_rate=0.0))
    if RUN["mode"] == "bias-oracle" and RUN["road"] == "uphill":
        now = RUN["now"]
        if RUN["held"] and now is False:
            new = new._replace(loop=new.loop._replace(bias=RUN["twin_bias"]))
        if now is not None:
            RUN["held"] = now
    RUN["bias"].append((t, new.loop.bias))
    return new, free


def read(self, data, arrival):
    values = ORIG_READ(self, data, arrival)
    x = RUN["exact"].get(round(arrival, 9)) if RUN["unq"] else None
    # a WheelSpeeds frame: four values within half a quantum of the exact ones
    if x is not None and len(values) == 4 and all(abs(v - e) <= 0.0151 for v, e in
                                                   zip(values, x, strict=True)):
        RUN["hits"] += 1
        return x
    return values


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mode", nargs="+", default=["none"],
                    choices=["none", "nohold", "early", "early-band", "filter-sum", "gam-freeze",
                             "bias-oracle", "bias-fixed", "start-truth"])
    ap.add_argument("--seeds", type=int, nargs="+", default=[7, 8, 11, 21, 31, 41])
    ap.add_argument("--real", action="store_true", help="the simulated sensors, not the ideal ones")
    ap.add_argument("--overlay", nargs="*", default=[], metavar="PATH.yaml",
                    help="further configuration overlays (paths)")
    ap.add_argument("--timeline", action="store_true",
                    help="per 0.05 s of the coast: the bias and the fronts' signed error")
    ap.add_argument("--unquantised", action="store_true",
                    help="the wheel speeds before the DBC's 0.03 rad/s quantum")
    a = ap.parse_args(argv)
    if compiled.is_compiled(core):
        sys.exit("e17_coast.py patches the pure core: run it with PYTHONPATH on a copy of src "
                 "without the compiled extensions")
    core.grade_settling = grade_settling
    core.speed_step = speed_step
    core.step = step
    core.start = start
    inputs_mod.InputState.read = read
    RUN["unq"] = a.unquantised
    names = [*BASE, *OVERLAYS] if a.real else [*BASE, *OVERLAYS, "e16-offset-calibrated"]
    tree, source = overlaid_tree(None, [*(OVER / f"{n}.yaml" for n in names),
                                        *map(Path, a.overlay)])
    cfg = make_config(tree, source)
    sim = {} if a.real else IDEAL
    runs = {}
    for seed in a.seeds:
        traffic, log = pedal_of("uphill-stop", seed, sim)
        flat = load_scenario("uphill-stop", scenario_overrides(seed=seed,
                                                               extra={**sim, "grade": 0.0}))
        spec = dataclasses.replace(flat.driver, type="script", pedal_profile=tuple(log),
                                   throttle_profile=())
        runs[seed] = (("pedal twin", generate(dataclasses.replace(flat, driver=spec))),
                      ("uphill", traffic))
    for mode in a.mode:
        RUN["mode"] = mode
        RUN["hits"] = 0
        acc: dict[str, list] = {}
        for seed in a.seeds:
            for road, traffic in runs[seed]:
                sm = traffic.samples["WheelSpeeds"]
                RUN["exact"] = {
                    round(float(sm["frame_time"][k]), 9):
                        tuple(float(sm[f"WheelSpeed_{w}"][k]) for w in WHEELS)
                    for k in range(len(sm["frame_time"]))}
                RUN["bias"] = []
                RUN["gam"] = None
                RUN["held"] = False
                RUN["road"] = road
                RUN["truth"] = traffic.truth
                r = run_scenario("uphill-stop", cfg, traffic=traffic)
                em, ph = phases(r)
                e = np.abs(r.torque - r.ref_torque)
                n = em.sum()
                bl = np.array(RUN["bias"])
                t_brake = float(r.t[np.argmax(np.asarray(r.brake, dtype=bool))])
                bsel = (bl[:, 0] > 0.5) & (bl[:, 0] < t_brake)
                if road == "pedal twin":
                    RUN["twin_bias"] = float(bl[(bl[:, 0] > 0.4) & (bl[:, 0] < t_brake), 1].mean())
                acc.setdefault(road, []).append((
                    (e[em][:, :2].mean(), e[em][:, 2:].mean()),
                    [(e[em & (ph == k)][:, :2].sum() / n / 2,
                      e[em & (ph == k)][:, 2:].sum() / n / 2) for k in range(4)],
                    [(e[em & (ph == k)][:, :2].mean(), e[em & (ph == k)][:, 2:].mean())
                     for k in range(4)],
                    bl[bsel, 1].std(),
                    [(bl[(bl[:, 0] >= w) & (bl[:, 0] < w + 0.05), 1].mean(),
                      (r.torque - r.ref_torque)[(r.t >= w) & (r.t < w + 0.05), :2].mean())
                     for w in WINDOWS]))
        speeds = f"unquantised ({RUN['hits']} frames)" if a.unquantised else "as decoded"
        print(f"\nmode {mode}; {'simulated' if a.real else 'ideal'} sensors; wheel speeds "
              f"{speeds}; seeds {' '.join(map(str, a.seeds))}")
        for road, rows in acc.items():
            mae = np.mean([x[0] for x in rows], axis=0)
            part = np.mean([x[1] for x in rows], axis=0)
            mabs = np.mean([x[2] for x in rows], axis=0)
            bstd = np.mean([x[3] for x in rows])
            print(f"  {road}: MAE {mae[0]:.2f} / {mae[1]:.2f} N m; bias std (0.5 s - brake) "
                  f"{bstd:.1f} N")
            for k, name in enumerate(PHASES):
                print(f"    {name}: part {part[k, 0]:.2f} / {part[k, 1]:.2f}, mean |e| "
                      f"{mabs[k, 0]:.2f} / {mabs[k, 1]:.2f}")
            if a.timeline:
                tl = np.mean([x[4] for x in rows], axis=0)
                print("    window [s] | bias [N] | fronts' signed error [N m]")
                for w, (b, e_f) in zip(WINDOWS, tl, strict=True):
                    print(f"      {w:.2f} | {b:+6.1f} | {e_f:+5.2f}")


if __name__ == "__main__":
    main()
