"""The project's small exception tree.

Every error a user can cause derives from :class:`TorqueObserverError`, so the CLI can print one
line and exit non-zero without a traceback (``--debug`` shows it). Mixed with the builtin it
specialises, as python-can does, so callers may also catch ``ValueError`` / ``OSError``.
"""

from __future__ import annotations


class TorqueObserverError(Exception):
    """Base of all errors raised on purpose by torque-observer."""


class ConfigError(TorqueObserverError, ValueError):
    """The configuration is invalid.

    ``errors`` holds every problem found in one pass as ``(key_path, message)`` pairs, e.g.
    ``("vehicle.mass", "must be > 0, got -3")``.
    """

    def __init__(self, errors: list[tuple[str, str]], source: str | None = None) -> None:
        self.errors = list(errors)
        self.source = source
        where = f"{source}: " if source else ""
        lines = [f"{where}{path}: {msg}" if path else f"{where}{msg}" for path, msg in self.errors]
        super().__init__("\n".join(lines) if lines else f"{where}invalid configuration")


class DbcError(TorqueObserverError, ValueError):
    """The DBC file, or the signal mapping into it, is unusable."""


class BusError(TorqueObserverError, OSError):
    """A fatal CAN bus condition (device gone, cannot open); the process should exit non-zero."""


class ScenarioError(TorqueObserverError, ValueError):
    """A simulator scenario file is invalid or unknown."""
