"""``torque-observer demo [--scenario NAME] [--speed X]``: see the observer work, no CAN needed."""

from __future__ import annotations

import argparse

from ..config import DEFAULT_CONFIG


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", default="nominal-braking", help="simulator scenario")
    p.add_argument("--speed", type=float, default=1.0, help="time-lapse factor (1 = real time)")
    p.add_argument("--config", default=str(DEFAULT_CONFIG), help="YAML configuration")


def run(args: argparse.Namespace) -> int:
    from ..demo import run_demo

    return run_demo(args)
