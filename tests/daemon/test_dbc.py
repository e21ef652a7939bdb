"""The DBC: loads strictly, carries what the daemon and users rely on, golden output frames."""

from __future__ import annotations

import math
from pathlib import Path

import cantools
import pytest
from cantools.autosar.end_to_end import compute_profile2_crc

from torque_observer import e2e
from torque_observer.codec import (
    COUNTERS16,
    OUTPUT_SIGNALS,
    ObserverState,
    OutputEncoder,
    StatusValues,
    resolve,
)

DBC_DIR = Path(__file__).resolve().parents[2] / "dbc"


@pytest.mark.parametrize("path", sorted(DBC_DIR.glob("*.dbc")), ids=lambda p: p.name)
def test_every_dbc_loads_strictly_with_cycle_times_and_comments(path):
    db = cantools.database.load_file(str(path), strict=True)
    assert db.messages
    for msg in db.messages:
        assert 0x100 <= msg.frame_id <= 0x3FF, msg.name
        assert msg.cycle_time, f"{msg.name} has no GenMsgCycleTime"
        assert msg.comment, f"{msg.name} has no comment"
        for sig in msg.signals:
            assert sig.comment, f"{msg.name}.{sig.name} has no comment"


def test_every_configured_signal_exists(cfg, db):
    mapping = resolve(cfg)
    for spec in mapping.inputs:
        msg = db.get_message_by_name(spec.message.name)
        for name in spec.signals:
            msg.get_signal_by_name(name)
    for name, signals in OUTPUT_SIGNALS.items():
        msg = db.get_message_by_name(name)
        assert {s.name for s in msg.signals} >= set(signals)


def test_resolution_and_range_suit_the_observer(db):
    ws = db.get_message_by_name("WheelSpeeds")
    for s in ws.signals[2:]:  # unsigned (a sensor's magnitude), 0.03 rad/s, past 270 km/h
        assert not s.is_signed and s.scale <= 0.03 and s.unit == "rad/s"
        assert s.maximum * 0.31 >= 75.0 and s.choices == {8191: "SNA"}
    for s in db.get_message_by_name("WheelLoads").signals[2:]:
        assert s.unit == "N" and s.maximum >= 20000 and s.scale <= 2.5
    tq = db.get_message_by_name("WheelTorqueEstimate")
    for w in ("FL", "FR", "RL", "RR"):
        s = tq.get_signal_by_name(f"Torque_{w}")
        assert s.scale <= 0.5 and s.minimum <= -5000 and s.maximum >= 5000
    assert ws.cycle_time == 10 and db.get_message_by_name("BrakeStatus").cycle_time == 20


def _golden_estimate(db):
    enc = OutputEncoder(db)
    p = enc.clamp_estimate(1.0, True, False, False, 27.5, (-1234.5, -1230.25, -600.0, -598.75),
                           (-4049.5, -4035.0, -1968.0, -1963.5))
    return enc, enc.estimate_frames(p)


def test_golden_estimate_frames(db):
    _, frames = _golden_estimate(db)
    got = [(f.arbitration_id, f.data.hex()) for f in frames]
    assert got == [
        (0x200, "9020b6ecc7ec0000"),  # front torques, counter 0, valid
        (0x200, "b531a0f6a5f60000"),  # rear torques, counter 1
        (0x201, "32205de07ae00000"),
        (0x201, "1231a0f0a9f00000"),
        # no uncertainty given: the sigmas say the most the DBC carries (2000 N m), never 0
        (0x204, "5810a00ffa646400"),
        (0x205, "1310000000000000"),  # radius scales 1 (the signals' offset): raw 0
        (0x202, "5e107c15"),  # 27.5 m/s = 5500 x 0.005 = 0x157c
    ]


def test_golden_confidence_frame(db):
    """EstimateConfidence: sigmas 12.5 / 6 N m, front friction 0.7, g sin(grade) of an 8 %
    grade, mismatch and aided set."""
    enc = OutputEncoder(db)
    gam = 9.80665 * math.sin(math.atan(0.08))
    p = enc.clamp_estimate(1.0, True, False, False, 27.5, (0.0,) * 4, (0.0,) * 4, (12.5, 6.0),
                           (0.7, 1.0), gam, True, True)
    frame = next(f for f in enc.estimate_frames(p) if f.arbitration_id == 0x204)
    assert frame.data.hex() == "237019c000466420"
    d = db.decode_message(0x204, frame.data)
    assert (d["TorqueSigma_Front"], d["TorqueSigma_Rear"]) == (12.5, 6.0)
    assert d["FrictionScale_Front"] == pytest.approx(0.7) and d["RoadGrade"] == 8.0
    assert (d["ModelMismatch"], d["AccelAided"], d["ConfidenceValid"]) == (1, 1, 1)


def test_golden_adaptation_frame(db):
    """EstimateAdaptation: the front's radius scale 0.98123 in 1E-05 steps about 1; a scale
    beyond the DBC's range is sent at its edge, a non-finite one as 1 and not valid."""
    enc = OutputEncoder(db)
    p = enc.clamp_estimate(1.0, True, False, False, 27.5, (0.0,) * 4, (0.0,) * 4, (12.5, 6.0),
                           (0.7, 1.0), 0.0, True, True, (0.98123, 1.0))
    frame = next(f for f in enc.estimate_frames(p) if f.arbitration_id == 0x205)
    assert frame.data.hex() == "0710abf800000000"
    d = db.decode_message(0x205, frame.data)
    assert (d["RadiusScale_Front"], d["RadiusScale_Rear"], d["AdaptationValid"]) == (
        pytest.approx(0.98123), 1.0, 1)
    p = enc.clamp_estimate(1.0, True, False, False, 27.5, (0.0,) * 4, (0.0,) * 4, (12.5, 6.0),
                           (0.7, 1.0), 0.0, True, True, (0.5, math.nan))
    frame = next(f for f in enc.estimate_frames(p) if f.arbitration_id == 0x205)
    d = db.decode_message(0x205, frame.data)
    assert (d["RadiusScale_Front"], d["RadiusScale_Rear"], d["AdaptationValid"]) == (
        pytest.approx(0.7), 1.0, 0)


def test_golden_status_frames(db):
    enc = OutputEncoder(db)
    s = StatusValues(estimates_valid=True, speeds_fresh=True, loads_fresh=True,
                     state=ObserverState.RUNNING, speeds_age=0.004, loads_age=0.0071,
                     brake_age=0.0123, resets=1, overruns=2, error_frames=3, unknown_ids=4,
                     dlc_errors=5, range_errors=6, e2e_errors=7, tx_drops=300,
                     rejects=(70000, *(0,) * 8), speeds_fault=True, fault_latched=True,
                     fault_input=1, fault_reason=1, clock_jumps=2, grid_anchors=65537)
    got = [f.data.hex() for f in enc.status_frames(s, 1.0)]
    assert got == ["08c01704070c0102", "52d103040506072c",  # 300 tx drops -> 300 mod 256 = 0x2c
                   "12e2150102000100", "2af3000300010400"]
    page1 = db.decode_message(0x203, bytes.fromhex(got[1]), decode_choices=False)
    assert page1["TxDropCount"] == 44 and page1["E2EErrorCount"] == 7
    page2 = db.decode_message(0x203, bytes.fromhex(got[2]), decode_choices=False)
    assert page2["WheelSpeedsFault"] == 1 and page2["WheelLoadsFault"] == 0
    assert page2["FaultReason"] == 1 and page2["GridAnchorCount"] == 1  # 65537 mod 65536
    page3 = db.decode_message(0x203, bytes.fromhex(got[3]), decode_choices=True)
    assert page3["CounterIdA"] == "ErrorFrames" and page3["CounterValueB"] == 4
    later = [db.decode_message(0x203, bytes(f.data), decode_choices=True)
             for _ in range(5) for f in enc.status_frames(s, 1.0)][-1]
    assert later["CounterIdA"] == "RejectWheelAccel" and later["CounterValueA"] == 70000 % 65536


def test_counter_ids_name_every_16_bit_counter(db):
    """The CounterId value tables name each of COUNTERS16 in its order, so `cantools decode`
    says which counter a page-3 value is (a counter added in code only would show as a bare
    number, one added in the DBC only would name the wrong one)."""
    status = db.get_message_by_name("ObserverStatus")
    for side in ("A", "B"):
        choices = {int(k): str(v) for k, v in status.get_signal_by_name(f"CounterId{side}")
                   .choices.items()}
        assert sorted(choices) == list(range(len(COUNTERS16)))
        named = [choices[i].lower() for i in sorted(choices) if not choices[i].startswith("Reject")]
        assert named == [n.replace("_", "") for n in COUNTERS16 if not n.startswith("rejects[")]
    assert choices[COUNTERS16.index("estimates_beyond")] == "EstimatesBeyond"


def test_output_crc_matches_cantools_profile2(db):
    enc, frames = _golden_estimate(db)
    for f in frames:
        name = db.get_message_by_frame_id(f.arbitration_id).name
        ids = enc.ids[name]
        counter = f.data[1] & 0x0F
        assert compute_profile2_crc(bytes(f.data), ids[counter]) == f.data[0]
        assert e2e.check_crc(f.data, ids)
        broken = bytearray(f.data)
        broken[-1] ^= 0x01
        assert not e2e.check_crc(broken, ids)


def test_counters_advance_per_frame_of_an_id_and_wrap(db):
    enc = OutputEncoder(db)
    p = enc.clamp_estimate(0.0, True, False, False, 1.0, (0,) * 4, (0,) * 4)
    counters = []
    for _ in range(10):
        counters += [f.data[1] & 0x0F for f in enc.estimate_frames(p) if f.arbitration_id == 0x202]
    assert counters == list(range(10))
    torque = []
    for _ in range(9):
        torque += [f.data[1] & 0x0F for f in enc.estimate_frames(p) if f.arbitration_id == 0x200]
    assert torque == [(20 + i) % 16 for i in range(18)]


def test_values_are_clamped_and_then_invalid(db):
    enc = OutputEncoder(db)
    p = enc.clamp_estimate(0.0, True, False, False, float("nan"), (9000, 0, 0, 0), (0,) * 4)
    assert not p.valid and p.speed == 0.0 and p.torque[0] == 8000.0
    ok = enc.clamp_estimate(0.0, True, False, False, 10.0, (7999, 0, 0, 0), (0,) * 4)
    assert ok.valid
    frames = enc.estimate_frames(p)
    for f in frames:
        d = db.decode_message(f.arbitration_id, bytes(f.data), decode_choices=False)
        assert not any(v for k, v in d.items() if k.endswith("Valid"))


def test_input_frames_round_trip_with_e2e(db, inputs):
    f = inputs.wheel_speeds([65.57, 65.58, 1.0, 245.7])
    assert f.data.hex() == "36a088145108f0ff"  # CRC, counter 0, 2186, 2186, 33, 8190
    assert e2e.check_crc(f.data, e2e.data_id_list(0x30))
    d = db.decode_message(f.arbitration_id, bytes(f.data), decode_choices=False)
    assert d["WheelSpeed_RL"] == pytest.approx(0.99) and d["WheelSpeed_RR"] == pytest.approx(245.7)
    assert inputs.wheel_speeds([-1.0] * 4).data[2:4] == b"\x00\x00"  # clamped: it cannot reverse
    loads = inputs.wheel_loads([4000, 4002.5, 0, 20000])
    assert e2e.check_crc(loads.data, e2e.data_id_list(0x10))
    d = db.decode_message(loads.arbitration_id, bytes(loads.data), decode_choices=False)
    assert [d[f"WheelLoad_{w}"] for w in ("FL", "FR", "RL", "RR")] == [4000, 4002.5, 0, 20000]




def test_published_takes_its_fields_as_the_dataclass_would():
    """``Published`` writes its own ``__init__`` (cheaper than the frozen dataclass's): its
    parameters are the fields in order with their defaults, and the instance stays frozen,
    equal and hashable by its fields."""
    import dataclasses
    import inspect

    from torque_observer.codec import Published

    params = list(inspect.signature(Published.__init__).parameters.values())[1:]
    fields = dataclasses.fields(Published)
    assert [p.name for p in params] == [f.name for f in fields]
    for p, f in zip(params, fields, strict=True):
        if f.default is dataclasses.MISSING:
            assert p.default is inspect.Parameter.empty, f.name
        else:
            assert repr(p.default) == repr(f.default), f.name  # repr: nan == nan
    values = [0.5, True, False, True, 12.0, (1.0, 2.0, 3.0, 4.0), (5.0, 6.0, 7.0, 8.0),
              (9.0, 10.0), (0.9, 1.1), 0.2, True, False, (1.01, 0.99)]
    p = Published(*values)
    assert [getattr(p, f.name) for f in fields] == values
    assert p == Published(**{f.name: v for f, v in zip(fields, values, strict=True)})
    assert hash(p) == hash(Published(*values))
    assert dataclasses.replace(p, t=1.5).t == 1.5
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.t = 1.0  # type: ignore[misc]
    short = Published(*values[:7])
    assert [repr(getattr(short, f.name)) for f in fields[7:]] == [repr(f.default)
                                                                   for f in fields[7:]]
