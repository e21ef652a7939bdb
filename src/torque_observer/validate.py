"""Key-path validation of a parsed YAML tree, shared by the configuration and the scenarios.

A :class:`Reader` walks one mapping: each known key is asked for once (``number``, ``choice``,
``sub`` ...) with its bounds, and ``finish`` reports the keys nobody asked for. Every problem is
appended to one shared list as ``(key_path, message)``, so a whole file is checked in one pass
and the caller raises one :class:`~torque_observer.errors.KeyPathError` subclass with all of
them. Standard library only: the simulator uses it without loading the observer's side.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

_MISSING = object()


class Reader:
    """Walks one mapping of the YAML tree, collecting errors with their key paths.

    Other sections (the CAN mapping, the runtime) use it the same way: ``get`` each known key,
    then ``finish`` to report the unknown ones.
    """

    def __init__(self, data: Any, path: str, errors: list[tuple[str, str]]) -> None:
        self.path = path
        self.errors = errors
        self.seen: set[str] = set()
        self.present = data is not None
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            self.error("", f"must be a mapping, got {type(data).__name__}")
            data = {}
        self.data: Mapping[str, Any] = data

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def error(self, name: str, message: str) -> None:
        self.errors.append((self.key(name) if name else self.path, message))

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default: Any = _MISSING) -> Any:
        self.seen.add(name)
        if name not in self.data:
            if default is _MISSING:
                self.error(name, "is required")
                return None
            return default
        return self.data[name]

    def sub(self, name: str, required: bool = False) -> Reader:
        value = self.raw(name, _MISSING if required else None)
        return Reader(value, self.key(name), self.errors)

    def number(
        self,
        name: str,
        default: Any = _MISSING,
        *,
        gt: float | None = None,
        ge: float | None = None,
        le: float | None = None,
        lt: float | None = None,
    ) -> float:
        """A finite real number within the given bounds (NaN is returned after an error)."""
        value = self.raw(name, default)
        return self._check_number(name, value, gt=gt, ge=ge, le=le, lt=lt)

    def _check_number(self, name: str, value: Any, **bounds: float | None) -> float:
        if value is None:
            return math.nan
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.error(name, f"must be a number, got {value!r}")
            return math.nan
        v = float(value)
        if not math.isfinite(v):
            self.error(name, f"must be finite, got {value!r}")
            return math.nan
        gt, ge, le, lt = bounds.get("gt"), bounds.get("ge"), bounds.get("le"), bounds.get("lt")
        if gt is not None and not v > gt:
            self.error(name, f"must be > {gt:g}, got {v:g}")
        if ge is not None and not v >= ge:
            self.error(name, f"must be >= {ge:g}, got {v:g}")
        if lt is not None and not v < lt:
            self.error(name, f"must be < {lt:g}, got {v:g}")
        if le is not None and not v <= le:
            self.error(name, f"must be <= {le:g}, got {v:g}")
        return v

    def integer(self, name: str, default: Any = _MISSING, *, ge: int = 0, le: int) -> int:
        """A whole number within ``ge..le`` (``ge`` is returned after an error)."""
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int):
            self.error(name, f"must be a whole number, got {value!r}")
            return ge
        if not ge <= value <= le:
            self.error(name, f"must be within {ge}..{le}, got {value}")
            return ge
        return value

    def numbers4(self, name: str, default: Any = _MISSING, **bounds: float) -> tuple[float, ...]:
        """One number for all four wheels, or a list of four (FL, FR, RL, RR)."""
        value = self.raw(name, default)
        if isinstance(value, list | tuple):
            if len(value) != 4:
                self.error(name, f"must be one number or four (FL, FR, RL, RR), got {len(value)}")
                return (math.nan,) * 4
            return tuple(
                self._check_number(f"{name}[{i}]", v, **bounds) for i, v in enumerate(value)
            )
        v = self._check_number(name, value, **bounds)
        return (v,) * 4

    def choice(self, name: str, options: tuple[str, ...], default: Any = _MISSING) -> str:
        value = self.raw(name, default)
        if value is None:
            return ""
        if not isinstance(value, str) or value not in options:
            self.error(name, f"must be one of {', '.join(options)}; got {value!r}")
            return ""
        return value

    def string(self, name: str, default: Any = _MISSING) -> str:
        value = self.raw(name, default)
        if value is None:
            return ""
        if not isinstance(value, str) or not value:
            self.error(name, f"must be a non-empty string, got {value!r}")
            return ""
        return value

    def boolean(self, name: str, default: Any = _MISSING) -> bool:
        value = self.raw(name, default)
        if value is None:
            return False
        if not isinstance(value, bool):
            self.error(name, f"must be true or false, got {value!r}")
            return False
        return value

    def finish(self) -> None:
        """Report every key of this mapping that no ``get`` asked for."""
        for name in self.data:
            if name not in self.seen:
                self.error(str(name), "unknown key")
