"""The project's one exception tree.

Every error a user can cause derives from :class:`TorqueObserverError`, so the CLI can print one
line and exit non-zero without a traceback (``--debug`` shows it). Mixed with the builtin it
specialises, as python-can does, so callers may also catch ``ValueError`` / ``OSError``.

Errors found while validating a tree of keys (a configuration, a scenario) are
:class:`KeyPathError`\\ s: they hold every problem of one pass as :class:`KeyPath` pairs, so a
caller can list them or look one up by its path. This module imports nothing but the standard
library: the maths, the simulator and the codec all raise from it.
"""

from __future__ import annotations

import enum
from collections.abc import Iterable
from typing import ClassVar, NamedTuple


class TorqueObserverError(Exception):
    """Base of all errors raised on purpose by torque-observer."""


class KeyPath(NamedTuple):
    """One validation problem: where (``vehicle.mass``; ``""`` = the file itself) and what."""

    path: str
    message: str


class KeyPathError(TorqueObserverError, ValueError):
    """A tree of keys is invalid; ``errors`` holds every problem found in one pass.

    ``errors`` are :class:`KeyPath` ``(path, message)`` pairs, e.g.
    ``("vehicle.mass", "must be > 0, got -3")``; a bare string is one problem of the whole file.
    ``source`` names the file (or files) the tree came from. Subclasses choose how the problems
    are joined into the message (``separator``) and what an empty list says (``empty``).
    """

    separator: ClassVar[str] = "\n"
    empty: ClassVar[str] = "invalid"

    def __init__(self, errors: Iterable[tuple[str, str]] | str, source: str | None = None) -> None:
        items = [("", errors)] if isinstance(errors, str) else errors
        self.errors: list[KeyPath] = [KeyPath(str(p), str(m)) for p, m in items]
        self.source = source
        super().__init__(self._text())

    def _text(self) -> str:
        where = f"{self.source}: " if self.source else ""
        parts = [f"{p}: {m}" if p else m for p, m in self.errors]
        return where + (self.separator.join(parts) if parts else self.empty)


class ConfigError(KeyPathError):
    """The configuration is invalid; one line per problem, each prefixed with the file name."""

    empty = "invalid configuration"

    def _text(self) -> str:
        where = f"{self.source}: " if self.source else ""
        lines = [f"{where}{p}: {m}" if p else f"{where}{m}" for p, m in self.errors]
        return "\n".join(lines) if lines else f"{where}{self.empty}"


class ScenarioError(KeyPathError):
    """A simulator scenario (file, overrides or run request) is invalid or unknown; one line."""

    separator = "; "
    empty = "invalid scenario"


class ManifestError(KeyPathError):
    """A fleet manifest (the CSV listing each drive's log, truth and configuration) is invalid;
    key paths are ``line N.COLUMN``."""

    separator = "; "
    empty = "invalid manifest"


class EngineError(TorqueObserverError, OSError):
    """The distributed engine a fleet runs on cannot be reached (``--scheduler``)."""


class DbcError(TorqueObserverError, ValueError):
    """The DBC file, or the signal mapping into it, is unusable."""


class BusError(TorqueObserverError, OSError):
    """A fatal CAN bus condition (device gone, cannot open); the process should exit non-zero."""


class ReplayError(TorqueObserverError, OSError):
    """The input log cannot be read or the output cannot be written."""


class FileError(TorqueObserverError, OSError):
    """An input file cannot be read (missing, empty, truncated, garbage) or an output cannot be
    written (no such directory, no permission, the output is an input); one line."""


class MissingDependencyError(TorqueObserverError, ImportError):
    """An optional dependency is not installed; the message names the extra that brings it."""


class CalibrationError(TorqueObserverError, ValueError):
    """The inputs cannot be calibrated from (missing columns, too few usable samples)."""


class Drop(enum.Enum):
    """Why a received frame that matched an input was not used (each has a counter in
    ``StatusValues``, the first three also in ObserverStatus; error frames and unknown IDs are
    counted before any decoding). The ``TIME_*`` reasons are judged before decoding, on the
    frame's own timestamp (docs/daemon.md, "Time faults")."""

    DLC = "wrong length"
    RANGE = "out of range"
    INVALID = "SNA or invalid raw value"  #: counted with RANGE (RangeErrorCount) and apart
    E2E = "e2e"  #: the E2E CRC failed
    #: the E2E alive counter repeated or jumped: counted with E2E (E2EErrorCount) and apart
    #: (``e2e_sequence``): a lost or stuck sender's frame, where a CRC failure is a corrupt or
    #: foreign one
    E2E_COUNTER = "e2e alive counter"
    TIME_INVALID = "timestamp not finite"
    TIME_BACKWARD = "timestamp steps back"
    TIME_FUTURE = "timestamp in the future"


class FrameError(TorqueObserverError):
    """A received frame is unusable; ``reason`` says which :class:`Drop` counter it goes to.

    Raised and caught inside the daemon's input path (a bad frame is counted, never fatal). Not a
    ``ValueError``: the callers' ``except ValueError`` around decoding must not swallow it.
    """

    def __init__(self, reason: Drop, detail: str) -> None:
        super().__init__(detail)
        self.reason = reason
