"""Files are never lost and bad input is one line: :mod:`torque_observer.files` and its users.

Each input case is a real file of the format (written by the injector, then cut, emptied or
overwritten with garbage) replayed through the CLI; each must exit 1 with one error line, or
(candump text) skip and count the bad lines. Outputs: an existing file survives a failed write
byte for byte, and an output that is the input (by name, symbolic or hard link) is refused.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from torque_observer.cli import main
from torque_observer.errors import FileError
from torque_observer.files import LogStats, atomic_output, read_log, refuse_same
from torque_observer.inject import generate, write_log
from torque_observer.sim import load_scenario

FORMATS = (".log", ".asc", ".blf", ".csv", ".trc", ".mf4")


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> dict[str, Path]:
    """nominal-braking in every format python-can writes."""
    d = tmp_path_factory.mktemp("logs")
    traffic = generate(load_scenario("nominal-braking"), seed=5)
    out = {}
    for fmt in FORMATS:
        write_log(traffic, d / f"nb{fmt}")
        out[fmt] = d / f"nb{fmt}"
    return out


def _replay(capsys, src: Path | str, out: Path | str) -> tuple[int, list[str]]:
    rc = main(["replay", "-q", str(src), "-o", str(out), "--no-progress"])
    return rc, capsys.readouterr().err.strip().splitlines()


def _one_line(capsys, src: Path | str, out: Path | str) -> str:
    rc, err = _replay(capsys, src, out)
    assert rc == 1 and len(err) == 1, (rc, err)
    assert err[0].startswith("torque-observer replay: error: "), err
    return err[0]


@pytest.mark.parametrize("fmt", FORMATS)
def test_every_format_replays_whole(logs, fmt, tmp_path, capsys):
    """The control of the cases below: the unbroken files replay with exit 0."""
    rc, err = _replay(capsys, logs[fmt], tmp_path / "out.log")
    assert rc == 0 and err == []
    assert len((tmp_path / "out.log").read_text().splitlines()) > 3000


@pytest.mark.parametrize("fmt", FORMATS)
def test_an_empty_file_is_one_line(fmt, tmp_path, capsys):
    src = tmp_path / f"empty{fmt}"
    src.write_bytes(b"")
    assert _one_line(capsys, src, tmp_path / "out.log").endswith(f"empty{fmt}: is empty")


@pytest.mark.parametrize("fmt", FORMATS)
def test_garbage_is_one_line(fmt, tmp_path, capsys):
    src = tmp_path / f"garbage{fmt}"
    src.write_bytes(os.urandom(1) + bytes(range(256)) * 20 + b"\n")
    line = _one_line(capsys, src, tmp_path / "out.log")
    assert f"garbage{fmt}" in line


@pytest.mark.parametrize("fmt", [".asc", ".blf", ".csv", ".trc", ".mf4"])
def test_a_file_cut_mid_frame_is_one_line(logs, fmt, tmp_path, capsys):
    data = logs[fmt].read_bytes()
    src = tmp_path / f"cut{fmt}"
    src.write_bytes(data[: len(data) // 2 + 7])
    assert "truncated" in _one_line(capsys, src, tmp_path / "out.log")


def test_an_asc_cut_at_a_line_end_is_one_line(logs, tmp_path, capsys):
    lines = logs[".asc"].read_text().splitlines(keepends=True)
    src = tmp_path / "cut.asc"
    src.write_text("".join(lines[: len(lines) // 2]))
    assert "no closing 'End TriggerBlock' line" in _one_line(capsys, src, tmp_path / "out.log")


def test_candump_text_skips_and_counts_bad_lines(logs, tmp_path, capsys):
    lines = logs[".log"].read_text().splitlines(keepends=True)
    src = tmp_path / "bad.log"
    src.write_text("".join([lines[0], "100##\n", *lines[1:40], "garbage here\n", *lines[40:]]))
    rc = main(["replay", str(src), "-o", str(tmp_path / "out.log"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 0
    assert "bad.log: skipped 2 unparsable line(s) (first: line 2: " in err
    stats = LogStats()
    assert sum(1 for _ in read_log(src, stats)) == len(lines)  # every good frame still read
    assert stats.skipped == 2


def test_a_100_hash_hash_line_alone_is_one_line(tmp_path, capsys):
    src = tmp_path / "x.log"
    src.write_text("100##\n")
    assert "x.log: no CAN frames (1 unparsable lines, line 1: " in _one_line(
        capsys, src, tmp_path / "out.log")


def test_dev_zero_is_one_line(tmp_path, capsys):
    link = tmp_path / "zero.log"
    link.symlink_to("/dev/zero")
    for src in ("/dev/zero", link):
        assert "is not a regular file" in _one_line(capsys, src, tmp_path / "out.log")


def test_a_truth_csv_is_no_input_log(logs, tmp_path, capsys):
    from torque_observer.inject import write_truth_csv

    truth = tmp_path / "truth.csv"
    write_truth_csv(generate(load_scenario("nominal-braking")), truth)
    line = _one_line(capsys, truth, tmp_path / "out.log")
    assert "not a python-can CSV log" in line and "truth" in line


def test_an_unknown_suffix_is_one_line(logs, tmp_path, capsys):
    assert "unknown log format '.txt'" in _one_line(capsys, logs[".log"], tmp_path / "out.txt")
    src = tmp_path / "x.txt"
    src.write_text("(1.0) vcan0 100#00\n")
    assert "unknown log format '.txt'" in _one_line(capsys, src, tmp_path / "out.log")


# ------------------------------------------------------------------------------ outputs


def test_output_equal_to_input_is_refused_also_through_links(logs, tmp_path, capsys):
    src = tmp_path / "in.log"
    src.write_bytes(logs[".log"].read_bytes())
    before = src.read_bytes()
    (tmp_path / "sym.log").symlink_to(src)
    os.link(src, tmp_path / "hard.log")
    for out in (src, tmp_path / "sym.log", tmp_path / "hard.log"):
        assert "refusing to overwrite it" in _one_line(capsys, src, out)
    assert src.read_bytes() == before


def test_a_failed_replay_leaves_the_existing_output_as_it_was(logs, tmp_path, capsys):
    out, table = tmp_path / "out.log", tmp_path / "out.csv"
    out.write_text("precious\n")
    table.write_text("precious too\n")
    data = logs[".csv"].read_bytes()
    bad = tmp_path / "bad.csv"
    bad.write_bytes(data[: len(data) // 2] + b"\nnot,a,frame,at,all,x,y\n")
    rc = main(["replay", "-q", str(bad), "-o", str(out), "--csv", str(table), "--no-progress"])
    assert rc == 1
    assert out.read_text() == "precious\n" and table.read_text() == "precious too\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv", "out.csv", "out.log"]


def test_atomic_output_keeps_the_mode_and_removes_the_temporary_on_error(tmp_path):
    target = tmp_path / "x.txt"
    target.write_text("old")
    target.chmod(0o640)
    with pytest.raises(RuntimeError), atomic_output(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("fails half way")
    assert target.read_text() == "old" and list(tmp_path.iterdir()) == [target]
    with atomic_output(target) as tmp:
        assert tmp.parent == target.parent and tmp.suffix == ".txt" and tmp != target
        tmp.write_text("new")
    assert target.read_text() == "new" and (target.stat().st_mode & 0o777) == 0o640


def test_refuse_same_compares_inodes(tmp_path):
    a = tmp_path / "a"
    a.write_text("x")
    (tmp_path / "b").write_text("x")  # same content, another file: allowed
    refuse_same(tmp_path / "b", [a])
    refuse_same(tmp_path / "new", [a])
    with pytest.raises(FileError, match="is the input"):
        refuse_same(tmp_path / "." / "a", [a])


def test_inject_into_a_missing_directory_is_one_line(tmp_path, capsys):
    rc = main(["inject", "--scenario", "nominal-braking", "--log",
               str(tmp_path / "nonexistent" / "x.log")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1
    assert err[0].endswith("x.log: cannot write: No such file or directory")


def test_inject_keeps_an_existing_log_when_the_truth_cannot_be_written(tmp_path, capsys):
    log = tmp_path / "x.log"
    rc = main(["inject", "--scenario", "nominal-braking", "--log", str(log),
               "--truth", str(tmp_path / "x.log")])
    assert rc == 1 and not log.exists()
    assert "--log, --truth and --plot must be different files" in capsys.readouterr().err


def test_evaluate_into_an_unwritable_place_is_one_line(capsys):
    rc = main(["evaluate", "nominal-braking", "--no-plots", "-o", "/proc/x"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1
    assert err[0].startswith("torque-observer evaluate: error: /proc/x: cannot create")


def test_an_mf4_cut_in_its_header_is_one_line(logs, tmp_path, capsys):
    """asammdf reads the block tree on opening: a file cut anywhere in it fails there, and the
    half-opened reader's own complaint when freed does not follow the error line."""
    src = tmp_path / "cut.mf4"
    src.write_bytes(logs[".mf4"].read_bytes()[:200])
    assert "cut.mf4: truncated or damaged MDF 4 file" in _one_line(capsys, src,
                                                                    tmp_path / "out.log")


def test_mf4_without_asammdf_is_one_line(logs, tmp_path, capsys, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "asammdf" else real(name, *a))
    assert "needs asammdf (the mf4 extra)" in _one_line(capsys, logs[".mf4"], tmp_path / "o.log")
    assert "needs asammdf (the mf4 extra)" in _one_line(capsys, logs[".log"], tmp_path / "o.mf4")


@settings(max_examples=100, deadline=None)
@given(frames=st.lists(st.tuples(
    st.one_of(st.none(), st.floats(-1.0, 5.0), st.integers(0, 5)),  # timestamp
    st.integers(0, 0x1FFFFFFF), st.booleans(), st.booleans(),  # ID, extended, rx
    st.sampled_from(("data", "data", "data", "error", "remote", "fd")),
    st.sampled_from((None, None, None, 0, "1", "can2")),  # the frame's channel
    st.binary(max_size=8)), min_size=1, max_size=12),
    channel=st.sampled_from(("vcan0", "0", 3)))
def test_candump_writer_writes_python_cans_text(frames, channel):
    """The project's candump writer and python-can's give the same text for every frame:
    earlier stamps than the first, error, remote and FD frames, channels of their own."""
    import io

    import can

    from torque_observer.files import CandumpWriter

    ours, theirs = io.StringIO(), io.StringIO()
    a, b = CandumpWriter(ours, channel=channel), can.CanutilsLogWriter(theirs, channel=channel)
    for ts, cid, ext, rx, kind, ch, data in frames:
        msg = can.Message(timestamp=ts, arbitration_id=cid if ext else cid & 0x7FF,
                          is_extended_id=ext, is_rx=rx, is_error_frame=kind == "error",
                          is_remote_frame=kind == "remote", is_fd=kind == "fd", channel=ch,
                          data=None if kind == "remote" else data, check=False)
        if ts is None:
            msg.timestamp = None  # type: ignore[assignment]
        a.on_message_received(msg)
        b.on_message_received(msg)
    assert ours.getvalue() == theirs.getvalue() and ours.getvalue().count("\n") == len(frames)
