"""Configuration: one pass, every error with its key path; check-config CLI."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from torque_observer.cli import main
from torque_observer.config import DEFAULT_CONFIG, load_config, parse_config
from torque_observer.errors import ConfigError
from torque_observer.model import SURFACES, Burckhardt


def default_tree() -> dict:
    return yaml.safe_load(DEFAULT_CONFIG.read_text())


def errors_of(tree) -> dict[str, str]:
    with pytest.raises(ConfigError) as info:
        parse_config(tree, "test.yaml")
    return dict(info.value.errors)


def test_default_config_describes_a_passenger_car():
    cfg = load_config(DEFAULT_CONFIG)
    v = cfg.vehicle
    assert 1100 <= v.mass <= 1500 and 0.30 <= v.free_radius <= 0.35
    assert all(1.0 <= i <= 1.7 for i in v.wheel_inertia)
    assert 150e3 <= v.vertical_stiffness <= 220e3
    assert cfg.tire.front == SURFACES["dry_asphalt"] and cfg.observer.theta == 100.0
    assert v.driven == (True, True, False, False)


def test_every_error_is_reported_with_its_key_path_in_one_pass():
    tree = default_tree()
    tree["vehicle"]["mass"] = -3
    tree["vehicle"]["drivetrain"] = "4wd"
    tree["vehicle"]["wheel_inertia"] = [1.2, 1.2, 1.2]
    tree["tire"] = {"surface": "gravel"}
    tree["observer"]["theta"] = "fast"
    tree["observer"]["thetaa"] = 5
    tree["extra"] = 1
    errs = errors_of(tree)
    assert "must be > 0" in errs["vehicle.mass"]
    assert "awd, fwd, rwd" in errs["vehicle.drivetrain"]
    assert "four" in errs["vehicle.wheel_inertia"]
    assert "dry_asphalt" in errs["tire.surface"]
    assert "number" in errs["observer.theta"]
    assert errs["observer.thetaa"] == "unknown key"
    assert errs["extra"] == "unknown key"
    assert len(errs) == 7


def test_missing_sections_and_keys_are_named():
    errs = errors_of({"vehicle": {"mass": 1000}})
    assert errs["vehicle.free_radius"] == "is required"
    assert errs["vehicle.drivetrain"] == "is required"
    assert "is required" in errs["tire"]


def test_per_wheel_inertia_and_per_axle_tyres():
    tree = default_tree()
    tree["vehicle"]["wheel_inertia"] = [1.1, 1.2, 1.3, 1.4]
    tree["tire"] = {"front": {"c1": 1.0, "c2": 20.0, "c3": 0.5}, "rear": {"surface": "snow"}}
    cfg = parse_config(tree)
    assert cfg.vehicle.wheel_inertia == (1.1, 1.2, 1.3, 1.4)
    assert cfg.tire.per_wheel == (Burckhardt(1.0, 20.0, 0.5),) * 2 + (SURFACES["snow"],) * 2


def test_tyre_law_conflicts_are_errors():
    tree = default_tree()
    tree["tire"] = {"surface": "snow", "c1": 1.0}
    assert "not both" in errors_of(tree)["tire.c1"]
    tree["tire"] = {"front": {"surface": "snow"}, "rear": {"c1": 1.0, "c2": 20.0}}
    assert errors_of(tree)["tire.rear.c3"] == "is required"
    tree["tire"] = {"front": {"surface": "snow"}}
    assert "is required" in errors_of(tree)["tire.rear"]


def test_nan_and_bool_are_not_numbers():
    tree = default_tree()
    tree["vehicle"]["mass"] = float("nan")
    tree["vehicle"]["free_radius"] = True
    errs = errors_of(tree)
    assert "finite" in errs["vehicle.mass"] and "number" in errs["vehicle.free_radius"]


def test_check_config_cli(tmp_path: Path, capsys):
    assert main(["check-config", str(DEFAULT_CONFIG)]) == 0
    out = capsys.readouterr().out
    assert "theta: 100.0" in out and "drivetrain: fwd" in out
    bad = tmp_path / "bad.yaml"
    tree = default_tree()
    tree["observer"]["rate_hz"] = 0
    tree["vehicle"]["foo"] = 1
    bad.write_text(yaml.safe_dump(tree))
    assert main(["check-config", str(bad)]) == 1
    err = capsys.readouterr().err
    assert "observer.rate_hz: must be >= 1" in err and "vehicle.foo: unknown key" in err
    assert main(["check-config", str(tmp_path / "missing.yaml")]) == 1
    assert "cannot read" in capsys.readouterr().err
    (tmp_path / "broken.yaml").write_text("vehicle: [\n")
    assert main(["check-config", str(tmp_path / "broken.yaml")]) == 1
    assert "not valid YAML" in capsys.readouterr().err


def test_every_shipped_configuration_loads():
    from torque_observer.config import load_config

    files = sorted(DEFAULT_CONFIG.parent.glob("*.yaml"))
    assert len(files) >= 2
    for f in files:
        cfg = load_config(f)
        o = cfg.observer
        assert o.speed_feedback <= min(o.theta / 5, 0.2 * o.rate_hz)


def test_the_simulated_car_is_the_default_car_with_the_calibration_and_tuning():
    sim = load_config(DEFAULT_CONFIG.parent / "simulated-car.yaml")
    base = load_config(DEFAULT_CONFIG)
    root = DEFAULT_CONFIG.parents[1] / "docs" / "results" / "config"
    cal = yaml.safe_load((root / "calibrated.yaml").read_text())
    tun = yaml.safe_load((root / "tuning.yaml").read_text())
    assert sim.tire.front == Burckhardt(**cal["tire"]["front"])
    assert sim.tire.rear == Burckhardt(**cal["tire"]["rear"])
    assert sim.vehicle.rolling_radius_factor == cal["vehicle"]["rolling_radius_factor"]
    assert sim.observer.theta == tun["observer"]["theta"]
    assert sim.observer.low_speed == tun["observer"]["low_speed"]
    assert sim.observer.smoothing == tun["observer"]["smoothing"] > 0
    assert sim.observer.smoothing_band == tun["observer"]["smoothing_band"]
    assert sim.vehicle.mass == base.vehicle.mass and sim.can == base.can


def test_the_flat_prior_is_a_probability_named_by_its_key():
    """``observer.flat_prior`` (the start's split, :func:`.observer.aided.flat_posterior`):
    the filter's default when not given, taken when given, refused outside (0, 1) with its key
    path."""
    from torque_observer.observer.params import AidParams

    assert load_config(DEFAULT_CONFIG).observer_params().aid.flat_prior == AidParams().flat_prior
    tree = default_tree()
    tree["observer"]["flat_prior"] = 0.95
    assert parse_config(tree, "test.yaml").observer_params().aid.flat_prior == 0.95
    for bad, says in ((1.0, "must be < 1"), (0, "must be > 0"), ("high", "number")):
        tree["observer"]["flat_prior"] = bad
        errs = errors_of(tree)
        assert list(errs) == ["observer.flat_prior"] and says in errs["observer.flat_prior"]
