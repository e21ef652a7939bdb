"""``calibrate --static-load`` measures the simulated car's level-road load share and load
transfer ratio from its brake-release run: against the simulator's own front weight, CG height
and wheelbase, not the observer's output."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest
import yaml

from torque_observer.calibrate_static import (
    GRADE_SHARE,
    GRADE_TRANSFER,
    SHARE_FLOOR,
    TRANSFER_FLOOR,
    fit_static_load,
)
from torque_observer.cli import main
from torque_observer.config import DEFAULT_CONFIG, load_config
from torque_observer.errors import CalibrationError
from torque_observer.inject import generate, write_log, write_truth_csv
from torque_observer.sim import load_scenario

from .test_calibrate_balance import _samples


def _write(d: Path, scenario: str, overrides: dict[str, Any] | None = None
           ) -> tuple[Path, Path, float, float]:
    """``(log, truth CSV, the car's front weight share, its CG height over wheelbase)``."""
    sc = load_scenario(scenario, overrides)
    traffic = generate(sc)
    write_log(traffic, d / f"{scenario}.log")
    write_truth_csv(traffic, d / f"{scenario}.csv")
    ch = sc.vehicle.chassis
    ratio = ch.cg_height / ch.wheelbase
    return d / f"{scenario}.log", d / f"{scenario}.csv", ch.front_weight, ratio


@pytest.fixture(scope="module")
def release(tmp_path_factory) -> tuple[Path, Path, float, float]:
    return _write(tmp_path_factory.mktemp("static"), "brake-release")


def test_the_share_and_the_ratio_are_the_simulators_within_their_sigma(release):
    log, csv, front, ratio = release
    assert (front, ratio) == pytest.approx((0.60, 0.55 / 2.6))  # docs/results.md compares
    cfg, s, truth = _samples(log, csv)
    res = fit_static_load(s, cfg, truth)
    # the loads carry 20 N of noise per sensor and the pitch mode's rebound after each release:
    # the corrected share averages to the car's front weight well inside the stated floor
    assert abs(res.front_share - front) <= 0.001
    assert abs(res.front_share - front) <= res.sigma
    assert res.sigma >= SHARE_FLOOR
    assert abs(res.transfer - ratio) <= 0.02 * ratio
    assert abs(res.transfer - ratio) <= res.transfer_sigma
    assert res.transfer_sigma >= TRANSFER_FLOOR * res.transfer
    assert res.n_quiet >= 100 and res.n_force >= 100
    # the run brakes and accelerates: the force spans both signs
    assert res.force[0] < -3.0 and res.force[1] > 1.0
    # the pitch mode explains the rebound the quasi-static relation leaves
    assert res.residual < 0.5 * res.quasi_static_residual


@pytest.mark.parametrize("scenario", ["uphill-stop", "downhill-stop"])
def test_a_graded_run_is_refused_with_the_grade_the_torques_measured(tmp_path, capsys,
                                                                    scenario):
    """The 8 % stops read the share confidently wrong (``h/L sin(grade)``, eight times its
    sigma): the known torques' force balance sees the grade, and the run is refused."""
    log, csv, front, ratio = _write(tmp_path, scenario)
    ((_, grade),) = load_scenario(scenario).vehicle.grade
    cfg, s, truth = _samples(log, csv)
    with pytest.raises(CalibrationError, match="the road is not level"):
        fit_static_load(s, cfg, truth)
    r = fit_static_load(s, cfg, truth, check_level=False)
    # unchecked, the share is off by the grade's load transfer, far beyond its stated sigma
    assert abs(r.front_share - front) > 5 * r.sigma
    assert (r.front_share - front) * grade < 0.0  # uphill the rear carries more
    # the force balance reads the simulator's grade, everywhere on the fit ...
    assert abs(r.grade - grade) <= 0.002
    assert grade - 0.003 <= r.grade_range[0] <= r.grade_range[1] <= grade + 0.003
    # ... and the bias it predicts is the share's actual error (h/L is not moved)
    assert abs(r.grade_share - (r.front_share - front)) <= 0.0005
    assert abs(r.grade_transfer) <= GRADE_TRANSFER * ratio
    assert abs(r.transfer - ratio) <= r.transfer_sigma
    rc = main(["calibrate", str(log), "--truth", str(csv), "--static-load"])
    out, err = capsys.readouterr()
    assert rc == 1
    assert out == ""  # no snippet, no number
    assert f"static load: the road is not level: the known torques' force balance reads a " \
           f"grade of {100 * r.grade:+.2f} %" in err
    assert err.count("\n") == 1  # one line


def _level_check(log: Path, csv: Path, front: float, ratio: float) -> None:
    cfg, s, truth = _samples(log, csv)
    res = fit_static_load(s, cfg, truth)  # not refused
    assert res.level_error() is None
    # the force balance reads a level road: within 0.15 % of grade, under a third of the
    # share's threshold (the level stops read -0.04 to -0.14 %, docs/results.md)
    assert abs(res.grade) <= 0.0015
    assert abs(res.grade_share) <= 0.3 * GRADE_SHARE
    assert res.n_grade >= 100
    # the share and ratio are as before the check (docs/results.md, c15_static_load.py)
    assert abs(res.front_share - front) <= 0.0015
    assert abs(res.front_share - front) <= res.sigma
    assert abs(res.transfer - ratio) <= 0.02 * ratio


def test_the_level_release_passes_the_level_check(release):
    _level_check(*release)


@pytest.mark.parametrize(("scenario", "overrides"), [
    ("brake-release", {"seed": 7}), ("brake-release", {"seed": 21}),
    ("nominal-braking", None), ("low-speed-stop", None), ("full-acceleration", None),
    ("uphill-stop", {"grade": 0.0}), ("downhill-stop", {"grade": 0.0}),
], ids=["release-7", "release-21", "nominal", "low-speed", "acceleration", "uphill-flat",
        "downhill-flat"])
def test_the_level_runs_pass_the_level_check(tmp_path, scenario, overrides):
    _level_check(*_write(tmp_path, scenario, overrides))


def test_a_rise_away_from_the_quiet_samples_passes_and_one_under_them_is_refused(tmp_path):
    """The wet mixed drive's 3 % rise lies under its traction and coast, not under the samples
    that give the share (their grade 0.3 %): it moves the share by 0.0006 and passes; the same
    release on a 1 % downhill moves it by +0.002 and is refused."""
    log, csv, front, _ = _write(tmp_path, "wet-mixed-drive")
    cfg, s, truth = _samples(log, csv)
    r = fit_static_load(s, cfg, truth)
    assert r.grade_range[1] >= 0.025  # it saw the rise
    assert abs(r.grade_share) <= GRADE_SHARE
    assert abs(r.grade_share - (r.front_share - front)) <= 0.0003
    log, csv, front, _ = _write(tmp_path, "brake-release", {"grade": -0.01})
    cfg, s, truth = _samples(log, csv)
    with pytest.raises(CalibrationError, match="the road is not level"):
        fit_static_load(s, cfg, truth)
    r = fit_static_load(s, cfg, truth, check_level=False)
    assert abs(r.grade + 0.01) <= 0.001
    assert r.grade_share > GRADE_SHARE
    assert abs(r.grade_share - (r.front_share - front)) <= 0.0005


@pytest.mark.parametrize("mass", [1330.0, 1470.0])
def test_a_wrong_configured_mass_moves_neither_the_grade_nor_the_verdict(release, tmp_path,
                                                                         mass):
    """A configured mass 5 % off reads ``e dvx/dt`` of phantom grade (0.25 m/s^2 in the stops'
    braking, where the grade under the standing car is read): the force balance fits ``e`` and
    takes it out, so the level run still passes and the uphill stop reads its 8 %."""
    log, csv, _, _ = release
    cfg, s, truth = _samples(log, csv)
    wrong = dataclasses.replace(cfg, vehicle=dataclasses.replace(cfg.vehicle, mass=mass))
    true_e = cfg.vehicle.mass / mass - 1.0  # the car's mass over the configured, less 1
    r = fit_static_load(s, wrong, truth)  # not refused
    assert abs(r.grade_scale - true_e) <= 0.005
    assert abs(r.grade) <= 0.0015
    log, csv, _, _ = _write(tmp_path, "uphill-stop")
    cfg, s, truth = _samples(log, csv)
    with pytest.raises(CalibrationError, match="the road is not level"):
        fit_static_load(s, wrong, truth)
    r = fit_static_load(s, wrong, truth, check_level=False)
    assert abs(r.grade_scale - true_e) <= 0.005
    assert abs(r.grade - 0.08) <= 0.002


def test_a_run_too_slow_to_read_the_grade_on_is_refused(tmp_path):
    """Below 2 m/s the force balance reads nothing: the level cannot be checked, so the run is
    refused though it has its quiet samples and its braking."""
    log, csv, _, _ = _write(tmp_path, "low-speed-stop", {
        "initial_speed": 1.9, "duration": 3.0,
        "driver": {"type": "deceleration", "target": 3.0, "start": 1.0, "ramp": 0.1}})
    cfg, s, truth = _samples(log, csv)
    with pytest.raises(CalibrationError, match="only 0 samples to check the road's level on"):
        fit_static_load(s, cfg, truth)
    r = fit_static_load(s, cfg, truth, check_level=False)
    assert r.n_quiet >= 40 and r.n_force >= 40  # what the other refusals need is there


def test_cli_writes_the_static_load_into_the_snippet_and_the_config_reads_it(
        release, tmp_path, capsys):
    log, csv, front, ratio = release
    out = tmp_path / "calibrated.yaml"
    rc = main(["calibrate", str(log), "--truth", str(csv), "--static-load", "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 0, err
    snippet = yaml.safe_load(out.read_text(encoding="utf-8"))
    sl = snippet["observer"]["static_load"]
    assert set(sl) == {"front_share", "sigma", "transfer", "transfer_sigma"}
    assert abs(sl["front_share"] - front) <= sl["sigma"]
    assert abs(sl["transfer"] - ratio) <= sl["transfer_sigma"]
    assert "theta" in snippet["observer"]  # the tuning keeps its place beside it
    assert "static load on " in err and "load transfer on " in err
    # the snippet merges into the car's configuration as every overlay does, every key intact
    got = load_config(DEFAULT_CONFIG, [out]).observer.static_load
    assert got is not None
    assert (got.front_share, got.sigma, got.transfer, got.transfer_sigma) == (
        sl["front_share"], sl["sigma"], sl["transfer"], sl["transfer_sigma"])


@pytest.mark.parametrize(("driver", "duration", "match", "message"), [
    # braked lightly from the start to the end: no quiet sample
    ({"pedal": [[0, 60], [5, 60]], "throttle": [[0, 0], [5, 0]]}, 5.0,
     "samples not accelerating", "static load: only 0 samples not accelerating (need 40"),
    # coasting only: the share is there, the load transfer is not
    ({"pedal": [[0, 0], [9, 0]], "throttle": [[0, 0], [9, 0]]}, 9.0,
     "of tyre force", "static load: only 0 samples beyond 1 m/s^2 of tyre force"),
], ids=["always-braking", "coasting-only"])
def test_a_run_without_the_needed_samples_is_refused(tmp_path, capsys, driver, duration, match,
                                                     message):
    log, csv, _, _ = _write(tmp_path, "brake-release", {"duration": duration, "driver": driver})
    cfg, s, truth = _samples(log, csv)
    with pytest.raises(CalibrationError, match=match):
        fit_static_load(s, cfg, truth)
    rc = main(["calibrate", str(log), "--truth", str(csv), "--static-load"])
    out, err = capsys.readouterr()
    assert rc == 1
    assert out == ""  # no snippet, no number
    assert message in err


def test_fleet_calibration_refuses_the_static_load(release, tmp_path, capsys):
    log, _, _, _ = release
    with pytest.raises(SystemExit) as exc:
        main(["calibrate", "--logs", str(log), "--out-dir", str(tmp_path / "fleet"),
              "--static-load"])
    assert exc.value.code == 2
    assert "--static-load" in capsys.readouterr().err


def test_into_merges_the_static_load_into_a_users_file(release, tmp_path, capsys):
    pytest.importorskip("ruamel.yaml")
    log, csv, front, ratio = release
    mine = tmp_path / "my-car.yaml"
    mine.write_text("# my car\n" + DEFAULT_CONFIG.read_text(encoding="utf-8"), encoding="utf-8")
    rc = main(["calibrate", str(log), "--truth", str(csv), "--static-load", "--into", str(mine)])
    assert rc == 0, capsys.readouterr().err
    assert mine.read_text(encoding="utf-8").startswith("# my car\n")
    got = load_config(mine).observer.static_load
    assert got is not None
    assert abs(got.front_share - front) <= got.sigma
    assert abs(got.transfer - ratio) <= got.transfer_sigma


def test_the_committed_calibrated_static_load_is_the_simulators():
    """docs/results/config/static-load-calibrated.yaml (written by reproduce.sh step 1, the
    command of docs/results.md "The level load share, calibrated") against the default car's
    front weight, CG height and wheelbase."""
    from torque_observer.sim.params import ChassisParams

    repo = Path(__file__).resolve().parents[2]
    over = repo / "docs" / "results" / "config" / "static-load-calibrated.yaml"
    sl = load_config(repo / "config" / "simulated-car.yaml", [over]).observer.static_load
    assert sl is not None
    ch = ChassisParams()
    assert abs(sl.front_share - ch.front_weight) <= sl.sigma
    assert abs(sl.transfer - ch.cg_height / ch.wheelbase) <= sl.transfer_sigma
