"""The codec's own decoder and packer against cantools, the reference they are built from.

:class:`~torque_observer.codec.MessageCodec` reads and writes payloads with integer shifts;
cantools' generic ``decode`` / ``encode`` must give the same raw values, the same scaled values
bit for bit and the same bytes, for every message of the project's DBC, for messages of real
production DBCs (Toyota's big-endian wheel speeds and steering angle, a Tesla multiplexed
message: ``tests/data/opendbc``, excerpts of the opendbc package) and for a DBC made here of the
awkward cases (IEEE floats of either byte order, signed odd lengths across bytes, a 64-bit
field, nested multiplexers, a 5-byte message).
"""

from __future__ import annotations

import math
import struct
from pathlib import Path
from typing import Any

import cantools
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from torque_observer.canconfig import PROJECT_DBC
from torque_observer.codec import FrameError, MessageCodec, resolve
from torque_observer.plausibility import invalid_raw

from .helpers import config

DATA = Path(__file__).resolve().parents[1] / "data" / "opendbc"

ODD_DBC = """VERSION ""

NS_ :

BS_:

BU_: X

BO_ 1 Floats: 8 X
 SG_ F32le : 0|32@1- (1,0) [0|0] "" X
 SG_ F32be : 39|32@0- (0.5,3) [0|0] "" X

BO_ 2 Double: 8 X
 SG_ F64 : 7|64@0- (1,0) [0|0] "" X

BO_ 3 Odd: 5 X
 SG_ S13le : 3|13@1- (0.03,-1.5) [-100|100] "" X
 SG_ S11be : 21|11@0- (2,-7) [0|0] "" X
 SG_ U7be : 26|7@0+ (1,0) [0|0] "" X
 SG_ S1 : 32|1@1- (1,0) [0|0] "" X

BO_ 4 Wide: 8 X
 SG_ U64 : 0|64@1+ (1,0) [0|0] "" X

BO_ 5 Nested: 8 X
 SG_ Top M : 0|2@1+ (1,0) [0|3] "" X
 SG_ A m0 : 16|8@1- (0.5,0) [0|0] "" X
 SG_ Inner m1M : 8|4@1+ (1,0) [0|0] "" X
 SG_ B m2 : 31|16@0+ (0.1,0) [0|0] "" X
 SG_ C m3 : 40|12@1+ (1,0) [0|0] "" X

SG_MUL_VAL_ 5 A Top 0-0;
SG_MUL_VAL_ 5 Inner Top 1-1;
SG_MUL_VAL_ 5 B Inner 2-2;
SG_MUL_VAL_ 5 C Inner 3-5;
SIG_VALTYPE_ 1 F32le : 1;
SIG_VALTYPE_ 1 F32be : 1;
SIG_VALTYPE_ 2 F64 : 2;
"""


def _databases(tmp: Path) -> list[Any]:
    (tmp / "odd.dbc").write_text(ODD_DBC)
    paths = [PROJECT_DBC, DATA / "toyota_2017_ref_pt_excerpt.dbc",
             DATA / "tesla_can_excerpt.dbc", tmp / "odd.dbc"]
    return [cantools.database.load_file(str(p), strict=True) for p in paths]


@pytest.fixture(scope="module")
def messages(tmp_path_factory):
    return [m for db in _databases(tmp_path_factory.mktemp("dbc")) for m in db.messages]


def _same(a: object, b: object) -> bool:
    """Equal, and of one kind: floats compared by their bits (NaN, -0.0)."""
    if isinstance(a, float) or isinstance(b, float):
        return isinstance(a, float) and isinstance(b, float) and (
            struct.pack(">d", a) == struct.pack(">d", b)
            or (math.isnan(a) and math.isnan(b)))
    return type(a) is type(b) and a == b


def test_the_reference_dbcs_hold_the_awkward_cases(messages):
    """The messages below do cover what they are meant to (or the tests would prove less)."""
    sigs = [s for m in messages for s in m.signals]
    assert any(s.byte_order == "big_endian" and s.is_signed and s.length % 8 for s in sigs)
    assert any(s.byte_order == "big_endian" and s.offset for s in sigs)
    assert {(s.byte_order, s.length) for s in sigs if s.is_float} >= {
        ("little_endian", 32), ("big_endian", 32), ("big_endian", 64)}
    assert any(s.is_multiplexer and s.multiplexer_signal for s in sigs)  # nested
    assert any(m.length % 4 for m in messages)
    assert len([m for m in messages if m.senders == ["CGW"]]) == 3  # Toyota's three


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_decode_gives_cantools_values_bit_for_bit(messages, data):
    for msg in messages:
        payload = data.draw(st.binary(min_size=msg.length, max_size=msg.length), msg.name)
        codec = MessageCodec(msg)
        try:
            raw = cantools_raw = msg.decode(payload, decode_choices=False, scaling=False)
            scaled = msg.decode(payload, decode_choices=False)
        except cantools.database.DecodeError as err:
            with pytest.raises(FrameError) as ours:
                codec.raw(payload)
            assert str(ours.value) == f"{msg.name}: cannot decode: {err}"
            continue
        got = codec.raw(payload)
        for name, value, f in zip(codec.names, got, codec.read, strict=True):
            if name not in cantools_raw:
                assert value is None, (msg.name, name)
                continue
            assert _same(value, raw[name]), (msg.name, name, value, raw[name])
            assert value is not None
            ours_scaled = value * f.scale + f.offset
            if isinstance(scaled[name], float) or isinstance(ours_scaled, float):
                assert _same(float(ours_scaled), float(scaled[name])), (msg.name, name)
            else:
                assert ours_scaled == scaled[name]


def _branch_values(msg: Any, data: st.DataObject) -> dict[str, Any]:
    """Values for one multiplexer branch of ``msg`` (every signal cantools' encode needs):
    raw values in range, some half a step off (rounded as cantools rounds), floats of any
    kind."""
    chosen: dict[str, int] = {}
    values: dict[str, Any] = {}

    def reached(s: Any) -> bool:
        if s.multiplexer_signal is None:
            return True
        parent = msg.get_signal_by_name(s.multiplexer_signal)
        return reached(parent) and chosen.get(parent.name) in (s.multiplexer_ids or ())

    for s in sorted(msg.signals, key=lambda s: not s.is_multiplexer):  # multiplexers first
        if not reached(s):
            continue
        if s.is_float:
            width = 32 if s.length == 32 else 64
            values[s.name] = data.draw(st.floats(width=width), s.name) * s.scale + s.offset
            continue
        lo, hi = (-(1 << (s.length - 1)), (1 << (s.length - 1)) - 1) if s.is_signed \
            else (0, (1 << s.length) - 1)
        if s.is_multiplexer:
            ids = sorted({i for c in msg.signals if c.multiplexer_signal == s.name
                          for i in c.multiplexer_ids or ()})
            chosen[s.name] = data.draw(st.sampled_from(ids), s.name)
            values[s.name] = chosen[s.name]
            continue
        raw = data.draw(st.integers(lo, hi), s.name)
        frac = data.draw(st.sampled_from((0.0, 0.0, 0.25, -0.25, 0.5, -0.5)), s.name)
        value = (raw + frac) * s.scale + s.offset
        if not lo <= s.conversion.numeric_scaled_to_raw(value) <= hi:  # rounded off the end
            value = raw * s.scale + s.offset
        values[s.name] = value
    return values


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_pack_gives_cantools_bytes(messages, data):
    for msg in messages:
        values = _branch_values(msg, data)
        ref = msg.encode(values, scaling=True, padding=False, strict=False)
        codec = MessageCodec(msg)
        assert codec.pack(values) == ref, (msg.name, values)
        assert codec.packer(tuple(values))(*values.values()) == ref, (msg.name, values)


def test_an_unknown_multiplexer_value_is_a_decode_drop(messages):
    msg = next(m for m in messages if m.name == "Nested")
    with pytest.raises(FrameError) as err:
        MessageCodec(msg).raw(bytes([1, 0x0F, 0, 0, 0, 0, 0, 0]))  # Top 1, Inner 15
    assert err.value.reason.name == "DLC" and "but got 15" in str(err.value)
    assert MessageCodec(msg, ["B", "A"]).raw(bytes([1, 2, 0, 0x12, 0x34, 0, 0, 0])) == [
        0x1234, None]


def _reference_decode(spec: Any, data: bytes) -> tuple[float, ...]:
    """An input's SI values by cantools: the checks of ``InputSpec.decode`` in their order
    (DLC and E2E aside), on cantools' raw values; raises FrameError with the same reason."""
    from torque_observer.errors import Drop

    msg = spec.message
    raws = msg.decode(data, decode_choices=False, scaling=False)
    values = []
    for name, check in zip(spec.signals, spec.raw_checks, strict=True):
        raw = raws.get(name)
        if isinstance(raw, int) and check is not None and invalid_raw(raw, check):
            raise FrameError(Drop.INVALID, name)
        sig = msg.get_signal_by_name(name)
        values.append(None if raw is None else raw * sig.scale + sig.offset)
    out = []
    for value, (lo, hi) in zip(values, spec.limits, strict=True):
        if value is None:
            raise FrameError(Drop.DLC, "missing")
        v = float(value)
        if not math.isfinite(v) or v < lo or v > hi or abs(v * spec.factor) > spec.bound:
            raise FrameError(Drop.RANGE, "range")
        out.append(v * spec.factor)
    return tuple(out)


@pytest.fixture(scope="module")
def specs():
    """The project's inputs, and Toyota's big-endian km/h wheel speeds (offset -67.67) as the
    wheel speed input of a car whose DBCs are its own and the project's."""
    off = {"e2e": False}  # random payloads: the decoding, not the CRC
    own = resolve(config(inputs={"wheel_speeds": off, "wheel_loads": off, "brake": off,
                                 "acceleration": {"message": "Acceleration",
                                                  "signal": "LongitudinalAcceleration",
                                                  "unit": "m/s^2", "e2e": False}}))
    toyota = resolve(config(
        dbc=[str(PROJECT_DBC), str(DATA / "toyota_2017_ref_pt_excerpt.dbc")],
        inputs={"wheel_speeds": {"message": "VSC1F01", "unit": "km/h", "cycle_time": 0.02,
                                 "signals": ["VXFL", "VXFR", "VXRL", "VXRR"], "e2e": False},
                "wheel_loads": off, "brake": off}))
    return [*own.inputs, toyota.speeds]


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(payload=st.binary(min_size=8, max_size=8))
def test_input_decode_matches_the_cantools_reference(specs, payload):
    assert specs[-1].message.name == "VSC1F01" and len(specs) == 5
    for spec in specs:
        data = payload[: spec.message.length]
        try:
            expected = _reference_decode(spec, data)
        except FrameError as ref:
            with pytest.raises(FrameError) as ours:
                spec.decode(data)
            assert ours.value.reason is ref.reason
            continue
        got = spec.decode(data)
        assert all(_same(a, b) for a, b in zip(got, expected, strict=True)), (spec.name, got)


def _by_name(enc, p):
    """The estimate frames as the encoder builds them by name (its general path, the one the
    status pages take), confidence and adaptation values by their signals' names: the reference
    of the positional packers."""
    from torque_observer.codec import _AXLE_NAMES, ADAPTATION_SIGNALS, CONFIDENCE_SIGNALS

    v, d = int(p.valid), int(p.degraded and p.valid)
    out = []
    for mname, q, values in (("WheelTorqueEstimate", "Torque", p.torque),
                             ("TireForceEstimate", "Force", p.force)):
        for axle, (a, b) in enumerate(_AXLE_NAMES[q]):
            out.append(enc._frame(mname, {f"{q}Axle": axle, f"{q}Valid": v, f"{q}Degraded": d,
                                          a: values[2 * axle], b: values[2 * axle + 1]}, p.t))
    if enc.confidence:
        values = dict(zip(CONFIDENCE_SIGNALS, enc.estimates.confidence_values(
            p.valid, p.sigma, p.scale, p.grade, p.mismatch, p.aided), strict=True))
        out.append(enc._frame("EstimateConfidence", values, p.t))
    if enc.adaptation:
        values = dict(zip(ADAPTATION_SIGNALS, enc.estimates.adaptation_values(p.radius, v),
                          strict=True))
        out.append(enc._frame("EstimateAdaptation", values, p.t))
    out.append(enc._frame("VehicleSpeedEstimate", {"SpeedValid": v, "SpeedDegraded": d,
                                                    "ObserverReset": int(p.reset),
                                                    "VehicleSpeed": p.speed}, p.t))
    return out


finite = st.floats(-1e5, 1e5, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(st.tuples(finite, finite, finite, finite), st.tuples(finite, finite, finite, finite),
       st.floats(-100, 100, allow_nan=False), st.booleans(), st.booleans(), st.booleans(),
       st.integers(1, 40))
def test_estimate_frames_are_the_frames_built_by_name(tq, fx, speed, valid, degraded, reset, n):
    """The positional packers of a tick's estimate frames give the bytes (counters and CRCs
    included, over ``n`` ticks) and the frame fields of the encoder's by-name path."""
    from torque_observer.codec import OutputEncoder
    from torque_observer.files import DataFrame

    db = cantools.database.load_file(str(PROJECT_DBC))
    fast, ref = OutputEncoder(db), OutputEncoder(db)
    for k in range(n):
        p = fast.clamp_estimate(0.01 * k, valid, degraded, reset and k == 0, speed, tq, fx)
        a, b = fast.estimate_frames(p), _by_name(ref, p)
        assert [type(f) for f in a] == [DataFrame] * len(b)
        assert [(f.timestamp, f.arbitration_id, f.is_extended_id, f.dlc, bytes(f.data), f.is_rx,
                 f.is_fd, f.is_remote_frame, f.is_error_frame, f.channel) for f in a] == [
            (f.timestamp, f.arbitration_id, f.is_extended_id, f.dlc, bytes(f.data), f.is_rx,
             f.is_fd, f.is_remote_frame, f.is_error_frame, f.channel) for f in b]
        assert all(f.equals(g) for f, g in zip(a, b, strict=True))


def _age_ms(age: float) -> int:
    """An age [s] as ObserverStatus carries it (whole ms, 255 for 255 ms or more, or never):
    the reference of ``encoding.age_ms``."""
    if not math.isfinite(age) or age >= 0.255:
        return 255
    return max(0, int(age * 1000.0))


def _status_by_name(enc, s, t):
    """The four ObserverStatus pages built by signal name (the encoder's by-name path): the
    reference of the positional status packers."""
    from torque_observer.codec import COUNTERS16

    common = {"EstimatesValid": int(s.estimates_valid), "BusUp": int(s.bus_up)}
    a = enc._counter16
    b = (a + 1) % len(COUNTERS16)
    enc._counter16 = (b + 1) % len(COUNTERS16)
    pages = (
        dict(common, StatusPage=0, WheelSpeedsValid=int(s.speeds_fresh),
             WheelLoadsValid=int(s.loads_fresh), BrakeStatusValid=int(s.brake_fresh),
             ObserverState=int(s.state), WheelSpeedsAge=_age_ms(s.speeds_age),
             WheelLoadsAge=_age_ms(s.loads_age), BrakeStatusAge=_age_ms(s.brake_age),
             ResetCount=s.resets % 256, OverrunCount=s.overruns % 256),
        dict(common, StatusPage=1, ErrorFrameCount=s.error_frames % 256,
             UnknownIdCount=s.unknown_ids % 256, DlcErrorCount=s.dlc_errors % 256,
             RangeErrorCount=s.range_errors % 256, E2EErrorCount=s.e2e_errors % 256,
             TxDropCount=s.tx_drops % 256),
        dict(common, StatusPage=2, WheelSpeedsFault=int(s.speeds_fault),
             WheelLoadsFault=int(s.loads_fault), FaultLatched=int(s.fault_latched),
             CycleMismatch=int(s.cycle_mismatch), FaultInput=s.fault_input,
             FaultReason=s.fault_reason, ClockJumpCount=s.clock_jumps % 65536,
             GridAnchorCount=s.grid_anchors % 65536),
        dict(common, StatusPage=3, CounterIdA=a, CounterValueA=s.counter16(a), CounterIdB=b,
             CounterValueB=s.counter16(b)),
    )
    return [enc._frame("ObserverStatus", page, t) for page in pages]


counts = st.integers(0, 10**6)
ages = st.one_of(st.floats(-1.0, 1.0), st.just(math.inf), st.just(math.nan))


@settings(max_examples=100, deadline=None)
@given(st.booleans(), st.booleans(), st.booleans(), st.booleans(), st.booleans(),
       st.integers(0, 5), ages, ages, ages, st.lists(counts, min_size=13, max_size=13),
       st.lists(st.booleans(), min_size=4, max_size=4), st.integers(0, 2), st.integers(0, 9),
       st.integers(1, 20))
def test_status_frames_are_the_pages_built_by_name(ev, up, sf, lf, bf, state, a1, a2, a3, c,
                                                   flags, fault_input, fault_reason, n):
    """The positional status packers give the by-name path's four pages, byte for byte (page
    3's counter rotation, the alive counter and the CRCs included, over ``n`` periods)."""
    from torque_observer.codec import ObserverState, OutputEncoder, StatusValues

    db = cantools.database.load_file(str(PROJECT_DBC))
    fast, ref = OutputEncoder(db), OutputEncoder(db)
    s = StatusValues(
        estimates_valid=ev, bus_up=up, speeds_fresh=sf, loads_fresh=lf, brake_fresh=bf,
        state=ObserverState(state), speeds_age=a1, loads_age=a2, brake_age=a3, resets=c[0],
        overruns=c[1], error_frames=c[2], unknown_ids=c[3], dlc_errors=c[4],
        range_errors=c[5], e2e_errors=c[6], tx_drops=c[7], clock_jumps=c[8],
        grid_anchors=c[9], grid_backlog=c[10], time_future=c[11], frame_faults=c[12],
        rejects=tuple(c[:9]), speeds_fault=flags[0], loads_fault=flags[1],
        fault_latched=flags[2], cycle_mismatch=flags[3], fault_input=fault_input,
        fault_reason=fault_reason)
    for k in range(n):
        a, b = fast.status_frames(s, 0.1 * k), _status_by_name(ref, s, 0.1 * k)
        assert [(f.timestamp, f.arbitration_id, bytes(f.data)) for f in a] == [
            (f.timestamp, f.arbitration_id, bytes(f.data)) for f in b]
        assert all(f.equals(g) for f, g in zip(a, b, strict=True))
