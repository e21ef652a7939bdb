"""Building configurations and synthetic braking traffic for the daemon tests."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import can
import pytest
import yaml

from torque_observer.codec import InputEncoder
from torque_observer.config import DEFAULT_CONFIG, Config, parse_config
from torque_observer.merge import merge

_TREE = yaml.safe_load(DEFAULT_CONFIG.read_text())


def config(**can_overrides: Any) -> Config:
    """The default configuration with ``can:`` keys replaced (nested dicts merge)."""
    return parse_config(merge(_TREE, {"can": can_overrides}), str(DEFAULT_CONFIG))


def braking_frames(
    enc: InputEncoder, duration: float = 2.0, v0: float = 20.0, decel: float = 6.0,
    t0: float = 0.0, radius: float = 0.305,
) -> Iterator[can.Message]:
    """A plain synthetic stop: WheelLoads then WheelSpeeds every 10 ms, brake every 20 ms."""
    n = round(duration / 0.01)
    for k in range(n):
        t = t0 + k * 0.01
        v = max(0.5, v0 - decel * (t - t0))
        yield enc.wheel_loads([4200, 4200, 2800, 2800], t)
        yield enc.wheel_speeds([v / radius * (1 - 0.01 * math.sin(k))] * 4, t + 0.0002)
        if k % 2 == 0:
            yield enc.brake_status(True, 40.0, t + 0.0004)


#: Preconditions of a meaningful live run (as tests/daemon/test_udp_multicast.py's): the
#: injector thread's send lateness against its schedule (a virtual bus stamps a frame when it
#: is sent, so lateness is timestamp error) and the daemon's tick rate.
MAX_LATE_MEAN_MS = 5.0
MAX_LATE_P99_MS = 30.0
MIN_TICK_SHARE = 0.9  #: of observer.rate_hz over the scenario


def on_time(run, cfg, traffic, figures: str) -> None:
    """Fail with a precondition message, not an accuracy figure, when the machine was too
    loaded for the run to mean anything: the injector late, frames lost, or the daemon's
    ticks short of its rate."""
    s = run.injector
    problems = []
    if s is None or s.sent != len(traffic.messages):
        problems.append(f"injector sent {None if s is None else s.sent} of "
                        f"{len(traffic.messages)} frames")
    elif s.mean_error * 1e3 > MAX_LATE_MEAN_MS or s.p99_error * 1e3 > MAX_LATE_P99_MS:
        problems.append(f"injector late: mean {s.mean_error * 1e3:.1f} ms (<= "
                        f"{MAX_LATE_MEAN_MS}), p99 {s.p99_error * 1e3:.1f} ms (<= "
                        f"{MAX_LATE_P99_MS})")
    rate = len(run.ticks) / traffic.duration
    if rate < MIN_TICK_SHARE * cfg.observer.rate_hz:
        problems.append(f"daemon ticked {rate:.1f}/s (>= "
                        f"{MIN_TICK_SHARE * cfg.observer.rate_hz:g})")
    if problems:
        pytest.fail("precondition not met (machine too loaded; not an observer result): "
                    + "; ".join(problems) + f" [for information: {figures}]")
