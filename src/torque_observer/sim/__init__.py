"""The independent reference vehicle simulator (the project's stand-in for the seed's Callas).

``load_scenario(name_or_path)`` reads ``config/scenarios/NAME.yaml``; ``list_scenarios()`` lists
them as ``(name, description)``; :func:`torque_observer.inject.generate` runs one and encodes its
CAN traffic. See ``docs/simulator.md``.
"""

from __future__ import annotations

from .scenario import SCENARIO_DIR, Scenario, list_scenarios, load_scenario, parse_scenario
from .vehicle import SimResult, simulate

__all__ = [
    "SCENARIO_DIR",
    "Scenario",
    "SimResult",
    "list_scenarios",
    "load_scenario",
    "parse_scenario",
    "simulate",
]
