"""``torque-observer calibrate LOG --truth CSV``: fit the tyre law from a run with known torques.

Examples::

    torque-observer inject --scenario brake-release --log run.log --truth run.csv
    torque-observer calibrate run.log --truth run.csv --radius -o calib.yaml --plots calib/
    torque-observer evaluate nominal-braking --overlay calib.yaml
    torque-observer calibrate run.log --truth run.csv --radius-factor --into my-car.yaml
    torque-observer calibrate run.log --truth run.csv --brake-balance --static-load -o calib.yaml

Prints the fit quality (RMS of the mu residual, R^2, beside the configuration's own law) and the
run's wheel-speed noise with the observer tuning recommended for it, writes the YAML snippet
(``-o``, default stdout; ``--into CONFIG`` merges it into an existing configuration, keeping a
backup: :mod:`torque_observer.config_update`) and, with ``--plots DIR``, the seed's Fig. 3 (mu
vs slip) and Figs. 6-7 (open-loop model check: the model driven by the known torques vs
measured). ``--brake-balance`` and ``--static-load`` add the car's brake balance and its
level-road load share and load transfer ratio (:mod:`torque_observer.calibrate_balance`,
:mod:`torque_observer.calibrate_static`) to the snippet's ``observer:`` mapping.

``calibrate --logs LOG... --out-dir DIR`` (truths beside the logs) or ``--manifest CSV`` fits
one law per axle over all the drives, weighted, and each drive's own fit, so that a drive on
other tyres shows: ``DIR/calibrate.yaml``, ``DIR/fleet_fit.md``, ``DIR/fleet_fit.csv``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import fleet
from .common import add_overlay, config_help


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("log", nargs="?", metavar="LOG",
                   help="CAN log of the input frames (any python-can format)")
    p.add_argument("--truth", metavar="CSV",
                   help="known torques and reference speed: time, vx, torque_FL..torque_RR")
    p.add_argument("--config", help=config_help() + "; with --into and no --config: that file")
    add_overlay(p)
    p.add_argument("-o", "--output", metavar="SNIPPET.yaml", help="write the YAML snippet here")
    p.add_argument("--into", metavar="CONFIG",
                   help="merge the snippet (tyre law, radius, recommended tuning) into this "
                        "existing configuration file, keeping its comments and other keys; the "
                        "previous file is kept as CONFIG.bak")
    p.add_argument("--no-tuning", action="store_true",
                   help="leave the observer tuning out of the snippet (tyre law and radius only)")
    p.add_argument("--radius", action="store_true",
                   help="also fit the effective free radius vehicle.free_radius "
                        "(Rr = R0 - factor Fz/kz, Rl = R0 - Fz/kz)")
    p.add_argument("--radius-factor", action="store_true",
                   help="also fit vehicle.rolling_radius_factor (Rr = R0 - factor Fz/kz, eq. 4)")
    p.add_argument("--min-speed", type=float, default=5.0, metavar="M_S",
                   help="use samples above this reference speed [m/s] (default 5)")
    p.add_argument("--prior-weight", type=float, default=0.3,
                   help="weight of the pull towards the configured law (default 0.3; 0 = none)")
    p.add_argument("--brake-balance", action="store_true",
                   help="also measure the car's brake balance (observer.brake_balance: the front "
                        "axle's share of the reference brake torques in established braking, "
                        "its scatter as sigma) and write it into the snippet")
    p.add_argument("--max-decel", type=float, metavar="M_S2",
                   help="with --brake-balance: the deceleration up to which the split holds "
                        "(e.g. where the car's EBD acts); default: as far as the run saw it "
                        "constant")
    p.add_argument("--static-load", action="store_true",
                   help="also measure the car's level-road load share and load transfer ratio "
                        "(observer.static_load: the front axle's share of the loads where the "
                        "car is not accelerating, and its move against the tyre force from the "
                        "reference speed's derivative; the run must be on a level road: one "
                        "whose grade, from the known torques' force balance, would move the "
                        "share by more than 0.001 is refused)")
    p.add_argument("--plots", metavar="DIR", help="write calibrate_fit.png and "
                   "calibrate_open_loop.png here")
    p.add_argument("--open-loop-until", type=float, default=3.0, metavar="M_S",
                   help="stop the open-loop check when the reference speed falls below this")
    fleet.add_arguments(p)
    p.set_defaults(_parser=p)


def run(args: argparse.Namespace) -> int:
    if fleet.requested(args):
        # one law over many drives (calibrate.fit_drives), each drive's fit beside it
        fleet.refuse(args, "calibrate", LOG=args.log, **{
            "--truth": args.truth, "-o": args.output, "--plots": args.plots,
            "--brake-balance": args.brake_balance, "--max-decel": args.max_decel,
            "--static-load": args.static_load})
        if not args.out_dir:
            args._parser.error("--logs/--manifest need --out-dir")
        return fleet.run(args, "calibrate", args.out_dir, options={
            "fit_radius": args.radius, "fit_factor": args.radius_factor,
            "min_speed": args.min_speed, "prior_weight": args.prior_weight},
            overlays=args.overlay)
    fleet.single(args, required={"LOG": args.log, "--truth": args.truth})
    if args.max_decel is not None and not args.brake_balance:
        args._parser.error("--max-decel: only with --brake-balance")
    import yaml

    from ..calibrate import (
        LogQuality,
        apply_fit,
        check_trust,
        fit,
        open_loop_check,
        plot_fit,
        plot_open_loop,
        read_log_inputs,
        read_truth_csv,
        reading_lags,
        recommend_tuning,
        samples_from,
    )
    from ..config import DEFAULT_CONFIG, load_config, merge_tree, overlaid_tree, parse_config
    from ..config_update import check_target, update_config_file
    from ..extras import require
    from ..files import display, output_dir, refuse_same, write_text

    require("scipy", *(["matplotlib"] if args.plots else []),
            *(["ruamel.yaml"] if args.into else []), what="calibrate")
    inputs = [args.log, args.truth]
    for out in (args.output, args.into):
        if out:
            refuse_same(out, inputs)
    if args.into:
        check_target(args.into)  # before the work: a wrong target is one line at once
    base = args.config or args.into
    cfg = load_config(base or DEFAULT_CONFIG, args.overlay)
    tree, source = overlaid_tree(base, args.overlay)
    quality = LogQuality()
    t, omega, load = read_log_inputs(cfg, args.log, quality)
    truth = read_truth_csv(args.truth)
    s = samples_from(t, omega, load, truth, lag=reading_lags(cfg, omega))
    res = fit(s, cfg, fit_radius=args.radius, fit_factor=args.radius_factor,
              min_speed=args.min_speed,
              prior_weight=args.prior_weight)
    comment = (f"torque-observer calibrate {args.log} --truth {args.truth}"
               f"{' --radius' if args.radius else ''}"
               f"{' --radius-factor' if args.radius_factor else ''}"
               f"{' --no-tuning' if args.no_tuning else ''}"
               f"{' --brake-balance' if args.brake_balance else ''}"
               f"{f' --max-decel {args.max_decel:g}' if args.max_decel is not None else ''}"
               f"{' --static-load' if args.static_load else ''}"
               f" (config {' + '.join([str(base or DEFAULT_CONFIG), *args.overlay])})")
    tuning, n_diff = recommend_tuning(s, args.min_speed)
    balance = None
    if args.brake_balance:
        from ..calibrate_balance import fit_balance

        balance = fit_balance(s, cfg, truth, min_speed=args.min_speed, max_decel=args.max_decel)
    static = None
    if args.static_load:
        from ..calibrate_static import fit_static_load

        static = fit_static_load(s, cfg, truth)
    snippet = res.snippet(comment, None if args.no_tuning else tuning,
                          [*([] if balance is None else balance.snippet_lines()),
                           *([] if static is None else static.snippet_lines())])
    print(f"fit on {res.n_used} wheel samples: RMS mu residual {res.rms:.4f} "
          f"(front {res.rms_axle[0]:.4f}, rear {res.rms_axle[1]:.4f}), R^2 {res.r2:.4f} "
          f"(front {res.r2_axle[0]:.4f}, rear {res.r2_axle[1]:.4f}); the configured law: "
          f"RMS {res.prior_rms:.4f}, R^2 {res.prior_r2:.4f}", file=sys.stderr)
    if tuning is None:
        print(f"wheel-speed noise: not measurable ({n_diff} steady second differences); the "
              "snippet keeps the configured tuning", file=sys.stderr)
    else:
        print(f"wheel-speed noise {tuning.sigma:.4f} rad/s ({n_diff} steady second "
              f"differences): recommended theta {tuning.theta:g} 1/s, smoothing "
              f"{tuning.smoothing:g} s, smoothing_band {tuning.smoothing_band:g} N m (configured: "
              f"{cfg.observer.theta:g}, {cfg.observer.smoothing:g}, "
              f"{cfg.observer.smoothing_band:g})", file=sys.stderr)
    if balance is not None:
        print("\n".join(balance.summary()), file=sys.stderr)
    if static is not None:
        print("\n".join(static.summary()), file=sys.stderr)
    if balance is not None or static is not None:
        # the configuration's own checks, with their key paths (observer.brake_balance.*,
        # observer.static_load.*)
        parse_config(merge_tree(tree, yaml.safe_load(snippet)), f"{source} + the snippet")
    check_trust(res, quality)
    if args.output:
        write_text(args.output, snippet, inputs)
        print(f"-> {display(args.output)}", file=sys.stderr)
    elif not args.into:
        print(snippet, end="")
    if args.into:
        done = update_config_file(args.into, yaml.safe_load(snippet), inputs)
        print(f"-> {display(done.path)} (previous version: {display(done.backup)})",
              file=sys.stderr)
    if args.plots:
        d = output_dir(args.plots)
        plot_fit(res, cfg, d / "calibrate_fit.png",
                 f"tyre fit (seed Fig. 3): {Path(args.log).name}")
        check = open_loop_check(cfg, parse_config(apply_fit(tree, res), source), s, truth,
                                args.open_loop_until)
        for name, rms in check.rms.items():
            print(f"open loop, {name}: wheel-speed RMS error {rms:.3f} rad/s "
                  f"(t {check.t0:.2f}-{check.t1:.2f} s)", file=sys.stderr)
        plot_open_loop(s, check.runs, d / "calibrate_open_loop.png", check.truth_force, cfg,
                       f"open-loop model check (seed Figs. 6-7): known torques, measured "
                       f"loads, {Path(args.log).name}")
        print(f"-> {display(d / 'calibrate_fit.png')}, {display(d / 'calibrate_open_loop.png')}",
              file=sys.stderr)
    return 0
