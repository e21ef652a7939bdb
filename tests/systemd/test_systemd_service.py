"""torque-observer@vcan0 under systemd as PID 1, deployed exactly as docs/deploy.md says.

The tests share one deployment and run in file order (a start costs ~20 s of imports under TCG):
start, hardening, estimates at rate, watchdog, BindsTo, stop. Every outcome is read from systemd
itself (``systemctl show``, ``journalctl``) or from the bus (``candump``).
"""

from __future__ import annotations

import itertools
import json
import os
import re
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest

from .conftest import sh
from .deploydoc import block

pytestmark = pytest.mark.systemd

UNIT = "torque-observer@vcan0.service"
REPO = Path(__file__).resolve().parents[2]
DBC = REPO / "dbc" / "torque_observer.dbc"
#: systemd's DynamicUser= range (systemd.exec(5))
DYNAMIC_UIDS = range(61184, 65520)


def show(*props: str) -> dict[str, str]:
    """The unit's properties. ``systemctl show`` fails only when it cannot reach PID 1 over
    D-Bus at all (a timeout in the slow guest): asked again twice, and each failure's own
    message is printed, before the test fails with all of them."""
    for _ in range(3):
        res = subprocess.run(["systemctl", "show", UNIT, *(f"-p{p}" for p in props)],
                             capture_output=True, text=True, check=False, timeout=60)
        if res.returncode == 0:
            break
        print(f"systemctl show {UNIT} exited {res.returncode}: {res.stderr.strip()}")
        time.sleep(2.0)
    if res.returncode != 0:
        jobs = subprocess.run(["systemctl", "list-jobs", "--no-pager"], capture_output=True,
                              text=True, check=False, timeout=60)
        pytest.fail(f"systemctl show {UNIT} exited {res.returncode}: {res.stderr.strip()}\n"
                    f"jobs: {jobs.stdout.strip()} {jobs.stderr.strip()}\n"
                    f"{journal_text()[-3000:]}")
    return dict(line.split("=", 1) for line in res.stdout.splitlines() if "=" in line)


def journal(since_usec: int = 0) -> list[dict[str, Any]]:
    res = subprocess.run(["journalctl", "-u", UNIT, "-b", "-o", "json", "--no-pager"],
                         capture_output=True, text=True, check=False, timeout=60)
    out = []
    for line in res.stdout.splitlines():
        try:
            e = json.loads(line)
        except ValueError:
            continue
        if int(e.get("__MONOTONIC_TIMESTAMP", 0)) >= since_usec:
            out.append(e)
    return out


def journal_text(since_usec: int = 0) -> str:
    return "\n".join(str(e.get("MESSAGE", "")) for e in journal(since_usec))


def mono_usec() -> int:
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC) // 1000


def wait_for(pred: Any, timeout: float, what: str, step: float = 0.5) -> Any:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        v = pred()
        if v:
            return v
        time.sleep(step)
    pytest.fail(f"timeout after {timeout} s waiting for {what}; {listed_state()}\n"
                f"{journal_text()[-3000:]}")


def show_all() -> dict[str, str]:
    return show("ActiveState", "SubState", "Result", "MainPID", "NRestarts", "StatusText",
                "ExecMainStatus", "ExecMainCode")


def record(name: str, figures: dict[str, Any]) -> None:
    print(f"{name}: {json.dumps(figures, sort_keys=True)}")
    results = os.environ.get("VCAN_VM_RESULTS")
    if results:
        path = Path(results) / "figures.json"
        data = json.loads(path.read_text()) if path.exists() else {}
        data[name] = figures
        path.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")


class Candump:
    def __init__(self, path: Path) -> None:
        self.path = path
        self._out = open(path, "w")  # noqa: SIM115 - closed in stop()
        self.proc = subprocess.Popen(["stdbuf", "-oL", "candump", "-L", "-D", "vcan0"],
                                     stdout=self._out, stderr=subprocess.DEVNULL)
        time.sleep(0.2)

    def times(self, can_id: int, since: float = 0.0) -> list[float]:
        out = []
        for line in self.path.read_text().splitlines():
            parts = line.split()
            if len(parts) == 3 and int(parts[2].split("#")[0], 16) == can_id:
                t = float(parts[0][1:-1])
                if t >= since:
                    out.append(t)
        return out

    def stop(self) -> None:
        self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        self._out.close()


@pytest.fixture(scope="module")
def deployed() -> dict[str, Any]:
    """docs/deploy.md step 2 (install) and 3b (try on vcan0), run verbatim."""
    wheels = REPO / "out" / "wheels"
    assert any(wheels.glob("torque_observer-*.whl")), (
        f"no wheels in {wheels}: run docs/deploy.md step 1 on the host first (make test-systemd)")
    t0 = time.monotonic()
    res = sh(block("deploy-install"), timeout=900)
    t_install = time.monotonic() - t0
    assert res.returncode == 0, f"deploy-install failed:\n{res.stdout}\n{res.stderr}"
    start_usec = mono_usec()
    t0 = time.monotonic()
    res = sh(block("deploy-vcan0"), timeout=300)
    t_start = time.monotonic() - t0
    assert res.returncode == 0, (f"deploy-vcan0 failed:\n{res.stdout}\n{res.stderr}\n"
                                 f"{journal_text()[-3000:]}")
    info = {"install_s": round(t_install, 1), "start_s": round(t_start, 1),
            "start_usec": start_usec}
    record("deploy", {k: v for k, v in info.items() if k != "start_usec"})
    return info


def test_active_only_after_ready_with_a_status_line(deployed: dict[str, Any]) -> None:
    p = show("ActiveState", "SubState", "StatusText", "MainPID", "Type", "NotifyAccess",
             "ExecMainStartTimestampMonotonic", "ActiveEnterTimestampMonotonic")
    assert p["ActiveState"] == "active" and p["SubState"] == "running", p
    assert p["Type"] == "notify", p
    # Type=notify: systemctl start returned, and the unit entered "active", only on READY=1,
    # which the daemon sends after its bus is open and its first cycle ran, with STATUS= in the
    # same datagram: so the status is there the moment the unit is active
    status = p["StatusText"]
    assert re.search(r"\d+(\.\d+)? Hz", status), f"no rate in StatusText={status!r}"
    assert re.search(r"speeds|loads|inputs", status), f"no input state in {status!r}"
    took = (int(p["ActiveEnterTimestampMonotonic"]) -
            int(p["ExecMainStartTimestampMonotonic"])) / 1e6
    record("start", {"exec_to_active_s": round(took, 2), "status": status})
    assert took > 0.5, f"active {took:.2f} s after exec: too early to be after READY=1"


def test_runs_as_a_dynamic_user_without_capabilities(deployed: dict[str, Any]) -> None:
    pid = int(show("MainPID")["MainPID"])
    status = Path(f"/proc/{pid}/status").read_text()
    fields = dict(line.split(":\t", 1) for line in status.splitlines() if ":\t" in line)
    uids = [int(x) for x in fields["Uid"].split()]
    record("identity", {"uid": uids[0], "CapEff": fields["CapEff"].strip(),
                        "CapBnd": fields["CapBnd"].strip()})
    assert all(u in DYNAMIC_UIDS for u in uids), f"uids {uids} not dynamic"
    for cap in ("CapInh", "CapPrm", "CapEff", "CapBnd", "CapAmb"):
        assert int(fields[cap], 16) == 0, f"{cap}={fields[cap].strip()}"
    assert fields["NoNewPrivs"].strip() == "1"


def test_security_score_in_the_guest_equals_the_offline_one(deployed: dict[str, Any]) -> None:
    def score(*extra: str) -> float:
        res = subprocess.run(["systemd-analyze", "security", *extra, UNIT], capture_output=True,
                             text=True, check=False, timeout=120)
        m = re.search(r"Overall exposure level for \S+: (\d+(?:\.\d+)?)", res.stdout)
        assert m, res.stdout[-2000:] + res.stderr
        return float(m.group(1))

    online, offline = score(), score("--offline=true")
    record("security", {"online": online, "offline": offline})
    assert online == offline
    assert online <= 1.5


def test_estimates_at_the_configured_rate_while_injecting(deployed: dict[str, Any],
                                                          tmp_path: Path) -> None:
    import cantools

    db = cantools.database.load_file(str(DBC))
    speed_id = db.get_message_by_name("VehicleSpeedEstimate").frame_id
    rate = 100.0  # observer.rate_hz of the installed config (config/default.yaml)
    dump = Candump(tmp_path / "rec.log")
    try:
        over0 = overruns()
        t0 = time.time()
        res = sh(block("deploy-feed"), timeout=300)
        over1 = overruns()
    finally:
        dump.stop()
    assert res.returncode == 0, f"injector failed:\n{res.stdout}\n{res.stderr}"
    ts = dump.times(speed_id, since=t0)
    assert len(ts) > 10, f"{len(ts)} VehicleSpeedEstimate frames while injecting"
    gaps = sorted(b - a for a, b in itertools.pairwise(ts))
    median = gaps[len(gaps) // 2]
    window = ts[-1] - ts[0]
    achieved = (len(ts) - 1) / window
    missed = over1 - over0
    record("rate", {"configured_hz": rate, "achieved_hz": round(achieved, 1),
                    "median_gap_ms": round(1000 * median, 2), "frames": len(ts),
                    "overruns_in_window": missed, "window_s": round(window, 1),
                    "inject": res.stdout.strip()[-200:]})
    # absolute deadlines: every period is either a frame on the bus or an overrun the daemon
    # counts and reports (STATUS=, ObserverStatus). Real hardware shows the first; a starved
    # TCG guest shows both, so the test accepts reported overruns, never silent loss
    assert len(ts) + missed >= 0.9 * rate * window, (
        f"{len(ts)} frames + {missed} overruns in {window:.1f} s at {rate:g} Hz")
    assert achieved > 0.3 * rate, f"{achieved:.1f} Hz of {rate:g} Hz"


def overruns() -> int:
    """The daemon's own overrun count, from its STATUS= line (not wrapped like ObserverStatus)."""
    m = re.search(r"overruns (\d+)", show("StatusText")["StatusText"])
    assert m, show("StatusText")
    return int(m.group(1))


def test_watchdog_kills_a_stalled_loop_and_restart_brings_frames_back(
        deployed: dict[str, Any], tmp_path: Path) -> None:
    before = show("MainPID", "NRestarts", "WatchdogUSec")
    pid, n0 = int(before["MainPID"]), int(before["NRestarts"])
    assert pid > 0 and before["WatchdogUSec"] not in ("0", "infinity"), before
    since = mono_usec()
    os.kill(pid, signal.SIGSTOP)  # a real freeze: the loop stops feeding WATCHDOG=1
    t0 = time.monotonic()
    wait_for(lambda: "watchdog timeout" in journal_text(since).lower(), 60, "a watchdog timeout")
    t_kill = time.monotonic() - t0
    p = wait_for(lambda: (lambda q: q if q["ActiveState"] == "active" and
                          int(q["MainPID"]) not in (0, pid) else None)(show_all()),
                 240, "the restarted unit to be active")
    t_back = time.monotonic() - t0
    import cantools

    status_id = cantools.database.load_file(str(DBC)).get_message_by_name(
        "ObserverStatus").frame_id
    dump = Candump(tmp_path / "after.log")
    time.sleep(2.0)
    dump.stop()
    frames = dump.times(status_id)
    record("watchdog", {"killed_after_s": round(t_kill, 1), "active_again_after_s":
                        round(t_back, 1), "NRestarts": int(p["NRestarts"]),
                        "status_frames_2s_after": len(frames)})
    assert int(p["NRestarts"]) == n0 + 1, p
    assert frames, "no ObserverStatus frames after the restart"


def listed_state() -> tuple[str, str, str]:
    """(LOAD, ACTIVE, SUB) of the unit from ``systemctl list-units``, which never loads a unit:
    once the unit is stopped and garbage-collected, ``systemctl show`` on it (a D-Bus GetAll
    that makes PID 1 load it again) timed out after 25 s in this guest's systemd 252 ("Failed to
    get properties: Connection timed out", systemd/systemd#6059 is of that kind), while
    ``list-jobs`` and ``list-units`` answered at once. A unit that is not listed is not loaded,
    so not running."""
    res = subprocess.run(["systemctl", "list-units", "--all", "--plain", "--no-legend",
                          "--no-pager", UNIT], capture_output=True, text=True, check=True,
                         timeout=60)
    for line in res.stdout.splitlines():
        parts = line.split()
        if parts and parts[0] == UNIT:
            return parts[1], parts[2], parts[3]
    return "not-loaded", "inactive", "dead"


def test_link_delete_stops_the_unit_and_re_adding_lets_it_start(deployed: dict[str, Any]) -> None:
    assert show("ActiveState")["ActiveState"] == "active"
    subprocess.run(["ip", "link", "del", "vcan0"], check=True, timeout=30)
    try:
        _link_deleted_stays_down()
    finally:  # the next test needs vcan0 and the unit back, whatever happened here
        subprocess.run(["ip", "link", "add", "vcan0", "type", "vcan"], check=True, timeout=30)
        subprocess.run(["ip", "link", "set", "vcan0", "up"], check=True, timeout=30)
        wait_for(lambda: subprocess.run(
            ["systemctl", "is-active", "sys-subsystem-net-devices-vcan0.device"],
            capture_output=True, text=True, check=False).stdout.strip() == "active",
            60, "the vcan0 device unit")
        res = subprocess.run(["systemctl", "start", UNIT], capture_output=True, text=True,
                             timeout=300, check=False)
    assert res.returncode == 0, res.stderr + journal_text()[-2000:]
    assert show("ActiveState")["ActiveState"] == "active"


def _link_deleted_stays_down() -> None:
    t0 = time.monotonic()
    since = mono_usec()
    p = wait_for(lambda: (lambda q: q if q[1] in ("inactive", "failed") else None)(
        listed_state()), 60, "the unit to stop after vcan0 was deleted")
    t_stop = time.monotonic() - t0
    time.sleep(5.0)  # Restart= must not bring it back while the device is missing
    later = listed_state()
    text = journal_text(since)
    record("bindsto", {"stopped_after_s": round(t_stop, 2), "state": p[1], "sub": p[2],
                       "state_5s_later": later[1], "load_5s_later": later[0],
                       "journal": text[-1500:]})
    # (NRestarts is no witness: a stop through BindsTo= resets it)
    assert later[1] in ("inactive", "failed") and later[2] in ("dead", "failed"), (
        f"running again without its device: {later}\n{text[-1500:]}")


def test_stop_is_clean_and_within_a_second(deployed: dict[str, Any]) -> None:
    assert show("ActiveState")["ActiveState"] == "active"
    t0 = mono_usec()
    res = subprocess.run(["systemctl", "stop", UNIT], capture_output=True, text=True,
                         timeout=60, check=False)
    assert res.returncode == 0, res.stderr
    # an inactive unit is garbage-collected at once (its ExecMain* properties with it), and
    # ``systemctl show`` on a collected unit can hang in this guest (listed_state): its state
    # comes from list-units, the exit status and the time from systemd's own journal lines
    p = {"ActiveState": listed_state()[1]}
    entries = journal(t0)
    text = "\n".join(str(e.get("MESSAGE", "")) for e in entries)
    done = [e for e in entries if "Deactivated successfully" in str(e.get("MESSAGE", ""))]
    # PID 1 logs "Stopping ..." as its stop job begins, just before it sends SIGTERM: from
    # there to "Deactivated successfully" is the daemon's own exit; before it, systemctl's
    # call and PID 1's job in the emulated guest, which are not the daemon's
    stopping = [e for e in entries if str(e.get("MESSAGE", "")).startswith("Stopping ")]

    def after(e: dict[str, Any], since: int) -> float:
        return (int(e["__MONOTONIC_TIMESTAMP"]) - since) / 1e6

    record("stop", {
        "state": p["ActiveState"], "journal": text[-600:],
        "deactivated_after_s": round(after(done[0], t0), 3) if done else None,
        "stopping_after_s": round(after(stopping[0], t0), 3) if stopping else None,
        "exit_s": round(after(done[0], int(stopping[0]["__MONOTONIC_TIMESTAMP"])), 3)
        if done and stopping else None})
    assert p["ActiveState"] == "inactive", p
    assert done, f"no 'Deactivated successfully' (clean exit) in the journal:\n{text}"
    assert stopping, f"no 'Stopping ...' (the stop job) in the journal:\n{text}"
    for bad in ("Main process exited, code=", "Failed with result", "SIGKILL", "timed out"):
        assert bad not in text, f"{bad!r} in the journal:\n{text}"
    took = after(done[0], int(stopping[0]["__MONOTONIC_TIMESTAMP"]))
    assert took < 1.0, (f"the daemon took {took:.2f} s to exit after its stop job began "
                        f"({after(done[0], t0):.2f} s after systemctl stop was called)")
