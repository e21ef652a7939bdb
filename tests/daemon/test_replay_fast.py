"""Replay's fast path (foreign frames reduced to their times in the reader) changes nothing.

A drive with foreign frames interleaved (90 % of the frames, standard and extended IDs, plus
the odd frames a real capture holds) is replayed in every format twice: through
:func:`~torque_observer.files.read_frames` (the default) and with ``--debug``-level logging,
which takes python-can's plain reader and hands every frame whole to the Core. The estimate
log, the CSV and the counts must be byte for byte the same, and the fast path must really have
skipped the foreign frames.
"""

from __future__ import annotations

import logging
from pathlib import Path

import can
import numpy as np
import pytest

from torque_observer.codec import resolve
from torque_observer.config import load_config
from torque_observer.decoding import Frame
from torque_observer.files import LogStats, read_frames, read_log
from torque_observer.inject import generate, with_foreign, write_log
from torque_observer.replay import replay_file, replay_ids
from torque_observer.sim import load_scenario

FORMATS = (".log", ".asc", ".blf", ".csv", ".trc", ".mf4")
CONFIG = Path(__file__).resolve().parents[2] / "config" / "simulated-car.yaml"


@pytest.fixture(scope="module")
def cfg():
    return load_config(CONFIG)


@pytest.fixture(scope="module")
def bus():
    """nominal-braking on a full bus, and odd frames: an input ID as an extended frame, a
    remote frame, an error frame, an estimate frame (a live daemon's log), a CAN FD frame."""
    traffic = with_foreign(generate(load_scenario("nominal-braking"), seed=4), 0.9, seed=3)
    odd = [
        can.Message(timestamp=2.0005, arbitration_id=0x100, is_extended_id=True, data=b"\0" * 8),
        can.Message(timestamp=2.5005, arbitration_id=0x321, is_extended_id=False,
                    is_remote_frame=True, dlc=8),
        can.Message(timestamp=3.0005, is_error_frame=True, dlc=0),
        can.Message(timestamp=3.5005, arbitration_id=0x200, is_extended_id=False,
                    data=b"\1" * 8),
        can.Message(timestamp=4.0005, arbitration_id=0x333, is_extended_id=False, is_fd=True,
                    data=b"\2" * 12),
    ]
    messages = sorted([*traffic.messages, *odd], key=lambda m: m.timestamp)
    return traffic.__class__(**{**vars(traffic), "messages": messages})


def _replay(cfg, src: Path, out: Path, plain: bool):
    logger = logging.getLogger("torque_observer.runtime")
    level = logger.level
    if plain:
        logger.setLevel(logging.DEBUG)
    try:
        return replay_file(cfg, src, out / "est.log", out / "est.csv", show_progress=False)
    finally:
        logger.setLevel(level)


@pytest.mark.parametrize("fmt", FORMATS)
def test_fast_and_plain_replay_are_byte_identical(cfg, bus, fmt, tmp_path):
    src = tmp_path / f"bus{fmt}"
    write_log(bus, src)
    fast, plain = tmp_path / "fast", tmp_path / "plain"
    fast.mkdir()
    plain.mkdir()
    a = _replay(cfg, src, fast, plain=False)
    b = _replay(cfg, src, plain, plain=True)
    assert a == b
    assert (fast / "est.log").read_bytes() == (plain / "est.log").read_bytes()
    assert (fast / "est.csv").read_bytes() == (plain / "est.csv").read_bytes()
    # the fast path did skip: every foreign frame (as python-can reads the file back) came as
    # its bare time, every other frame as python-can's message (a plain candump line's as a
    # Frame with its fields)
    keep = replay_ids(resolve(cfg))[0]
    items = list(read_frames(src, keep, LogStats()))
    whole = list(read_log(src))
    assert len(items) == len(whole) == a.frames_in and a.frames_out > 3000
    n_foreign = 0
    for item, m in zip(items, whole, strict=True):
        if not m.is_error_frame and (m.arbitration_id, m.is_extended_id) not in keep:
            assert item == m.timestamp
            n_foreign += 1
        else:
            assert isinstance(item, can.Message | Frame) and _fields(item) == _fields(m)
    assert n_foreign > 0.85 * len(items)


def _fields(m: can.Message) -> tuple:
    return (m.timestamp, m.arbitration_id, m.is_extended_id, m.is_error_frame,
            m.is_remote_frame, m.is_fd, m.dlc, bytes(m.data))


def test_candump_lines_python_can_reads_otherwise_take_its_parser(cfg, tmp_path):
    """Lines the fast parser leaves to python-can: bad hex in a foreign frame (skipped and
    counted as a bad line, not as a foreign frame), an odd-length payload, flags in the ID."""
    tr = generate(load_scenario("nominal-braking"), seed=4)
    src = tmp_path / "in.log"
    write_log(tr, src)
    lines = src.read_text().splitlines(keepends=True)
    odd = ["(1.000100) vcan0 321#ZZ11223344556677 R\n", "(1.000200) vcan0 321#123 R\n",
           "(1.000300) vcan0 40000321#1122 R\n", "(1.000400) vcan0 20000080#0000000000000000 R\n",
           "\n", "(1.000500) vcan0 7FF#\n"]
    k = next(i for i, ln in enumerate(lines) if ln.startswith("(1.0"))
    src.write_text("".join([*lines[:k], *odd, *lines[k:]]))
    fast, plain = tmp_path / "fast", tmp_path / "plain"
    fast.mkdir()
    plain.mkdir()
    a = _replay(cfg, src, fast, plain=False)
    b = _replay(cfg, src, plain, plain=True)
    assert a == b and a.skipped is not None and "skipped 1 unparsable" in a.skipped
    assert (fast / "est.log").read_bytes() == (plain / "est.log").read_bytes()


def test_a_drive_round_trips_through_mf4(cfg, tmp_path):
    """inject -> .mf4 -> replay: the frames and the estimates of inject -> .log -> replay.

    The two formats keep the frame times to different resolutions (.log: microseconds; MF4: a
    float64 of the absolute time, ~0.24 us at 1.7e9 s), so the times agree to 1 us and the
    estimates to that: the same validity on every tick, the speed within 1 mm/s, the torques
    within 0.05 N m on 99 % of the ticks."""
    tr = generate(load_scenario("nominal-braking"), seed=3)
    for fmt in (".log", ".mf4"):
        write_log(tr, tmp_path / f"rt{fmt}", start_time=1.7e9)
        replay_file(cfg, tmp_path / f"rt{fmt}", tmp_path / f"est{fmt}", tmp_path / f"{fmt}.csv",
                    show_progress=False)
    a, b = list(can.LogReader(str(tmp_path / "rt.log"))), list(can.LogReader(
        str(tmp_path / "rt.mf4")))
    assert [(m.arbitration_id, m.is_extended_id, bytes(m.data)) for m in a] == [
        (m.arbitration_id, m.is_extended_id, bytes(m.data)) for m in b]
    assert max(abs(x.timestamp - y.timestamp) for x, y in zip(a, b, strict=True)) < 1e-6
    ea = np.loadtxt(tmp_path / ".log.csv", delimiter=",", skiprows=1)
    eb = np.loadtxt(tmp_path / ".mf4.csv", delimiter=",", skiprows=1)
    assert ea.shape == eb.shape and len(ea) > 700
    assert (ea[:, :4] == eb[:, :4]).all()  # time, valid, degraded, reset
    assert np.abs(ea[:, 4] - eb[:, 4]).max() < 1e-3
    assert np.percentile(np.abs(ea[:, 5:9] - eb[:, 5:9]), 99) < 0.05
    # the estimates written as .mf4 read back as the .log ones
    out = list(can.LogReader(str(tmp_path / "est.mf4")))
    replay_file(cfg, tmp_path / "rt.mf4", tmp_path / "again.mf4", show_progress=False)
    ref = list(can.LogReader(str(tmp_path / "again.mf4")))
    assert len(out) > 3000 and [bytes(m.data) for m in out] == [bytes(m.data) for m in ref]


def test_calibration_reads_a_full_bus_as_the_plain_path(cfg, tmp_path):
    """calibrate's inputs (read_log_inputs) through the fast path: the same samples and counts."""
    from torque_observer.calibrate import LogQuality, read_log_inputs

    traffic = with_foreign(generate(load_scenario("brake-release"), seed=2), 0.9, seed=5)
    src = tmp_path / "br.blf"
    write_log(traffic, src)
    logger = logging.getLogger("torque_observer.runtime")
    out = []
    for level in (logging.NOTSET, logging.DEBUG):
        logger.setLevel(level)
        try:
            quality = LogQuality()
            out.append((read_log_inputs(cfg, src, quality), quality))
        finally:
            logger.setLevel(logging.NOTSET)
    (fast, qa), (plain, qb) = out
    assert qa == qb and qa.frames < 0.15 * len(traffic.messages)
    for a, b in zip(fast, plain, strict=True):
        assert a.shape == b.shape and len(a) > 500 and (a == b).all()
