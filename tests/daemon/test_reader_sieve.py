"""The readers' foreign-frame fast paths against python-can's own readers, line by line.

:func:`~torque_observer.files.read_frames` recognises a foreign data frame's line in candump
``.log``, ``.asc`` and ``.trc`` text by a regular expression before python-can sees it, and
takes only the plainest lines that way. These tests write lines of every kind near that edge
(case, spacing, ID lengths, flags in the ID, odd data, lower-case frame types, FD and remote
frames, junk) among good ones and hold the fast path to python-can's plain reader: the same
items in the same order (a foreign frame as python-can's timestamp of it, every other frame as
python-can's message), the same skipped lines, and the same error where python-can refuses.
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import can
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from torque_observer.compiled import load_pure
from torque_observer.decoding import CandumpPlain, Frame
from torque_observer.errors import FileError
from torque_observer.files import LogStats, read_frames, read_log

#: kept: two standard inputs, one extended; 0x1A3 also kept, to test the case of its digits
KEEP = frozenset({(0x100, False), (0x1A3, False), (0x18DAF110, True)})


def _fields(m: can.Message) -> tuple:
    return (m.timestamp, m.arbitration_id, m.is_extended_id, m.is_error_frame,
            m.is_remote_frame, m.is_fd, m.dlc, bytes(m.data), m.is_rx, m.channel)


def _outcome(fn, path: Path):
    """The items (or the error) and the skipped-line count of one reader."""
    stats = LogStats()
    try:
        items = list(fn(path, stats))
    except FileError as err:
        return ("error", str(err)), stats.skipped
    return items, stats.skipped


def _same_as_python_can(path: Path) -> int:
    """Assert the fast path reads ``path`` as python-can does; returns how many foreign frames
    it gave as bare timestamps."""
    fast, skipped_fast = _outcome(lambda p, s: read_frames(p, KEEP, s), path)
    plain, skipped_plain = _outcome(read_log, path)
    assert skipped_fast == skipped_plain
    if isinstance(plain, tuple):
        assert fast == plain
        return 0
    assert not isinstance(fast, tuple), fast
    assert len(fast) == len(plain)
    n = 0
    for item, m in zip(fast, plain, strict=True):
        if not m.is_error_frame and (m.arbitration_id, m.is_extended_id) not in KEEP:
            assert type(item) is float and item == m.timestamp
            n += 1
        else:  # a python-can message, or the plain line's Frame with python-can's fields
            assert isinstance(item, can.Message | Frame) and _fields(item) == _fields(m)
    return n


HEX = "0123456789abcdefABCDEF"
hexes = st.text(HEX, min_size=0, max_size=18)
ids = st.one_of(
    st.sampled_from(["100", "1A3", "1a3", "18DAF110", "18daf110", "00000100", "0100", "321",
                     "7FF", "1FFFFFFF", "20000080", "40000321", "ZZZ", "1234", "123456789"]),
    st.text(HEX, min_size=1, max_size=9))


@st.composite
def candump_line(draw) -> str:
    ts = draw(st.sampled_from(["1.000100", "2.5", "17.000000", "1e3", "x1.0", "3."]))
    channel = draw(st.sampled_from(["vcan0", "can1", "0", "12", "v c"]))
    data = draw(st.one_of(hexes, st.sampled_from(["R", "r8", "#1AABB", "ZZ", "+1"])))
    rx = draw(st.sampled_from(["", " R", " T", " r", " t", " X", "  R"]))
    sp = draw(st.sampled_from([" ", " ", " ", "  ", "\t"]))
    lead = draw(st.sampled_from(["", "", "", " "]))
    line = f"{lead}({ts}){sp}{channel} {draw(ids)}#{data}{rx}\n"
    return draw(st.sampled_from([line, line, line, line, "\n", "garbage\n"]))


_SLOW = settings(max_examples=150, deadline=None,
                 suppress_health_check=[HealthCheck.function_scoped_fixture])


@_SLOW
@given(st.lists(candump_line(), min_size=1, max_size=12))
def test_candump_lines_read_as_python_can_reads_them(tmp_path, lines):
    good = "(0.5) vcan0 100#1122334455667788 R\n(0.6) vcan0 555#11 R\n"
    src = tmp_path / "x.log"
    src.write_text(good + "".join(lines) + good)
    _same_as_python_can(src)


def _plain_pattern(keep: frozenset[tuple[int, bool]]):
    """The plainest candump line as a regular expression (the reader's before round 11):
    the reference of :class:`~torque_observer.decoding.CandumpPlain`. Groups: timestamp,
    channel, the ID when kept (None: foreign), data, direction."""
    kept = sorted({f"{i:08X}" if ext else f"{i:03X}" for i, ext in keep if ext or i <= 0xFFF})
    alt = "|".join("".join(f"[{c}{c.lower()}]" if c.isalpha() else c for c in k)
                   for k in kept) or "(?!)"
    h = "[0-9A-Fa-f]"
    return re.compile(rf"\(([0-9]+\.[0-9]+)\) ([!-~]+) (?:({alt})|{h}{{3}}|[01]{h}{{7}})#"
                      rf"((?:{h}{h})*)(?: ([RTrt]))?\n?", re.ASCII).fullmatch


PLAIN = _plain_pattern(KEEP)
PARSERS = [CandumpPlain(KEEP).parse, load_pure("decoding").CandumpPlain(KEEP).parse]


def _plain_agrees(line: str) -> None:
    """Both parsers (compiled, pure) read ``line`` as the pattern does, with python-can's
    fields for a kept frame."""
    m = PLAIN(line)
    for parse in PARSERS:
        got = parse(line)
        if m is None:
            assert got is None, (line, got)
            continue
        ts, _channel, cid, data, rx = m.groups()
        if cid is None:
            assert type(got) is float and got == float(ts), (line, got)
            continue
        want = list(can.CanutilsLogReader(io.StringIO(line)))
        assert len(want) == 1 and got is not None and type(got) is not float
        assert _fields(got) == _fields(want[0]), (line, got, want[0])
        assert (got.arbitration_id, got.is_extended_id, got.is_rx) == (
            int(cid, 16), len(cid) > 3, rx is None or rx in "rR")
        assert type(got.data) is bytes and got.data == bytes.fromhex(data)


#: a plain line's fields, and what goes wrong near each of them
stamps = st.sampled_from(["1.000100", "2.5", "17.000000", "0.0", "1e3", "x1.0", "3.", ".5",
                          "1..2", "1.2.3", "١.٢", "12", "(1.0", "1.0)", "-1.0", " 1.0"])
channels = st.sampled_from(["vcan0", "can1", "0", "12", "v c", "", "c#h", "ä", "c\x7f", "c\t",
                            "007", "x" * 20])
ids_edge = st.one_of(ids, st.sampled_from(["", "1a", "2000000F", "0000000g", "1A3 ", " 1A3",
                                           "0x1", "1_3", "+13"]))
datas = st.one_of(hexes, st.sampled_from(["R", "RR", "r8", "#1AABB", "ZZ", "+1", "11 22",
                                          " 11", "11 ", "1122\t", "١١", "1\n1", "0x"]))
ends = st.sampled_from(["", "\n", " R", " T", " r", " t", " R\n", " X", "  R", " R ", " RT",
                        "\n\n", "\r\n", " \n", "R"])


@settings(max_examples=3000, deadline=None)
@given(stamps, st.sampled_from([" ", " ", "  ", "\t", ""]), channels,
       st.sampled_from([" ", " ", "  ", ""]), ids_edge, st.sampled_from(["#", "#", "##", ""]),
       datas, ends, st.sampled_from(["(", "(", " (", ""]))
def test_the_plain_line_parser_reads_what_the_pattern_matches(stamp, sp1, channel, sp2, cid,
                                                               hash_, data, end, lead):
    _plain_agrees(f"{lead}{stamp}){sp1}{channel}{sp2}{cid}{hash_}{data}{end}")


@settings(max_examples=1500, deadline=None)
@given(st.text(st.sampled_from("()0123456789.abcdefABCDEF# RTrtvcanx\n\t"), max_size=60))
def test_the_plain_line_parser_on_junk(line):
    _plain_agrees(line)
    _plain_agrees("(1.5) vcan0 " + line)
    _plain_agrees("(1.5) vcan0 1A3#" + line)


def test_the_plain_line_parser_on_its_edges():
    """Lines of every kind the pattern takes or refuses by one character; the control that
    the cases above reach all three answers."""
    lines = ["(1.5) vcan0 1A3#1122 R\n", "(1.5) vcan0 1a3#\n", "(1.5) 0 18DAF110#01 T",
             "(1.5) vcan0 555#11", "(1.5) vcan0 18daf111#0011223344556677\n",
             "(1.5) vcan0 1A3# R\n", "(1.5) vcan0 1A3#11  R\n", "(1.5) vcan0 1A3#11 \n",
             "(1.5) vcan0 20000080#00\n", "(1.5) vcan0 1A3#1\n", "(1.5)  vcan0 1A3#11\n",
             "(1.5) vcan0 1A3#11\n\n", "(1.5) v\x7f 1A3#11\n", "(1.5) vcan0 1A3#11 22\n",
             "(1.5) vcan0 1A3# 11\n", "(1.5) vcan0 1A3#11\t\n", "(1.5) vcan0 1A3#R\n"]
    kinds = set()
    for line in lines:
        _plain_agrees(line)
        got = PARSERS[0](line)
        kinds.add("none" if got is None else type(got).__name__)
    assert kinds == {"none", "float", "Frame"}


def test_plain_candump_foreign_lines_take_the_fast_path(tmp_path):
    """The control of the test above: the plain foreign lines really are bare times."""
    src = tmp_path / "x.log"
    src.write_text("(0.5) vcan0 100#1122 R\n(0.6) vcan0 555#11 R\n(0.7) can1 0ABCDEF1#\n"
                   "(0.8) vcan0 1a3#00 T\n(0.9) vcan0 20000080#0000000000000000 R\n"
                   "(1.0) vcan0 40000321#1122 R\n(1.1) vcan0 18daf110#01 R\n")
    # 555, 0ABCDEF1 and 40000321 (python-can drops the flag bit: 0x321, extended) are
    # foreign; 20000080 is an error frame, 1a3 and 18daf110 are kept in any case
    assert _same_as_python_can(src) == 3


def _traffic() -> list[can.Message]:
    out = []
    for k in range(40):
        t = 1.0 + 0.001 * k
        out.append(can.Message(timestamp=t, arbitration_id=0x100, is_extended_id=False,
                               data=bytes([k, 1, 2, 3, 4, 5, 6, 7])))
        out.append(can.Message(timestamp=t + 0.0002, arbitration_id=0x555 + k,
                               is_extended_id=False, data=bytes([k] * (k % 9))))
        out.append(can.Message(timestamp=t + 0.0004, arbitration_id=0x18DAF110 + k % 2,
                               is_extended_id=True, data=b"\xaa\xbb"))
    return out


def _written(path: Path) -> list[str]:
    with can.Logger(str(path)) as w:
        for m in _traffic():
            w.on_message_received(m)
    return path.read_text().splitlines(keepends=True)


#: edits of an .asc data line that python-can reads otherwise (or not at all)
ASC_EDITS = [
    lambda ln: ln.replace(" Rx ", " rx "), lambda ln: ln.replace(" d ", " D "),
    lambda ln: ln.replace(" d ", " r "), lambda ln: ln.replace("Rx", "Rx  "),
    lambda ln: ln.replace(" 1  ", " 1 "), lambda ln: ln.replace(" 1  ", " X  "),
    lambda ln: ln[:-1] + " 99\n", lambda ln: ln.replace(" d ", " d 9 "),
    lambda ln: ln.replace(" d ", " d Z"), lambda ln: ln.lower(), lambda ln: ln.upper(),
    lambda ln: ln.replace("x ", "X "), lambda ln: "   " + ln, lambda ln: ln.rstrip() + "  \n",
    lambda ln: ln.replace(".", ","), lambda ln: "// " + ln, lambda ln: ln.replace(" d 0", " d 0 "),
]

#: edits of a .trc data line
TRC_EDITS = [
    lambda ln: ln.replace(" DT ", " dt "), lambda ln: ln.replace(" DT ", " FD "),
    lambda ln: ln.replace(" DT ", " RR "), lambda ln: ln.replace(" Rx ", " rx "),
    lambda ln: ln.replace(" -  ", " x  "), lambda ln: ln.replace(" 1  ", " a  "),
    lambda ln: ln[:-1] + " 9Z\n", lambda ln: ln.replace("    ", " "), lambda ln: ln.lower(),
    lambda ln: ln.rstrip() + "   \n", lambda ln: ";" + ln, lambda ln: ln.replace(".", ","),
    lambda ln: ln.replace(" 8  ", " 0  "), lambda ln: ln.replace(" 8  ", " 12  "),
]


@pytest.mark.parametrize("fmt, edits", [(".asc", ASC_EDITS), (".trc", TRC_EDITS)])
def test_text_logs_read_as_python_can_reads_them(tmp_path, fmt, edits):
    """Each edit applied to some data lines of a python-can log, one file per edit; and the
    unedited file, whose foreign lines must take the fast path."""
    lines = _written(tmp_path / f"w{fmt}")
    body = [i for i, ln in enumerate(lines) if ln.strip() and ln.lstrip()[:1].isdigit()
            and "Start of" not in ln]
    assert len(body) >= 100
    src = tmp_path / f"x{fmt}"
    src.write_text("".join(lines))
    assert _same_as_python_can(src) >= 40  # the plain lines: foreign frames as bare times
    for e, edit in enumerate(edits):
        edited = list(lines)
        for i in body[5 + e % 3::7]:
            edited[i] = edit(edited[i])
        src.write_text("".join(edited))
        _same_as_python_can(src)


def test_a_long_run_of_foreign_frames_is_read_in_order(tmp_path):
    """More foreign frames in a row than a sieve holds back: python-can reads the rest whole,
    the order stays the file's."""
    msgs = [can.Message(timestamp=1.0 + 1e-4 * k, arbitration_id=0x555, is_extended_id=False,
                        data=b"\1\2") for k in range(10000)]
    msgs.append(can.Message(timestamp=2.5, arbitration_id=0x100, is_extended_id=False,
                            data=b"\0" * 8))
    for fmt in (".asc", ".trc"):
        src = tmp_path / f"long{fmt}"
        with can.Logger(str(src)) as w:
            for m in msgs:
                w.on_message_received(m)
        assert _same_as_python_can(src) == 10000
