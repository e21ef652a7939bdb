"""The runtime's I/O-free core: bad frames are counted, never fatal; stale inputs invalidate."""

from __future__ import annotations

import math

import can
import cantools
import pytest

from torque_observer.codec import COUNTERS16, InputEncoder, ObserverState, decode_estimates, resolve
from torque_observer.errors import ConfigError
from torque_observer.runtime import Core, TickGrid

from .helpers import braking_frames, config


def std_frame(can_id: int, data: bytes | bytearray, t: float = 0.0) -> can.Message:
    return can.Message(arbitration_id=can_id, is_extended_id=False, data=data, timestamp=t)


def feed(core: Core, frames, tick_every: float = 0.01):
    """Frames at their timestamps, ticks on a 10 ms grid; returns all output frames."""
    out = []
    grid = TickGrid(tick_every)
    for f in frames:
        if grid.origin is None:
            grid.start(f.timestamp)
        while grid.due <= f.timestamp:
            out += core.tick(grid.due)
            grid.advance()
        core.on_frame(f, f.timestamp)
    return out


def status_pages(db, frames):
    pages: dict[int, list] = {0: [], 1: [], 2: [], 3: []}
    for f in frames:
        if f.arbitration_id == 0x203:
            d = db.decode_message(0x203, bytes(f.data), decode_choices=False)
            pages[d["StatusPage"]].append(d)
    return pages


def test_clean_traffic_gives_valid_running_estimates(cfg, db, inputs):
    core = Core(cfg, resolve(cfg))
    out = feed(core, braking_frames(inputs))
    rows = decode_estimates(db, out)
    assert not rows[0]["valid"]  # before any input
    assert all(r["valid"] for r in rows[5:])
    assert core.samples == 200
    last = status_pages(db, out)[0][-1]
    assert last["ObserverState"] == ObserverState.RUNNING and last["EstimatesValid"] == 1
    assert last["WheelSpeedsAge"] < 10 and last["BrakeStatusValid"] == 1
    assert rows[-1]["speed"] == pytest.approx(20 - 6 * 1.99, abs=0.3)


def test_bad_frames_are_counted_and_never_stop_the_loop(db, inputs):
    off = {"e2e": False}  # the raw SNA frame carries no CRC
    cfg = config(inputs={"wheel_speeds": off, "wheel_loads": off, "brake": off})
    core = Core(cfg, resolve(cfg))
    frames = list(braking_frames(inputs, duration=1.0))
    t = frames[-1].timestamp

    def std(can_id: int, data: bytes) -> can.Message:
        return can.Message(timestamp=t, arbitration_id=can_id, is_extended_id=False, data=data)

    bad = [
        std(0x100, b"\x00" * 6),  # short WheelSpeeds
        std(0x101, b"\x00" * 7),  # short WheelLoads
        std(0x555, b"\x01\x02"),  # foreign ID
        can.Message(timestamp=t, arbitration_id=0x100, is_extended_id=True, data=b"\x00" * 8),
        can.Message(timestamp=t, arbitration_id=0x100, is_extended_id=False,
                    is_remote_frame=True, dlc=8),
        can.Message(timestamp=t, is_error_frame=True, arbitration_id=0x20000004, dlc=8),
        std(0x100, b"\x00\xf0\xff\x01" + b"\x00" * 4),  # WheelSpeed_FL raw 8191 = SNA
        inputs.frame("WheelLoads", {"WheelLoad_FL": 0, "WheelLoad_FR": 0, "WheelLoad_RL": 0,
                                    "WheelLoad_RR": 0}, t),
    ]
    raw_sna = bytearray(bad[-1].data)
    raw_sna[7] = 0xFF  # WheelLoad_RR raw 8191 (SNA, > 20000 N)
    bad[-1] = std(0x101, bytes(raw_sna))
    for f in bad:
        core.on_frame(f, t)
    out = feed(core, list(braking_frames(inputs, duration=0.5, t0=t + 0.01, v0=14)))
    s = core.stats
    assert (s.dlc_errors, s.unknown_ids, s.error_frames, s.range_errors) == (2, 3, 1, 2)
    page1 = status_pages(db, out)[1][-1]
    assert page1["DlcErrorCount"] == 2 and page1["UnknownIdCount"] == 3
    assert page1["ErrorFrameCount"] == 1 and page1["RangeErrorCount"] == 2
    assert decode_estimates(db, out)[-1]["valid"]  # the loop went on, estimates still valid


def test_non_finite_float_signals_are_dropped(tmp_path):
    dbc = tmp_path / "float.dbc"
    dbc.write_text("""VERSION ""
NS_ :
BS_:
BU_: ABS
BO_ 288 Speeds: 8 ABS
 SG_ FrontLeft : 0|32@1- (1,0) [-400|400] "rad/s" Vector__XXX
 SG_ FrontRight : 32|32@1- (1,0) [-400|400] "rad/s" Vector__XXX
BO_ 289 SpeedsRear: 8 ABS
 SG_ RearLeft : 0|32@1- (1,0) [-400|400] "N" Vector__XXX
 SG_ RearRight : 32|32@1- (1,0) [-400|400] "N" Vector__XXX
BA_DEF_ BO_ "GenMsgCycleTime" INT 0 65535;
BA_DEF_DEF_ "GenMsgCycleTime" 0;
BA_ "GenMsgCycleTime" BO_ 288 10;
SIG_VALTYPE_ 288 FrontLeft : 1;
SIG_VALTYPE_ 288 FrontRight : 1;
""")
    # a float-signal speed message, loads and brake from the project DBC via a 4-signal trick:
    # here only the decode path matters, so map all four wheels to the two front signals
    cfg = config(dbc=str(dbc), inputs={
        "wheel_speeds": {"message": "Speeds",
                         "signals": ["FrontLeft", "FrontRight", "FrontLeft", "FrontRight"]},
        "wheel_loads": {"message": "SpeedsRear",
                        "signals": ["RearLeft", "RearRight", "RearLeft", "RearRight"],
                        "cycle_time": 0.01},
        "brake": None,
    })
    core = Core(cfg, resolve(cfg))
    db = cantools.database.load_file(str(dbc))
    speeds = db.get_message_by_name("Speeds")
    nan = speeds.encode({"FrontLeft": math.nan, "FrontRight": 10.0}, strict=False)
    inf = speeds.encode({"FrontLeft": 10.0, "FrontRight": math.inf}, strict=False)
    ok = speeds.encode({"FrontLeft": 10.0, "FrontRight": 10.0})
    for data in (nan, inf, ok):
        core.on_frame(std_frame(288, data), 0.0)
    assert core.stats.range_errors == 2 and core.speeds.values == (10.0, 10.0, 10.0, 10.0)


def test_bad_counters_and_crcs_are_dropped_with_e2e_on(db, inputs):
    cfg = config(inputs={"wheel_loads": {"e2e": True}, "brake": {"e2e": True}})
    core = Core(cfg, resolve(cfg))
    t = 0.0
    good = inputs.wheel_loads([4000] * 4, t)
    core.on_frame(good, t)
    core.on_frame(good, t + 0.01)  # repeated counter
    crc = bytearray(inputs.wheel_loads([4000] * 4, t).data)
    crc[3] ^= 0x10  # corrupted payload
    core.on_frame(std_frame(0x101, crc, t), t + 0.02)
    for _ in range(5):
        inputs.wheel_loads([4000] * 4)  # five frames the daemon never sees: counter jumps 6
    core.on_frame(inputs.wheel_loads([4000] * 4, t), t + 0.03)  # wrong sequence
    core.on_frame(inputs.wheel_loads([4000] * 4, t), t + 0.04)  # resynchronised: accepted
    unprotected = can.Message(arbitration_id=0x102, is_extended_id=False, data=b"\x00\x10\x00\x00",
                              timestamp=t)
    core.on_frame(unprotected, t + 0.05)  # BrakeStatus without a CRC
    assert core.stats.e2e_errors == 4
    # of them the alive counter's (a lost or stuck sender), not the CRC's (a corrupt frame)
    assert core.stats.e2e_sequence == 2
    assert "drops 4 (e2e crc 2, alive counter 2)" in core.status_line(0.1)
    assert core.loads.accepted == 2 and core.brake is not None and core.brake.accepted == 0
    out = core.tick(0.1)
    page1 = [db.decode_message(0x203, bytes(f.data)) for f in out if f.arbitration_id == 0x203][1]
    assert page1["E2EErrorCount"] == 4
    index = COUNTERS16.index("e2e_sequence")
    assert db.get_message_by_name("ObserverStatus").get_signal_by_name("CounterIdA") \
        .choices[index] == "E2ESequence"
    assert core.stats.counter16(index) == 2


def test_e2e_off_accepts_frames_without_crc(inputs):
    cfg = config(inputs={"wheel_loads": {"e2e": False}})
    core = Core(cfg, resolve(cfg))
    for t in (0.0, 0.01):
        data = bytearray(inputs.wheel_loads([3430.0] * 4).data)
        data[0] ^= 0xFF  # a wrong CRC
        core.on_frame(std_frame(0x101, data), t)
    assert core.loads.accepted == 2 and core.stats.e2e_errors == 0


@pytest.mark.parametrize("stopped", ["wheel_speeds", "wheel_loads"])
def test_stopping_an_input_invalidates_outputs_within_its_timeout(cfg, db, inputs, stopped):
    core = Core(cfg, resolve(cfg))
    frames = list(braking_frames(inputs, duration=1.0))
    out = feed(core, frames)
    assert decode_estimates(db, out)[-1]["valid"]
    t_stop = max(f.timestamp for f in frames if f.arbitration_id ==
                 (0x100 if stopped == "wheel_speeds" else 0x101))
    timeout = core.speeds.spec.timeout if stopped == "wheel_speeds" else core.loads.spec.timeout
    assert timeout == pytest.approx(0.05)  # 5 x 10 ms
    keep = 0x101 if stopped == "wheel_speeds" else 0x100
    later = [f for f in braking_frames(inputs, duration=0.3, t0=frames[-1].timestamp + 0.01, v0=14)
             if f.arbitration_id in (keep, 0x102)]
    out = feed(core, later)
    rows = decode_estimates(db, out)
    valid_times = [r["time"] for r in rows if r["valid"]]
    invalid_times = [r["time"] for r in rows if not r["valid"]]
    assert max(valid_times) <= t_stop + timeout + 1e-9
    assert min(invalid_times) <= t_stop + timeout + 0.01  # the first tick after the timeout
    assert all(not r["valid"] for r in rows if r["time"] > t_stop + timeout)
    page0 = status_pages(db, out)[0][-1]
    assert page0["ObserverState"] == ObserverState.INPUT_TIMEOUT and page0["EstimatesValid"] == 0
    # and back: the input returns, the outputs become valid again
    t1 = later[-1].timestamp + 0.01
    out = feed(core, list(braking_frames(inputs, duration=0.2, t0=t1, v0=12)))
    assert decode_estimates(db, out)[-1]["valid"]


def test_user_dbc_mapping_with_kmh_and_kn(tmp_path, cfg):
    dbc = tmp_path / "car.dbc"
    dbc.write_text("""VERSION ""
NS_ :
BS_:
BU_: ABS
BO_ 416 WHEEL_SPEEDS: 8 ABS
 SG_ WHL_FL : 0|16@1+ (0.01,0) [0|655.35] "km/h" Vector__XXX
 SG_ WHL_FR : 16|16@1+ (0.01,0) [0|655.35] "km/h" Vector__XXX
 SG_ WHL_RL : 32|16@1+ (0.01,0) [0|655.35] "km/h" Vector__XXX
 SG_ WHL_RR : 48|16@1+ (0.01,0) [0|655.35] "km/h" Vector__XXX
BO_ 417 LOADS: 8 ABS
 SG_ FZ_FL : 0|16@1+ (0.001,0) [0|60] "kN" Vector__XXX
 SG_ FZ_FR : 16|16@1+ (0.001,0) [0|60] "kN" Vector__XXX
 SG_ FZ_RL : 32|16@1+ (0.001,0) [0|60] "kN" Vector__XXX
 SG_ FZ_RR : 48|16@1+ (0.001,0) [0|60] "kN" Vector__XXX
BA_DEF_ BO_ "GenMsgCycleTime" INT 0 65535;
BA_DEF_DEF_ "GenMsgCycleTime" 0;
BA_ "GenMsgCycleTime" BO_ 416 20;
""")
    c = config(dbc=str(dbc), inputs={
        "wheel_speeds": {"message": "WHEEL_SPEEDS", "unit": "km/h", "radius": 0.3,
                         "signals": ["WHL_FL", "WHL_FR", "WHL_RL", "WHL_RR"]},
        "wheel_loads": {"message": "LOADS", "unit": "kN", "cycle_time": 0.05,
                        "signals": ["FZ_FL", "FZ_FR", "FZ_RL", "FZ_RR"]},
        "brake": None,
    })
    m = resolve(c)
    assert m.speeds.timeout == pytest.approx(0.1) and m.loads.timeout == pytest.approx(0.25)
    db = cantools.database.load_file(str(dbc))
    data = db.get_message_by_name("WHEEL_SPEEDS").encode(
        {"WHL_FL": 108.0, "WHL_FR": 36.0, "WHL_RL": 0.0, "WHL_RR": 72.0})
    assert m.speeds.decode(data) == pytest.approx((100.0, 100 / 3, 0.0, 200 / 3))
    data = db.get_message_by_name("LOADS").encode(
        {"FZ_FL": 4.2, "FZ_FR": 4.0, "FZ_RL": 3.0, "FZ_RR": 2.5})
    assert m.loads.decode(data) == pytest.approx((4200, 4000, 3000, 2500))
    assert m.brake is None
    fl = m.can_filters()
    assert fl[0] == {"can_id": 416, "can_mask": 0x7FF | 0x40000000, "extended": False}


def test_mapping_errors_name_their_key_paths(tmp_path):
    c = config(inputs={
        "wheel_speeds": {"signals": ["WheelSpeed_FL", "WheelSpeed_FR", "Nope", "WheelSpeed_RR"]},
        "wheel_loads": {"message": "NoSuchMessage"},
        "brake": {"signal": "Pedal", "e2e": True},
    })
    with pytest.raises(ConfigError) as info:
        resolve(c)
    errs = dict(info.value.errors)
    assert "Nope" in errs["can.inputs.wheel_speeds.signals[2]"]
    assert "NoSuchMessage" in errs["can.inputs.wheel_loads.message"]
    assert "Pedal" in errs["can.inputs.brake.signal"]
    with pytest.raises(ConfigError) as info:
        config(interface=3, inputs={"wheel_speeds": {"unit": "mph", "timeout_cycles": 0}})
    errs = dict(info.value.errors)
    assert set(errs) >= {"can.interface", "can.inputs.wheel_speeds.unit",
                         "can.inputs.wheel_speeds.timeout_cycles"}


def test_missing_dbc_is_a_dbc_error_naming_the_key():
    from torque_observer.errors import DbcError

    with pytest.raises(DbcError, match=r"can\.dbc"):
        resolve(config(dbc="/nonexistent/car.dbc"))


def test_inputs_and_status_ages_use_the_arrival_clock(cfg, db):
    core = Core(cfg, resolve(cfg))
    enc = InputEncoder(db)
    core.on_frame(enc.wheel_loads([4000] * 4, 1000.0), 5.0)  # timestamp far from arrival
    core.on_frame(enc.wheel_speeds([30.0] * 4, 1000.001), 5.001)
    s = core.status(5.021)
    assert s.loads_age == pytest.approx(0.021) and s.speeds_age == pytest.approx(0.020)
