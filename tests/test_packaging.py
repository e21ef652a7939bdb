"""A built wheel carries the default configuration, the DBC and the scenarios, and an installed
package finds them without a checkout (``torque_observer.resources``)."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow

CHECK = """
import json, sys
import torque_observer
from torque_observer.canconfig import PROJECT_DBC
from torque_observer.cli import main
from torque_observer.config import DEFAULT_CONFIG, load_config
from torque_observer.sim import list_scenarios, load_scenario
load_config(DEFAULT_CONFIG)
load_config(DEFAULT_CONFIG.parent / "simulated-car.yaml")
load_scenario("nominal-braking")
print(json.dumps({"package": torque_observer.__file__, "config": str(DEFAULT_CONFIG),
                  "dbc": str(PROJECT_DBC), "dbc_exists": PROJECT_DBC.exists(),
                  "scenarios": [n for n, _ in list_scenarios()],
                  "check_config": main(["check-config", str(DEFAULT_CONFIG)])}))
"""


def _extensions() -> list[Path]:
    """The checkout's compiled extensions (the editable install's, beside the sources)."""
    return sorted((REPO / "src").rglob("*.so")) + sorted((REPO / "src").rglob("*.pyd"))


def test_an_installed_wheel_finds_its_data_without_a_checkout(tmp_path):
    import json

    built = _extensions()
    env = dict(os.environ, TORQUE_OBSERVER_PURE="1")  # the data, not the compiler, is tested
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w",
                    str(tmp_path / "dist"), str(REPO)], check=True, env=env, cwd=tmp_path,
                   timeout=600)
    # a pure wheel build leaves the checkout's compiled install as it was (it once deleted it,
    # and every test after this one ran pure Python)
    assert _extensions() == built
    (wheel,) = (tmp_path / "dist").glob("torque_observer-*.whl")
    site = tmp_path / "site"
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        z.extractall(site)
    for rel in ("dbc/torque_observer.dbc", "config/default.yaml", "config/simulated-car.yaml",
                "config/scenarios/nominal-braking.yaml", "config/systemd/torque-observer@.service"):
        assert f"torque_observer/_data/{rel}" in names, rel
    # the unpacked wheel first on the path (before the editable checkout), run from elsewhere
    out = subprocess.run([sys.executable, "-c", CHECK], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=str(site)), cwd=tmp_path, timeout=120)
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["package"].startswith(str(site))
    assert got["config"].startswith(str(site / "torque_observer" / "_data"))
    assert got["dbc"].startswith(str(site)) and got["dbc_exists"]
    assert "nominal-braking" in got["scenarios"] and len(got["scenarios"]) >= 6
    assert got["check_config"] == 0


def test_the_checkout_uses_its_own_files_and_no_copy_in_the_source_tree():
    from torque_observer.config import DEFAULT_CONFIG
    from torque_observer.resources import BUNDLED

    assert DEFAULT_CONFIG == REPO / "config" / "default.yaml"
    assert not BUNDLED.exists()
