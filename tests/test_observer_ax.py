"""``Observer.update(..., ax=...)``: the contract of the accelerometer input.

With ``observer.aiding: false`` the estimates are identical with and without ``ax``, in the
installed (compiled) observer and in its pure-Python sources alike; with aiding on they say
``aided`` and the speed comes from the aided filter; the state holds the latest ``ax`` (None
when not given); a non-finite ``ax`` is refused like a non-finite time. The physics of the
aiding is tested against the simulator in tests/test_aiding.py.
"""

from __future__ import annotations

import math
import pickle

import pytest

from torque_observer import Observer, load_config
from torque_observer.compiled import load_pure
from torque_observer.config import DEFAULT_CONFIG, parse_config, read_yaml
from torque_observer.merge import merge

CFG = load_config(DEFAULT_CONFIG)
OFF = parse_config(merge(read_yaml(DEFAULT_CONFIG), {"observer": {"aiding": False}}),
                   str(DEFAULT_CONFIG))


def profile(n: int = 300):
    """Braking, free rolling, traction and a gap (re-initialised): every branch of the step."""
    v, t = 25.0, 0.0
    for k in range(n):
        phase = (3 * k) // n
        if phase == 0:
            v, slip, brake = v - 0.06, (0.95, 0.95, 0.98, 0.98), True
        elif phase == 1:
            slip, brake = (1.0, 1.0, 1.0, 1.0), False
        else:
            v, slip, brake = v + 0.04, (1.02, 1.02, 1.0, 1.0), None
        t += 0.01
        if k == n - 40:
            t += 1.0
        w = v / 0.305
        # the accelerometer's reading: deceleration, roughly the pitch and an offset
        ax = -6.3 if phase == 0 else (-0.2 if phase == 1 else 1.4)
        yield t, tuple(w * s for s in slip), (4900.0, 4900.0, 1950.0, 1950.0), brake, ax + 0.1


def side_by_side(kind, cfg):
    """The profile through two observers of ``cfg``, one without and one with ``ax``: yields
    both estimates, the sample's time and ``ax``, and the two observers."""
    cls = Observer if kind == "installed" else load_pure("observer.core").Observer
    plain, aided = cls(cfg), cls(cfg)
    for t, omega, load, brake, ax in profile():
        yield plain.update(t, omega, load, brake), aided.update(t, omega, load, brake, ax), \
            t, ax, plain, aided


@pytest.mark.parametrize("kind", ["installed", "pure"])
def test_with_aiding_off_the_estimates_are_the_same_with_and_without_ax(kind):
    n = 0
    for a, b, t, ax, plain, aided in side_by_side(kind, OFF):
        assert a == b, t
        assert aided.state.ax == ax and plain.state.ax is None
        n += 1
    assert n == 300 and aided.resets == plain.resets == 1


@pytest.mark.parametrize("kind", ["installed", "pure"])
def test_with_aiding_on_ax_is_used_and_said(kind):
    differ = 0
    for a, b, _, _, _, aided in side_by_side(kind, CFG):
        assert not a.aided and (b.aided or b.reset)  # the first sample after a reset: no step
        assert math.isfinite(b.speed) and all(math.isfinite(x) for x in b.torque + b.sigma)
        differ += a.speed != b.speed
        if b.aided:  # the estimate's speed is the aided filter's
            assert aided.state is not None and aided.state.aid is not None
            assert b.speed == aided.state.aid.vx
    assert differ > 200


def test_ax_is_a_keyword_and_takes_numpy_scalars():
    np = pytest.importorskip("numpy")
    obs = Observer(CFG)
    obs.update(0.0, (80.0,) * 4, (4000.0,) * 4, ax=np.float32(-2.5))
    assert obs.state is not None and obs.state.ax == -2.5
    obs.update(0.01, (80.0,) * 4, (4000.0,) * 4)  # not given: unknown again
    assert obs.state.ax is None


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_ax_is_refused(bad):
    obs = Observer(CFG)
    with pytest.raises(ValueError, match="ax must be finite"):
        obs.update(0.0, (80.0,) * 4, (4000.0,) * 4, None, bad)
    assert obs.state is None


@pytest.mark.parametrize("kind", ["installed", "pure"])
def test_the_state_and_estimate_read_like_the_named_tuples_they_replace(kind):
    """``State``, ``LoopState`` and ``Estimate`` are native classes when compiled; what the
    project uses of their NamedTuple form still holds: fields in order, ``_replace``, equality,
    ``repr``, pickling of the estimate (a copy equal to the original, of the same class)."""
    cls = Observer if kind == "installed" else load_pure("observer.core").Observer
    obs = cls(CFG)
    for t, omega, load, brake, ax in profile(20):
        est = obs.update(t, omega, load, brake, ax)
    s = obs.state
    for record in (est, s, s.loop):
        assert tuple(record) == tuple(getattr(record, f) for f in record._fields)
        assert record._asdict() == dict(zip(record._fields, record, strict=True))
        assert repr(record).startswith(f"{type(record).__name__}({record._fields[0]}=")
    for record in (est, s.loop):  # (a State holds an AidState, which does not pickle)
        back = pickle.loads(pickle.dumps(record))
        assert type(back) is type(record) and back == record and back is not record
    assert est._fields[:4] == ("t", "torque", "force", "speed") and len(est._fields) == 15
    moved = est._replace(speed=est.speed + 1.0)
    assert moved.speed == est.speed + 1.0 and moved != est
    assert moved._replace(speed=est.speed) == est
    assert s._replace(loop=s.loop._replace(bias=5.0)).loop.bias == 5.0 and s.loop.bias != 5.0
    with pytest.raises(ValueError, match="unexpected field names: \\['nope'\\]"):
        est._replace(nope=1.0)
