"""Replay: a recorded log through the daemon's own :class:`~torque_observer.runtime.Core`.

The log's clock replaces the monotonic one: frames arrive at their timestamps, ticks fall at
``t0 + k / rate_hz`` from the first input frame's time ``t0`` (restarted where the log's clock
steps back or jumps: :func:`run_replay`), and nothing sleeps. The same input
therefore gives the same output byte for byte (for the formats whose writer adds no wall-clock
header: ``.log``, ``.csv``, ``.blf``, ``.trc``; python-can's ``.asc`` writer stamps today's date
into its header). Estimate frames already in the input (a log of a live daemon) are skipped, so
they neither count as unknown IDs nor mix with the new estimates.
"""

from __future__ import annotations

import contextlib
import csv
import logging
import math
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO, cast

import can

from . import runtime
from .canconfig import WHEELS
from .codec import Mapping, Published, StatusValues, resolve
from .config import Config
from .decoding import Frame
from .encoding import Frames
from .errors import ReplayError
from .files import Foreign, LogStats, read_frames, read_log
from .runtime import BACKWARD, Core, Sample, TickGrid

CSV_COLUMNS = (
    "time", "valid", "degraded", "reset", "speed",
    *(f"torque_{w}" for w in WHEELS), *(f"force_{w}" for w in WHEELS),
)


@dataclass
class ReplayResult:
    frames_in: int = 0
    frames_out: int = 0
    ticks: int = 0
    samples: int = 0
    first: float = math.nan  #: [s] log time of the first input frame
    last: float = math.nan
    time_resets: int = 0  #: the log's clock stepped back or jumped: observer restarted
    time_drops: int = 0  #: frames dropped for their timestamp
    #: the Core's counters at the end (drops by reason: unknown IDs, DLC, range, E2E, time)
    status: StatusValues | None = field(default=None, repr=False)


def csv_row(p: Published) -> list[str]:
    return [f"{p.t:.6f}", str(int(p.valid)), str(int(p.degraded)), str(int(p.reset)),
            f"{p.speed:.4f}", *(f"{v:.3f}" for v in p.torque), *(f"{v:.2f}" for v in p.force)]


def run_replay(
    cfg: Config,
    messages: Iterable[can.Message | Frame | Foreign],
    emit: Callable[[can.Message], None],
    *,
    on_tick: Callable[[Core, Published], None] | None = None,
    on_sample: Callable[[Sample], None] | None = None,
    progress: Any = None,
    mapping: Mapping | None = None,
    out: Frames | None = None,
) -> ReplayResult:
    """Drive a Core with ``messages`` on their own clock; ``emit`` each output frame.

    ``mapping``: ``resolve(cfg)`` when the caller has it already (the DBCs are loaded once).
    ``out``: takes each tick's output frames as they are sealed, in place of ``emit`` (no
    frame objects: ``files.CandumpWriter.lines``).

    ``on_tick`` sees each tick's published values, ``on_sample`` each wheel-speed sample the
    observer was fed (after E2E, the sample clock and de-jitter: what calibration fits to).

    An item of ``messages`` may be a bare timestamp [s] (:data:`~torque_observer.files.Foreign`,
    as :func:`~torque_observer.files.read_frames` gives them): a data frame of an ID that is
    neither an input nor an estimate of this configuration. It is counted as an unknown ID and
    its time drives the tick grid exactly as the whole frame would; nothing else of it is
    needed, so a full bus's foreign frames cost a comparison or two each.

    The tick grid starts at the first frame of an input. The log's clock is trusted only as far
    as it is consistent (docs/daemon.md, "Time faults"): a frame with a non-finite stamp is
    dropped and counted; a step back of more than :data:`~torque_observer.runtime.BACKWARD`
    (captures concatenated) or forward by more than ``observer.max_gap`` restarts the observer,
    its inputs and the tick grid at the new time, so no tick is generated across the gap and a
    replay's work is bounded by its frames, not its time span. A forward jump is taken only
    when the frame after it confirms the new time; a lone frame stamped ahead of its neighbours
    (+10 s, 1e9 s) is dropped and counted as ``time_future``.
    """
    mapping = resolve(cfg) if mapping is None else mapping
    core = Core(cfg, mapping)
    core.on_sample = on_sample
    own = replay_ids(mapping)[1]
    inputs = {k for k, _ in core.mapping.by_id.items()}
    jump = cfg.observer.max_gap
    grid = TickGrid(core.period)
    stats = core.stats
    res = ReplayResult()
    last_t = -math.inf
    #: a frame after a forward jump (None: a foreign one) and its time, until the next confirms
    ahead: tuple[can.Message | Frame | None, float] | None = None

    def tick(t: float) -> None:
        if out is None:
            frames = core.tick(t)
            for frame in frames:
                emit(frame)
            res.frames_out += len(frames)
        else:
            core.tick_into(t, out)
        if on_tick is not None and core.last is not None:
            on_tick(core, core.last)
        res.ticks += 1

    def count(msg: can.Message | Frame | None, ts: float) -> None:
        """A frame that drives no tick: counted by its reason (a foreign one: unknown ID)."""
        if msg is None:
            stats.unknown_ids += 1
        else:
            core.on_frame(msg, ts)

    def take(msg: can.Message | Frame | None, ts: float) -> None:
        nonlocal last_t
        if grid.origin is None:
            if msg is None or (msg.arbitration_id, bool(msg.is_extended_id)) not in inputs:
                count(msg, ts)  # counted (unknown ID, error frame), no tick before it
                return
            res.first = ts
            grid.start(ts)
        elif ts < last_t - BACKWARD or ts > last_t + jump:
            core.limited.warning("restart", ts, "the log's clock %s %.3f s at %.6f s: observer "
                                 "and ticks restarted", "steps back" if ts < last_t else
                                 "jumps", abs(ts - last_t), last_t)
            core.restart_time()
            grid.start(ts)
            last_t = ts
        last_t = max(last_t, ts)
        while grid.due <= ts:
            tick(grid.due)
            grid.advance()
        if msg is None:
            stats.unknown_ids += 1
        elif msg.is_error_frame or msg.arbitration_id not in own:
            core.on_frame(msg, ts)

    due = -math.inf  #: [s] the next tick while the grid runs (-inf before: no shortcut)
    #: foreign frames taken by the shortcut below, not yet in the counts (added when a frame
    #: that is not goes on, and at the end: nothing reads the counts in between)
    skipped = 0
    for item in messages:
        if progress is not None:
            progress.update(1)
        msg: can.Message | Frame | None
        if type(item) is float:
            # a foreign frame between two ticks on a consistent clock, nothing pending: all
            # that take() would do is count it and move the clock on
            if ahead is None and last_t - BACKWARD <= item < due and item <= last_t + jump:
                skipped += 1
                if item > last_t:
                    last_t = item
                continue
            msg, ts = None, item
        else:
            msg = cast("can.Message | Frame", item)
            ts = float(msg.timestamp)
            if ahead is None and last_t - BACKWARD <= ts < due and ts <= last_t + jump:
                # the same shortcut for a frame to decode: take() would move the clock on and
                # hand it to the core, with no tick due and nothing pending
                res.frames_in += skipped + 1
                stats.unknown_ids += skipped
                skipped = 0
                if ts > last_t:
                    last_t = ts
                if msg.is_error_frame or msg.arbitration_id not in own:
                    core.on_frame(msg, ts)
                continue
        res.frames_in += skipped + 1
        stats.unknown_ids += skipped
        skipped = 0
        if not math.isfinite(ts):
            count(msg, ts)  # dropped and counted by its reason
            continue
        if ahead is not None:  # the frame after a jump: does it confirm the new time?
            if ts >= ahead[1] - BACKWARD:
                take(*ahead)
            else:
                stats.time_future += 1
            ahead = None
        if grid.origin is not None and ts > last_t + jump:
            ahead = (msg, ts)
        else:
            take(msg, ts)
        due = grid.due if grid.origin is not None else -math.inf
    res.frames_in += skipped
    stats.unknown_ids += skipped
    if ahead is not None:  # a jump at the very end that nothing confirmed
        stats.time_future += 1
    if grid.origin is not None:
        res.last = last_t
        tick(grid.due)  # one closing tick after the last frame
    if out is not None:
        res.frames_out += out.count
    res.samples = core.samples
    res.status = stats
    res.time_resets = stats.time_resets
    res.time_drops = stats.time_invalid + stats.time_backward + stats.time_future
    return res


def replay_samples(cfg: Config, messages: Iterable[can.Message | Frame | Foreign]) -> list[Sample]:
    """The wheel-speed samples the observer is fed when ``messages`` are replayed with ``cfg``
    (:func:`run_replay`'s ``on_sample``; its output frames dropped): what the analysis scripts
    and tests feed an :class:`~torque_observer.observer.Observer` to read its state."""
    samples: list[Sample] = []
    run_replay(cfg, messages, lambda _: None, on_sample=samples.append)
    return samples


def replay_ids(mapping: Mapping) -> tuple[frozenset[tuple[int, bool]], frozenset[int]]:
    """The ``(arbitration_id, is_extended_id)`` pairs a replay reads whole, and the estimate IDs.

    The inputs are decoded; the estimates (a log of a live daemon holds them) are skipped by
    their ID alone, standard or extended, and counted as unknown only before the first input
    frame, so they are read whole too. Every other data frame is foreign.
    """
    own = frozenset(mapping.encoder.frame_ids) if mapping.encoder is not None else frozenset()
    keep = frozenset(mapping.by_id) | {(i, ext) for i in own for ext in (False, True)}
    return keep, own


def log_frames(src: str | Path, mapping: Mapping,
               stats: LogStats | None = None) -> Iterable[can.Message | Frame | Foreign]:
    """The frames of log ``src`` (``-``: stdin) for :func:`run_replay` with ``mapping``: the
    foreign ones reduced to their times in the reader (:func:`~torque_observer.files.read_frames`),
    but all whole when the runtime logs at DEBUG (``--debug``): it logs each foreign frame, as
    the daemon does."""
    if logging.getLogger(runtime.__name__).isEnabledFor(logging.DEBUG):
        return read_log(src, stats)
    return read_frames(src, replay_ids(mapping)[0], stats)


def _frame_count_hint(src: Path) -> int | None:
    """Roughly how many frames ``src`` holds, for the progress bar (None = unknown)."""
    if src.suffix.lower() == ".blf":
        try:
            with can.BLFReader(str(src)) as reader:  # the header counts the objects
                count = reader.object_count
        except Exception:  # a broken header: read_log reports it, the bar just has no total
            return None
        return count if isinstance(count, int) and count > 0 else None
    if src.suffix.lower() in (".log", ".asc", ".csv", ".trc"):
        n = 0
        with open(src, "rb") as f:  # one line per frame, give or take a header
            for block in iter(lambda: f.read(1 << 20), b""):
                n += block.count(b"\n")
        return n or None
    return None


@dataclass
class FileReplay(ReplayResult):
    """A replayed file: the counts, and the unparsable input lines it skipped."""

    skipped: str | None = None  #: the one line saying how many input lines were skipped
    skipped_lines: int = 0  #: how many (unparsable candump text lines)


def replay_file(
    cfg: Config, src: str | Path, out: str | Path, csv_path: str | Path | None = None,
    *, show_progress: bool | None = None, on_frame: Callable[[can.Message], None] | None = None,
) -> FileReplay:
    """Replay log ``src`` into log ``out`` (formats by suffix, ``-`` = candump ``-L`` text on
    stdin / stdout), optionally a CSV too.

    Outputs are written through :func:`~torque_observer.files.atomic_output` (an output that is
    the input is refused; a failure leaves existing files as they were). The estimate frames are
    marked transmitted (``is_rx=False``: ``T`` in ``.log``, ``Tx`` in ``.asc``): the daemon
    sends them. ``on_frame`` also sees each of them (the fleet summary decodes them).
    """
    from .files import STDIO, CandumpWriter, atomic_output, log_writer, skipped_line

    outputs = [p for p in (out, csv_path) if p is not None and str(p) != STDIO]
    if csv_path is not None and str(csv_path) == STDIO:
        raise ReplayError("--csv needs a file name (stdout is for -o -)")
    if len(outputs) == 2 and Path(outputs[0]).resolve() == Path(outputs[1]).resolve():
        raise ReplayError(f"{out}: is both -o and --csv")
    if show_progress is None:
        show_progress = sys.stderr.isatty()
    stats = LogStats()
    with contextlib.ExitStack() as stack:
        tmp: dict[str, Path] = {}
        for path in outputs:
            tmp[str(path)] = stack.enter_context(
                atomic_output(path, inputs=[src], log=str(path) == str(out)))
        writer = log_writer(tmp.get(str(out), out))
        csv_file: TextIO | None = None
        writer_csv = None
        try:
            if csv_path is not None:
                csv_file = open(tmp[str(csv_path)], "w", newline="", encoding="utf-8")  # noqa: SIM115
                writer_csv = csv.writer(csv_file, lineterminator="\n")
                writer_csv.writerow(CSV_COLUMNS)

            def on_tick(core: Core, p: Published) -> None:
                if writer_csv is not None:
                    writer_csv.writerow(csv_row(p))

            def emit(frame: can.Message) -> None:
                frame.is_rx = False
                writer.on_message_received(frame)
                if on_frame is not None:
                    on_frame(frame)

            #: candump text takes the frames as they are sealed (no frame objects)
            lines = writer.lines() if isinstance(writer, CandumpWriter) \
                and on_frame is None else None
            mapping = resolve(cfg)
            frames = log_frames(src, mapping, stats)
            progress = None
            if show_progress and str(src) != STDIO:
                from tqdm import tqdm

                progress = tqdm(total=_frame_count_hint(Path(src)), unit=" frames",
                                unit_scale=True, desc=Path(src).name, file=sys.stderr)
            try:
                res = run_replay(cfg, frames, emit,
                                 on_tick=on_tick if writer_csv is not None else None,
                                 progress=progress, mapping=mapping, out=lines)
            finally:
                if progress is not None:
                    progress.close()
        finally:
            writer.stop()
            if csv_file is not None:
                csv_file.close()
    return FileReplay(**vars(res), skipped=skipped_line(src, stats), skipped_lines=stats.skipped)
