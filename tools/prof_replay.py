#!/usr/bin/env python3
"""Replay one log N times, for a profiler (docs/daemon.md, "Replay speed").

Usage: ``.venv/bin/python tools/prof_replay.py LOG N`` (``config/simulated-car.yaml``, logging at
ERROR, the output to ``out/prof_replay/out.log``: the suffix of LOG). N = 0 imports the same and
loads the configuration (and so resolves the DBCs) without replaying: an instruction count
(``valgrind --tool=callgrind``) of N = 1 minus N = 0 is the replay's own.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

from torque_observer.codec import resolve
from torque_observer.config import load_config
from torque_observer.replay import replay_file

ROOT = Path(__file__).resolve().parent.parent


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    log, n = Path(argv[0]), int(argv[1])
    logging.basicConfig(level=logging.ERROR)
    cfg = load_config(ROOT / "config" / "simulated-car.yaml")
    out_dir = ROOT / "out" / "prof_replay"
    out_dir.mkdir(parents=True, exist_ok=True)
    if n == 0:
        resolve(cfg)  # what a replay does before its first frame: load and resolve the DBCs
    for _ in range(n):
        replay_file(cfg, log, out_dir / f"out{log.suffix}", show_progress=False)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
