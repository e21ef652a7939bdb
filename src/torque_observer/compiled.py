"""The modules mypyc compiles (one group), whether they run compiled, and their pure sources.

``setup.py`` compiles :data:`GROUP` (it reads this file: one list for the build and the tests).
One group, so calls between these modules stay native C calls. :func:`load_pure` imports the
same sources as plain Python under another package name, for the compiled == pure test and
``tools/bench_observer.py``.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

#: The observer's maths (no I/O, no configuration, no third-party imports).
OBSERVER = (
    "torque_observer.model",
    "torque_observer.observer.params",
    "torque_observer.observer.state",
    "torque_observer.observer.hold",
    "torque_observer.observer.drivetrain",
    "torque_observer.observer.balance",
    "torque_observer.observer.aided",
    "torque_observer.observer.chassis",
    "torque_observer.observer.confidence",
    "torque_observer.observer.smoother",
    "torque_observer.observer.core",
)
#: The daemon's per-frame and per-tick code (docs/daemon.md, "Replay speed"): the E2E counter
#: and CRC check, an input frame's decode (its good case), the output frames' packing,
#: clamping and E2E protection, the plausibility checks, the inputs'
#: sample-and-hold, sample clock, cycle monitor and sample grid (pure logic with every time an
#: argument), and the ``runtime.Core`` that drives them on every input frame and tick (with
#: the live loop around it). Compiled with the observer in one group, so the ``Core``'s calls
#: into the observer and the input checks are native calls.
DAEMON = (
    "torque_observer.e2e",
    "torque_observer.decoding",
    "torque_observer.encoding",
    "torque_observer.plausibility",
    "torque_observer.inputs",
    "torque_observer.runtime",
)
#: Every compiled module: one mypyc group, so calls between them stay native.
GROUP = OBSERVER + DAEMON
#: Name of the package the pure sources are imported as.
PURE = "_torque_observer_pure"
_ROOT = Path(__file__).resolve().parent


def source(module: str) -> Path:
    """The ``.py`` file of a module of the package (``torque_observer.x.y`` -> ``x/y.py``)."""
    return _ROOT.joinpath(*module.split(".")[1:]).with_suffix(".py")


def is_compiled(module: ModuleType) -> bool:
    """Was ``module`` loaded from an extension (not from its ``.py`` source)?"""
    return not str(module.__file__).endswith(".py")


class _PureFinder(importlib.abc.MetaPathFinder):
    """Finds ``_torque_observer_pure.*`` as the ``.py`` sources of ``torque_observer.*``."""

    def find_spec(
        self, name: str, path: object = None, target: object = None
    ) -> importlib.machinery.ModuleSpec | None:
        if name != PURE and not name.startswith(PURE + "."):
            return None
        rel = _ROOT.joinpath(*name.split(".")[1:])
        if name == PURE:  # the top package without running its __init__ (it imports much)
            spec = importlib.machinery.ModuleSpec(name, None, is_package=True)
            spec.submodule_search_locations = [str(rel)]
            return spec
        if rel.is_dir():  # a subpackage with its __init__ (what ``from .observer import`` reads)
            init = rel / "__init__.py"
            return importlib.util.spec_from_file_location(
                name, init, loader=importlib.machinery.SourceFileLoader(name, str(init)),
                submodule_search_locations=[str(rel)])
        return importlib.util.spec_from_file_location(
            name, rel.with_suffix(".py"), loader=importlib.machinery.SourceFileLoader(
                name, str(rel.with_suffix(".py"))
            )
        )


def load_pure(module: str) -> ModuleType:
    """``torque_observer.<module>`` from its ``.py`` source as plain Python (with the pure
    versions of what it imports relatively), whether or not the installed one is compiled."""
    if not any(isinstance(f, _PureFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _PureFinder())
    return importlib.import_module(f"{PURE}.{module}")
