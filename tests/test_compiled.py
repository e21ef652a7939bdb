"""The mypyc-compiled group (setup.py) against its own pure-Python sources.

``torque_observer.compiled.GROUP`` (the observer package and the tyre model, ``OBSERVER``; the
daemon's per-frame modules, ``DAEMON``) is compiled at install time unless
``TORQUE_OBSERVER_PURE=1`` (or no compiler); the sources beside the extensions are the one
source of truth. Here the pure sources are imported under another package name
(``torque_observer.compiled.load_pure``) and both are fed the same braking profile: the
estimates must agree (to 1e-12 relative; in practice they are bit-identical); and both replay
the same damaged traffic: the output frames must be the same bytes. No timing.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import os
from pathlib import Path

import pytest

from torque_observer import load_config
from torque_observer.compiled import DAEMON, GROUP, OBSERVER, is_compiled, load_pure, source
from torque_observer.config import DEFAULT_CONFIG

MODULES = {m: importlib.import_module(m) for m in GROUP}
COMPILED = [m for m, mod in MODULES.items() if is_compiled(mod)]
EXPECT_COMPILED = os.environ.get("TORQUE_OBSERVER_EXPECT_COMPILED") == "1"
installed = MODULES["torque_observer.observer.core"]


def braking_profile(n: int = 400):
    """Brake (fronts slipping more), roll free, slow through standstill to reversing with no
    brake signal, then traction; a jittery bus and one gap. With each sample the
    accelerometer's reading [m/s^2] of that motion, a little off (for the aided filter)."""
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
        ax = (-8.0, 0.0, -12.0, 5.0)[phase] + 0.1 + 0.05 * math.sin(0.3 * k)
        yield t, tuple(w * s for s in slip), load, brake, ax


def _close(a: object, b: object) -> bool:
    if isinstance(a, tuple):
        return isinstance(b, tuple) and len(a) == len(b) and all(map(_close, a, b))
    if isinstance(a, float) and isinstance(b, float):
        return a == b or math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-300)
    return a == b


def test_the_group_is_every_module_of_the_observer_package():
    """A module added to the observer package and left out of the group would run as pure
    Python, and its calls from the group would leave native code."""
    package = Path(source("torque_observer.observer.core")).parent
    found = {f"torque_observer.observer.{p.stem}" for p in package.glob("*.py")}
    assert found - {"torque_observer.observer.__init__"} == set(OBSERVER) - {
        "torque_observer.model"}
    assert set(GROUP) == set(OBSERVER) | set(DAEMON)


def test_the_group_is_compiled_where_the_build_is_meant_to_compile():
    """Insists on the compiled group where the build is meant to compile
    (``TORQUE_OBSERVER_EXPECT_COMPILED=1``, set by ``make test-host`` unless the venv was made
    with ``TORQUE_OBSERVER_PURE=1``): a build that silently fell back to pure Python, or left
    one module out, on the project's machines turns red."""
    print(f"compiled: {COMPILED or 'none'}")
    if not EXPECT_COMPILED:
        pytest.skip("TORQUE_OBSERVER_EXPECT_COMPILED is not 1: a pure install is allowed")
    pure = {m: str(mod.__file__) for m, mod in MODULES.items() if m not in COMPILED}
    assert not pure, f"expected every module of the group compiled (mypyc), got .py for {pure}"


def test_the_pure_sources_are_imported_as_python():
    """The reference of the comparison really is the pure source (else it compares the
    compiled code with itself)."""
    pure = load_pure("observer.core")
    assert str(pure.__file__) == str(source("torque_observer.observer.core"))
    assert not is_compiled(pure) and pure.Observer is not installed.Observer
    assert not is_compiled(load_pure("model"))


@pytest.mark.skipif(not COMPILED, reason="pure install: nothing compiled to compare with")
@pytest.mark.parametrize("with_ax", [False, True])
@pytest.mark.parametrize("smoothing", [0.0, 0.05])
@pytest.mark.parametrize("drivetrain", ["fwd", "rwd", "awd"])
def test_compiled_and_pure_give_the_same_estimates(drivetrain, smoothing, with_ax):
    pure = load_pure("observer.core")
    base = load_config(DEFAULT_CONFIG)
    vehicle = dataclasses.replace(base.vehicle, drivetrain=drivetrain)
    observer = dataclasses.replace(base.observer, theta=100.0, smoothing=smoothing)
    cfg = dataclasses.replace(base, vehicle=vehicle, observer=observer)
    a, b = installed.Observer(cfg), pure.Observer(cfg)
    aided = 0
    for t, omega, load, brake, ax in braking_profile():
        acc = ax if with_ax else None
        ea, eb = a.update(t, omega, load, brake, acc), b.update(t, omega, load, brake, acc)
        aided += ea.aided
        assert _close(tuple(ea), tuple(eb)), (
            f"t={t}: compiled {ea} != pure {eb} (is the compiled module stale? "
            "`make venv` / `pip install -e .` rebuilds it)"
        )
    assert a.resets == b.resets > 0
    assert (aided > 0) == with_ax  # the aided filter ran (or not) on both


def damaged(messages, every: int = 37):
    """Input traffic with faults for the daemon's per-frame code: every ``every``-th frame's
    CRC byte flipped, the next one sent twice (a repeated counter), one in 50 left out, and
    one wheel-speed frame in 97 a jump of all four wheels to 150 rad/s with a good CRC and
    the sender's counter (the plausibility checks)."""
    import can

    from torque_observer.codec import InputEncoder

    enc = InputEncoder()
    speeds = enc.db.get_message_by_name("WheelSpeeds").frame_id
    out, n = [], 0
    for i, m in enumerate(messages):
        data = bytearray(m.data)
        if m.arbitration_id == speeds:
            n += 1
            if n % 97 == 0:
                values = {f"WheelSpeed_{w}": 150.0 for w in ("FL", "FR", "RL", "RR")}
                data = bytearray(enc.encode("WheelSpeeds", {**values,
                                                            "WheelSpeeds_Counter": data[1] & 15}))
        if i % every == 0:
            data[0] ^= 0x5A
        if i % 50 == 7:
            continue
        frame = can.Message(timestamp=m.timestamp, arbitration_id=m.arbitration_id,
                            is_extended_id=False, data=data)
        out.append(frame)
        if i % every == 1:
            out.append(frame)
    return out


@pytest.mark.skipif(not COMPILED, reason="pure install: nothing compiled to compare with")
def test_compiled_and_pure_replay_the_same_frames():
    """The daemon's per-frame modules (``DAEMON``: E2E check, plausibility, sample-and-hold,
    sample clock, sample grid, input decode, the output frames' packing and E2E protection,
    the Core) compiled and pure: the same output bytes, ticks and drop counts on traffic that
    takes their fault paths too."""
    from torque_observer.config import load_config as load
    from torque_observer.inject import generate
    from torque_observer.replay import run_replay
    from torque_observer.sim import load_scenario

    config = Path(__file__).resolve().parents[1] / "config" / "simulated-car.yaml"
    traffic = damaged(generate(load_scenario("wet-mixed-drive"), seed=3).messages)
    got = {}
    for name, replay, cfg in (
            ("installed", run_replay, load(config)),
            ("pure", load_pure("replay").run_replay, load_pure("config").load_config(config))):
        frames = []
        res = replay(cfg, traffic, frames.append)
        s = res.status
        got[name] = ([(f.timestamp, f.arbitration_id, bytes(f.data)) for f in frames],
                     res.ticks, res.samples,
                     (s.e2e_errors, s.range_errors, s.dlc_errors, tuple(s.rejects)))
    assert is_compiled(MODULES["torque_observer.inputs"]) or not EXPECT_COMPILED
    assert not is_compiled(load_pure("inputs"))
    assert is_compiled(MODULES["torque_observer.runtime"]) or not EXPECT_COMPILED
    assert not is_compiled(load_pure("runtime"))
    assert is_compiled(MODULES["torque_observer.encoding"]) or not EXPECT_COMPILED
    assert not is_compiled(load_pure("encoding"))
    frames, ticks, _, drops = got["installed"]
    assert len(frames) >= 5 * ticks > 0
    assert drops[0] > 0 and sum(drops[3]) > 0  # the fault paths ran
    assert got["installed"] == got["pure"]
