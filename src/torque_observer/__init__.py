"""torque-observer: wheel torques, tyre forces and vehicle speed from wheel speeds and loads.

A high-gain unknown-input observer on the 4-wheel longitudinal model of "Evaluation of Torque
Observer in Automotive Context". Wheel order FL, FR, RL, RR; SI units throughout.

>>> from torque_observer import Observer, load_config
>>> obs = Observer(load_config("config/default.yaml"))          # doctest: +SKIP
>>> est = obs.update(t, omega, load)                            # doctest: +SKIP
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .config import Config, load_config
from .errors import ConfigError, TorqueObserverError

__version__ = "0.1.0"

if TYPE_CHECKING:
    from .observer import Estimate, Observer

__all__ = ["Config", "ConfigError", "Estimate", "Observer", "TorqueObserverError", "load_config"]


def __getattr__(name: str) -> Any:
    if name in ("Observer", "Estimate"):
        from . import observer

        return getattr(observer, name)
    raise AttributeError(name)
