"""The service as users run it: systemd as PID 1, the unit and config installed by docs/deploy.md.

Run by ``tools/vcan-vm --systemd --pytest -m systemd tests/systemd`` (the QEMU guest boots this
host's own Debian userspace with systemd as PID 1 over a tmpfs overlay, so installing into /opt
and /etc touches nothing on the host). Anywhere else they skip with the reason; ``.ci/run``
fails when they skipped.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

HOWTO = ("run `tools/vcan-vm --systemd --pytest -m systemd tests/systemd` (QEMU guest with "
         "systemd as PID 1; build the wheels first: docs/deploy.md step 1)")


def systemd_problem() -> str | None:
    try:
        pid1 = Path("/proc/1/comm").read_text().strip()
    except OSError as err:
        return f"cannot read /proc/1/comm ({err})"
    if pid1 != "systemd":
        return f"PID 1 is {pid1!r}, not systemd"
    if os.environ.get("VCAN_VM_MODE") != "systemd":
        # these tests install into /opt and /etc and delete vcan0: only in the throw-away guest
        return "not inside tools/vcan-vm --systemd (VCAN_VM_MODE unset): refusing to deploy here"
    if os.geteuid() != 0:
        return "not root"
    if not Path("/sys/class/net/vcan0").exists():
        return "no vcan0"
    return None


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    items_sd = [i for i in items if i.get_closest_marker("systemd")]
    if not items_sd:
        return
    problem = systemd_problem()
    if problem:
        skip = pytest.mark.skip(reason=f"systemd: {problem}; {HOWTO}")
        for item in items_sd:
            item.add_marker(skip)


def sh(script: str, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["bash", "-euo", "pipefail", "-c", script], capture_output=True,
                          text=True, timeout=timeout, check=False,
                          cwd=Path(__file__).resolve().parents[2])
