"""A tick's output frames clamped, packed and E2E-protected in compiled code: the plans of
``codec.OutputEncoder``, typed.

``codec.OutputEncoder`` resolves the output DBC once; the frames of every tick are then built
here, compiled with the daemon's per-frame modules (``compiled.DAEMON``): each message's
signals packed in a fixed order by a :class:`Packer` (the one packer of ``codec``: by name and
positional alike), its alive counter and Profile 2 CRC written by its :class:`Sender`, and the
estimate tick's clamping and seven payloads in :class:`EstimateEncoder`. A payload leaves as
``(arbitration ID, extended, data)``: the caller makes a frame object of it where it needs one
(the live loop's send), replay's candump writer writes it as it is.

The common case is typed arithmetic, never boxed: a packer whose fields are all little-endian
integer fields of at most 32 bits (every output field of the project's DBC) packs a float value
with float arithmetic and :func:`round_half_even` (Python's ``round``, bit for bit) into two
32-bit words, and :meth:`Sender.seal` writes the counter and a table-driven CRC8H2F into them
before the one payload object is made. Any other field (Motorola, IEEE float, wider) takes the
big-integer path with the field's own expression; :meth:`Sender.protect` (the E2E library) is
the reference ``tests/daemon/test_encoding_native.py`` holds :meth:`Sender.seal` to.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, Final

from e2e.p02 import e2e_p02_protect

from .e2e import COUNTER_MODULO, CRC8H2F_TABLE
from .model import G

#: how a field's raw value is computed (``codec._Field.kind``: the same numbers)
#: (``Final``: constants of the compiled code, not a module dictionary's look-up per use)
IDENTITY: Final = 0
LINEAR: Final = 1
LINEAR_INT: Final = 2
FLOAT: Final = 3

#: one output frame: arbitration ID, extended, payload
Payload = tuple[int, bool, bytearray]
Limits = tuple[float, float]


def round_half_even(x: float) -> int:
    """``round(x)`` of a finite float (to the nearest integer, ties to even) in typed float
    arithmetic: the same integer as Python's ``round`` for every finite ``x``
    (``tests/daemon/test_encoding_native.py``); non-finite ``x`` raises, as ``round`` does."""
    fl = x // 1.0  # floor(x), exact: a float's fraction is a float
    diff = x - fl  # exact too
    r = int(fl)
    if diff > 0.5 or (diff == 0.5 and r % 2 != 0):
        r += 1
    return r


#: the widest field the typed path packs [bits]: its raw value stays a short (unboxed) int
_NATIVE_BITS: Final = 32


class _Slot:
    """One signal of a :class:`Packer`: where its raw bits go and how its value scales."""

    def __init__(self, plan: tuple[Any, ...]) -> None:
        big, shift, mask, kind, scale, offset, to_raw = plan
        self.big: bool = bool(big)  #: Motorola: into the big-endian payload integer
        self.shift: int = int(shift)
        self.mask: int = int(mask)
        self.kind: int = int(kind)
        self.scale: Any = scale  #: as the DBC gives it (int or float: scaled as cantools does)
        self.offset: Any = offset
        #: ``codec._Field.to_raw`` for the kinds computed there (integer scale, float signal)
        self.to_raw: Callable[[Any], int] | None = to_raw
        #: the scale and offset as the float arithmetic of a float value uses them (Python
        #: converts an int operand of float arithmetic to float the same way)
        self.scale_f: float = float(scale)
        self.offset_f: float = float(offset)
        #: a little-endian integer field of at most _NATIVE_BITS: packed by the typed path
        self.native: bool = (not self.big and kind in (IDENTITY, LINEAR, LINEAR_INT)
                             and 0 < self.mask < (1 << _NATIVE_BITS)
                             and self.scale_f != 0.0)
        #: a native slot's raw bits: those below bit 32 (masked so), shifted into the low word;
        #: the rest (``spill``) into the high word
        self.lo_mask: int = (1 << (32 - self.shift)) - 1 if self.shift < 32 else 0
        self.spill: bool = self.shift < 32 < self.shift + self.mask.bit_length()

    def raw(self, v: Any) -> int:
        """The raw value of physical ``v`` (unmasked), as ``codec._Field.to_raw`` computes it:
        a float by typed arithmetic (the same operations on the same doubles), an int of an
        identity field as it is, anything else by the field's own expression."""
        kind = self.kind
        if isinstance(v, float) and self.native:
            # LINEAR_INT's divmod(d, scale) with remainder 0 has the quotient d / scale: one
            # expression for the three kinds (``(value - offset) / scale`` in doubles)
            if kind == IDENTITY:
                return round_half_even(v)
            return round_half_even((v - self.offset_f) / self.scale_f)
        if kind == IDENTITY and isinstance(v, int):
            return int(v)
        if kind == LINEAR:
            return round((v - self.offset) / self.scale)
        if kind == IDENTITY:
            return round(v)
        to_raw = self.to_raw
        assert to_raw is not None
        return to_raw(v)


class Packer:
    """The payload of one message's signals, given their physical values in a fixed order
    (within their raw ranges: the caller clamps) and every other bit 0: byte for byte what
    cantools' ``encode`` gives (``tests/daemon/test_codec_fast.py``).

    ``plan``: per signal ``(big-endian, shift, mask, kind, scale, offset, to_raw)`` with
    ``to_raw`` the field's own conversion for :data:`LINEAR_INT` and :data:`FLOAT` (None
    otherwise); ``length``: the payload's [bytes]. Calling it with the values packs them.
    """

    def __init__(self, plan: Sequence[tuple[Any, ...]], length: int) -> None:
        self.slots = [_Slot(p) for p in plan]
        self.length = length
        self.big = any(s.big for s in self.slots)
        #: every slot native, at most 8 bytes: packed as two 32-bit words of typed ints
        self.native = length <= 8 and all(s.native for s in self.slots)
        self.lo = 0  #: the last :meth:`words`: bytes 0-3 of the payload, little-endian
        self.hi = 0  #: and bytes 4-7

    def __call__(self, *values: Any) -> bytearray:
        return self.pack(values)

    def pack(self, values: Sequence[Any]) -> bytearray:
        """The payload of ``values`` (one per slot, in order)."""
        if self.native:
            self.words(values)
            return bytearray(_payload(self.lo, self.hi, self.length))
        vals = tuple(values)  # a tuple: indexed natively in compiled code
        le = 0
        be = 0
        for i, s in enumerate(self.slots):
            raw = s.raw(vals[i])
            if s.big:
                be |= (raw & s.mask) << s.shift
            else:
                le |= (raw & s.mask) << s.shift
        if self.big:
            le |= int.from_bytes(be.to_bytes(self.length, "big"), "little")
        return bytearray(le.to_bytes(self.length, "little"))

    def words(self, values: Sequence[Any]) -> None:
        """A native packer's payload of ``values`` as :attr:`lo` (bytes 0-3) and :attr:`hi`
        (bytes 4-7), little-endian: 32-bit ints, never boxed."""
        vals = tuple(values)  # a tuple: indexed natively in compiled code
        lo = 0
        hi = 0
        for i, s in enumerate(self.slots):
            raw = s.raw(vals[i]) & s.mask
            shift = s.shift
            if shift >= 32:
                hi |= raw << (shift - 32)
            else:
                lo |= (raw & s.lo_mask) << shift
                if s.spill:
                    hi |= raw >> (32 - shift)
        self.lo = lo
        self.hi = hi

    def sealed(self, values: Sequence[Any], tx: Sender) -> Payload:
        """The payload of ``values`` with ``tx``'s alive counter and CRC written: what
        ``tx.protect(self.pack(values))`` gives, with no intermediate payload for a native
        packer."""
        if not self.native or self.length < 2:
            return tx.protect(self.pack(values))
        self.words(values)
        return tx.seal(self.lo, self.hi, self.length)

    def seal_into(self, values: Sequence[Any], tx: Sender, out: Frames) -> None:
        """:meth:`sealed`'s frame handed to ``out``: a native packer's as its sealed words
        (no payload object unless ``out`` makes one)."""
        if not self.native or self.length < 2:
            out.data(tx.protect(self.pack(values)))
            return
        self.words(values)
        out.words(tx, tx.seal_lo(self.lo, self.hi, self.length), self.hi, self.length)


def _payload(lo: int, hi: int, length: int) -> bytes:
    """``length`` bytes of the little-endian words ``lo`` (bytes 0-3) and ``hi`` (4-7)."""
    if length <= 4:
        return lo.to_bytes(length, "little")
    return (lo | (hi << 32)).to_bytes(length, "little")


class Sender:
    """One output message's header and alive counter: writes the counter and the Profile 2 CRC
    into a payload (as ``e2e.protect`` writes them) and says where the frame goes."""

    def __init__(self, frame_id: int, extended: bool, ids: bytes) -> None:
        self.frame_id = frame_id
        self.extended = extended
        self.ids = ids  #: the message's E2E DataIDList
        self.counter = 0  #: the next frame's alive counter
        self.table = CRC8H2F_TABLE

    def protect(self, data: bytearray) -> Payload:
        """Counter and CRC written into ``data`` by the E2E library (the reference of
        :meth:`seal`)."""
        counter = self.counter
        self.counter = (counter + 1) % COUNTER_MODULO
        data[1] = (data[1] & 0xF0) | counter
        e2e_p02_protect(data, self.ids, length=len(data), increment_counter=False)
        return (self.frame_id, self.extended, data)

    def seal(self, lo: int, hi: int, length: int) -> Payload:
        """The payload of little-endian words ``lo`` (bytes 0-3) and ``hi`` (bytes 4-7),
        ``length`` (2-8) bytes, with the next alive counter in byte 1's low nibble and the
        Profile 2 CRC in byte 0, computed here: the bytes :meth:`protect` gives (Profile 2:
        CRC8H2F, start 0xFF, over bytes 1 .. length-1 then ``DataIDList[counter]``, final XOR
        0xFF)."""
        return (self.frame_id, self.extended,
                bytearray(_payload(self.seal_lo(lo, hi, length), hi, length)))

    def seal_lo(self, lo: int, hi: int, length: int) -> int:
        """:meth:`seal`'s low word (counter and CRC written; ``hi`` stays as it is), and the
        counter advanced: the sealed frame as words."""
        counter = self.counter
        self.counter = (counter + 1) % COUNTER_MODULO
        lo = (lo & 0xFFFFF0FF) | (counter << 8)
        table = self.table
        # bytes 1-3 of the low word (all the speed frame's), then of the high word
        crc = table[table[table[0xFF ^ ((lo >> 8) & 0xFF)] ^ ((lo >> 16) & 0xFF)]
                    ^ ((lo >> 24) & 0xFF)] if length >= 4 else 0xFF
        if length == 8:
            crc = table[table[table[table[crc ^ (hi & 0xFF)] ^ ((hi >> 8) & 0xFF)]
                              ^ ((hi >> 16) & 0xFF)] ^ ((hi >> 24) & 0xFF)]
        else:
            for k in range(1 if length < 4 else 4, length):
                b = (lo >> (8 * k)) & 0xFF if k < 4 else (hi >> (8 * (k - 4))) & 0xFF
                crc = table[crc ^ b]
        crc = table[crc ^ self.ids[counter]] ^ 0xFF
        return (lo & 0xFFFFFF00) | crc


#: a byte's two upper-case hex digits: candump text's payload (``data.hex().upper()``)
HEX: Final = tuple(f"{b:02X}" for b in range(256))
#: lines a :class:`CandumpLines` holds before it writes them (one write per this many)
_LINES_PER_WRITE: Final = 1024


#: "00" .. "99": two decimal digits of a timestamp's microseconds
_DEC2: Final = tuple(f"{k:02d}" for k in range(100))
_LOW23: Final = (1 << 23) - 1


def stamp_text(t: float) -> str:
    """``f"{t:f}"``: ``t`` to six decimals, correctly rounded (ties to even), as Python formats
    it; for 1 <= t < 2**31 (a log's times, epoch seconds to 2038) in typed arithmetic, by
    ``format`` otherwise (``tests/daemon/test_candump_text.py``)."""
    if not 1.0 <= t < 2147483648.0:
        return f"{t:f}"
    whole = t // 1.0
    # t >= 1 is a multiple of 2**-52, and so is its fraction: f / 2**52 exactly, f < 2**52
    f = int((t - whole) * 4503599627370496.0)
    # f * 10**6 / 2**52 = f * 15625 / 2**46, in 23-bit halves of f so that no product
    # leaves a 62-bit int (a short int in compiled code): f * 15625 = a * 2**23 + low
    b = (f & _LOW23) * 15625
    a = (f >> 23) * 15625 + (b >> 23)
    micro = a >> 23
    rest = ((a & _LOW23) << 23) | (b & _LOW23)  # of 2**46: the part below one microsecond
    if rest > (1 << 45) or (rest == (1 << 45) and micro & 1):
        micro += 1
    sec = int(whole)
    if micro == 1000000:
        sec += 1
        micro = 0
    d = _DEC2
    return f"{sec}.{d[micro // 10000]}{d[(micro // 100) % 100]}{d[micro % 100]}"


def hex_words(lo: int, hi: int, length: int) -> str:
    """``data.hex().upper()`` of the ``length`` (0-8) bytes of little-endian words ``lo``
    (bytes 0-3) and ``hi`` (bytes 4-7)."""
    h = HEX
    return "".join([h[(lo >> (8 * k)) & 0xFF] if k < 4 else h[(hi >> (8 * (k - 4))) & 0xFF]
                    for k in range(length)])


def candump_head(channel: str, can_id: int, extended: bool) -> str:
    """The text of a candump ``-L`` line between its timestamp and its payload, as python-can's
    ``CanutilsLogWriter`` writes it for a data frame: `` CHANNEL ID#`` (``channel`` as that
    writer names it: ``can0`` for 0)."""
    return f" {channel} {can_id:08X}#" if extended else f" {channel} {can_id:03X}#"


def candump_line(stamp: str, head: str, data: bytes | bytearray, rx: bool) -> str:
    """One candump ``-L`` line of a classical data frame: ``stamp`` (``(t)``: the timestamp as
    python-can's ``CanutilsLogWriter`` writes it, ``f"({t:f})"``), ``head``
    (:func:`candump_head`), the payload in upper-case hex and `` R`` (received) or `` T``."""
    return f"{stamp}{head}{data.hex().upper()}{' R' if rx else ' T'}\n"


class Frames:
    """Where a tick's sealed output frames go, one by one as they are made: here into
    :attr:`payloads` as ``(arbitration ID, extended, data)`` (the live loop's frames);
    :class:`CandumpLines` writes them as candump text instead, without payload objects."""

    def __init__(self) -> None:
        self.payloads: list[Payload] = []
        self.count = 0  #: frames taken

    def begin(self, t: float) -> None:
        """The frames that follow are stamped ``t`` [s] (a tick's time)."""

    def words(self, tx: Sender, lo: int, hi: int, length: int) -> None:
        """A frame of ``tx`` whose ``length`` payload bytes are the little-endian words ``lo``
        (bytes 0-3) and ``hi`` (4-7), sealed."""
        self.payloads.append((tx.frame_id, tx.extended, bytearray(_payload(lo, hi, length))))
        self.count += 1

    def data(self, frame: Payload) -> None:
        """A sealed frame as its payload (a packer of the big-integer path)."""
        self.payloads.append(frame)
        self.count += 1


class CandumpLines(Frames):
    """Sealed frames as candump ``-L`` lines into text file ``file``: byte for byte what
    python-can's ``CanutilsLogWriter(file, channel)`` writes for each as a transmitted
    classical data frame without a channel of its own, stamped at :meth:`begin`'s time
    (``tests/daemon/test_candump_text.py``). ``first``: that writer's ``last_timestamp`` (the
    first frame's stamp, None before one was written); a frame stamped before it is written
    with it, as that writer does. The lines are written every :data:`_LINES_PER_WRITE` lines
    and at :meth:`flush`."""

    def __init__(self, channel: str, file: Any, first: float | None = None) -> None:
        super().__init__()
        self.channel = channel  #: as the line names it (``can0`` for 0)
        self.file = file
        self.first = first
        self.stamp = ""  #: the current frames' ``(t)``
        self.parts: list[str] = []
        self.heads: dict[Sender, str] = {}

    def begin(self, t: float) -> None:
        first = self.first
        if first is None:
            first = self.first = t or 0.0
        self.stamp = f"({stamp_text(first if t < first else t)})"
        if len(self.parts) >= _LINES_PER_WRITE:
            self.flush()

    def words(self, tx: Sender, lo: int, hi: int, length: int) -> None:
        stamp, head, h = self.stamp, self.head(tx), HEX
        if length == 8:  # the line in one string build, not the payload's text first
            line = (f"{stamp}{head}{h[lo & 0xFF]}{h[(lo >> 8) & 0xFF]}{h[(lo >> 16) & 0xFF]}"
                    f"{h[(lo >> 24) & 0xFF]}{h[hi & 0xFF]}{h[(hi >> 8) & 0xFF]}"
                    f"{h[(hi >> 16) & 0xFF]}{h[(hi >> 24) & 0xFF]} T\n")
        elif length == 4:
            line = (f"{stamp}{head}{h[lo & 0xFF]}{h[(lo >> 8) & 0xFF]}{h[(lo >> 16) & 0xFF]}"
                    f"{h[(lo >> 24) & 0xFF]} T\n")
        else:
            line = f"{stamp}{head}{hex_words(lo, hi, length)} T\n"
        self.parts.append(line)
        self.count += 1

    def data(self, frame: Payload) -> None:
        can_id, extended, data = frame
        self.parts.append(candump_line(self.stamp, candump_head(self.channel, can_id, extended),
                                       data, False))
        self.count += 1

    def head(self, tx: Sender) -> str:
        """:func:`candump_head` of ``tx``'s frames (made once)."""
        head = self.heads.get(tx)
        if head is None:
            head = self.heads[tx] = candump_head(self.channel, tx.frame_id, tx.extended)
        return head

    def flush(self) -> None:
        """Write the lines held."""
        if self.parts:
            self.file.write("".join(self.parts))
            self.parts = []


def clamp(lim: Limits, value: float) -> tuple[float, bool]:
    """(value within the DBC range ``lim``, True if it was already finite and inside)."""
    lo, hi = lim
    if value - value != 0.0:  # not finite (math.isfinite is a generic call when compiled)
        return 0.0, False
    if value < lo:
        return lo, False
    if value > hi:
        return hi, False
    return value, True


def _clamp4(limits: list[Limits], values: Sequence[float]) -> tuple[tuple[float, ...], bool]:
    """Four values each clamped to its range, and whether all of them were inside (a tuple
    object: the tick packs and publishes it as it is, not boxed again for each)."""
    ok = True
    out: list[float] = []
    for i in range(4):
        v = float(values[i])
        lo, hi = limits[i]
        if not (lo <= v <= hi and v - v == 0.0):
            v = clamp(limits[i], v)[0]
            ok = False
        out.append(v)
    return tuple(out), ok


def age_ms(age: float) -> int:
    """An input's age [s] as ObserverStatus carries it: whole ms, 255 for 255 ms or more (or
    never)."""
    if age - age != 0.0 or age >= 0.255:  # not finite, or too old
        return 255
    return max(0, int(age * 1000.0))


class StatusEncoder:
    """The four ObserverStatus pages of a ``codec.StatusValues`` ``s`` (read by attribute),
    packed and sealed: ``packers`` per page (values in ``codec.STATUS_SIGNALS`` order), their
    :class:`Sender`; page 3 carries the next two of ``counters`` (``codec.COUNTERS16``, by
    ``s.counter16``), :attr:`next` the first of them."""

    def __init__(self, packers: Sequence[Packer], tx: Sender, counters: int) -> None:
        self.page0, self.page1, self.page2, self.page3 = packers
        self.tx = tx
        self.counters = counters  #: how many counters page 3 takes in turn
        self.next = 0

    def seal_into(self, s: Any, out: Frames) -> None:
        """The pages' frames handed to ``out`` in their order."""
        ev, up = int(s.estimates_valid), int(s.bus_up)
        a = self.next
        b = (a + 1) % self.counters
        self.next = (b + 1) % self.counters
        tx = self.tx
        self.page0.seal_into(
            (ev, up, 0, int(s.speeds_fresh), int(s.loads_fresh), int(s.brake_fresh),
             int(s.state), age_ms(s.speeds_age), age_ms(s.loads_age), age_ms(s.brake_age),
             int(s.resets) % 256, int(s.overruns) % 256), tx, out)
        self.page1.seal_into(
            (ev, up, 1, int(s.error_frames) % 256, int(s.unknown_ids) % 256,
             int(s.dlc_errors) % 256, int(s.range_errors) % 256, int(s.e2e_errors) % 256,
             int(s.tx_drops) % 256), tx, out)
        self.page2.seal_into(
            (ev, up, 2, int(s.speeds_fault), int(s.loads_fault), int(s.fault_latched),
             int(s.cycle_mismatch), int(s.fault_input), int(s.fault_reason),
             int(s.clock_jumps) % 65536, int(s.grid_anchors) % 65536), tx, out)
        self.page3.seal_into((ev, up, 3, a, int(s.counter16(a)), b, int(s.counter16(b))), tx,
                             out)


class EstimateEncoder:
    """A tick's estimate payloads: torque front and rear, force front and rear, confidence and
    adaptation (where the output DBC has them) and speed last (it closes a tick for a reader).

    ``torque``, ``force``: per axle (front, rear) the packer of (axle, valid, degraded, left,
    right); ``speed``: of (valid, degraded, reset, speed); ``confidence``, ``adaptation``: of
    ``codec.CONFIDENCE_SIGNALS`` and ``codec.ADAPTATION_SIGNALS`` (None: not in the DBC), each
    with its :class:`Sender`; ``limits``: the DBC ranges of the speed, the four torques, the
    four forces, the two torque sigmas, the two friction scales, the grade and the two radius
    scales (unused entries of a missing message: anything).
    """

    def __init__(self, torque: tuple[Packer, Packer], force: tuple[Packer, Packer],
                 speed: Packer, confidence: Packer | None, adaptation: Packer | None,
                 senders: tuple[Sender, Sender, Sender, Sender | None, Sender | None],
                 limits: Sequence[Limits]) -> None:
        self.torque = torque
        self.force = force
        self.speed = speed
        self.confidence = confidence
        self.adaptation = adaptation
        self.torque_tx, self.force_tx, self.speed_tx, self.confidence_tx, self.adaptation_tx = \
            senders
        lim = list(limits)
        self.speed_lim: Limits = lim[0]
        self.torque_lim: list[Limits] = lim[1:5]
        self.force_lim: list[Limits] = lim[5:9]
        self.sigma_lim: list[Limits] = lim[9:11]
        self.scale_lim: list[Limits] = lim[11:13]
        self.grade_lim: Limits = lim[13]
        self.radius_lim: list[Limits] = lim[14:16]

    def clamp(self, valid: bool, speed: float, torque: Sequence[float],
              force: Sequence[float]) -> tuple[bool, float, tuple[float, ...],
                                               tuple[float, ...]]:
        """(valid, speed, torques, forces) clamped to the DBC ranges: a clamped or non-finite
        value clears valid."""
        sp, ok = clamp(self.speed_lim, float(speed))
        tq, ok_t = _clamp4(self.torque_lim, torque)
        fx, ok_f = _clamp4(self.force_lim, force)
        return ok and ok_t and ok_f and valid, sp, tq, fx

    def payloads(self, valid: bool, degraded: bool, reset: bool, speed: float,
                 tq: Sequence[float], fx: Sequence[float], sigma: Sequence[float],
                 scale: Sequence[float], grade: float, mismatch: bool, aided: bool,
                 radius: Sequence[float]) -> list[Payload]:
        """The tick's payloads of clamped values (``codec.Published``'s fields)."""
        out = Frames()
        self.seal_into(out, valid, degraded, reset, speed, tq, fx, sigma, scale, grade,
                       mismatch, aided, radius)
        return out.payloads

    def seal_into(self, out: Frames, valid: bool, degraded: bool, reset: bool, speed: float,
                  tq: Sequence[float], fx: Sequence[float], sigma: Sequence[float],
                  scale: Sequence[float], grade: float, mismatch: bool, aided: bool,
                  radius: Sequence[float]) -> None:
        """:meth:`payloads`' frames handed to ``out`` in their order."""
        v = int(valid)
        d = int(degraded and valid)
        tf, tr = self.torque
        ff, fr = self.force
        tf.seal_into((0, v, d, tq[0], tq[1]), self.torque_tx, out)
        tr.seal_into((1, v, d, tq[2], tq[3]), self.torque_tx, out)
        ff.seal_into((0, v, d, fx[0], fx[1]), self.force_tx, out)
        fr.seal_into((1, v, d, fx[2], fx[3]), self.force_tx, out)
        conf, conf_tx = self.confidence, self.confidence_tx
        if conf is not None and conf_tx is not None:
            conf.seal_into(self.confidence_values(valid, sigma, scale, grade, mismatch, aided),
                           conf_tx, out)
        adapt, adapt_tx = self.adaptation, self.adaptation_tx
        if adapt is not None and adapt_tx is not None:
            adapt.seal_into(self.adaptation_values(radius, v), adapt_tx, out)
        self.speed.seal_into((v, d, int(reset), speed), self.speed_tx, out)

    def confidence_values(self, valid: bool, sigma: Sequence[float], scale: Sequence[float],
                          grade: float, mismatch: bool, aided: bool) -> tuple[Any, ...]:
        """EstimateConfidence's values, in ``codec.CONFIDENCE_SIGNALS`` order: an uncertainty
        that does not fit (or is not finite) is sent as the largest the DBC carries, never as a
        small one; the grade g sin(grade) [m/s^2] as a slope in percent."""
        sigma_f, sigma_r = self.sigma_lim
        scale_f, scale_r = self.scale_lim
        front, fine = clamp(sigma_f, float(sigma[0]))
        rear, fine_r = clamp(sigma_r, float(sigma[1]))
        g = grade / G
        pct = 100.0 * math.tan(math.asin(g)) if -1.0 < g < 1.0 else math.copysign(1e9, g)
        return (int(valid), int(mismatch), int(aided),
                front if fine else sigma_f[1], clamp(scale_f, float(scale[0]))[0],
                rear if fine_r else sigma_r[1], clamp(scale_r, float(scale[1]))[0],
                clamp(self.grade_lim, pct)[0])

    def adaptation_values(self, radius: Sequence[float], valid: int) -> tuple[Any, ...]:
        """EstimateAdaptation's values, in ``codec.ADAPTATION_SIGNALS`` order: a scale within
        the DBC's range, a non-finite one as 1 (as configured) with the valid bit cleared."""
        out: list[Any] = []
        for axle in range(2):
            x = float(radius[axle])
            if x - x != 0.0:  # not finite
                x, valid = 1.0, 0
            out.append(clamp(self.radius_lim[axle], x)[0])
        out.append(valid)
        return tuple(out)
