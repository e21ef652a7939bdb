"""Input plausibility: physical traffic passes, garbage does not, every rejection is counted."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from torque_observer.codec import resolve
from torque_observer.config import DEFAULT_CONFIG, load_config
from torque_observer.inject import generate
from torque_observer.plausibility import (
    FrozenDetector,
    Plausibility,
    PlausibilityLimits,
    Qualifier,
    RawCheck,
    Reject,
    invalid_raw,
)
from torque_observer.sim import load_scenario

CFG = load_config(DEFAULT_CONFIG)
V = CFG.vehicle
#: the project's car: 180 bar x 15.5 / 6.6 N m/bar; 230 N m x 3.46 x 3.65 x 0.93 / 2 per wheel
LIMITS = PlausibilityLimits.from_vehicle(V.mass, V.wheel_inertia, V.free_radius,
                                         (15.5 * 180, 6.6 * 180), 1351.0, V.driven)
MAPPING = resolve(CFG, outputs=False)


def test_the_bound_is_the_wheel_equation():
    road = V.free_radius * 1.2 * 0.6 * V.mass * 9.80665
    assert LIMITS.max_wheel_accel == pytest.approx((15.5 * 180 + road) / 1.2)
    # fwd: all four can only rise together as fast as an undriven wheel, by the road alone
    assert LIMITS.max_common_accel == pytest.approx(road / 1.2)


@pytest.mark.parametrize("scenario", ["icy-road", "full-acceleration", "brake-release"])
def test_the_injectors_traffic_is_never_rejected(scenario):
    traffic = generate(load_scenario(scenario))
    truth_t, truth_v = traffic.truth["time"], traffic.truth["vx"]
    p = Plausibility(LIMITS)
    n = 0
    for msg in traffic.messages:
        spec = MAPPING.by_id.get((msg.arbitration_id, False))
        if spec is None or spec.name == "brake":
            continue
        assert (msg.is_fd, msg.dlc) == (spec.message.is_fd, spec.message.length)
        values = spec.decode(msg.data)
        if spec.name == "wheel_speeds":
            v = float(np.interp(msg.timestamp, truth_t, truth_v))
            assert p.speeds(msg.timestamp, values, bytes(msg.data), v) is None, msg
            n += 1
        else:
            assert p.loads(values) is None, values
    assert n > 500 and sum(p.counts.values()) == 0
    assert not p.faulted("wheel_speeds") and not p.faulted("wheel_loads")


def test_one_wheel_at_300_rad_s_is_rejected_and_counted():
    p = Plausibility(LIMITS)
    w = 25.0 / 0.31
    assert p.speeds(0.0, [w] * 4) is None
    assert p.speeds(0.01, [300.0, w, w, w]) is Reject.WHEEL_ACCEL
    assert p.speeds(0.02, [w] * 4) is None  # judged against the last good sample
    assert p.counts[Reject.WHEEL_ACCEL] == 1 and not p.faulted("wheel_speeds")


def test_all_four_jumping_together_and_a_reversed_wheel():
    p = Plausibility(LIMITS)
    assert p.speeds(0.0, [60.0] * 4) is None
    jump = LIMITS.max_common_accel * 0.01 + 1.0
    assert p.speeds(0.01, [60.0 + jump] * 4) is Reject.COMMON_JUMP
    assert p.speeds(0.01, [60.0, 60.0, 60.0, -5.0]) is Reject.WHEEL_ACCEL
    assert p.speeds(2.0, [60.0, 60.0, 60.0, -5.0]) is Reject.WHEEL_INCONSISTENT
    assert p.speeds(3.0, [60.0, 60.0, 90.0, 60.0], v_est=18.6) is Reject.WHEEL_INCONSISTENT
    assert p.speeds(4.0, [90.0, 60.0, 60.0, 60.0], v_est=18.6) is None  # a driven wheel spins
    assert p.speeds(5.0, [400.0] * 4) is Reject.SPEED_CEILING


def test_loads():
    w = LIMITS.weight
    assert Plausibility(LIMITS).loads([0.3 * w, 0.3 * w, 0.2 * w, 0.2 * w]) is None
    assert Plausibility(LIMITS).loads([0.45 * w, 0.45 * w, 0.05 * w, 0.05 * w]) is None
    assert Plausibility(LIMITS).loads([-1000, 0.5 * w, 0.3 * w, 0.2 * w]) is Reject.LOAD_RANGE
    assert Plausibility(LIMITS).loads([0.1 * w] * 4) is Reject.LOAD_SUM
    assert Plausibility(LIMITS).loads([math.nan, 0, 0, 0]) is Reject.LOAD_RANGE


def test_qualifier_is_n_out_of_m():
    q = Qualifier(3, 5, 5)
    assert [q.update(b) for b in (True, False, True, False, False)] == [False] * 5
    assert not q.update(True)  # two bad of the last five
    assert q.update(True)  # the third
    assert [q.update(False) for _ in range(5)] == [True] * 4 + [False]
    assert not q.update(True)  # one bad frame does not set it again
    with pytest.raises(ValueError, match="n <= m"):
        Qualifier(6, 5)


def test_raw_values():
    sna = RawCheck(16, all_ones=True)
    assert invalid_raw(0xFFFF, sna) and invalid_raw(-1, sna) and not invalid_raw(0x7FFF, sna)
    table = RawCheck.from_choices(8, {0: "Off", 254: "Error", 255: "SNA", 3: "Init"}, extra=[7])
    assert table.invalid == frozenset({254, 255, 3, 7})
    assert not invalid_raw(0, table) and invalid_raw(255, table)


def test_frozen_sender_only_while_moving():
    f = FrozenDetector(3)
    assert [f.update(b"x", True) for _ in range(5)] == [False, False, False, True, True]
    assert not f.update(b"y", True)
    g = FrozenDetector(3)
    assert not any(g.update(b"x", False) for _ in range(10))  # standing still: same payload


# ------------------------------------------------------------------------------ properties


@st.composite
def physical_runs(draw):
    """Wheel-speed traces whose steps stay inside 90 % of the bounds, at irregular times."""
    n = draw(st.integers(5, 60))
    v0 = draw(st.floats(0.0, 60.0))
    w = np.full(4, v0 / V.free_radius)
    t = 0.0
    out = []
    for _ in range(n):
        dt = draw(st.floats(0.005, 0.05))
        common = draw(st.floats(-0.9, 0.9)) * LIMITS.max_common_accel * max(dt, 0.01)
        rel = draw(st.lists(st.floats(-0.9, 0.9), min_size=4, max_size=4))
        rest = LIMITS.max_wheel_accel * max(dt, 0.01) * 0.9 - abs(common)
        step = common + np.array(rel) * max(rest, 0.0)
        step[draw(st.integers(0, 3))] = common  # the weakest wheel: the chassis's share only
        w = np.clip(w + step, 0.0, 0.9 * LIMITS.max_speed)
        t += dt
        out.append((t, tuple(float(x) for x in w)))
    return out


@settings(max_examples=60, deadline=None)
@given(physical_runs())
def test_physical_traffic_is_never_rejected(run):
    p = Plausibility(LIMITS)
    for t, w in run:
        assert p.speeds(t, w) is None
    assert sum(p.counts.values()) == 0


@settings(max_examples=60, deadline=None)
@given(physical_runs(), st.data())
def test_garbage_is_always_rejected_and_counted_exactly(run, data):
    p = Plausibility(LIMITS)
    bad = 0
    for t, w in run:
        assert p.speeds(t, w) is None
        if data.draw(st.booleans()):
            wheel = data.draw(st.integers(0, 3))
            kick = data.draw(st.floats(1.1, 10.0)) * (LIMITS.max_wheel_accel * 0.01 + 1)
            g = list(w)
            g[wheel] += kick if data.draw(st.booleans()) else -kick
            assert p.speeds(t + 1e-4, g) is not None
            bad += 1
    assert sum(p.counts.values()) == bad
    assert p.counts[Reject.WHEEL_ACCEL] + p.counts[Reject.SPEED_CEILING] \
        + p.counts[Reject.WHEEL_INCONSISTENT] == bad
