"""The conventions of python-can, cantools and can-utils, and a newcomer's first hour.

``--version``; global options after the subcommand; ``-`` for stdin/stdout in a real shell
pipeline with ``cantools decode``; ``run``'s start line; help texts with the real defaults;
estimate frames marked transmitted; strict JSON; paths printed without ``//``; the
configuration and tyre law named by every estimating command; a missing optional dependency
named by its extra.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from torque_observer import __version__
from torque_observer.cli import build_parser, main
from torque_observer.inject import generate, write_log, write_truth_csv
from torque_observer.sim import load_scenario

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
SIMULATED = str(ROOT / "config" / "simulated-car.yaml")


@pytest.fixture(scope="module")
def nb_log(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("conv")
    write_log(generate(load_scenario("nominal-braking"), seed=11), d / "nb.log")
    return d / "nb.log"


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"torque-observer {__version__}"
    assert re.fullmatch(r"\d+\.\d+\.\d+.*", __version__)


@pytest.mark.parametrize("argv", [
    ["run", "-v", "--debug", "-q", "--config", "x.yaml"],
    ["-v", "run", "--debug", "-q", "--config", "x.yaml"],
    ["-v", "--debug", "-q", "run", "--config", "x.yaml"],
])
def test_global_options_before_or_after_the_subcommand(argv):
    args = build_parser().parse_args(argv)
    assert (args.verbose, args.debug, args.quiet, args.config) == (True, True, True, "x.yaml")


def test_global_options_default_off_after_the_subcommand():
    args = build_parser().parse_args(["replay", "a.log", "-o", "b.log"])
    assert (args.verbose, args.debug, args.quiet) == (False, False, False)


def test_help_texts_give_the_real_defaults():
    sub = build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    helps = {name: p.format_help() for name, p in sub.items()}
    for name in ("run", "replay", "demo", "evaluate", "calibrate"):
        flat = " ".join(helps[name].split())
        assert "(default: config/default.yaml)" in flat, name
    flat = " ".join(helps["run"].split())
    assert "(default: from the config's can.interface)" in flat
    assert "(default: from the config's can.channel)" in flat
    assert "(default: can.interface)" not in flat


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash (for pipefail)")
def test_replay_pipes_between_a_candump_log_and_cantools_decode(nb_log, tmp_path):
    """``cat X.log | torque-observer replay - -o - | cantools decode DBC`` as a shell runs it."""
    cmd = (f"cat {nb_log} | {BIN}/torque-observer replay - -o - --config {SIMULATED} | "
           f"{BIN}/cantools decode --single-line {ROOT}/dbc/torque_observer.dbc")
    proc = subprocess.run(["bash", "-o", "pipefail", "-c", cmd], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    torque = [ln for ln in lines if "WheelTorqueEstimate(" in ln and "TorqueValid: Valid" in ln]
    speed = [ln for ln in lines if "VehicleSpeedEstimate(" in ln]
    assert len(torque) > 900 and len(speed) > 500, proc.stdout[:500]
    assert all(ln.split(" :: ")[0].endswith(" T") for ln in torque)  # sent by the daemon
    # braking: the front torques decoded from the pipe are large and negative mid-stop
    fl = [float(m.group(1)) for ln in torque if (m := re.search(r"Torque_FL: (-?[\d.]+)", ln))]
    assert min(fl) < -500
    assert "frames out -> stdout" in proc.stderr
    assert "config: " in proc.stderr and "tyre law: front c1 " in proc.stderr


def test_estimate_frames_are_marked_transmitted_in_written_logs(nb_log, tmp_path, capsys):
    for suffix, mark in ((".log", re.compile(r" T$")), (".asc", re.compile(r"\bTx\b"))):
        out = tmp_path / f"est{suffix}"
        assert main(["replay", "-q", str(nb_log), "-o", str(out), "--no-progress"]) == 0
        frames = [ln for ln in out.read_text().splitlines() if re.search(r"\b20[0-3]\b|20[0-3]#",
                                                                          ln)]
        assert len(frames) > 1000 and all(mark.search(ln) for ln in frames), frames[:3]


def test_every_estimating_command_names_config_and_law(nb_log, tmp_path, capsys):
    assert main(["replay", str(nb_log), "-o", str(tmp_path / "o.log"), "--no-progress"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "config: config/default.yaml; tyre law: preset dry-asphalt (uncalibrated)"
    assert err[1].startswith("torque-observer: warning: the tyre law is a generic surface preset")
    assert main(["replay", "--config", SIMULATED, str(nb_log), "-o", str(tmp_path / "o.log"),
                 "--no-progress"]) == 0
    err = capsys.readouterr().err
    import yaml
    law = yaml.safe_load(Path(SIMULATED).read_text())["tire"]
    front, rear = law["front"], law["rear"]
    # the coefficients as the file writes them, in the order c1 c2 c3, front then rear
    assert (f"tyre law: front c1 {front['c1']}, c2 {front['c2']}, c3 {front['c3']}; "
            f"rear c1 {rear['c1']}") in err
    assert "warning" not in err
    assert main(["replay", "-q", str(nb_log), "-o", str(tmp_path / "o.log"), "--no-progress"]) == 0
    assert capsys.readouterr().err == ""


def test_evaluate_writes_strict_json_and_prints_clean_paths(tmp_path, capsys):
    out = tmp_path / "res"
    assert main(["evaluate", "full-acceleration", "--drivetrain", "fwd", "--no-plots",
                 "-o", f"{out}//"]) == 0
    err = capsys.readouterr().err
    assert "config: config/default.yaml; tyre law: preset dry-asphalt (uncalibrated)" in err
    assert f"-> {out}/results.md" in err and "//" not in err
    text = (out / "metrics.json").read_text()
    data = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-strict JSON: {c}"))
    # the fwd car's rear wheels have no torque peak: their % of peak is undefined -> null
    assert data[0]["wheels"]["RL"]["torque_pct"] is None
    assert "NaN" not in text


def _without(module: str, argv: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    """Run the CLI in a fresh interpreter where ``module`` cannot be imported."""
    code = (
        "import sys, importlib.abc\n"
        "class Block(importlib.abc.MetaPathFinder):\n"
        "    def find_spec(self, name, path, target=None):\n"
        f"        if name == {module!r} or name.startswith({module!r} + '.'):\n"
        "            raise ModuleNotFoundError(name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "import importlib.util\n"
        "_find = importlib.util.find_spec\n"
        f"importlib.util.find_spec = lambda n, *a: None if n == {module!r} else _find(n, *a)\n"
        "from torque_observer.cli import main\n"
        f"sys.exit(main({argv!r}))\n"
    )
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


@pytest.mark.parametrize(("module", "argv"), [
    ("matplotlib", ["inject", "--scenario", "nominal-braking", "--plot", "t.png"]),
    ("matplotlib", ["evaluate", "nominal-braking", "-o", "ev"]),
    ("scipy", ["calibrate", "run.log", "--truth", "run.csv"]),
])
def test_a_missing_analysis_extra_is_one_line_naming_it(module, argv, tmp_path):
    traffic = generate(load_scenario("brake-release"))
    write_log(traffic, tmp_path / "run.log")
    write_truth_csv(traffic, tmp_path / "run.csv")
    proc = _without(module, argv, tmp_path)
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 1 and len(err) == 1, proc.stderr
    assert module in err[0] and "pip install 'torque-observer[analysis]'" in err[0]
    assert not (tmp_path / "t.png").exists() and not (tmp_path / "ev").exists()


def test_run_says_what_it_listens_on_and_sends(capsys):
    assert main(["run", "-i", "virtual", "-c", "to-test-conv", "--config", SIMULATED,
                 "--duration", "0.2"]) == 0
    err = capsys.readouterr().err
    assert ("torque-observer run: listening on virtual to-test-conv for WheelSpeeds 0x100, "
            "WheelLoads 0x101, BrakeStatus 0x102; sends 0x200, 0x201, 0x202, 0x203, 0x204, "
            "0x205 at 100 Hz"
            in err), err
    assert main(["run", "-q", "-i", "virtual", "-c", "to-test-conv", "--duration", "0.2"]) == 0
    assert "listening" not in capsys.readouterr().err


_IMPORTS = """
import sys
from torque_observer import cli
sys.argv = ["torque-observer", *sys.argv[1:]]
rc = cli.main()
print(rc, sys.modules.get("asammdf") is not None, "pandas" in sys.modules)
"""


def _imports(*argv: str) -> list[str]:
    out = subprocess.run([sys.executable, "-c", _IMPORTS, *argv], capture_output=True,
                         text=True, timeout=60, check=True).stdout
    return out.split()[-3:]


def test_the_daemons_process_keeps_python_cans_mf4_support_out(tmp_path):
    """``import can`` loads asammdf (and pandas) when the mf4 extra is installed, 64 MB of
    RSS the daemon never uses: ``run``'s own process keeps it out; a command that may read
    .mf4 logs keeps it, and an in-process ``main(argv)`` changes no import of its caller."""
    pytest.importorskip("asammdf")  # the test extra installs it: present in CI
    assert _imports("-q", "run", "-i", "virtual", "-c", "keep-out", "--duration", "0.2") \
        == ["0", "False", "False"]
    assert _imports("-q", "check-config", SIMULATED) == ["0", "True", "True"]
    before = sys.modules.get("asammdf")
    assert main(["-q", "run", "-i", "virtual", "-c", "keep-out-2", "--duration", "0.1"]) == 0
    assert sys.modules.get("asammdf") is before
