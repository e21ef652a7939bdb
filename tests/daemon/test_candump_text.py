"""Replay's candump ``-L`` text against python-can's ``CanutilsLogWriter``, byte for byte.

The project writes ``.log`` output with its own formatter (``encoding.candump_line`` under
``files.CandumpWriter``, and ``encoding.CandumpLines``, which takes a tick's sealed frames as
words, without frame objects); python-can's writer is the reference: random frames (standard
and extended IDs, 0-8 bytes, timestamps of many magnitudes and out of order, channels by name,
number or none, received and sent, and the odd remote, error and FD frame that python-can's
own code writes) must give the same text. Each for the compiled module and its pure source.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import can
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import torque_observer.encoding as compiled_encoding
from torque_observer.compiled import load_pure
from torque_observer.config import load_config
from torque_observer.files import CandumpWriter, DataFrame
from torque_observer.inject import generate, write_log
from torque_observer.replay import replay_file, run_replay
from torque_observer.sim import load_scenario

MODULES = [compiled_encoding, load_pure("encoding")]
IDS = ["compiled", "pure"]
CONFIG = Path(__file__).resolve().parents[2] / "config" / "simulated-car.yaml"

#: timestamps of many magnitudes: log times, epoch times, tiny, huge, negative, ties at 1e-6
stamps = st.one_of(
    st.floats(min_value=0.0, max_value=1e4),
    st.floats(min_value=1.6e9, max_value=1.8e9),
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from([0.0, -0.0, 5e-324, 0.0000005, 0.0000015, 1.0000005, 2.5e-7, 1e22,
                     1699999999.9999995, 123.4567895, math.nan, math.inf, -math.inf]),
    st.integers(min_value=0, max_value=10 ** 6).map(lambda k: k * 0.01),
)
channels = st.one_of(st.none(), st.sampled_from(["vcan0", "can1", "0", "7", "any name", ""]),
                     st.integers(min_value=0, max_value=12))


@st.composite
def frames(draw: st.DrawFn) -> can.Message:
    extended = draw(st.booleans())
    can_id = draw(st.integers(0, 0x1FFFFFFF if extended else 0x7FF))
    data = draw(st.binary(min_size=0, max_size=8))
    kind = draw(st.sampled_from(["data"] * 8 + ["remote", "error", "fd"]))
    ts = draw(st.one_of(stamps, st.none())) if kind == "data" else draw(stamps)
    ch = draw(channels)
    rx = draw(st.booleans())
    if kind == "remote":
        return can.Message(timestamp=ts, arbitration_id=can_id, is_extended_id=extended,
                           is_remote_frame=True, dlc=len(data), channel=ch, is_rx=rx)
    if kind == "error":
        return can.Message(timestamp=ts, is_error_frame=True, channel=ch, is_rx=rx)
    if kind == "fd":
        return can.Message(timestamp=ts, arbitration_id=can_id, is_extended_id=extended,
                           is_fd=True, data=data * 2, bitrate_switch=draw(st.booleans()),
                           channel=ch, is_rx=rx)
    if draw(st.booleans()):  # the frame type the reader and the codec make
        return DataFrame(ts, can_id, extended, bytearray(data), is_rx=rx, channel=ch)
    return can.Message(timestamp=ts, arbitration_id=can_id, is_extended_id=extended,
                       data=data, channel=ch, is_rx=rx)


def _python_can(msgs: list[can.Message], channel: str) -> str:
    out = io.StringIO()
    writer = can.CanutilsLogWriter(out, channel=channel)
    for m in msgs:
        writer.on_message_received(m)
    return out.getvalue()


@settings(max_examples=400, deadline=None)
@given(msgs=st.lists(frames(), max_size=12), channel=st.sampled_from(["vcan0", "0", "can2"]))
def test_the_writer_writes_what_python_can_writes(msgs, channel):
    out = io.StringIO()
    writer = CandumpWriter(out, channel=channel)
    for m in msgs:
        writer.on_message_received(m)
    writer.flush_lines()
    assert out.getvalue() == _python_can(msgs, channel)


def _words(data: bytes) -> tuple[int, int]:
    padded = bytes(data) + bytes(8 - len(data))
    return int.from_bytes(padded[:4], "little"), int.from_bytes(padded[4:], "little")


@pytest.mark.parametrize("enc", MODULES, ids=IDS)
@settings(max_examples=300, deadline=None)
@given(ticks=st.lists(st.tuples(stamps, st.lists(st.tuples(
    st.booleans(), st.integers(0, 0x7FF), st.binary(min_size=0, max_size=8),
    st.booleans()), min_size=1, max_size=8)), min_size=1, max_size=10),
    channel=st.sampled_from(["vcan0", "can0", "x"]))
def test_lines_of_sealed_words_are_python_cans_lines(enc, ticks, channel):
    """:class:`CandumpLines` (frames as words or as payloads, a few lines per write) against
    python-can's writer given the transmitted frames, stamps out of order included."""
    out = io.StringIO()
    lines = enc.CandumpLines(channel, out)
    ref = []
    senders: dict[tuple[int, bool], object] = {}
    for t, tick in ticks:
        lines.begin(t)
        for extended, can_id, data, as_words in tick:
            tx = senders.setdefault((can_id, extended), enc.Sender(can_id, extended, bytes(16)))
            if as_words:
                lines.words(tx, *_words(data), len(data))
            else:
                lines.data((can_id, extended, bytearray(data)))
            ref.append(DataFrame(t, can_id, extended, bytearray(data), is_rx=False))
        if len(lines.parts) > 5:
            lines.flush()
    lines.flush()
    assert lines.count == len(ref)
    assert out.getvalue() == _python_can(ref, channel)


@pytest.mark.parametrize("enc", MODULES, ids=IDS)
@given(data=st.binary(min_size=0, max_size=8))
def test_hex_words_is_bytes_hex_upper(enc, data):
    assert enc.hex_words(*_words(data), len(data)) == data.hex().upper()


@settings(max_examples=100, deadline=None)
@given(before=st.lists(frames(), max_size=4), after=st.lists(frames(), max_size=4),
       t=stamps, payload=st.binary(min_size=2, max_size=8))
def test_the_writers_lines_and_frames_interleave_as_python_can(before, after, t, payload):
    """Frames through the writer and through its :meth:`CandumpWriter.lines` in any order:
    the same lines, in the same order, with the first stamp shared, as python-can's writer
    given all of them."""
    out = io.StringIO()
    writer = CandumpWriter(out)
    for m in before:
        writer.on_message_received(m)
    lines = writer.lines()
    lines.begin(t)
    tx = compiled_encoding.Sender(0x200, False, bytes(16))
    lines.words(tx, *_words(payload), len(payload))
    for m in after:
        writer.on_message_received(m)
    writer.flush_lines()
    ref = [*before, DataFrame(t, 0x200, False, bytearray(payload), is_rx=False), *after]
    assert out.getvalue() == _python_can(ref, "vcan0")


def test_a_replays_log_is_python_cans_writer_of_its_frames(tmp_path):
    """replay's ``.log`` (a tick's frames sealed into candump text, no frame objects) is what
    python-can's writer makes of the frames :func:`run_replay` emits for the same drive."""
    cfg = load_config(CONFIG)
    src = tmp_path / "drive.log"
    write_log(generate(load_scenario("nominal-braking"), seed=5), src)
    out = tmp_path / "est.log"
    res = replay_file(cfg, src, out, show_progress=False)
    from torque_observer.files import read_log

    text = io.StringIO()
    ref = can.CanutilsLogWriter(text)

    def emit(frame: can.Message) -> None:
        frame.is_rx = False
        ref.on_message_received(frame)

    ref_res = run_replay(cfg, read_log(src), emit)
    assert res.frames_out == ref_res.frames_out > 1000
    assert out.read_text() == text.getvalue()


@pytest.mark.parametrize("enc", MODULES, ids=IDS)
@settings(max_examples=2000, deadline=None)
@given(t=st.one_of(stamps, st.floats(min_value=1.0, max_value=2.0 ** 31),
                   st.integers(0, 1 << 52).map(lambda k: 1.0 + k * 2.0 ** -52)))
def test_stamp_text_is_format_f(enc, t):
    assert enc.stamp_text(t) == f"{t:f}"


@pytest.mark.parametrize("enc", MODULES, ids=IDS)
def test_stamp_text_rounds_ties_to_even_and_carries(enc):
    """Exact ties (a fraction of k / 128: 7 812.5 microseconds apart), the carry into the
    seconds (x.9999995 and up), the edges of the typed range and a tick grid's times."""
    cases = [1.0 + k / 128 for k in range(128)] + [1.0, 2.0 ** 31 - 2.0 ** -21, 2.0 ** 31,
                                                    1.9999995, 999.9999995, 1699999999.9999995]
    cases += [1.0 + k / 2 ** 20 for k in range(0, 2 ** 20, 97)]
    cases += [12.345 + k * 0.01 for k in range(20000)]
    for t in cases:
        assert enc.stamp_text(t) == f"{t:f}", t
