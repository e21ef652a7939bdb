"""The run / replay subcommands as a user (and systemd) sees them: exit codes and messages."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import can
import numpy as np
import pytest
import yaml

from torque_observer.cli import main
from torque_observer.config import DEFAULT_CONFIG

from .helpers import braking_frames, on_time


def write_config(tmp_path: Path, **can_section) -> Path:
    tree = yaml.safe_load(DEFAULT_CONFIG.read_text())
    tree["can"].update(can_section)
    p = tmp_path / "cfg.yaml"
    p.write_text(yaml.safe_dump(tree))
    return p


def test_config_error_exits_1_with_the_key_path(tmp_path, capsys):
    p = write_config(tmp_path, receive_filters="sometimes",
                     inputs={"wheel_speeds": {"unit": "furlong/s"}})
    assert main(["run", "--config", str(p), "-i", "virtual", "-c", "x"]) == 1
    err = capsys.readouterr().err
    assert "can.receive_filters" in err and "can.inputs.wheel_speeds.unit" in err


def test_unknown_signal_exits_1_naming_the_key(tmp_path, capsys):
    p = write_config(tmp_path, inputs={"wheel_loads": {"signals": ["A", "B", "C", "D"]}})
    assert main(["run", "--config", str(p), "-i", "virtual", "-c", "x"]) == 1
    err = capsys.readouterr().err
    assert "can.inputs.wheel_loads.signals[0]" in err and "'A'" in err


def test_unopenable_bus_exits_1_with_one_line(capsys):
    # this machine has no AF_CAN at all; on a CAN host the channel does not exist
    rc = main(["run", "-i", "socketcan", "-c", "to-test-nonexistent0", "--duration", "0.1"])
    assert rc == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot open CAN socketcan channel to-test-nonexistent0" in err[0]


def test_run_on_a_virtual_bus_for_a_while(capsys):
    assert main(["run", "-i", "virtual", "-c", f"to-test-run-{os.getpid()}",
                 "--duration", "0.3"]) == 0


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signals_stop_the_daemon_cleanly_with_exit_0(sig):
    proc = subprocess.Popen(
        [sys.executable, "-m", "torque_observer.cli", "-v", "run", "-i", "virtual", "-c", "x"],
        stderr=subprocess.PIPE, text=True,
    )
    try:
        deadline = time.monotonic() + 30
        line = ""
        while "running at" not in line and time.monotonic() < deadline:
            line = proc.stderr.readline()  # type: ignore[union-attr]
        assert "running at 100 Hz" in line
        proc.send_signal(sig)
        assert proc.wait(timeout=10) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _write_log(path: Path, inputs) -> None:
    with can.Logger(str(path)) as log:
        for f in braking_frames(inputs, duration=2.0, t0=1_700_000_000.0):
            log.on_message_received(f)


@pytest.mark.parametrize("suffix", [".log", ".blf", ".csv"])
def test_replay_is_byte_identical_on_re_run(tmp_path, inputs, suffix, capsys):
    src = tmp_path / "in.log"
    _write_log(src, inputs)
    outs = []
    for i in range(2):
        out = tmp_path / f"out{i}{suffix}"
        table = tmp_path / f"est{i}.csv"
        assert main(["replay", str(src), "-o", str(out), "--csv", str(table)]) == 0
        outs.append((out.read_bytes(), table.read_bytes()))
    assert outs[0] == outs[1]
    assert "500 frames in (1.99 s)" in capsys.readouterr().err
    rows = outs[0][1].decode().splitlines()
    assert rows[0].startswith("time,valid,degraded,reset,speed,torque_FL")
    assert len(rows) == 1 + 201  # a tick per 10 ms over 2 s, plus the closing one


#: [s] the log's clock: a capture's absolute receive times
T0 = 1_700_000_000.0


@pytest.mark.slow
def test_replay_of_a_log_gives_the_estimates_of_a_live_run(tmp_path, cfg, db):
    """The same traffic, replayed from a log by the CLI and sent in real time on a virtual bus
    through the daemon's live loop, gives the same estimates.

    Tolerances, for the live run's timing on a loaded 2-core machine (bus send times late by
    ~1-2 ms, ticks up to a period apart): speed within 0.1 m/s at every tick (16 ms of the 6 m/s^2
    stop), mean torque per wheel over the stop within 1 % (measured: 0.07 %), and as many valid
    ticks within 5 %.
    """
    from types import SimpleNamespace

    from torque_observer.codec import InputEncoder, decode_estimates
    from torque_observer.live import run_live, tick_rows

    frames = list(braking_frames(InputEncoder(db), duration=2.0))
    src = tmp_path / "in.log"
    with can.Logger(str(src)) as log:
        for f in frames:
            log.on_message_received(can.Message(
                timestamp=T0 + f.timestamp, arbitration_id=f.arbitration_id,
                is_extended_id=False, data=f.data))
    out = tmp_path / "out.log"
    assert main(["replay", str(src), "-o", str(out), "--no-progress"]) == 0
    replayed = decode_estimates(db, list(can.LogReader(str(out))))
    traffic = SimpleNamespace(messages=frames, duration=2.0)
    run = run_live(cfg, traffic)
    live = tick_rows(run.ticks)
    on_time(run, cfg, traffic, f"{len(live)} live ticks")

    def steady(rows):
        return [r for r in rows if r["valid"] and 0.3 <= r["time"] <= 1.9]

    rt = np.array([r["time"] - T0 for r in replayed])
    rep = steady([{**r, "time": t} for r, t in zip(replayed, rt, strict=True)])
    liv = steady(live)
    assert len(rep) > 150 and abs(len(liv) - len(rep)) <= 0.05 * len(rep)
    t_rep = np.array([r["time"] for r in rep])
    for r in liv:
        assert r["speed"] == pytest.approx(np.interp(r["time"], t_rep, [q["speed"] for q in rep]),
                                           abs=0.1), r["time"]
    for w in ("FL", "FR", "RL", "RR"):
        mean_rep = np.mean([r[f"torque_{w}"] for r in rep])
        mean_liv = np.mean([r[f"torque_{w}"] for r in liv])
        assert mean_liv == pytest.approx(mean_rep, rel=0.01), w


def test_replay_missing_input_exits_1(tmp_path, capsys):
    assert main(["replay", str(tmp_path / "nope.log"), "-o", str(tmp_path / "o.log")]) == 1
    assert "not found" in capsys.readouterr().err


def test_device_gone_while_running_exits_1_naming_the_channel(monkeypatch, capsys):
    import errno

    from torque_observer.commands import run as run_cmd

    from .fakes import FakeBus, FakeClock, op_error

    clock = FakeClock()
    bus = FakeBus(clock, [(clock.s + 0.05, op_error(errno.ENODEV))])
    monkeypatch.setattr(run_cmd, "open_bus", lambda *a, **k: bus)
    assert main(["run", "-q", "-i", "socketcan", "-c", "vcan0"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "vcan0 is gone (ENODEV on receive)" in err[0]
    assert bus.closed


@pytest.mark.parametrize("suffix", [".asc", ".blf", ".csv"])
def test_replay_reads_other_log_formats(tmp_path, inputs, db, suffix, capsys):
    from torque_observer.codec import decode_estimates

    src = tmp_path / f"in{suffix}"
    _write_log(src, inputs)
    out = tmp_path / "out.log"
    assert main(["replay", str(src), "-o", str(out)]) == 0
    rows = decode_estimates(db, list(can.LogReader(str(out))))
    assert len(rows) >= 200 and all(r["valid"] for r in rows[3:])


def test_listen_only_sends_nothing(cfg, inputs):
    import dataclasses

    from torque_observer.codec import resolve
    from torque_observer.runtime import Core, Runtime

    from .fakes import FakeBus, FakeClock

    clock = FakeClock()
    script = [(clock.s + f.timestamp, f) for f in braking_frames(inputs, duration=0.5)]
    bus = FakeBus(clock, script)
    quiet = dataclasses.replace(cfg, can=dataclasses.replace(cfg.can, send=False))
    rt = Runtime(Core(quiet, resolve(quiet)), bus, clock=clock, send=quiet.can.send)
    rt.run(duration=0.5)
    assert bus.sent == [] and rt.core.samples == 50 and rt.core.last is not None
    assert rt.core.last.valid


@pytest.mark.slow
def test_run_notifies_systemd_ready_watchdog_status_stopping():
    import socket

    name = f"to-test-run-notify-{os.getpid()}"
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind("\0" + name)
    sock.settimeout(30)
    env = dict(os.environ, NOTIFY_SOCKET="@" + name, WATCHDOG_USEC="200000")
    env.pop("WATCHDOG_PID", None)
    proc = subprocess.Popen(
        [sys.executable, "-m", "torque_observer.cli", "run", "-i", "virtual", "-c", "x"],
        env=env, stderr=subprocess.DEVNULL,
    )
    got: list[str] = []
    try:
        got.append(sock.recv(4096).decode())  # waits for the daemon's start-up
        sock.settimeout(2)
        t_end = time.monotonic() + 1.2
        while time.monotonic() < t_end:
            got.append(sock.recv(4096).decode())
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0
        got.append(sock.recv(4096).decode())
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        sock.close()
    assert got[0].startswith("READY=1\nSTATUS=100 Hz, starting")
    assert got.count("WATCHDOG=1") >= 8  # every 100 ms for 1.2 s
    assert any(g.startswith("STATUS=") for g in got[1:])
    assert got[-1] == "STOPPING=1"


def test_replay_progress_bar_knows_the_total(tmp_path, inputs, cfg, capsys):
    from torque_observer.replay import replay_file

    src = tmp_path / "in.blf"
    _write_log(src, inputs)
    res = replay_file(cfg, src, tmp_path / "out.log", show_progress=True)
    err = capsys.readouterr().err
    assert res.frames_in == 500 and "500/500" in err
