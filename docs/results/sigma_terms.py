"""What the torque sigma is made of: each term's share of it, against the truth's error.

The figures of docs/results.md "What sigma is made of" come from this script. Each scenario
runs the evaluation's way (injector frames -> the daemon's replay path -> DBC decode -> the
simulator's truth), with the configuration of the overlays and the observer not told about
the road (as ``evaluate --no-match-surface``); the wheel-speed samples the observer was fed
are fed once more to the observer's pure-Python sources (:func:`~torque_observer.compiled.
load_pure`), whose :func:`~torque_observer.observer.confidence.confidence` is asked for the
variance of each of its terms (``parts``, :data:`~torque_observer.observer.confidence.PARTS`).

    python docs/results/sigma_terms.py --overlay docs/results/config/calibrated.yaml \
        --overlay docs/results/config/tuning.yaml [--scenario nominal-braking ...] [--seed 31]

Reports per scenario and axle, over the evaluation's scored samples (at each output row the
latest sample's terms): RMS sigma and RMS error (both wheels), sigma / RMS error, the share
of error beyond 2 sigma (the sigma clipped as the output frame clips it, 2000 N m: the
evaluation's figures), and each term's share of the mean square sigma [%] (before the clip).
Then, for the noise term, what it stands for: the RMS of the noise term itself, and of the published
torque's error about its own 0.5 s centred mean (the error's fast part; the slow part is the
other terms') and the same for the raw torque's.
"""

from __future__ import annotations

import argparse

import numpy as np
import yaml

from torque_observer import evaluate as ev
from torque_observer.codec import dbc_path, decode_estimates, load_dbc
from torque_observer.compiled import load_pure
from torque_observer.inject import generate
from torque_observer.metrics import scored_mask
from torque_observer.replay import run_replay
from torque_observer.sim import list_scenarios, load_scenario

PARTS = load_pure("observer.confidence").PARTS
#: [s] the centred window the error's fast part is taken about
FAST_WINDOW = 0.5


def config(overlays):
    tree, src = ev.config_tree()
    for p in overlays:
        with open(p, encoding="utf-8") as f:
            tree = ev.merge_tree(tree, yaml.safe_load(f) or {})
    return ev.make_config(tree, src)


def evaluated(cfg, scenario, traffic):
    """The run of ``traffic`` (an injector's) through the daemon's replay path, as ``evaluate``
    scores it: the observer's samples, per output row the latest sample it had, the aligned
    run (``evaluate.align``) and the output DBC."""
    samples: list = []
    ticks: list[int] = []  # per tick: the latest sample the observer had
    out: list = []
    run_replay(cfg, traffic.messages, out.append, on_sample=samples.append,
               on_tick=lambda core, pub: ticks.append(len(samples) - 1))
    db = load_dbc(dbc_path(cfg.can.output_dbc, cfg), "can.output_dbc")
    dt = traffic.scenario.vehicle.powertrain.drivetrain
    undriven = {"fwd": (False, False, True, True), "rwd": (True, True, False, False)}.get(
        dt, (False, False, False, False))
    r = ev.align(scenario, scenario, decode_estimates(db, out), traffic.truth, undriven, cfg)
    assert len(ticks) == len(r.t), (scenario, len(ticks), len(r.t))
    return samples, np.array(ticks), r, db


def sigma_top(db) -> float:
    """The output frame's range, which clips the sigma (EstimateConfidence: 2000 N m): the
    evaluation's figures are of the clipped sigma."""
    return db.get_message_by_name("EstimateConfidence").get_signal_by_name(
        "TorqueSigma_Front").maximum


def replay_pure(cfg, samples, traced) -> None:
    """Feed ``samples`` to the observer's pure-Python sources, with ``traced(confidence, p, s,
    c, torque, published)`` standing in for each call of their ``confidence`` (which it is
    given, to call and return)."""
    core = load_pure("observer.core")
    conf = load_pure("observer.confidence")
    core.confidence = lambda *args: traced(conf.confidence, *args)
    try:
        obs = core.Observer(cfg)
        for s in samples:
            obs.update(s.t, s.omega, s.load, s.brake, s.ax)
    finally:
        core.confidence = conf.confidence


def run(cfg, scenario, seed=None):
    """The evaluated run, per output row the latest observer sample, and per sample: its
    time, the terms' variances (2 axles x PARTS), the sigmas (as the output frame clips them),
    the raw and the published torques."""
    traffic = generate(load_scenario(scenario, {} if seed is None else {"seed": seed}))
    samples, ticks, r, db = evaluated(cfg, scenario, traffic)
    rows: list = []

    def traced(confidence, p, s, c, torque, published):
        parts: list[float] = []
        res = confidence(p, s, c, torque, published, parts)
        rows.append((s.t, parts, res[1], tuple(torque), tuple(published)))
        return res

    replay_pure(cfg, samples, traced)
    t = np.array([x[0] for x in rows])
    parts = np.array([x[1] for x in rows]).reshape(len(rows), 2, len(PARTS))
    sig = np.array([x[2] for x in rows])
    raw = np.array([x[3] for x in rows])
    pub = np.array([x[4] for x in rows])
    return r, ticks, t, parts, np.minimum(sig, sigma_top(db)), raw, pub


def centred_mean(t, x, window):
    """``x`` (n, k) minus its mean over ``window`` [s] centred at each time ``t``."""
    c = np.vstack([np.zeros((1, x.shape[1])), np.cumsum(x, axis=0)])
    lo = np.searchsorted(t, t - 0.5 * window)
    hi = np.searchsorted(t, t + 0.5 * window, side="right")
    return x - (c[hi] - c[lo]) / (hi - lo)[:, None]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--overlay", action="append", default=[], help="observer-config overlay YAML")
    ap.add_argument("--scenario", action="append", default=[], help="default: all")
    ap.add_argument("--seed", type=int, help="the scenarios' seed (default: their own)")
    a = ap.parse_args(argv)
    cfg = config(a.overlay)
    names = a.scenario or [n for n, _ in list_scenarios()]
    print(f"overlays {a.overlay or '-'}; shares of the mean square sigma [%], terms "
          f"{', '.join(PARTS)}\n")
    print("| scenario | axle | RMS sigma / RMS error [N m] | ratio | beyond 2 sigma % | "
          + " | ".join(PARTS) + " |")
    print("|---|---|---|---|---|" + "---|" * len(PARTS))
    noise_rows = []
    dmax = (0.0, "-")  # the replay's sigma against the decoded one's (0.5 N m steps)
    for name in names:
        r, k, t, parts, sig, raw, pub = run(cfg, name, a.seed)
        vm = scored_mask(r.t, r.valid, r.degraded)
        err = r.torque - r.ref_torque
        # the truth at the observer's own sample times, for the raw torque's error
        tt = r.truth["time"]
        true_s = np.column_stack([np.interp(t, tt, r.truth[f"torque_{w}"]) for w in ev.WHEELS])
        fast_pub = centred_mean(t, pub - true_s, FAST_WINDOW)
        fast_raw = centred_mean(t, raw - true_s, FAST_WINDOW)
        ks = np.unique(k[vm])
        for axle in range(2):
            w = slice(2 * axle, 2 * axle + 2)
            e = np.abs(err[vm][:, w])
            s_dec = r.sigma[vm, axle]
            s_rep = sig[k[vm], axle]
            # the replay runs the sources; the evaluation the installed observer (compiled)
            d = np.abs(s_rep - s_dec)
            if float(d.max()) > dmax[0]:
                dmax = (float(d.max()), f"{name} at {r.t[vm][int(np.argmax(d))]:.2f} s")
            pa = parts[k[vm], axle, :]
            total = float(np.mean(s_rep ** 2))
            whole = float(np.mean(pa.sum(axis=1)))  # (the shares: of the sigma before the clip)
            rms_e = float(np.sqrt(np.mean(e ** 2)))
            beyond = 100.0 * float(np.mean(e > 2.0 * s_rep[:, None]))
            shares = " | ".join(f"{100.0 * float(np.mean(pa[:, j])) / whole:.0f}"
                                for j in range(len(PARTS)))
            print(f"| {name} | {'front' if axle == 0 else 'rear'} | {np.sqrt(total):.1f} / "
                  f"{rms_e:.1f} | {np.sqrt(total) / rms_e:.2f} | {beyond:.1f} | {shares} |")
            noise_rows.append((name, axle, np.sqrt(np.mean(pa[:, 0])),
                               np.sqrt(np.mean(fast_pub[ks][:, w] ** 2)),
                               np.sqrt(np.mean(fast_raw[ks][:, w] ** 2))))
    print(f"\nThe replay's sigma against the evaluation's decoded one (0.5 N m steps): at most "
          f"{dmax[0]:.2f} N m apart ({dmax[1]})")
    print(f"\nThe noise term against the errors' fast parts (about their {FAST_WINDOW:g} s "
          "centred mean), RMS over the scored samples [N m]:\n")
    print("| scenario | axle | noise term | published error's fast part | raw error's |")
    print("|---|---|---|---|---|")
    for name, axle, nz, fp, fr in noise_rows:
        print(f"| {name} | {'front' if axle == 0 else 'rear'} | {nz:.1f} | {fp:.1f} | "
              f"{fr:.1f} |")


if __name__ == "__main__":
    main()
