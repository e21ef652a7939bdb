"""``torque-observer run [-i INTERFACE] [-c CHANNEL] [--config FILE]``: the daemon.

Exit status: 0 after SIGTERM/SIGINT, 1 on a configuration error (with its key path) or when the
CAN device cannot be opened or disappears (systemd's ``Restart=on-failure`` then restarts it).
"""

from __future__ import annotations

import argparse
import logging
import time

from ..codec import resolve
from ..config import DEFAULT_CONFIG, load_config
from ..runtime import Core, Runtime, install_signal_handlers, open_bus, restore_signal_handlers
from ..sdnotify import Notifier

log = logging.getLogger(__name__)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("-i", "--interface", help="python-can interface (default: can.interface)")
    p.add_argument("-c", "--channel", help="CAN channel, e.g. can0, vcan0 (default: can.channel)")
    p.add_argument("--config", default=str(DEFAULT_CONFIG), help="YAML configuration")
    p.add_argument("--duration", type=float, default=None, help=argparse.SUPPRESS)


def run(args: argparse.Namespace) -> int:
    cfg = load_config(args.config)
    mapping = resolve(cfg)
    interface = args.interface or cfg.can.interface
    channel = args.channel or cfg.can.channel
    bus = open_bus(interface, channel, mapping, cfg.can.receive_filters)
    notifier = Notifier()
    runtime = Runtime(Core(cfg, mapping), bus, channel=channel, notifier=notifier,
                      send=cfg.can.send)
    previous = install_signal_handlers(runtime.stop)
    try:
        runtime.run(args.duration)
        log.info("stopping: %s", runtime.core.status_line(time.monotonic(), runtime.overruns))
        return 0
    finally:
        notifier.stopping()
        restore_signal_handlers(previous)
        bus.shutdown()
        notifier.close()
