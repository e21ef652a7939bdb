"""The uphill stop and its pedal twin, term by term (u15_terms.py's terms), per phase and per
speed band below 7 m/s: the figures of docs/results.md "The uphill stop's end and coast,
traced with oracles".

    python docs/results/e16_terms.py [--seeds 7 8 11 21 31 41] [--overlay NAME ...]
    python docs/results/e16_terms.py --wheel-speed enabled=false   # the true wheel speeds
    python docs/results/e16_terms.py --readings   # the readings' error per band
    python docs/results/e16_terms.py --truth      # the truth's loads, slips, torques per band

The configuration is l15_pedal_twin.py's with ``friction brake-balance-calibrated
static-load-calibrated`` (``balance-level``'s); the pedal twin replays the grade stop's pedal
on a level road (l15_pedal_twin.py). Per road, per band of the established samples (the coast,
the brake's first second, the rest above 7 m/s, then 7-5 m/s and below 5 m/s by the truth's vx:
the established samples end near 3 m/s), the six seeds' means of: the band's share of the
established samples, the truth's deceleration [m/s^2], the mean |error| and mean error [N m],
each of u15_terms.py's terms [N m], and the readings' scatter: the ``meas`` term's mean
|deviation from its band mean| [N m], fronts / rears. ``--wheel-speed`` changes the simulated
wheel-speed sensor on both roads (the same pedal: the driver sees the truth).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np
import yaml

from torque_observer.config import overlaid_tree
from torque_observer.evaluate import make_config, scenario_overrides
from torque_observer.inject import generate
from torque_observer.replay import replay_samples
from torque_observer.sim import load_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
import u15_phases
from l15_pedal_twin import BASE, OVER, pedal_of
from u15_terms import TERMS, WHEELS, one

BANDS = ("coast", "onset", "sustained", "7-5 m/s", "5-3 m/s")
OVERLAYS = ("friction", "brake-balance-calibrated", "static-load-calibrated")


def bands(scenario: str, seed: int, traffic) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The terms per established sample, each sample's band and the truth's deceleration
    [m/s^2]."""
    times: list[float] = []
    rows, em, ph = one(scenario, seed, False, traffic=traffic, times=times)
    tt = np.asarray(traffic.truth["time"], dtype=float)
    v = np.interp(np.array(times), tt, np.asarray(traffic.truth["vx"], dtype=float))
    band = np.where(ph < 3, ph, np.where(v >= 5.0, 3, 4))
    dec = -np.interp(np.array(times), tt, np.asarray(traffic.truth["dvx_dt"], dtype=float))
    return rows[em], band[em], dec[em]


def readings(cfg_overlays: list[str], seeds: list[int], runs: dict) -> None:
    """Per band after the brake's first second, the wheel-speed readings' surface-speed error
    ``(omega_meas - omega_true) Rr_true`` [mm/s] on the daemon's replay path: its mean (the lag
    times the deceleration) and its mean |deviation from that mean| (the edge timing's
    scatter), all wheels; the six seeds' means."""
    tree, source = overlaid_tree(None, [OVER / f"{n}.yaml" for n in (*BASE, *cfg_overlays)])
    cfg = make_config(tree, source)
    acc: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for seed in seeds:
        for road, tr in runs[seed]:
            c = {k: np.asarray(v, dtype=float) for k, v in tr.truth.items()}
            t = c["time"]
            tb = t[np.argmax(c["brake"] > 0.5)]
            samples = list(replay_samples(cfg, tr.messages))
            ts = np.array([x.t for x in samples])
            om = np.array([x.omega for x in samples])
            v = np.interp(ts, t, c["vx"])
            err = np.column_stack([(om[:, i] - np.interp(ts, t, c[f"omega_{w}"]))
                                   * np.interp(ts, t, c[f"rolling_radius_{w}"])
                                   for i, w in enumerate(WHEELS)])
            after = ts >= tb + 1.0
            for name, m in (("sustained", after & (v >= 7.0)),
                            ("7-5 m/s", after & (v < 7.0) & (v >= 5.0)),
                            ("5-3 m/s", after & (v < 5.0) & (v >= 3.0))):
                e = err[m]
                mean = e.mean(axis=0)
                acc.setdefault((road, name), []).append(
                    (1e3 * mean.mean(), 1e3 * np.abs(e - mean).mean()))
    print("road | band | readings' mean error [mm/s] | mean |deviation| [mm/s]")
    for (road, name), v in acc.items():
        x = np.mean(np.array(v), axis=0)
        print(f"{road} | {name} | {x[0]:+.1f} | {x[1]:.1f}")


def truth(seeds: list[int], runs: dict) -> None:
    """Per band after the brake's first second (the truth's 1 kHz record, vx >= 7 m/s and 7-3
    m/s): FL's and RL's load [N], slip [%] and torque [N m], the deceleration [m/s^2] and the
    band's duration [s]; the six seeds' means."""
    acc: dict[tuple[str, str], list[tuple[float, ...]]] = {}
    for seed in seeds:
        for road, tr in runs[seed]:
            c = {k: np.asarray(v, dtype=float) for k, v in tr.truth.items()}
            t, v = c["time"], c["vx"]
            after = t >= t[np.argmax(c["brake"] > 0.5)] + 1.0
            slip = {w: (c[f"omega_{w}"] * c[f"rolling_radius_{w}"] - v) / v for w in ("FL", "RL")}
            for name, m in (("sustained", after & (v >= 7.0)),
                            ("7-3 m/s", after & (v < 7.0) & (v > 3.0))):
                acc.setdefault((road, name), []).append((
                    c["load_FL"][m].mean(), c["load_RL"][m].mean(), 100 * slip["FL"][m].mean(),
                    100 * slip["RL"][m].mean(), c["torque_FL"][m].mean(),
                    c["torque_RL"][m].mean(), -c["dvx_dt"][m].mean(), m.sum() * (t[1] - t[0])))
    print("road | band | load FL, RL [N] | slip FL, RL [%] | torque FL, RL [N m] | decel [m/s^2] "
          "| duration [s]")
    for (road, name), rows in acc.items():
        x = np.mean(np.array(rows), axis=0)
        print(f"{road} | {name} | {x[0]:.0f} {x[1]:.0f} | {x[2]:+.2f} {x[3]:+.2f} | "
              f"{x[4]:.1f} {x[5]:.1f} | {x[6]:.2f} | {x[7]:.2f}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[7, 8, 11, 21, 31, 41])
    ap.add_argument("--scenario", default="uphill-stop")
    ap.add_argument("--overlay", nargs="*", default=list(OVERLAYS))
    ap.add_argument("--readings", action="store_true",
                    help="print the wheel-speed readings' error per band instead")
    ap.add_argument("--truth", action="store_true",
                    help="print the truth's loads, slips, torques and deceleration instead")
    ap.add_argument("--wheel-speed", nargs="*", default=[], metavar="KEY=VALUE",
                    help="the simulated wheel-speed sensor's fields on both roads, e.g. "
                    "enabled=false (the true wheel speeds), teeth=96, window=0.02")
    a = ap.parse_args(argv)
    ws = {k: yaml.safe_load(v) for k, v in (x.split("=", 1) for x in a.wheel_speed)}
    sensors = {"sensors": {"wheel_speed": ws}} if ws else {}
    u15_phases.EXTRA.extend(a.overlay)
    acc: dict[str, list[np.ndarray]] = {}
    runs = {}
    for seed in a.seeds:
        traffic, log = pedal_of(a.scenario, seed)
        if sensors:  # the same pedal (the driver sees the truth), other wheel-speed readings
            traffic = generate(load_scenario(a.scenario, scenario_overrides(seed=seed,
                                                                            extra=sensors)))
        flat = load_scenario(a.scenario, scenario_overrides(seed=seed, extra={"grade": 0.0,
                                                                              **sensors}))
        spec = dataclasses.replace(flat.driver, type="script", pedal_profile=tuple(log),
                                   throttle_profile=())
        twin = generate(dataclasses.replace(flat, driver=spec))
        runs[seed] = (("grade", traffic), ("pedal twin", twin))
    if a.readings:
        readings(a.overlay, a.seeds, runs)
        return
    if a.truth:
        truth(a.seeds, runs)
        return
    for seed in a.seeds:
        for road, tr in runs[seed]:
            rows, band, dec = bands(a.scenario, seed, tr)
            out = np.full((len(BANDS), 2 + 2 * (2 + len(TERMS)) + 2), np.nan)
            for k in range(len(BANDS)):
                x = rows[band == k]
                if not len(x):
                    continue
                scat = np.abs(x[:, :, 2] - x[:, :, 2].mean(axis=0))  # the readings' scatter
                cells = [len(x) / len(rows), dec[band == k].mean(),
                         np.abs(x[:, :2, 0]).mean(), np.abs(x[:, 2:, 0]).mean()]
                for c in range(1 + len(TERMS)):
                    cells += [x[:, :2, c].mean(), x[:, 2:, c].mean()]
                out[k] = [*cells, scat[:, :2].mean(), scat[:, 2:].mean()]
            acc.setdefault(road, []).append(out)
    print(f"{a.scenario}; overlays {' '.join(a.overlay)}; wheel speed {ws or 'as is'}; "
          f"seeds {' '.join(map(str, a.seeds))}")
    for road, rows in acc.items():
        m = np.nanmean(np.array(rows), axis=0)
        print(f"{road}: band | share | decel [m/s^2] | mean |e| F / R | mean e F / R | "
              + " | ".join(f"{t} F / R" for t in TERMS)
              + " | meas's mean |deviation from its mean| F / R [N m]")
        for k, name in enumerate(BANDS):
            r = m[k]
            print(f"  {name} | {r[0]:.3f} | {r[1]:.2f} | {r[2]:.2f} / {r[3]:.2f} | "
                  + " | ".join(f"{r[4 + 2 * c]:+.1f} / {r[5 + 2 * c]:+.1f}"
                               for c in range(1 + len(TERMS)))
                  + f" | {r[-2]:.1f} / {r[-1]:.1f}")


if __name__ == "__main__":
    main()
