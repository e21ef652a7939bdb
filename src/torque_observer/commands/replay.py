"""``torque-observer replay IN -o OUT [--config FILE] [--csv FILE]``: a log through the daemon."""

from __future__ import annotations

import argparse
import sys

from ..config import DEFAULT_CONFIG, load_config
from ..replay import replay_file


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", metavar="IN", help="any python-can log (.log, .asc, .blf, .csv, ...)")
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="estimate frames, format by suffix (.log, .blf, .asc, .csv, ...)")
    p.add_argument("--config", default=str(DEFAULT_CONFIG), help="YAML configuration")
    p.add_argument("--csv", metavar="FILE", help="also write the estimates as a table")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    cfg = load_config(args.config)
    res = replay_file(cfg, args.input, args.output, args.csv,
                      show_progress=False if args.no_progress else None)
    span = res.last - res.first if res.frames_in else 0.0
    print(f"{res.frames_in} frames in ({span:.2f} s), {res.samples} wheel-speed samples, "
          f"{res.ticks} ticks, {res.frames_out} frames out -> {args.output}", file=sys.stderr)
    return 0
