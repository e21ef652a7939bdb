"""Reading CAN logs and writing outputs so that no file is ever lost or half written.

Every output of the commands (replay's log and CSV, the injector's log, truth and plot, the
evaluation's tables and figures, the calibration snippet and plots) goes through
:func:`atomic_output`: it is written to a temporary file in the target's own directory and
renamed over the target only when writing succeeded, so a failure leaves an existing file as it
was and never a truncated one; an output that is one of the command's inputs (also through a
symbolic or hard link: same device and inode) is refused before anything is opened.

Every CAN log input goes through :func:`read_log`, which turns what python-can's readers raise
on an unreadable, empty, truncated or garbage file into one :class:`FileError` line. The
candump ``-L`` text format (``.log`` and ``-`` for stdin) is read line by line with python-can's
own parser; a line it cannot parse is skipped and counted (the reader resynchronises on the next
line), so one bad line does not end a capture.
"""

from __future__ import annotations

import contextlib
import gc
import importlib.util
import io
import locale
import os
import re
import stat
import sys
import tempfile
from base64 import b64decode
from collections.abc import Collection, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, cast

import can
from can.io.trc import TRCFileVersion

from .decoding import CandumpPlain, Frame
from .encoding import CandumpLines, candump_head, candump_line
from .errors import FileError

#: the name that means stdin (as an input) or stdout (as an output), candump -L text format
STDIO = "-"

#: suffixes python-can reads (can.LogReader) and writes (can.Logger)
LOG_SUFFIXES = (".log", ".asc", ".blf", ".csv", ".trc", ".mf4")


def _reason(err: OSError) -> str:
    return err.strerror or str(err)


def refuse_same(out: str | Path, inputs: Iterable[str | Path]) -> None:
    """Raise :class:`FileError` when ``out`` is one of ``inputs`` (same device and inode)."""
    if str(out) == STDIO:
        return
    try:
        o = os.stat(out)
    except OSError:
        return  # does not exist yet: cannot be an input
    for inp in inputs:
        if str(inp) == STDIO:
            continue
        try:
            i = os.stat(inp)
        except OSError:
            continue
        if (o.st_dev, o.st_ino) == (i.st_dev, i.st_ino):
            raise FileError(f"{out}: is the input {inp}; refusing to overwrite it")


def _mode_for(path: Path) -> int:
    """The permission bits a new file at ``path`` would get (an existing one keeps its own)."""
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


@contextlib.contextmanager
def atomic_output(path: str | Path, inputs: Iterable[str | Path] = (),
                  log: bool = False) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it over ``path`` if the block succeeds.

    The temporary name keeps ``path``'s suffixes (python-can and matplotlib choose the format by
    them). On any exception the temporary file is removed and ``path`` is untouched. Raises
    :class:`FileError` when the directory cannot take a file, ``path`` is one of ``inputs``, or
    (``log``) python-can cannot write a log of ``path``'s suffix.
    """
    p = Path(path)
    refuse_same(p, inputs)
    if log:
        check_output_format(p)
    if p.is_dir():
        raise FileError(f"{p}: is a directory")
    suffix = "".join(Path(p.name).suffixes[-2:])
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{p.name}.", suffix=suffix,
                                        dir=p.parent if str(p.parent) else ".")
    except OSError as err:
        raise FileError(f"{p}: cannot write: {_reason(err)}") from err
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.chmod(tmp, _mode_for(p))
        os.replace(tmp, p)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        if isinstance(err, FileError | BrokenPipeError):  # a pipe's reader left: not this file
            raise
        raise FileError(f"{p}: cannot write: {_reason(err)}") from err
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def output_dir(path: str | Path) -> Path:
    """Create the output directory ``path`` (and its parents); :class:`FileError` if it cannot."""
    d = Path(path)
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise FileError(f"{d}: cannot create the directory: {_reason(err)}") from err
    return d


def write_text(path: str | Path, text: str, inputs: Iterable[str | Path] = ()) -> None:
    """Write ``text`` (UTF-8) to ``path`` through :func:`atomic_output`."""
    with atomic_output(path, inputs) as tmp:
        tmp.write_text(text, encoding="utf-8")


# ----------------------------------------------------------------------------- reading logs


@dataclass
class LogStats:
    """What :func:`read_log` skipped: candump text lines it could not parse."""

    skipped: int = 0
    first_bad: str = ""  #: "line N: what was wrong" of the first skipped line


class _Lines:
    """A text file's lines, numbered, shared by the successive parsers after a bad line."""

    def __init__(self, fh: IO[str]) -> None:
        self.fh = fh
        self.lineno = 0

    def __iter__(self) -> Iterator[str]:
        for line in self.fh:
            self.lineno += 1
            yield line

    def close(self) -> None:
        """python-can's reader closes its file when it stops; the caller owns this one."""


def _canutils(fh: IO[str], stats: LogStats) -> Iterator[can.Message]:
    """candump ``-L`` text with python-can's parser; a bad line is skipped and counted."""
    lines = _Lines(fh)
    source = iter(lines)

    class _Rest:  # the rest of the lines, for a fresh parser after a bad one
        def __iter__(self) -> Iterator[str]:
            return source

        def close(self) -> None:
            pass

    while True:
        try:
            yield from can.CanutilsLogReader(_Rest())  # type: ignore[arg-type]
            return
        except (ValueError, IndexError, TypeError) as err:
            stats.skipped += 1
            if not stats.first_bad:
                stats.first_bad = f"line {lines.lineno}: {err}"


def check_input(path: str | Path) -> None:
    """Raise :class:`FileError` unless ``path`` (or ``-``) looks like a readable CAN log."""
    if str(path) == STDIO:
        return
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError as err:
        raise FileError(f"{path}: not found") from err
    except OSError as err:
        raise FileError(f"{path}: cannot read: {_reason(err)}") from err
    if stat.S_ISDIR(st.st_mode):
        raise FileError(f"{path}: is a directory, not a CAN log")
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISFIFO(st.st_mode)):
        raise FileError(f"{path}: is not a regular file (a device?), not a CAN log")
    if stat.S_ISREG(st.st_mode) and st.st_size == 0:
        raise FileError(f"{path}: is empty")
    fmt = _format(path)
    if fmt not in LOG_SUFFIXES:
        raise FileError(f"{path}: unknown log format {path.suffix or '(no suffix)'!r}; use one "
                        f"of {', '.join(LOG_SUFFIXES)}, or - for candump -L text on stdin")
    if stat.S_ISREG(st.st_mode) and fmt in (".asc", ".csv", ".trc") and path.suffix != ".gz":
        try:
            _check_text(path, fmt)
        except FileError:
            raise
        except OSError as err:
            raise FileError(f"{path}: cannot read: {_reason(err)}") from err


#: the header line of python-can's CSV log format
CSV_HEADER = "timestamp,arbitration_id,extended,remote,error,dlc,data"


def _check_text(path: Path, fmt: str) -> None:
    """A text log cut off mid-line, an ASC without its closing line, a CSV of another kind."""
    with path.open("rb") as fh:
        head = fh.readline(4096).decode("utf-8", "replace").strip()
        fh.seek(max(0, os.fstat(fh.fileno()).st_size - 4096))
        tail = fh.read()
    if fmt == ".csv" and head != CSV_HEADER:
        raise FileError(f"{path}: not a python-can CSV log: its header is {head[:60]!r}, not "
                        f"{CSV_HEADER!r} (a truth or estimate table is no input log)")
    if not tail.endswith(b"\n"):
        raise FileError(f"{path}: truncated: the last line is cut off")
    if fmt == ".asc" and not tail.rstrip().splitlines()[-1].startswith(b"End TriggerBlock"):
        raise FileError(f"{path}: truncated: no closing 'End TriggerBlock' line")


def _format(path: Path) -> str:
    """The log format's suffix (``.log`` of ``x.log`` and of a compressed ``x.log.gz``)."""
    sfx = [s.lower() for s in path.suffixes]
    if sfx and sfx[-1] == ".gz":
        sfx.pop()
    return sfx[-1] if sfx else ""


def _blf_truncated(path: Path, reader: Any) -> bool:
    """A BLF header states the file's size; a shorter file was cut off."""
    size = getattr(reader, "file_size", None)
    try:
        return isinstance(size, int) and size > 0 and os.stat(path).st_size < size
    except OSError:
        return False


def need_asammdf(name: str, verb: str) -> None:
    """Raise :class:`FileError` unless asammdf (the ``mf4`` extra) is installed."""
    if importlib.util.find_spec("asammdf") is None:
        raise FileError(f"{name}: {verb} .mf4 needs asammdf (the mf4 extra): pip install "
                        f"'torque-observer[mf4]'")


def _ignore_unraisable(_: Any) -> None:
    """An exception raised where Python can only print it: none worth printing here."""


def _open_mf4(p: Path, name: str) -> Any:
    """python-can's MF4 reader (asammdf) on ``p``, or one :class:`FileError` line.

    asammdf reads an MF4 file's block tree when it opens it, so a file cut off or damaged fails
    here; the half-built reader it leaves then raises again when it is freed, which Python can
    only print (a traceback after the error line): that one is silenced.
    """
    need_asammdf(name, "reading")
    hook = sys.unraisablehook
    sys.unraisablehook = _ignore_unraisable
    try:
        try:
            return can.MF4Reader(str(p))
        except Exception as err:  # asammdf raises a mix of its own, struct and OS errors
            what = str(err) or type(err).__name__
        gc.collect()  # the half-built reader, freed while its complaint is silenced
        with p.open("rb") as fh:
            magic = fh.read(16)
        if magic.startswith(b"MDF     4."):
            raise FileError(f"{name}: truncated or damaged MDF 4 file: {what}")
        raise FileError(f"{name}: not an MDF 4 file: {what}")
    finally:
        sys.unraisablehook = hook


def read_log(path: str | Path, stats: LogStats | None = None) -> Iterator[can.Message]:
    """The frames of a CAN log (format by suffix; ``-`` = candump ``-L`` text on stdin).

    Raises :class:`FileError` (one line) when the file cannot be read, is empty, is cut off (a
    BLF shorter than its header says) or holds no frame, and when a binary or tabular format's
    reader fails part way (``frame N``). Unparsable ``.log`` lines are skipped and counted in
    ``stats``.
    """
    return cast(Iterator[can.Message], _read(path, stats, None))


#: a frame :func:`read_frames` was told not to keep: its timestamp [s], nothing else
Foreign = float


def read_frames(path: str | Path, keep: Collection[tuple[int, bool]],
                stats: LogStats | None = None) -> Iterator[can.Message | Frame | Foreign]:
    """The frames of a CAN log as :func:`read_log` reads them, but a data frame whose
    ``(arbitration_id, is_extended_id)`` is not in ``keep`` comes as its timestamp alone.

    Replay needs nothing else of a foreign frame (it counts it and lets its time drive the tick
    grid), and a car's full bus is mostly foreign frames: for candump ``-L`` text (``.log``,
    ``-``), ``.asc``, ``.trc`` and python-can's ``.csv`` the ID is read from the line before a
    :class:`can.Message` is built (``.asc`` and ``.trc``: the lines are sieved before python-can's
    reader sees them, :class:`_Sieve`), and only lines python-can parses without fail are taken
    that way, so that a line python-can refuses is refused the same way. A kept frame of the
    plainest candump line comes as a :class:`~torque_observer.decoding.Frame` (python-can's
    fields, typed; its ``data`` is ``bytes``), any other as a :class:`can.Message`. Error
    frames always come as messages. ``.blf`` and ``.mf4`` are read by python-can's readers and
    then filtered. The errors, the skipped lines and the frame count in them are those of
    :func:`read_log`.
    """
    return _read(path, stats, frozenset(keep))


def _read(path: str | Path, stats: LogStats | None,
          keep: frozenset[tuple[int, bool]] | None) -> Iterator[can.Message | Frame | Foreign]:
    stats = stats if stats is not None else LogStats()
    name = "stdin" if str(path) == STDIO else str(path)
    if str(path) == STDIO:
        yield from (_canutils(sys.stdin, stats) if keep is None
                    else _canutils_frames(sys.stdin, stats, keep, [0]))
        return
    p = Path(path)
    check_input(p)
    suffix = p.suffix.lower()
    #: the frames read so far, kept by the readers below in a cell (a counter per frame
    #: here would be one more generator level per frame)
    count = [0]
    try:
        if suffix == ".log":  # not .log.gz: python-can's reader decompresses that
            with p.open(encoding="utf-8", errors="replace") as fh:
                if keep is None:
                    for msg in _canutils(fh, stats):
                        count[0] += 1
                        yield msg
                else:
                    yield from _canutils_frames(fh, stats, keep, count)
        elif suffix == ".csv" and keep is not None:
            with p.open(encoding=locale.getpreferredencoding(False)) as fh:  # as python-can
                yield from _csv_frames(fh, keep, count)
        elif suffix in (".asc", ".trc") and keep is not None:
            with p.open(encoding=locale.getpreferredencoding(False)) as fh:  # as python-can
                sieve = _AscSieve if suffix == ".asc" else _TrcSieve
                yield from sieve(fh, keep).frames(count)
        else:
            with _open_mf4(p, name) if suffix == ".mf4" else can.LogReader(str(p)) as reader:
                if suffix == ".blf" and _blf_truncated(p, reader):
                    raise FileError(f"{name}: truncated: the BLF header says "
                                    f"{getattr(reader, 'file_size', '?')} bytes, the file has "
                                    f"{os.stat(p).st_size}")
                for msg in reader:
                    count[0] += 1
                    if keep is None or msg.is_error_frame or (
                            msg.arbitration_id, msg.is_extended_id) in keep:
                        yield msg
                    else:
                        yield float(msg.timestamp)
    except FileError:
        raise
    except OSError as err:
        raise FileError(f"{name}: cannot read: {_reason(err)}") from err
    except Exception as err:  # python-can's readers raise a mix of parse and struct errors
        what = type(err).__name__ if not str(err) else str(err)
        raise FileError(f"{name}: not a readable {p.suffix} log at frame {count[0] + 1}: "
                        f"{what}") from err
    if count[0] == 0:
        detail = f" ({stats.skipped} unparsable lines, {stats.first_bad})" if stats.skipped else ""
        raise FileError(f"{name}: no CAN frames{detail}")


#: the bits of a CAN ID; candump's error and RTR flags lie above them
_CAN_ID_MASK = 0x1FFFFFFF
#: the data of a candump line that python-can reads otherwise (CAN FD "##", remote "R")
_SPECIAL_DATA = frozenset("#rR")


class DataFrame(can.Message):
    """A :class:`can.Message` of a classical data frame with the slots set directly: the same
    fields as ``can.Message(timestamp=t, arbitration_id=can_id, is_extended_id=extended,
    is_rx=is_rx, dlc=len(data), data=data, channel=channel)``, at half the constructor's cost.
    Built for every estimate frame the codec sends."""

    __slots__ = ()

    def __init__(self, t: float, can_id: int, extended: bool, data: bytearray,
                 is_rx: bool = True, channel: int | str | None = None) -> None:
        self.timestamp = t
        self.arbitration_id = can_id
        self.is_extended_id = extended
        self.is_remote_frame = False
        self.is_error_frame = False
        self.channel = channel
        self.is_fd = False
        self.is_rx = is_rx
        self.bitrate_switch = False
        self.error_state_indicator = False
        self.data = data
        self.dlc = len(data)


def _canutils_frames(fh: IO[str], stats: LogStats, keep: frozenset[tuple[int, bool]],
                     count: list[int]) -> Iterator[can.Message | Frame | Foreign]:
    """candump ``-L`` text, foreign frames as their timestamps (:func:`read_frames`); adds the
    frames to ``count[0]``.

    The plainest data frame's line is read in compiled code
    (:class:`~torque_observer.decoding.CandumpPlain`: a kept one as a
    :class:`~torque_observer.decoding.Frame`); anything else (CAN FD, remote and error frames,
    a line python-can might read otherwise or refuse) is split by :func:`_canutils_split` or
    handed to python-can's own parser, one line at a time, so the two agree line for line.
    """
    plain = CandumpPlain(keep)
    kept: dict[str, int | None] = {}  #: ID field -> the ID to keep, or None: a foreign ID

    def other(line: str, lineno: int) -> Iterator[can.Message | Foreign]:
        return _canutils_split(line, lineno, stats, keep, kept)

    try:
        yield from plain.frames(fh, other)
    finally:
        count[0] += plain.count


def _canutils_split(line: str, lineno: int, stats: LogStats, keep: frozenset[tuple[int, bool]],
                    kept: dict[str, int | None]) -> Iterator[can.Message | Foreign]:
    """One candump line that is not of the plainest kind: a classical data frame's line split
    here, anything else through :func:`_canutils_line`."""
    parts = line.split()
    if not parts:
        return
    n = len(parts)
    if n == 4 and len(parts[3]) == 1 and parts[3] in "rRtT":
        is_rx = parts[3] in "rR"
    elif n != 3 or (len(parts[2]) == 1 and parts[2] in "rRtT"):
        yield from _canutils_line(line, lineno, stats, keep)
        return
    else:
        is_rx = True
    cid, sep, data = parts[2].partition("#")
    if cid in kept:
        can_id = kept[cid]
    else:
        try:
            can_id = int(cid, 16)
        except ValueError:
            can_id = -1
        if not 0 <= can_id <= _CAN_ID_MASK:  # flags in the ID: python-can decodes them
            yield from _canutils_line(line, lineno, stats, keep)
            return
        if (can_id, len(cid) > 3) not in keep:
            can_id = None
        if len(kept) < 4096:
            kept[cid] = can_id
    if not sep or (data and data[0] in _SPECIAL_DATA):
        yield from _canutils_line(line, lineno, stats, keep)
        return
    try:
        ts = float(parts[0][1:-1])
        payload = bytearray.fromhex(data)
    except ValueError:
        yield from _canutils_line(line, lineno, stats, keep)
        return
    if can_id is None:
        yield ts
        return
    channel = parts[1]
    yield can.Message(timestamp=ts, arbitration_id=can_id, is_extended_id=len(cid) > 3,
                      is_rx=is_rx, dlc=len(payload), data=payload,
                      channel=int(channel) if channel.isdigit() else channel)


def _canutils_line(line: str, lineno: int, stats: LogStats,
                   keep: frozenset[tuple[int, bool]]) -> Iterator[can.Message | Foreign]:
    """One candump line through python-can's parser: a bad line is skipped and counted."""
    try:
        msgs = list(can.CanutilsLogReader(io.StringIO(line)))
    except (ValueError, IndexError, TypeError) as err:
        stats.skipped += 1
        if not stats.first_bad:
            stats.first_bad = f"line {lineno}: {err}"
        return
    for msg in msgs:
        if msg.is_error_frame or (msg.arbitration_id, msg.is_extended_id) in keep:
            yield msg
        else:
            yield float(msg.timestamp)


def _csv_frames(fh: IO[str], keep: frozenset[tuple[int, bool]],
                count: list[int]) -> Iterator[can.Message | Foreign]:
    """python-can's CSV log (its CSVReader's parse, line for line), foreign frames as their
    timestamps: their fields converted (so that a bad one raises as python-can would) but no
    :class:`can.Message` built; adds the frames to ``count[0]``."""
    if next(fh, None) is None:  # the header
        return
    ids: dict[str, int] = {}
    for line in fh:
        timestamp, arbitration_id, extended, remote, error, dlc, data = line.split(",")
        ts = float(timestamp)
        can_id = ids.get(arbitration_id)
        if can_id is None:
            can_id = int(arbitration_id, base=16)
            if len(ids) < 4096:
                ids[arbitration_id] = can_id
        n = int(dlc)
        payload = b64decode(data)
        ext = extended == "1"
        count[0] += 1
        if error != "1" and (can_id, ext) not in keep:
            yield ts
            continue
        yield can.Message(timestamp=ts, is_remote_frame=(remote == "1"), is_extended_id=ext,
                          is_error_frame=(error == "1"), arbitration_id=can_id, dlc=n,
                          data=payload)


#: the most foreign frames a sieve holds back before it lets python-can read one whole (a
#: bound on its memory through a long stretch of foreign frames only)
_SIEVE_HOLD = 4096


class _Sieve:
    """Lines for one of python-can's text readers with the foreign data frames taken out.

    python-can's reader pulls its lines from :meth:`_lines`; a line that :meth:`_foreign`
    recognises as a foreign data frame (the plainest kind only: python-can parses such a line
    without fail, into a frame of that ID) is not passed on, its timestamp is held back, as
    python-can's reader would compute it from its state at that line (the reader has read
    every line before it). The held timestamps come out in file order before the next frame
    the reader gives (:meth:`frames`), and before the exception it raises, so the frames, the
    order and the errors are the plain reader's. The header is left to the reader whole.
    """

    reader: Any

    def __init__(self, fh: IO[str], keep: frozenset[tuple[int, bool]]) -> None:
        self.fh = fh
        self.keep = keep
        self.held: list[float] = []
        self.body = False  #: the reader has read its header
        self._iter = self._lines()
        #: ID field -> True: foreign, False: kept
        self._foreign_ids: dict[str, bool] = {}

    def __iter__(self) -> Iterator[str]:
        return self._iter

    def close(self) -> None:
        """The reader closes its file when it ends; the caller owns this one."""

    def _lines(self) -> Iterator[str]:
        held, foreign = self.held, self._foreign
        for line in self.fh:
            if self.body and len(held) < _SIEVE_HOLD:
                ts = foreign(line)
                if ts is not None:
                    held.append(ts)
                    continue
            yield line

    def _foreign(self, line: str) -> float | None:
        raise NotImplementedError

    def _is_foreign(self, cid: str, ext: bool) -> bool:
        key = cid if not ext else cid + "x"
        known = self._foreign_ids.get(key)
        if known is None:
            known = (int(cid, 16), ext) not in self.keep
            if len(self._foreign_ids) < 4096:
                self._foreign_ids[key] = known
        return known

    def frames(self, count: list[int]) -> Iterator[can.Message | Foreign]:
        """The reader's frames, foreign ones as their timestamps (whether the sieve or the
        reader read them); adds them to ``count[0]``."""
        held, keep = self.held, self.keep
        reader = iter(self.reader)
        n = 0
        try:
            while True:
                try:
                    msg = next(reader)
                except StopIteration:
                    break
                except Exception:
                    n += len(held)
                    yield from held  # the frames before the line python-can refused
                    held.clear()
                    raise
                if held:
                    n += len(held)
                    yield from held
                    held.clear()
                n += 1
                if msg.is_error_frame or (msg.arbitration_id, msg.is_extended_id) in keep:
                    yield msg
                else:
                    yield float(msg.timestamp)
            n += len(held)
            yield from held
            held.clear()
        finally:
            count[0] += n


#: a classical data frame's line of a hexadecimal ASC log (stripped): timestamp, ID (``x``:
#: extended); python-can splits it into these fields and parses each without fail
_ASC_DATA = re.compile(r"[ \t]*([0-9]+\.[0-9]+) [0-9]+ +([0-9A-Fa-f]{1,8})([xX]?) +[RrTt][xX] +"
                       r"[dD] [0-8](?: [0-9A-Fa-f]{2})*[ \t]*\n?", re.ASCII).fullmatch


class _AscSieve(_Sieve):
    """:class:`_Sieve` for python-can's ASC reader: a foreign frame's time is its timestamp
    plus the reader's ``start_time`` (as python-can adds them), on hexadecimal logs only."""

    def __init__(self, fh: IO[str], keep: frozenset[tuple[int, bool]]) -> None:
        super().__init__(fh, keep)
        sieve = self

        class Reader(can.ASCReader):
            def _extract_header(self) -> None:
                super()._extract_header()
                sieve.body = self.base == "hex"

        self.reader = Reader(self)  # type: ignore[arg-type]

    def _foreign(self, line: str) -> float | None:
        m = _ASC_DATA(line)
        if m is None or not self._is_foreign(m[2], m[3] != ""):
            return None
        return float(m[1]) + self.reader.start_time


#: a data frame's line of a TRC 2.x log with python-can's columns ``N,O,T,B,I,d,R,L,D``
#: (stripped): time offset [ms], ID (5 digits or more: extended)
_TRC_DATA = re.compile(r"[ \t]*[0-9]+ +([0-9]+\.[0-9]+) +DT +[0-9]+ +([0-9A-Fa-f]{1,8}) +[!-~]+ +"
                       r"[!-~]+ +[1-8] +[0-9A-Fa-f]{2}(?: +[0-9A-Fa-f]{2})*[ \t]*\n?",
                       re.ASCII).fullmatch
#: the TRC columns :data:`_TRC_DATA` reads, as python-can's writer writes them
_TRC_COLUMNS = {c: i for i, c in enumerate(["N", "O", "T", "B", "I", "d", "R", "L", "D"])}


class _TrcSieve(_Sieve):
    """:class:`_Sieve` for python-can's TRC reader: a foreign frame's time is its offset / 1000
    plus the reader's start time (as python-can computes it), on version 2.x logs with
    python-can's columns only."""

    def __init__(self, fh: IO[str], keep: frozenset[tuple[int, bool]]) -> None:
        super().__init__(fh, keep)
        sieve = self

        class Reader(can.TRCReader):
            def _extract_header(self) -> str:
                line = super()._extract_header()
                sieve.body = (self.columns == _TRC_COLUMNS and self.file_version in (
                    TRCFileVersion.V2_0, TRCFileVersion.V2_1))
                return line

        self.reader = Reader(self)  # type: ignore[arg-type]

    def _foreign(self, line: str) -> float | None:
        m = _TRC_DATA(line)
        if m is None:
            return None
        cid = m[2]
        if not self._is_foreign(cid, len(cid) > 4):
            return None
        return float(m[1]) / 1000 + self.reader._start_time


def skipped_line(path: str | Path, stats: LogStats) -> str | None:
    """The one line that reports skipped input lines, or None when none were skipped."""
    if not stats.skipped:
        return None
    name = "stdin" if str(path) == STDIO else str(path)
    return f"{name}: skipped {stats.skipped} unparsable line(s) (first: {stats.first_bad})"


def candump_channel(channel: Any) -> str:
    """A frame's channel as python-can's ``CanutilsLogWriter`` names it in a line: ``can0``
    for 0 or ``"0"``, any other as it formats."""
    if isinstance(channel, int) or (isinstance(channel, str) and channel.isdigit()):
        return f"can{channel}"
    return f"{channel}"


class CandumpWriter(can.CanutilsLogWriter):
    """python-can's candump ``-L`` writer, line for line, with the common frame formatted by
    compiled code (``encoding.candump_line``): a classical data frame on no channel or one
    named by a string or an int, stamped no earlier than the first frame. Any other frame goes
    through python-can's own code, so the text is python-can's in every case
    (``tests/daemon/test_candump_text.py``). :meth:`lines` gives replay a compiled sink of its
    estimate frames writing into the same file, without frame objects."""

    def __init__(self, file: Any, channel: str = "vcan0", **kwargs: Any) -> None:
        super().__init__(file, channel=channel, **kwargs)
        self._prefix = candump_channel(self.channel)
        #: (channel, arbitration ID, extended) -> the line's text between timestamp and data
        self._heads: dict[tuple[Any, int, bool], str] = {}
        self._lines: CandumpLines | None = None

    def lines(self) -> CandumpLines:
        """Transmitted classical data frames as sealed words in, this writer's lines out
        (:class:`~torque_observer.encoding.CandumpLines`: no channel of their own, python-can's
        stamp rule), written at every thousand lines and when the writer stops."""
        if self._lines is None:
            self._lines = CandumpLines(self._prefix, self.file, self.last_timestamp)
        return self._lines

    def on_message_received(self, msg: can.Message) -> None:
        self.flush_lines()  # its lines first, and the first stamp shared
        self._write(msg)
        if self._lines is not None:
            self._lines.first = self.last_timestamp

    def _write(self, msg: can.Message) -> None:
        first = self.last_timestamp
        ts = msg.timestamp
        ch = msg.channel
        data = msg.data
        if (first is None or ts is None or ts < first or msg.is_error_frame
                or msg.is_remote_frame or msg.is_fd
                or not (ch is None or type(ch) is str or type(ch) is int)
                or not (type(data) is bytearray or type(data) is bytes)
                or type(msg.arbitration_id) is not int):
            super().on_message_received(msg)
            return
        key = (ch, msg.arbitration_id, bool(msg.is_extended_id))
        head = self._heads.get(key)
        if head is None:
            head = self._heads[key] = candump_head(
                self._prefix if ch is None else candump_channel(ch), key[1], key[2])
        self.file.write(candump_line(f"({ts:f})", head, data, bool(msg.is_rx)))

    def flush_lines(self) -> None:
        """Write what :meth:`lines` holds."""
        if self._lines is not None:
            self._lines.flush()
            if self.last_timestamp is None:
                self.last_timestamp = self._lines.first

    def stop(self) -> None:
        self.flush_lines()
        super().stop()


class _StdoutWriter(CandumpWriter):
    """candump ``-L`` text on stdout; stopping flushes it but leaves stdout open."""

    def stop(self) -> None:
        self.flush_lines()
        self.file.flush()


def check_output_format(path: str | Path) -> None:
    """Raise :class:`FileError` unless python-can can write a log named ``path`` (or ``-``)."""
    if str(path) == STDIO:
        return
    p = Path(path)
    if _format(p) not in LOG_SUFFIXES:
        raise FileError(f"{p}: unknown log format {p.suffix or '(no suffix)'!r}; use one of "
                        f"{', '.join(LOG_SUFFIXES)}, or - for candump -L text on stdout")
    if _format(p) == ".mf4":
        need_asammdf(str(p), "writing")


def log_writer(path: str | Path) -> can.Listener:
    """A python-can writer for ``path`` (format by suffix; ``-`` = candump ``-L`` on stdout)."""
    if str(path) == STDIO:
        return _StdoutWriter(sys.stdout)
    p = Path(path)
    check_output_format(p)
    try:
        if p.suffix.lower() == ".log":  # not .log.gz: python-can's logger compresses that
            return CandumpWriter(str(p))
        return can.Logger(str(p))
    except (ValueError, OSError) as err:
        raise FileError(f"{p}: cannot write: {err}") from err


def display(path: str | Path) -> str:
    """A path as printed to the user: relative to the working directory when below it, and
    normalised (no ``//``, no ``./``)."""
    p = Path(path)
    try:
        return str(p.resolve().relative_to(Path.cwd().resolve()))
    except (ValueError, OSError):
        return os.path.normpath(str(p))


def save_png(plt: Any, fig: Any, path: Path) -> Path:
    """Write a matplotlib figure to ``path`` as an 80 dpi PNG, atomically, and close it."""
    try:
        with atomic_output(path) as tmp:
            fig.savefig(str(tmp), dpi=80, format="png")
    finally:
        plt.close(fig)
    return path
