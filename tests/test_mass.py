"""An unannounced payload: the observer reads the car's mass from the wheel loads' sum
(docs/design.md s.7, "The mass from the loads"; docs/results.md "An unannounced payload").

Against the simulator's truth: the simulated car carries 300 kg more than the configured
1400 kg, most of it over the rear axle (docs/results/config/payload.yaml), the observer not
told. With the configured mass (the code before 2026-12-18) nominal braking's torques were
13-20 % of peak off and 75 % of the errors beyond 2 sigma.
"""

from __future__ import annotations

from functools import cache

import pytest

from scenario_runs import OVERLAYS, car, pct
from torque_observer.config import read_yaml
from torque_observer.evaluate import compute_metrics, run_scenario
from torque_observer.observer import Observer
from torque_observer.observer.core import MASS_STEP
from torque_observer.sim import load_scenario
from torque_observer.sim.vehicle import static_loads

PAYLOAD = read_yaml(OVERLAYS / "payload.yaml")


@cache
def payload_run(scenario: str, *overlays: str):
    return compute_metrics(run_scenario(scenario, car(*overlays), overrides=PAYLOAD))


def test_the_payload_overlay_is_the_heavier_car():
    """The overlay is what the test means: the truth's car 300 kg heavier than configured."""
    sc = load_scenario("nominal-braking", PAYLOAD)
    assert sc.vehicle.chassis.mass == pytest.approx(car().vehicle.mass + 300.0)


def test_the_mass_is_read_from_the_loads_sum():
    """Fed the simulated car's static wheel loads (their sum is M g on a level road), the
    observer's mass is the truth's within the step it takes it in; ``reset`` forgets it."""
    cfg = car("calibrated", "tuning")
    sc = load_scenario("nominal-braking", PAYLOAD)
    front, rear = static_loads(sc.vehicle)
    obs = Observer(cfg)
    for i in range(200):
        obs.update(0.01 * i, (80.0,) * 4, (front, front, rear, rear))
    assert obs.params.vehicle.mass == pytest.approx(sc.vehicle.chassis.mass, rel=MASS_STEP)
    obs.reset()
    assert obs.params.vehicle.mass == cfg.vehicle.mass


def test_without_mass_from_loads_the_configured_mass_holds():
    """``vehicle.mass_from_loads: 0``: the loads' sum is not read."""
    cfg = car("calibrated", "tuning", "mass-configured")
    sc = load_scenario("nominal-braking", PAYLOAD)
    front, rear = static_loads(sc.vehicle)
    obs = Observer(cfg)
    for i in range(200):
        obs.update(0.01 * i, (80.0,) * 4, (front, front, rear, rear))
    assert obs.params.vehicle.mass == cfg.vehicle.mass


def test_an_unannounced_payload_keeps_the_torques_and_an_honest_sigma():
    """Nominal braking with the payload: every wheel within 5 % of its peak (configured mass:
    13.4-20.2 %) and sigma honest (<= 5 % beyond 2 sigma, RMS sigma within 3x of the error)."""
    m = payload_run("nominal-braking", "calibrated", "tuning")
    assert max(pct(m)) <= 5.0, pct(m)
    assert max(m.beyond_2sigma) <= 5.0, m.beyond_2sigma
    assert all(1.0 / 3.0 <= r <= 3.0 for r in m.sigma_ratio), m.sigma_ratio
