"""What the aiding, brake-balance and static-load tests share: scenario runs of the simulated
car with the overlays docs/results.md uses (docs/results/config/), through the replay path,
cached per call, and the errors a configuration tree raises."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import pytest

from torque_observer.config import Config, parse_config, read_yaml
from torque_observer.errors import ConfigError
from torque_observer.evaluate import compute_metrics, run_scenario
from torque_observer.merge import merge

REPO = Path(__file__).resolve().parents[1]
CAR = REPO / "config" / "simulated-car.yaml"
OVERLAYS = REPO / "docs" / "results" / "config"


@cache
def car(*overlays: str) -> Config:
    """The simulated car's configuration with the named overlays merged onto it, in order."""
    tree = read_yaml(CAR)
    for name in overlays:
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    return parse_config(tree, str(CAR))


@cache
def run(scenario: str, *overlays: str, level: bool = False):
    """The scenario's run and its metrics with the named overlays merged onto the car;
    ``level``: the scenario on a level road (its seed, speed, driver and sensors unchanged)."""
    r = run_scenario(scenario, car(*overlays), overrides={"grade": 0.0} if level else None)
    return r, compute_metrics(r)


def pct(m) -> list[float]:
    """Each wheel's torque MAE, % of its peak."""
    return [w.torque_pct for w in m.wheels]


def config_errors(tree) -> list[str]:
    """The errors ``parse_config`` raises for ``tree``, as ``key.path: message`` lines."""
    with pytest.raises(ConfigError) as err:
        parse_config(tree, "test")
    return [f"{k}: {m}" for k, m in err.value.errors]
