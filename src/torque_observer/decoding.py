"""An input frame's good case, decoded in compiled code: the plan of ``codec.InputSpec``, typed.

``codec.InputSpec`` resolves an input against its DBC once; a frame of plain integer signals
(no float, no multiplexer) is then read by a :class:`FastDecode` made from that resolution,
compiled with the daemon's per-frame modules (``compiled.DAEMON``): the length, the all-0xFF
"not available" frame, the E2E CRC, each signal's SNA raw values, sign, scaling and range in
one pass. Anything it does not accept returns None and takes ``InputSpec``'s checked path,
which says why in the order of its checks: so this module decides no frame's fate, it only
reads the good ones fast, to the same values (the DBC's integer or float scale and offset are
applied as Python applies them, so the floats are the same bits).

The frame before that: :class:`CandumpPlain` reads the plainest candump ``-L`` line (the
replay reader's common line, ``files.read_frames``) into a :class:`Frame`, the fields of
python-can's ``can.Message`` that a replay reads, typed, so that ``runtime.Core.on_frame``
reads them natively rather than by generic attribute look-ups.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from typing import Any, Final

from .e2e import crc_ok

#: how a raw value is scaled: the DBC's scale and offset both integers, an integer scale with
#: a float offset, a float scale
_INT: Final = 0
_INT_SCALE: Final = 1
_FLOAT: Final = 2


class _Signal:
    """One signal of the plan: where its bits lie, its SNA raw values, scaling and range."""

    def __init__(self, plan: tuple[Any, ...]) -> None:
        big, shift, mask, sign, scale, offset, cm, ones, bad, lo, hi = plan
        self.big: bool = bool(big)  #: Motorola: read from the big-endian payload integer
        self.shift: int = int(shift)
        self.mask: int = int(mask)
        self.sign: int = int(sign)  #: the sign bit of a signed signal, 0 otherwise
        self.cm: int = int(cm)  #: the bits the SNA check looks at, 0: no check
        self.ones: int = int(ones)  #: ``cm`` when all ones means SNA, else -1
        self.bad: frozenset[int] = frozenset(bad)  #: SNA raw values
        self.lo: float = float(lo)  #: the DBC's range (physical)
        self.hi: float = float(hi)
        if isinstance(scale, int) and isinstance(offset, int):
            self.mode = _INT
        elif isinstance(scale, int):
            self.mode = _INT_SCALE
        else:
            self.mode = _FLOAT
        self.iscale: int = int(scale) if isinstance(scale, int) else 0
        self.ioffset: int = int(offset) if isinstance(offset, int) else 0
        self.scale: float = float(scale)
        self.offset: float = float(offset)
        self.has_bad: bool = bool(self.bad)
        #: the same as a list: a few native comparisons, no boxed int for a set look-up
        self.bad_list: list[int] = sorted(self.bad)
        #: a little-endian signal of at most 32 bits: read from the payload's two 32-bit words
        #: (bytes 0-3, 4-7), so that no value is wider than a short (unboxed) int
        self.native: bool = not self.big and 0 < self.mask < (1 << 32)
        #: a native signal in bytes 4-7 (``hi``): its shift within that word
        self.in_hi: bool = self.shift >= 32
        self.hi_shift: int = self.shift - 32 if self.in_hi else 0
        #: a native signal from bytes 0-3 that runs on into bytes 4-7: the bits of ``hi`` it
        #: takes, and where they go in its raw value
        width = self.mask.bit_length()
        self.spill: bool = self.shift < 32 < self.shift + width
        self.spill_mask: int = (1 << (self.shift + width - 32)) - 1 if self.spill else 0
        self.spill_shift: int = 32 - self.shift if self.spill else 0


class FastDecode:
    """The SI values of a good frame of one input, or None (take the checked path).

    ``plan``: per signal ``(big-endian, shift, mask, sign bit, scale, offset, SNA mask, SNA
    all-ones pattern or -1, SNA raw values, lo, hi)``; ``factor``: DBC value x factor = SI
    value; ``bound``: the largest plausible |SI value|; ``ids``: the E2E DataIDList (None: not
    checked); ``sna_frame``: an all-0xFF payload is the "not available" frame.
    """

    def __init__(self, plan: tuple[tuple[Any, ...], ...], length: int, factor: float,
                 bound: float, ids: bytes | None, sna_frame: bool, big: bool) -> None:
        self.signals = [_Signal(p) for p in plan]
        self.length = length  #: [bytes] the DBC's
        self.factor = factor
        self.bound = bound
        self.ids = ids
        self.sna_frame = sna_frame
        self.big = big  #: a Motorola signal is read
        #: every signal native and at most 8 bytes: read from two 32-bit words, never boxed
        self.native = not big and length <= 8 and all(s.native for s in self.signals)

    def __call__(self, data: bytes | bytearray) -> tuple[float, ...] | None:
        return self.decode(data)

    def decode(self, data: bytes | bytearray) -> tuple[float, ...] | None:
        """The SI values, or None (the checked path decides); what calling it does, and what
        compiled callers call (a native call, not the generic ``__call__``)."""
        # indexed natively in compiled code (a bytearray: one copy)
        raw_bytes = data if isinstance(data, bytes) else bytes(data)
        n = len(raw_bytes)
        if n != self.length:
            return None
        native = self.native
        lo = 0  # a native frame's bytes 0-3, little-endian
        hi = 0  # and 4-7
        le = 0  # the whole payload's integer (the big-integer path)
        be = 0
        ones = 0  # the bytes that are 0xFF
        for k in range(n):
            b = raw_bytes[k]
            if b == 0xFF:
                ones += 1
            if native:
                if k < 4:
                    lo |= b << (8 * k)
                else:
                    hi |= b << (8 * (k - 4))
        if self.sna_frame and ones == n:  # the all-0xFF "not available" frame
            return None
        ids = self.ids
        if ids is not None and not crc_ok(raw_bytes, ids):
            return None
        if not native:
            le = int.from_bytes(data, "little")
            be = int.from_bytes(data, "big") if self.big else 0
        factor, bound = self.factor, self.bound
        out: list[float] = []
        for s in self.signals:
            if not native:
                raw = ((be if s.big else le) >> s.shift) & s.mask
            elif s.in_hi:
                raw = (hi >> s.hi_shift) & s.mask
            elif s.spill:
                raw = ((lo >> s.shift) | ((hi & s.spill_mask) << s.spill_shift)) & s.mask
            else:
                raw = (lo >> s.shift) & s.mask
            cm = s.cm
            if cm:
                masked = raw & cm
                if masked == s.ones:
                    return None
                if s.has_bad:
                    for b in s.bad_list:  # masked in s.bad
                        if masked == b:
                            return None
            if raw & s.sign:
                raw -= s.sign << 1
            mode = s.mode
            if mode == _INT:
                v = float(raw * s.iscale + s.ioffset)
            elif mode == _INT_SCALE:
                v = float(raw * s.iscale) + s.offset
            else:
                v = float(raw) * s.scale + s.offset
            si = v * factor
            if not (s.lo <= v <= s.hi and v - v == 0.0 and abs(si) <= bound):
                return None
            out.append(si)
        return tuple(out)


class Frame:
    """A classical data frame of a candump line, as python-can's reader makes it: the same
    fields as ``can.Message(timestamp=t, arbitration_id=can_id, is_extended_id=extended,
    is_rx=is_rx, dlc=len(data), data=data, channel=channel)`` (``data`` is ``bytes`` here, a
    ``bytearray`` there). Typed, so compiled code reads them natively."""

    def __init__(self, timestamp: float, arbitration_id: int, is_extended_id: bool,
                 data: bytes, is_rx: bool = True, channel: Any = None) -> None:
        self.timestamp = timestamp
        self.arbitration_id = arbitration_id
        self.is_extended_id = is_extended_id
        self.data = data
        self.dlc = len(data)
        self.is_rx = is_rx
        self.channel: Any = channel
        self.is_remote_frame = False
        self.is_error_frame = False
        self.is_fd = False
        self.bitrate_switch = False
        self.error_state_indicator = False

    def __repr__(self) -> str:
        return (f"Frame(timestamp={self.timestamp!r}, arbitration_id={self.arbitration_id:#x}, "
                f"is_extended_id={self.is_extended_id}, data={self.data!r}, "
                f"is_rx={self.is_rx}, channel={self.channel!r})")


#: ``bytes.fromhex``, looked up once
_FROMHEX: Final = bytes.fromhex


def _hex(c: int) -> int:
    """The value of the ASCII hex digit ``c`` (a code point), -1 if it is none."""
    if 48 <= c <= 57:
        return c - 48
    if 65 <= c <= 70:
        return c - 55
    if 97 <= c <= 102:
        return c - 87
    return -1


class CandumpPlain:
    """Reads a candump ``-L`` line of the plainest kind, ``(SECONDS.FRACTION) CHANNEL ID#DATA
    [R|T]``: single spaces, the seconds in ASCII digits, a channel of printable ASCII, an ID of
    3 hex digits (standard) or 8 whose first is 0 or 1 (extended, no flag bits), the data in hex
    pairs, an optional direction letter (``RTrt``) and newline. python-can splits such a line
    into exactly these fields and parses each without fail, so such a line is a classical data
    frame for it too. :meth:`parse` answers a :class:`Frame` for an ID in ``keep``, its
    timestamp alone for any other ID, None for any other line (the caller's general path)."""

    def __init__(self, keep: frozenset[tuple[int, bool]]) -> None:
        #: the kept IDs as ``2 * ID + extended``
        self.keys: set[int] = {2 * i + int(ext) for i, ext in keep}
        self.channels: dict[str, Any] = {}  #: the channel field -> python-can's channel
        #: the last kept line's channel field and channel (a log has one channel, or a few)
        self.last_field = ""
        self.last_channel: Any = None
        self.count = 0  #: the items :meth:`frames` gave

    def parse(self, line: str) -> Frame | float | None:
        n = len(line)
        if n < 11 or ord(line[0]) != 40:  # "("
            return None
        i = 1
        while i < n and 48 <= ord(line[i]) <= 57:  # [0-9]+
            i += 1
        if i == 1 or i >= n or ord(line[i]) != 46:  # "."
            return None
        i += 1
        j = i
        while i < n and 48 <= ord(line[i]) <= 57:
            i += 1
        if i == j or i + 1 >= n or ord(line[i]) != 41 or ord(line[i + 1]) != 32:  # ") "
            return None
        stamp_end = i
        i += 2
        ch_start = i
        last = self.last_field
        same = True  #: the channel field so far is the last kept line's
        while i < n:
            c = ord(line[i])
            if c < 33 or c > 126:  # [!-~]
                break
            k = i - ch_start
            if same and (k >= len(last) or ord(last[k]) != c):
                same = False
            i += 1
        if i == ch_start or i >= n or ord(line[i]) != 32:
            return None
        ch_end = i
        same = same and ch_end - ch_start == len(last)
        i += 1
        id_start = i
        can_id = 0
        while i < n:
            v = _hex(ord(line[i]))
            if v < 0:
                break
            can_id = can_id * 16 + v
            i += 1
        width = i - id_start
        if i >= n or ord(line[i]) != 35:  # "#"
            return None
        if width == 3:
            extended = False
        elif width == 8 and 48 <= ord(line[id_start]) <= 49:  # "0", "1": no flag bits
            extended = True
        else:
            return None
        data_start = i + 1
        end = n - 1 if ord(line[n - 1]) == 10 else n  # the newline
        is_rx = True
        if end - 2 >= data_start and ord(line[end - 2]) == 32:  # " R" or " T"
            c = ord(line[end - 1])
            if c == 84 or c == 116:  # "T", "t"
                is_rx = False
            elif c != 82 and c != 114:  # "R", "r"
                return None
            end -= 2
        width = end - data_start
        if width % 2:
            return None
        try:
            data = _FROMHEX(line[data_start:end])  # its error: a character not hex
        except ValueError:
            return None
        if 2 * len(data) != width:  # fromhex skips white space: there must be none
            return None
        stamp = float(line[1:stamp_end])
        if 2 * can_id + int(extended) not in self.keys:
            return stamp
        if not same:
            field = line[ch_start:ch_end]
            channel = self.channels.get(field)
            if channel is None:
                channel = int(field) if field.isdigit() else field
                self.channels[field] = channel
            self.last_field = field
            self.last_channel = channel
        return Frame(stamp, can_id, extended, data, is_rx, self.last_channel)

    def frames(self, lines: Iterable[str],
               other: Callable[[str, int], Iterable[Any]]) -> Iterator[Any]:
        """The items of ``lines``: :meth:`parse`'s for a plain line, those of ``other(line,
        its number from 1)`` for any other; :attr:`count` counts them."""
        for lineno, line in enumerate(lines, 1):
            item = self.parse(line)
            if item is None:
                for got in other(line, lineno):
                    self.count += 1
                    yield got
            else:
                self.count += 1
                yield item
