"""A fuzz harness of :class:`~torque_observer.runtime.Core` (issue 11, part 7).

A hypothesis state machine drives one Core as the live loop does (frames stamped on a wall
clock, arrivals on a monotonic one, ticks on a 10 ms grid) with random interleavings of

* good frames: the simulated nominal-braking drive as the injector encodes it (the project's
  own :class:`~torque_observer.codec.InputEncoder`, alive counters and E2E), so the values are
  physical and the observer runs on them;
* corrupted frames: a bit flipped, a random payload, all 0xFF, a wrong length, FD on a
  classic ID, a remote frame on an input ID, a foreign ID, an error frame;
* timing faults: a copy of a frame stamped NaN, +-inf, far in the future or before its input's
  previous frame; a frame stamped 0.0 (unstamped); a delivery stall that releases the frames
  held back in one burst; an NTP step of the wall clock;
* bus faults: ENETDOWN as the runtime reports it (:meth:`Core.on_bus_down`).

After every step it checks the invariants: nothing raised; every drop counter equals what the
harness injected of its kind (where the mapping is exact: the E2E counter only while every
corrupted frame failed its CRC, which the harness computes itself); a valid tick has finite
values inside the DBC's ranges and the car's physical bounds, fresh inputs by the harness's
own clock, and no bus fault since the last input frame; and every sample the observer saw
(the ``on_sample`` hook) is a plausible one, with E2E exactly the values of a good frame.
"""

from __future__ import annotations

import functools
import logging
import math
from collections import Counter
from collections.abc import Iterator

import can
import hypothesis.strategies as st
import pytest
import yaml
from hypothesis import HealthCheck, settings
from hypothesis.stateful import RuleBasedStateMachine, invariant, precondition, rule

from torque_observer import e2e
from torque_observer.codec import COUNTERS16, Mapping, resolve
from torque_observer.config import DEFAULT_CONFIG, Config, parse_config
from torque_observer.merge import merge
from torque_observer.plausibility import Reject, check_loads
from torque_observer.runtime import Core, Sample, TickGrid

pytestmark = pytest.mark.slow

CAR = DEFAULT_CONFIG.parent / "simulated-car.yaml"
BASE = 100.0  #: [s] the monotonic (arrival) clock at the drive's time 0
WALL = 1.7e9  #: [s] the wall clock (the frames' stamps) at the drive's time 0
LATENCY = 0.0002  #: [s] from a frame's stamp to its arrival
INPUT_NAMES = {0x100: "wheel_speeds", 0x101: "wheel_loads", 0x102: "brake"}
#: exactly counted drops: StatusValues counter -> what the harness injected of that kind
EXACT = ("error_frames", "unknown_ids", "dlc_errors", "time_invalid", "time_future",
         "zero_stamps")
#: [s] how far after the latest frame a corrupted one is stamped: on time, or ahead within
#: what the sample clock accepts (0.5 s)
AHEAD = st.one_of(st.just(0.0), st.floats(0.0, 0.45))


@functools.cache
def drive() -> tuple[can.Message, ...]:
    """The good frames: the simulated nominal braking's inputs as the injector sends them."""
    from torque_observer.inject import generate
    from torque_observer.sim import load_scenario

    traffic = generate(load_scenario("nominal-braking"), 21)
    return tuple(m for m in traffic.messages if m.arbitration_id in INPUT_NAMES)


@functools.cache
def setup(e2e_on: bool) -> tuple[Config, Mapping]:
    tree = yaml.safe_load(CAR.read_text())
    flag = "auto" if e2e_on else False
    cfg = parse_config(merge(tree, {"can": {"inputs": {
        name: {"e2e": flag} for name in INPUT_NAMES.values()}}}), str(CAR))
    return cfg, resolve(cfg)


def copy(m: can.Message, **changes: object) -> can.Message:
    fields: dict[str, object] = {
        "timestamp": m.timestamp, "arbitration_id": m.arbitration_id, "is_extended_id": False,
        "data": bytes(m.data), "is_fd": False}
    fields.update(changes)
    data = fields["data"]
    assert isinstance(data, bytes)
    return can.Message(dlc=len(data), **fields)  # type: ignore[arg-type]


class CoreFuzz(RuleBasedStateMachine):
    """One Core, fed as the live loop feeds it; the subclasses pick E2E on or off."""

    e2e_on = True

    def __init__(self) -> None:
        super().__init__()
        self.cfg, self.mapping = setup(self.e2e_on)
        self.core = Core(self.cfg, self.mapping)
        self.samples: list[Sample] = []
        self.core.on_sample = self.samples.append
        self.frames = drive()
        self.next = 0  #: the next good frame
        self.wall = WALL  #: the wall clock at the drive's time 0 (an NTP step moves it)
        self.t = 0.0  #: [s] the drive's time of the latest delivered frame
        self.grid = TickGrid(self.core.period)
        self.expected: Counter[str] = Counter()
        self.rejects: Counter[Reject] = Counter()
        self.e2e_exact = True  #: no corrupted frame passed its CRC (its fate is then open)
        self.range_exact = True  #: no corrupted payload could decode (E2E off)
        #: no corrupted payload could be taken: every sample must then be a good frame's
        self.provenance = True
        #: no corrupted payload stamped ahead could be taken as the input's latest frame
        self.time_exact = True
        self.good: dict[str, set[tuple[float, ...]]] = {n: set() for n in INPUT_NAMES.values()}
        #: [s] drive time of each input's latest frame that Core may have taken
        self.last_good: dict[str, float] = {}
        self.bus_down = False  #: ENETDOWN reported and no input frame since
        lim = self.core.plausibility.limits
        iw = max(self.cfg.vehicle.wheel_inertia)
        self.max_speed = lim.max_speed * lim.radius  #: [m/s]
        self.max_torque = lim.max_wheel_accel * iw  #: [N m] brake/drive torque + the road's
        self.max_force = self.cfg.plausibility.mu_max * lim.load_max  #: [N]
        self.ticks = 0
        self.valid_ticks = 0

    # -- delivering, as Runtime does: ticks due before a frame's arrival first -------------

    def _tick_until(self, arrival: float) -> None:
        if self.grid.origin is None:
            self.grid.start(arrival)
        while self.grid.due <= arrival:
            now = self.grid.due
            self.core.tick(now)
            self._check_tick(now)
            self.grid.advance()

    def _deliver(self, m: can.Message, t: float, arrival: float | None = None) -> None:
        """Frame ``m`` (already stamped) arriving at drive time ``t`` (+ latency) or at
        ``arrival`` [s, monotonic]."""
        a = BASE + t + LATENCY if arrival is None else arrival
        self._tick_until(a)
        if not m.is_error_frame and not m.is_remote_frame and m.arbitration_id in INPUT_NAMES:
            self.bus_down = False  # any frame of an input ID: the bus is there
        self.core.on_frame(m, a, self.wall - BASE)
        self.t = max(self.t, t)

    def _good(self, arrival: float | None = None, stamp: float | None = None) -> None:
        m = self.frames[self.next]
        self.next += 1
        name = INPUT_NAMES[m.arbitration_id]
        spec = self.core._by_id[(m.arbitration_id, False)].spec
        self.good[name].add(spec.decode(m.data))
        self.last_good[name] = max(self.last_good.get(name, -math.inf), m.timestamp)
        self._deliver(copy(m, timestamp=self.wall + m.timestamp if stamp is None else stamp),
                      m.timestamp, arrival)

    def _current(self) -> can.Message:
        """The next good frame (what a corruption or a copy is made of)."""
        return self.frames[min(self.next, len(self.frames) - 1)]

    def _stamped_now(self, m: can.Message, **changes: object) -> can.Message:
        return copy(m, timestamp=self.wall + self.t, **changes)

    # -- good frames, stalls and clocks ------------------------------------------------------

    @precondition(lambda self: self.next < len(self.frames))
    @rule(n=st.integers(1, 40))
    def good_frames(self, n: int) -> None:
        for _ in range(min(n, len(self.frames) - self.next)):
            self._good()

    @precondition(lambda self: self.next < len(self.frames))
    @rule(held=st.floats(0.02, 0.4))
    def stall_then_burst(self, held: float) -> None:
        """The frames of the next ``held`` seconds are held back and arrive in one burst."""
        t0 = self.frames[self.next].timestamp
        k = self.next
        while k < len(self.frames) and self.frames[k].timestamp <= t0 + held:
            k += 1
        release = BASE + self.frames[k - 1].timestamp + LATENCY
        while self.next < k:
            self._good(arrival=release)

    @precondition(lambda self: self.next < len(self.frames))
    @rule()
    def unstamped_frame(self) -> None:
        """The next good frame stamped 0.0 (python-can's default): timed by its arrival."""
        self.expected["zero_stamps"] += 1
        self._good(stamp=0.0)

    @rule(step=st.floats(-3600.0, 3600.0))
    def ntp_step(self, step: float) -> None:
        """The wall clock steps: the kernel's stamps and the loop's wall reading alike."""
        self.wall += step

    @rule()
    def bus_down(self) -> None:
        self._tick_until(BASE + self.t + LATENCY)
        self.core.on_bus_down(BASE + self.t + LATENCY)
        self.bus_down = True

    # -- corrupted frames --------------------------------------------------------------------

    def _payload(self, m: can.Message, data: bytes, ahead: float) -> None:
        """A corrupted payload of input frame ``m``'s ID and length, stamped ``ahead`` [s]
        after the latest frame (within what the clock accepts): what must become of it."""
        name = INPUT_NAMES[m.arbitration_id]
        spec = self.core._by_id[(m.arbitration_id, False)].spec
        if data == bytes(m.data):
            return  # not corrupted after all (a random payload equal to the real one)
        taken = self.t + ahead  # if Core may take it: then its input is that fresh
        if spec.e2e_ids is not None:
            if e2e.check_crc(data, spec.e2e_ids):  # 1 in 256: its fate is the counter's
                self.e2e_exact = self.range_exact = self.provenance = self.time_exact = False
                self.last_good[name] = max(self.last_good.get(name, -math.inf), taken)
            else:
                self.expected["e2e_errors"] += 1
        elif data == b"\xff" * len(data):
            self.expected["range_errors"] += 1  # every input of the DBC marks all ones SNA
            self.rejects[Reject.INVALID_RAW] += 1
        else:  # it may decode: then it is the input's latest frame, its stamp the latest time
            self.range_exact = self.provenance = False
            self.time_exact = self.time_exact and ahead == 0.0
            self.last_good[name] = max(self.last_good.get(name, -math.inf), taken)
        self._deliver(copy(m, timestamp=self.wall + self.t + ahead, data=data), self.t)

    @rule(bit=st.integers(0, 63), ahead=AHEAD)
    def bit_flip(self, bit: int, ahead: float) -> None:
        m = self._current()
        data = bytearray(m.data)
        data[(bit // 8) % len(data)] ^= 1 << (bit % 8)
        self._payload(m, bytes(data), ahead)

    @rule(data=st.data(), ahead=AHEAD)
    def random_payload(self, data: st.DataObject, ahead: float) -> None:
        m = self._current()
        self._payload(m, data.draw(st.binary(min_size=len(m.data), max_size=len(m.data))),
                      ahead)

    @rule(ahead=AHEAD)
    def all_ones(self, ahead: float) -> None:
        m = self._current()
        self._payload(m, b"\xff" * len(m.data), ahead)

    @rule(length=st.integers(0, 8), fd=st.booleans())
    def wrong_kind(self, length: int, fd: bool) -> None:
        """A wrong length, or an FD frame on a classic ID: dropped before anything else."""
        m = self._current()
        if length == len(m.data) and not fd:
            return
        self.expected["dlc_errors"] += 1
        self.rejects[Reject.FRAME_KIND] += 1
        self._deliver(self._stamped_now(m, data=bytes(m.data[:length]).ljust(length, b"\0"),
                                        is_fd=fd), self.t)

    @rule()
    def remote_frame(self) -> None:
        m = self._current()
        self.expected["unknown_ids"] += 1
        self._deliver(can.Message(timestamp=self.wall + self.t, arbitration_id=m.arbitration_id,
                                  is_extended_id=False, is_remote_frame=True, dlc=m.dlc),
                      self.t)

    @rule(ident=st.integers(0, 0x1FFFFFFF), extended=st.booleans(), data=st.binary(max_size=8))
    def foreign_id(self, ident: int, extended: bool, data: bytes) -> None:
        if not extended:
            ident &= 0x7FF
            if ident in INPUT_NAMES:
                return
        self.expected["unknown_ids"] += 1
        self._deliver(can.Message(timestamp=self.wall + self.t, arbitration_id=ident,
                                  is_extended_id=extended, data=data), self.t)

    @rule()
    def error_frame(self) -> None:
        self.expected["error_frames"] += 1
        self._deliver(can.Message(timestamp=self.wall + self.t, arbitration_id=0x4,
                                  is_error_frame=True, dlc=8, data=bytes(8)), self.t)

    # -- timing faults: copies of a frame already taken --------------------------------------

    @precondition(lambda self: self.next > 0)
    @rule(stamp=st.sampled_from([math.nan, math.inf, -math.inf]))
    def non_finite_stamp(self, stamp: float) -> None:
        self.expected["time_invalid"] += 1
        self._deliver(copy(self.frames[self.next - 1], timestamp=stamp), self.t)

    @precondition(lambda self: self.next > 0)
    @rule(ahead=st.floats(0.6, 3000.0))
    def far_future_stamp(self, ahead: float) -> None:
        self.expected["time_future"] += 1
        self._deliver(copy(self.frames[self.next - 1], timestamp=self.wall + self.t + ahead),
                      self.t)

    @precondition(lambda self: self.next > 0)
    @rule(back=st.floats(0.0015, 5.0))
    def backward_stamp(self, back: float) -> None:
        """A copy of the last good frame stamped before it (reordered, or a replayed one)."""
        m = self.frames[self.next - 1]
        self.expected["time_backward"] += 1
        self._deliver(copy(m, timestamp=self.wall + m.timestamp - back), self.t)

    # -- the invariants ----------------------------------------------------------------------

    def _check_tick(self, now: float) -> None:
        pub = self.core.last
        assert pub is not None
        self.ticks += 1
        if not pub.valid:
            return
        self.valid_ticks += 1
        values = (pub.speed, *pub.torque, *pub.force)
        assert all(math.isfinite(v) for v in values), pub
        enc = self.mapping.encoder
        assert enc is not None
        est = enc.estimates  # the DBC ranges it clamps to
        lo, hi = est.speed_lim
        assert lo <= pub.speed <= hi and (pub.degraded or abs(pub.speed) <= self.max_speed), pub
        for i in range(4):
            assert est.torque_lim[i][0] <= pub.torque[i] <= est.torque_lim[i][1], pub
            assert est.force_lim[i][0] <= pub.force[i] <= est.force_lim[i][1], pub
            # a degraded tick says "not to be trusted" (at standstill the clean drive itself
            # reads 10 kN); a trusted one must be physical
            assert pub.degraded or abs(pub.torque[i]) <= self.max_torque, pub
            assert pub.degraded or abs(pub.force[i]) <= self.max_force, pub
        assert not self.bus_down, "valid after ENETDOWN with no input frame since"
        for name in ("wheel_speeds", "wheel_loads"):
            spec = next(s for s in self.mapping.inputs if s.name == name)
            age = now - (BASE + self.last_good.get(name, -math.inf))
            assert age <= spec.timeout + LATENCY + 1e-9, f"valid with {name} {age:.3f} s old"

    @invariant()
    def drops_are_counted_exactly(self) -> None:
        s = self.core.stats
        for name in EXACT:
            assert getattr(s, name) == self.expected[name], (name, getattr(s, name),
                                                             self.expected[name])
        assert s.frame_faults == 0
        if self.time_exact:
            assert s.time_backward == self.expected["time_backward"], (s.time_backward,
                                                                       self.expected)
        counts = self.core.plausibility.counts
        assert counts[Reject.FRAME_KIND] == self.rejects[Reject.FRAME_KIND]
        if self.e2e_exact:
            assert s.e2e_errors == self.expected["e2e_errors"], (s.e2e_errors, self.expected)
        if self.range_exact and self.e2e_exact:
            assert s.range_errors == self.expected["range_errors"], (s.range_errors,
                                                                     self.expected)
            assert counts[Reject.INVALID_RAW] == self.rejects[Reject.INVALID_RAW]

    @invariant()
    def the_observer_saw_only_accepted_samples(self) -> None:
        lim = self.core.plausibility.limits
        for sample in self.samples:
            assert all(math.isfinite(w) and abs(w) <= lim.max_speed for w in sample.omega)
            assert check_loads(lim, sample.load) is None, sample
            if self.provenance:
                assert sample.omega in self.good["wheel_speeds"], sample
                assert sample.load in self.good["wheel_loads"], sample
        self.samples.clear()


class CoreFuzzE2EOff(CoreFuzz):
    """The same with E2E checking off on every input (``e2e: false``): payloads are judged by
    their values alone."""

    e2e_on = False


FUZZ = settings(max_examples=20, stateful_step_count=50, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(autouse=True)
def _quiet() -> Iterator[None]:
    """The rate-limited warnings of thousands of bad frames are the subject, not news."""
    logger = logging.getLogger("torque_observer")
    level = logger.level
    logger.setLevel(logging.ERROR)
    yield
    logger.setLevel(level)


TestCoreFuzz = CoreFuzz.TestCase
TestCoreFuzz.settings = FUZZ
TestCoreFuzzE2EOff = CoreFuzzE2EOff.TestCase
TestCoreFuzzE2EOff.settings = FUZZ


# -- what the harness found, as plain regression tests -----------------------------------------


def live_frames(enc, duration: float, wall: float = WALL):
    """Loads and speeds every 10 ms, stamped on the wall clock: (frame, arrival) pairs."""
    for k in range(round(duration / 0.01)):
        t = k * 0.01
        for m in (enc.wheel_loads([4200, 4200, 2800, 2800]), enc.wheel_speeds([60.0] * 4)):
            m.timestamp = wall + t
            yield m, BASE + t + LATENCY


def test_a_bad_crc_stamped_ahead_does_not_make_the_next_frames_backward(inputs):
    """One WheelSpeeds frame with a bad CRC, stamped 0.3 s ahead (the clock accepts up to
    0.5 s): it was taken as the input's latest time, and the sender's next 30 frames were
    dropped as stamped "before the previous one" (the harness: all_ones(ahead=0.25))."""
    cfg, mapping = setup(True)
    core = Core(cfg, mapping)
    for k, (m, arrival) in enumerate(live_frames(inputs, 0.5)):
        if k == 41:  # the 21st speeds frame's slot
            bad = bytearray(m.data)
            bad[0] ^= 0xFF
            core.on_frame(copy(m, timestamp=m.timestamp + 0.3, data=bytes(bad)), arrival,
                          WALL - BASE)
        core.on_frame(m, arrival, WALL - BASE)
    assert core.stats.e2e_errors == 1
    assert core.stats.time_backward == 0
    assert core.speeds.accepted == 50


def test_a_flood_on_an_input_id_is_not_its_cycle(inputs):
    """Frames that fail their CRC are not the sender's: 39 of them between each two of its own
    10 ms frames must not make its measured cycle 0.25 ms (a false CycleMismatch, and a
    "set its cycle_time" warning, under a flood of the vcan test's kind)."""
    cfg, mapping = setup(True)
    core = Core(cfg, mapping)
    for m, arrival in live_frames(inputs, 3.0):
        core.on_frame(m, arrival, WALL - BASE)
        if m.arbitration_id == 0x100:
            bad = bytearray(m.data)
            bad[0] ^= 0xFF
            for j in range(1, 40):
                core.on_frame(copy(m, timestamp=m.timestamp + j * 2.5e-4, data=bytes(bad)),
                              arrival + j * 2.5e-4, WALL - BASE)
    assert core.stats.e2e_errors == 300 * 39
    assert core.cycles["wheel_speeds"].measured == pytest.approx(0.01, rel=0.01)
    assert not core.stats.cycle_mismatch


def test_an_estimate_beyond_the_cars_physics_is_never_valid(inputs):
    """Without E2E, forged but plausible samples (bit flips, payloads stamped ahead) drove the
    observer to a valid, non-degraded tyre force of 10.4 kN, beyond mu_max Fz_max = 9.9 kN
    (the harness's E2E-off machine). Such an estimate is now invalid, and counted; a degraded
    one is left as it was (degraded already says "not to be trusted")."""
    cfg, mapping = setup(True)
    core = Core(cfg, mapping)
    for m, arrival in live_frames(inputs, 1.0):
        core.on_frame(m, arrival, WALL - BASE)
    now = BASE + 1.0
    core.tick(now)
    assert core.last is not None and core.last.valid
    est = core.estimate
    assert est is not None
    lim = core.plausibility.limits
    assert lim.max_force == pytest.approx(1.2 * 0.6 * 1400 * 9.80665)
    for beyond in (est._replace(force=(lim.max_force * 1.05, *est.force[1:])),
                   est._replace(torque=(*est.torque[:3], -lim.max_torque * 1.05)),
                   est._replace(speed=lim.max_speed * lim.radius * 1.05)):
        core.estimate = beyond
        core.tick(now)
        assert not core.last.valid
    assert core.stats.estimates_beyond == 3
    core.estimate = est._replace(force=(lim.max_force * 1.05, *est.force[1:]), degraded=True)
    core.tick(now)
    assert core.last.valid and core.last.degraded
    core.estimate = est
    core.tick(now)
    assert core.last.valid
    assert core.stats.estimates_beyond == 3
    # and it is said: on ObserverStatus page 3 (16-bit counter "EstimatesBeyond") and in STATUS=
    index = COUNTERS16.index("estimates_beyond")
    assert core.status(now).counter16(index) == 3
    assert "estimates beyond physics 3" in core.status_line(now)
