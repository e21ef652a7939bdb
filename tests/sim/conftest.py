"""Shared, cached simulator runs: each scenario is generated once per test session."""

from __future__ import annotations

from functools import cache

import pytest

from torque_observer.inject import Traffic, generate
from torque_observer.sim import load_scenario


@cache
def traffic_of(name: str, seed: int | None = None) -> Traffic:
    return generate(load_scenario(name), seed=seed)


@pytest.fixture(scope="session")
def nominal() -> Traffic:
    return traffic_of("nominal-braking")
