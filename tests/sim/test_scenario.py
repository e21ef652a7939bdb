"""Scenario files: every shipped one loads; errors name their key paths, all in one pass."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from torque_observer.errors import ScenarioError
from torque_observer.sim import SCENARIO_DIR, list_scenarios, load_scenario, parse_scenario

REQUIRED = {"nominal-braking", "worn-front-tires", "full-acceleration", "brake-release",
            "low-speed-stop", "wet-road", "icy-road"}


def test_all_required_scenarios_listed_with_descriptions() -> None:
    listed = dict(list_scenarios())
    assert set(listed) >= REQUIRED
    for name, desc in listed.items():
        assert desc and "\n" not in desc, name


@pytest.mark.parametrize("path", sorted(SCENARIO_DIR.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_scenario_file_validates(path: Path) -> None:
    sc = load_scenario(path)
    assert sc.name == path.stem
    assert sc.duration > 0
    assert load_scenario(path.stem) == sc


def test_worn_front_tires_only_in_the_truth() -> None:
    sc = load_scenario("worn-front-tires")
    assert sc.vehicle.friction_scale == (0.7, 1.0)
    assert load_scenario("nominal-braking").vehicle.friction_scale == (1.0, 1.0)


def test_errors_carry_key_paths_all_at_once() -> None:
    data = yaml.safe_load((SCENARIO_DIR / "nominal-braking.yaml").read_text())
    data["duration"] = -1
    data["chassis"] = {"mass": "heavy", "wheelbase": 0, "colour": "red"}
    data["driver"]["target"] = 99
    data["sensors"]["wheel_speed"]["teeth"] = 0
    data["sensors"]["frames"]["cycle_times"] = {"WheelSpeeds": -1}
    data["surface"] = "lava"
    data["friction_scale"] = {"front": 0}
    data["radius_scale"] = {"rear": 1.5, "middle": 1.0}
    data["seed"] = -3
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(data, source="bad.yaml")
    paths = {p for p, _ in exc.value.errors}
    assert paths >= {
        "duration", "chassis.mass", "chassis.wheelbase", "chassis.colour", "driver.target",
        "sensors.wheel_speed.teeth", "sensors.frames.cycle_times.WheelSpeeds", "surface",
        "friction_scale.front", "seed", "radius_scale.rear", "radius_scale.middle",
    }
    text = str(exc.value)
    assert text.startswith("bad.yaml: ") and "\n" not in text
    assert "chassis.colour: unknown key" in text
    assert "chassis.mass: must be a number" in text


def test_script_profile_errors() -> None:
    data = {"description": "x", "duration": 1.0, "driver": {
        "type": "script", "pedal": [[0, 0], [2, 10], [1, 5], "x"], "throttle": [[0, 2]]}}
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(data)
    paths = {p for p, _ in exc.value.errors}
    assert {"driver.pedal[2]", "driver.pedal[3]", "driver.throttle[0]"} <= paths


def test_missing_required_keys() -> None:
    with pytest.raises(ScenarioError) as exc:
        parse_scenario({"duration": 1.0})
    paths = {p for p, _ in exc.value.errors}
    assert {"description", "driver"} <= paths


def test_unknown_scenario_names_the_known_ones() -> None:
    with pytest.raises(ScenarioError, match="nominal-braking"):
        load_scenario("no-such-scenario")


def test_overrides_merge_and_validate() -> None:
    sc = load_scenario("nominal-braking", {"sensors": {"wheel_speed": {"noise": 0.05}},
                                           "seed": 11})
    assert sc.seed == 11
    assert sc.sensors.wheel_speed.noise == 0.05
    assert sc.sensors.wheel_speed.teeth == 48  # the rest of the block stays
    with pytest.raises(ScenarioError, match=r"sensors\.load\.noise"):
        load_scenario("nominal-braking", {"sensors": {"load": {"noise": -1}}})


def test_magic_formula_overrides_the_surface_preset() -> None:
    from torque_observer.sim.tyre import SURFACES

    sc = load_scenario("nominal-braking", {"magic_formula": {"p_k2": 0.0, "p_k3": 0.0,
                                                             "p_d2": 0.0}})
    mf = sc.vehicle.magic_formula
    assert mf is not None and mf.b == SURFACES["dry_asphalt"].b
    # no load sensitivity left: the force per unit load is the same at any load
    assert mf.force(0.05, 2000.0) / 2000.0 == pytest.approx(mf.force(0.05, 6000.0) / 6000.0)
    assert load_scenario("nominal-braking").vehicle.magic_formula is None
    with pytest.raises(ScenarioError) as exc:
        load_scenario("nominal-braking", {"magic_formula": {"e": 1.5, "b": -1, "x": 1}})
    paths = {p for p, _ in exc.value.errors}
    assert {"magic_formula.e", "magic_formula.b", "magic_formula.x"} <= paths


def test_vehicle_overrides_of_every_section() -> None:
    sc = load_scenario("nominal-braking", {
        "chassis": {"mass": 1500.0}, "tyre": {"wheel_inertia": [1.1, 1.1, 1.0, 1.0]},
        "brakes": {"lag": 0.06},
        "powertrain": {"drivetrain": "rwd", "gears": [3.5, 2.1, 1.4, 1.0, 0.8],
                       "torque_curve": [[1000, 100], [6000, 200], [7000, 0]]}})
    v = sc.vehicle
    assert v.chassis.mass == 1500.0
    assert v.tyre.wheel_inertia == (1.1, 1.1, 1.0, 1.0)
    assert v.brakes.lag == 0.06
    assert v.powertrain.drivetrain == "rwd"
    assert v.powertrain.gears == (3.5, 2.1, 1.4, 1.0, 0.8)
    assert v.powertrain.torque_curve[1] == (6000.0, 200.0)
    with pytest.raises(ScenarioError) as exc:
        load_scenario("nominal-braking", {"powertrain": {"gears": [], "torque_curve": [[1, 2]],
                                                         "drivetrain": "4x4"}})
    paths = {p for p, _ in exc.value.errors}
    assert {"powertrain.gears", "powertrain.torque_curve", "powertrain.drivetrain"} <= paths
