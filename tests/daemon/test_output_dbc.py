"""A broken ``can.output_dbc`` stops the daemon at start-up with its key path, never mid-run.

Each case edits one thing in a copy of the project's DBC, names the copy in a configuration file
beside it (``output_dbc: out.dbc``, relative to that file) and resolves the configuration as the
daemon does (:func:`torque_observer.codec.resolve`). The unedited copy is the control.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from torque_observer.canconfig import PROJECT_DBC
from torque_observer.cli import main
from torque_observer.codec import resolve
from torque_observer.config import DEFAULT_CONFIG, load_config
from torque_observer.errors import ConfigError, DbcError

DBC = PROJECT_DBC.read_text(encoding="utf-8")


def _config(tmp_path: Path, dbc_text: str | None) -> Path:
    """A copy of the default configuration whose output DBC is ``dbc_text`` (None: no file)."""
    if dbc_text is not None:
        (tmp_path / "out.dbc").write_text(dbc_text, encoding="utf-8")
    tree = yaml.safe_load(DEFAULT_CONFIG.read_text(encoding="utf-8"))
    tree.setdefault("can", {})["dbc"] = str(PROJECT_DBC)
    tree["can"]["output_dbc"] = "out.dbc"
    path = tmp_path / "car.yaml"
    path.write_text(yaml.safe_dump(tree), encoding="utf-8")
    return path


def _edit(old: str, new: str, text: str = DBC) -> str:
    assert old in text, old  # the edit must change something, or the case tests nothing
    return text.replace(old, new)


def _output_errors(tmp_path: Path, dbc_text: str) -> str:
    """The ``can.output_dbc`` message of the ConfigError that resolving raises."""
    cfg = load_config(_config(tmp_path, dbc_text))
    with pytest.raises(ConfigError) as info:
        resolve(cfg)
    errs = dict(info.value.errors)
    assert set(errs) == {"can.output_dbc"}, errs
    assert str(info.value).startswith(f"{tmp_path / 'car.yaml'}: can.output_dbc: ")
    return errs["can.output_dbc"]


def test_an_intact_copy_resolves(tmp_path):
    m = resolve(load_config(_config(tmp_path, DBC)))
    assert m.encoder is not None
    assert sorted(m.encoder.frame_ids) == [0x200, 0x201, 0x202, 0x203, 0x204, 0x205]


@pytest.mark.parametrize(("cut", "left"), [
    ((516, 517), [0x200, 0x201, 0x202, 0x203]),
    ((517,), [0x200, 0x201, 0x202, 0x203, 0x204]),
])
def test_an_output_dbc_without_the_confidence_frames_still_works(tmp_path, cut, left):
    """EstimateConfidence and EstimateAdaptation are optional: an older output DBC sends the
    other frames unchanged."""
    text = DBC
    for fid in cut:  # the message's block (up to its blank line), then its comments, attributes
        start = text.index(f"\nBO_ {fid} ")
        text = text[:start] + text[text.index("\n\n", start + 1):]
        text = "\n".join(line for line in text.splitlines() if f" {fid} " not in line) + "\n"
    m = resolve(load_config(_config(tmp_path, text)))
    assert m.encoder is not None and not m.encoder.adaptation
    assert m.encoder.confidence == (516 not in cut)
    assert sorted(m.encoder.frame_ids) == left


def test_missing_message(tmp_path):
    text = _edit("BO_ 514 VehicleSpeedEstimate:", "BO_ 514 SpeedOut:")
    msg = _output_errors(tmp_path, text)
    assert msg == f"{tmp_path / 'out.dbc'}: no message VehicleSpeedEstimate"


def test_missing_signals(tmp_path):
    text = _edit(" SG_ VehicleSpeed :", " SG_ Speed :")
    text = _edit(" SG_ Force_RR m1 :", " SG_ F_RR m1 :", text)
    msg = _output_errors(tmp_path, text)
    assert "TireForceEstimate lacks Force_RR" in msg
    assert "VehicleSpeedEstimate lacks VehicleSpeed" in msg


def test_missing_e2e_data_id(tmp_path):
    text = _edit('BA_ "E2EDataID" BO_ 514 96;\n', "")
    msg = _output_errors(tmp_path, text)
    assert msg.endswith("VehicleSpeedEstimate has no E2EDataID attribute")


def test_e2e_profile_none(tmp_path):
    text = _edit('BA_ "E2EProfile" BO_ 513 1;', 'BA_ "E2EProfile" BO_ 513 0;')
    assert _output_errors(tmp_path, text).endswith("TireForceEstimate has no E2EDataID attribute")


def test_every_problem_in_one_pass(tmp_path):
    text = _edit("BO_ 515 ObserverStatus:", "BO_ 515 Health:")
    text = _edit(" SG_ Torque_FL m0 :", " SG_ T_FL m0 :", text)
    text = _edit('BA_ "E2EDataID" BO_ 514 96;\n', "", text)
    msg = _output_errors(tmp_path, text)
    assert msg.count("; ") == 2, msg
    for part in ("no message ObserverStatus", "WheelTorqueEstimate lacks Torque_FL",
                 "VehicleSpeedEstimate has no E2EDataID attribute"):
        assert part in msg


def test_output_id_that_is_also_an_input(tmp_path):
    # the speed estimate moved onto the brake input's ID (and BrakeStatus out of the way)
    text = re.sub(r"\b(BO_|VAL_) 258\b", r"\1 300", DBC)
    text = re.sub(r"\b(BO_|VAL_) 514\b", r"\1 258", text)
    assert text != DBC
    assert _output_errors(tmp_path, text) == "output ID 0x102 is also an input"


def test_message_too_short_for_its_signals(tmp_path):
    """A wrong size is refused when the DBC is loaded (strictly), before any frame is built."""
    text = _edit("BO_ 514 VehicleSpeedEstimate: 4", "BO_ 514 VehicleSpeedEstimate: 2")
    cfg = load_config(_config(tmp_path, text))
    with pytest.raises(DbcError, match=r"^can\.output_dbc: cannot load DBC .*out\.dbc: .*"
                       r"VehicleSpeed does not fit in message VehicleSpeedEstimate"):
        resolve(cfg)


def test_not_a_dbc(tmp_path):
    cfg = load_config(_config(tmp_path, "VERSION \"\"\nthis is not a DBC {\n"))
    with pytest.raises(DbcError, match=r"^can\.output_dbc: cannot load DBC .*out\.dbc"):
        resolve(cfg)


def test_missing_file(tmp_path):
    cfg = load_config(_config(tmp_path, None))
    with pytest.raises(DbcError, match=rf"^can\.output_dbc: DBC file {tmp_path / 'out.dbc'} "
                       "not found$"):
        resolve(cfg)


def test_the_outputs_are_checked_only_when_sending(tmp_path):
    """Listen-only consumers (calibration) resolve the inputs without the output DBC."""
    cfg = load_config(_config(tmp_path, _edit("BO_ 514 VehicleSpeedEstimate:", "BO_ 514 X:")))
    assert resolve(cfg, outputs=False).encoder is None


def test_replay_refuses_a_broken_output_dbc_in_one_line(tmp_path, capsys):
    path = _config(tmp_path, _edit(" SG_ VehicleSpeed :", " SG_ Speed :"))
    log = tmp_path / "in.log"
    log.write_text("(0.000000) vcan0 100#0000000000000000 R\n")
    rc = main(["replay", str(log), "-o", str(tmp_path / "out.log"), "--config", str(path),
               "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1
    assert len(err) == 1 and err[0].startswith("torque-observer replay: error: "), err
    assert err[0].endswith(f"{path}: can.output_dbc: {tmp_path / 'out.dbc'}: "
                           "VehicleSpeedEstimate lacks VehicleSpeed")
