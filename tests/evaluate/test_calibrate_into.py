"""``calibrate --into CONFIG``: the fit and the recommended tuning written into a user's file.

It must never destroy or lose the user's file: the result loads back with the fitted values and
passes ``check-config``, the user's comments and other keys stay, the previous file is kept as
``CONFIG.bak``; a target that is missing, not a file, or not a valid configuration is refused
in one line with exit 1 before anything is written.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest
import yaml

from torque_observer.cli import main
from torque_observer.config import DEFAULT_CONFIG, load_config
from torque_observer.config_update import BACKUP_SUFFIX, update_config_file
from torque_observer.inject import generate, write_log, write_truth_csv
from torque_observer.sim import load_scenario

#: a user's own lines, added to a copy of the default configuration
USER_COMMENT = "# my car: the winter set, measured on 2026-12-01"


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> tuple[Path, Path]:
    """``(log, truth CSV)`` of one brake-release run."""
    d = tmp_path_factory.mktemp("into")
    traffic = generate(load_scenario("brake-release"))
    write_log(traffic, d / "run.log")
    write_truth_csv(traffic, d / "run.csv")
    return d / "run.log", d / "run.csv"


def _user_config(tmp_path: Path) -> Path:
    """The default configuration with a comment and a changed key of the user's."""
    text = DEFAULT_CONFIG.read_text(encoding="utf-8")
    text = text.replace("  mu_max: 1.2 ", "  mu_max: 1.1 ")
    text = text.replace("\nobserver:\n", f"\n{USER_COMMENT}\nobserver:\n")
    p = tmp_path / "car.yaml"
    p.write_text(text, encoding="utf-8")
    return p


def _calibrate(capsys, *args: str) -> tuple[int, str, list[str]]:
    rc = main(["calibrate", *args])
    out, err = capsys.readouterr()
    return rc, out, err.strip().splitlines()


def test_into_writes_the_fit_and_the_tuning_and_keeps_the_rest(run, tmp_path, capsys):
    log, truth = run
    car = _user_config(tmp_path)
    before = car.read_bytes()
    snip = tmp_path / "snippet.yaml"
    rc, out, err = _calibrate(capsys, str(log), "--truth", str(truth), "--radius-factor",
                              "-o", str(snip), "--into", str(car))
    assert rc == 0, err
    assert out == ""
    fitted = yaml.safe_load(snip.read_text(encoding="utf-8"))
    cfg = load_config(car)
    law = fitted["tire"]["front"]
    assert (cfg.tire.front.c1, cfg.tire.front.c2, cfg.tire.front.c3) == (
        law["c1"], law["c2"], law["c3"])
    assert cfg.tire.surface is None and not cfg.tire.uncalibrated
    assert cfg.vehicle.rolling_radius_factor == fitted["vehicle"]["rolling_radius_factor"]
    assert cfg.observer.theta == fitted["observer"]["theta"]
    assert cfg.observer.smoothing_band == fitted["observer"]["smoothing_band"]
    # the user's own: the changed key, the comment, the other comments
    assert cfg.plausibility.mu_max == 1.1
    text = car.read_text(encoding="utf-8")
    assert USER_COMMENT in text
    assert "# N m, the smoothed torque stays within this of the observer's own" in text
    assert "acceleration: null" in text
    backup = car.with_name(car.name + BACKUP_SUFFIX)
    assert backup.read_bytes() == before
    assert any(line.startswith(f"-> {car}") or "car.yaml (previous version:" in line
               for line in err)
    capsys.readouterr()
    assert main(["check-config", str(car)]) == 0


def test_into_equals_the_overlay(run, tmp_path, capsys):
    """``--into`` is the overlay merge, in the file: the same effective configuration as
    ``--config CONFIG --overlay SNIPPET``."""
    log, truth = run
    car = _user_config(tmp_path)
    original = tmp_path / "original.yaml"
    original.write_bytes(car.read_bytes())
    snip = tmp_path / "snippet.yaml"
    rc, _, err = _calibrate(capsys, str(log), "--truth", str(truth), "-o", str(snip),
                            "--into", str(car))
    assert rc == 0, err
    merged = load_config(original, [snip])
    into = load_config(car)
    for part in ("vehicle", "tire", "observer", "plausibility", "can"):
        assert getattr(into, part) == getattr(merged, part), part


def test_into_follows_a_link(run, tmp_path, capsys):
    log, truth = run
    car = _user_config(tmp_path)
    link = tmp_path / "link.yaml"
    link.symlink_to(car)
    rc, _, err = _calibrate(capsys, str(log), "--truth", str(truth), "--into", str(link))
    assert rc == 0, err
    assert link.is_symlink() and os.readlink(link) == str(car)
    assert load_config(car).tire.surface is None
    assert car.with_name(car.name + BACKUP_SUFFIX).exists()


@pytest.mark.parametrize("content, expect", [
    (None, "not found (--into updates an existing configuration"),
    ("vehicle: [\n", "not a valid configuration (1 error(s), first: not valid YAML"),
    ("- a\n- b\n", "not a valid configuration"),
    ("vehicle: {mass: 1400}\ntire: {surface: dry_asphalt}\n",
     "not a valid configuration (4 error(s), first: vehicle.wheel_inertia: is required)"),
    ("dir", "not a regular file"),
])
def test_into_refuses_what_is_not_a_valid_configuration(run, tmp_path, capsys, content,
                                                         expect):
    log, truth = run
    target = tmp_path / "target.yaml"
    if content == "dir":
        target.mkdir()
    elif content is not None:
        target.write_text(content, encoding="utf-8")
    rc, out, err = _calibrate(capsys, str(log), "--truth", str(truth), "--into", str(target))
    assert rc == 1
    assert out == ""
    assert len(err) == 1, err
    assert err[0].startswith("torque-observer calibrate: error: ") and expect in err[0], err
    if content not in (None, "dir"):
        assert target.read_text(encoding="utf-8") == content  # untouched
    assert not target.with_name(target.name + BACKUP_SUFFIX).exists()


def test_into_refuses_the_log_itself(run, tmp_path, capsys):
    log, truth = run
    rc, _, err = _calibrate(capsys, str(log), "--truth", str(truth), "--into", str(truth))
    assert rc == 1 and len(err) == 1 and "refusing to overwrite it" in err[0], err


def test_a_failed_write_leaves_the_file_and_no_backup(tmp_path, monkeypatch):
    """The new text is written only after the backup, both atomically: a failure while writing
    leaves the configuration exactly as it was."""
    from torque_observer import config_update
    from torque_observer.errors import FileError

    car = _user_config(tmp_path)
    before = car.read_bytes()
    real = config_update.atomic_output
    calls = []

    def failing(path, inputs=()):
        calls.append(Path(path))
        if len(calls) == 2:  # the configuration itself
            raise FileError(f"{path}: cannot write: disk full")
        return real(path, inputs)

    monkeypatch.setattr(config_update, "atomic_output", failing)
    with pytest.raises(FileError, match="disk full"):
        update_config_file(car, {"observer": {"theta": 90.0}})
    assert car.read_bytes() == before
    assert calls[0].name == car.name + BACKUP_SUFFIX


def test_new_keys_go_inside_their_section(tmp_path):
    """A key the file lacks is added at the end of its section, before the blank lines and
    comments that lead into the next section (ruamel.yaml keeps those on the last entry)."""
    car = tmp_path / "car.yaml"
    car.write_text(
        "vehicle:\n  mass: 1400.0\n  wheel_inertia: 1.2\n  free_radius: 0.31\n"
        "  vertical_stiffness: 200000.0\n  drivetrain: fwd\n\n# the tyre\ntire:\n"
        "  surface: dry_asphalt  # preset\n\n# observer tuning\nobserver:\n"
        "  theta: 700.0  # mine\n",
        encoding="utf-8")
    update_config_file(car, {"vehicle": {"rolling_radius_factor": 0.3368},
                             "tire": {"front": {"c1": 1.2, "c2": 20.0, "c3": 0.5},
                                      "rear": {"c1": 1.1, "c2": 21.0, "c3": 0.4}},
                             "observer": {"theta": 90.0}})
    lines = car.read_text(encoding="utf-8").splitlines()
    assert lines[lines.index("  drivetrain: fwd") + 1] == "  rolling_radius_factor: 0.3368"
    assert lines[lines.index("# the tyre") + 1] == "tire:"
    assert lines[lines.index("# observer tuning") + 1] == "observer:"
    assert "  front: {c1: 1.2, c2: 20.0, c3: 0.5}" in lines
    assert any(re.fullmatch(r"  theta: 90.0 +# mine", line) for line in lines)  # comment kept
    assert load_config(car).observer.theta == 90.0


def test_the_law_carries_its_timing_and_a_car_with_another_is_refused(run, tmp_path, capsys):
    """The snippet names the wheel-speed timing the fit paired the readings with; a law fitted
    without the readings' lag has absorbed it, so a configuration that sets a lag beside that
    law is refused, naming ``tire.calibrated_timing``, and one that sets the same
    timing the law was fitted with is accepted."""
    log, truth = run
    lag = {"observer": {"wheel_speed_timing": {"latency": 0.001, "window": 0.005, "teeth": 48}}}
    lag_file = tmp_path / "lag.yaml"
    lag_file.write_text(yaml.safe_dump(lag), encoding="utf-8")
    plain, timed = tmp_path / "plain.yaml", tmp_path / "timed.yaml"
    assert _calibrate(capsys, str(log), "--truth", str(truth), "-o", str(plain))[0] == 0
    assert _calibrate(capsys, str(log), "--truth", str(truth), "--overlay", str(lag_file),
                      "-o", str(timed))[0] == 0
    assert yaml.safe_load(plain.read_text())["tire"]["calibrated_timing"] == {
        "latency": 0, "window": 0, "teeth": 0}
    assert yaml.safe_load(timed.read_text())["tire"]["calibrated_timing"] == lag["observer"][
        "wheel_speed_timing"]
    assert load_config(DEFAULT_CONFIG, [plain]).tire.calibrated_timing is not None
    assert load_config(DEFAULT_CONFIG, [timed, lag_file]).observer.wheel_speed_timing.teeth == 48
    capsys.readouterr()
    rc = main(["check-config", str(DEFAULT_CONFIG), "--overlay", str(plain),
               "--overlay", str(lag_file)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc != 0
    assert "tire.calibrated_timing: the law was calibrated with latency 0 s" in err[0], err
    assert err[1:] == ["1 error(s)"], err
    # and the other way round: a lag-fitted law on a car that sets no timing
    assert main(["check-config", str(DEFAULT_CONFIG), "--overlay", str(timed)]) != 0
