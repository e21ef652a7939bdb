"""The mypyc-compiled observer (setup.py) against its own pure-Python source.

``torque_observer.observer`` is compiled at install time unless ``TORQUE_OBSERVER_PURE=1`` (or
no compiler); the source file beside it is the one source of truth. Here the pure module is
loaded from that ``.py`` file under another name and both are fed the same braking profile:
the estimates must agree (to 1e-12 relative; in practice they are bit-identical). No timing.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import os
import sys
from pathlib import Path
from types import ModuleType

import pytest

import torque_observer.observer as installed
from torque_observer import load_config
from torque_observer.config import DEFAULT_CONFIG

SOURCE = Path(installed.__file__).with_name("observer.py")
COMPILED = not installed.__file__.endswith(".py")


def load_pure() -> ModuleType:
    """``observer.py`` as plain Python, as ``torque_observer._pure_observer``."""
    name = "torque_observer._pure_observer"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, SOURCE)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def braking_profile(n: int = 400):
    """Brake (fronts slipping more), roll free, slow through standstill to reversing with no
    brake signal, then traction; a jittery bus and one gap."""
    v, t = 27.0, 0.0
    for k in range(n):
        phase = (4 * k) // n
        if phase == 0:  # braking: fronts slip more than rears
            v, slip, brake = max(v - 0.08, 3.0), (0.93, 0.94, 0.98, 0.985), True
        elif phase == 1:  # free rolling, brake released (speed feedback, re-anchoring)
            v, slip, brake = v, (1.0, 1.0, 1.0, 1.0), False
        elif phase == 2:  # down to standstill and a little backwards, no brake signal
            v, slip, brake = v - 0.12, (0.99, 0.99, 1.0, 1.0), None
        else:  # traction
            v, slip, brake = v + 0.05, (1.03, 1.03, 1.0, 1.0), None
        w = v / 0.305
        t += 0.01 + (0.002 if k % 7 == 0 else 0.0)  # a jittery bus
        if k == n - n // 8:
            t += 1.0  # a gap: re-initialised
        load = (4900.0 + 10.0 * phase, 4900.0, 1950.0, 1950.0 - 5.0 * phase)
        yield t, tuple(w * s for s in slip), load, brake


def _close(a: object, b: object) -> bool:
    if isinstance(a, tuple):
        return isinstance(b, tuple) and len(a) == len(b) and all(map(_close, a, b))
    if isinstance(a, float) and isinstance(b, float):
        return a == b or math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-300)
    return a == b


@pytest.mark.parametrize("smoothing", [0.0, 0.05])
@pytest.mark.parametrize("drivetrain", ["fwd", "rwd", "awd"])
def test_compiled_and_pure_give_the_same_estimates(drivetrain, smoothing):
    pure = load_pure()
    base = load_config(DEFAULT_CONFIG)
    vehicle = dataclasses.replace(base.vehicle, drivetrain=drivetrain)
    observer = dataclasses.replace(base.observer, theta=100.0, smoothing=smoothing)
    cfg = dataclasses.replace(base, vehicle=vehicle, observer=observer)
    a, b = installed.Observer(cfg), pure.Observer(cfg)
    for t, omega, load, brake in braking_profile():
        ea, eb = a.update(t, omega, load, brake), b.update(t, omega, load, brake)
        assert _close(tuple(ea), tuple(eb)), (
            f"t={t}: installed {ea} != pure {eb}"
            + (" (is the compiled module stale? `make venv` / `pip install -e .` rebuilds it)"
               if COMPILED else "")
        )
    assert a.resets == b.resets


def test_which_observer_is_in_use():
    """Says which one runs; insists on the compiled one only where the build is meant to
    compile (``TORQUE_OBSERVER_EXPECT_COMPILED=1``, set by ``make test-host`` unless the venv
    was made with ``TORQUE_OBSERVER_PURE=1``), so that a build that silently fell back to pure
    Python on the project's machines turns red, while a user's pure install stays green."""
    kind = "compiled (mypyc)" if COMPILED else "pure Python"
    print(f"torque_observer.observer: {kind}, {installed.__file__}")
    if os.environ.get("TORQUE_OBSERVER_EXPECT_COMPILED") == "1":
        assert COMPILED, f"expected the mypyc-compiled observer, got {installed.__file__}"
    else:
        assert installed.__file__.endswith((".py", ".so", ".pyd"))
