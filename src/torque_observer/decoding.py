"""An input frame's good case, decoded in compiled code: the plan of ``codec.InputSpec``, typed.

``codec.InputSpec`` resolves an input against its DBC once; a frame of plain integer signals
(no float, no multiplexer) is then read by a :class:`FastDecode` made from that resolution,
compiled with the daemon's per-frame modules (``compiled.DAEMON``): the length, the all-0xFF
"not available" frame, the E2E CRC, each signal's SNA raw values, sign, scaling and range in
one pass. Anything it does not accept returns None and takes ``InputSpec``'s checked path,
which says why in the order of its checks: so this module decides no frame's fate, it only
reads the good ones fast, to the same values (the DBC's integer or float scale and offset are
applied as Python applies them, so the floats are the same bits).
"""

from __future__ import annotations

from typing import Any

from .e2e import check_crc

#: how a raw value is scaled: the DBC's scale and offset both integers, an integer scale with
#: a float offset, a float scale
_INT, _INT_SCALE, _FLOAT = range(3)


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

    def __call__(self, data: bytes | bytearray) -> tuple[float, ...] | None:
        n = len(data)
        if n != self.length or (self.sna_frame and data.count(0xFF) == n):
            return None
        ids = self.ids
        if ids is not None and not check_crc(data, ids):
            return None
        le = int.from_bytes(data, "little")
        be = int.from_bytes(data, "big") if self.big else 0
        factor, bound = self.factor, self.bound
        out: list[float] = []
        for s in self.signals:
            raw = ((be if s.big else le) >> s.shift) & s.mask
            cm = s.cm
            if cm and ((raw & cm) == s.ones or (raw & cm) in s.bad):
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
