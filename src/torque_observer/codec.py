"""The DBC mapping: received frames -> SI input values, estimates -> protected output frames.

The codec knows the DBCs and builds :class:`can.Message` objects; it never opens a bus and never
reads a clock (times are arguments). Everything configured is resolved against the DBCs once, in
:func:`resolve`, and every problem is reported with its configuration key path; at frame time a
bad frame raises :class:`FrameError` with a reason the runtime counts.

Wheel order is FL, FR, RL, RR everywhere. Inputs are converted to rad/s and N; outputs are N m, N
and m/s, clamped to the DBC's range (a clamped or non-finite value makes its frame invalid and is
sent as 0 if non-finite). Output frames carry AUTOSAR E2E Profile 2 (see :mod:`.e2e`).
"""

from __future__ import annotations

import dataclasses
import enum
import math
import struct
from collections.abc import Mapping as AbcMapping
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import can
import cantools
from cantools.database.can import Database
from cantools.database.can import Message as DbcMessage
from cantools.database.utils import format_or

from . import e2e
from .canconfig import ALL_ONES, PROJECT_DBC, WHEELS, InputConfig
from .config import Config
from .decoding import FastDecode
from .encoding import FLOAT as _FLOAT
from .encoding import IDENTITY as _IDENTITY
from .encoding import LINEAR as _LINEAR
from .encoding import LINEAR_INT as _LINEAR_INT
from .encoding import EstimateEncoder, Frames, Packer, Payload, Sender, StatusEncoder
from .errors import ConfigError, DbcError, Drop, FrameError, KeyPath
from .files import DataFrame
from .plausibility import MAX_ACCELERATION, G, RawCheck, Reject, invalid_raw

SPEED_FACTORS = {"rad/s": 1.0, "rpm": 2.0 * math.pi / 60.0}
LOAD_FACTORS = {"N": 1.0, "kN": 1000.0, "kg": G}  #: kg x the standard gravity
ACCEL_FACTORS = {"m/s^2": 1.0, "g": G}
#: DBC unit strings (lower case, spaces removed) that mean each configurable unit: a DBC that
#: names a unit is held to the configured one (``unit: N`` on a kN signal is a 1000x error that
#: no check downstream would see); a DBC signal without a unit string is taken on trust.
UNIT_SYNONYMS: dict[str, frozenset[str]] = {
    "rad/s": frozenset({"rad/s", "rad/sec", "rads", "rad.s-1", "rad*s^-1", "rad/s^1"}),
    "rpm": frozenset({"rpm", "1/min", "u/min", "min-1", "min^-1", "rev/min", "r/min"}),
    "km/h": frozenset({"km/h", "kph", "kmh", "km/hr", "kmph"}),
    "m/s": frozenset({"m/s", "mps", "m/sec"}),
    "N": frozenset({"n", "newton"}),
    "kN": frozenset({"kn", "kilonewton"}),
    "kg": frozenset({"kg"}),
    "m/s^2": frozenset({"m/s^2", "m/s2", "m/s\u00b2", "m/s/s", "m*s^-2", "m.s-2", "ms^-2",
                        "m/(s^2)", "m/sec^2", "mps2"}),
    "g": frozenset({"g", "gn", "g0"}),
}
#: Bit 30 in a kernel filter mask makes it match data frames only: the kernel's O(1) path
#: for single-ID filters needs it (docs/design.md s.4).
CAN_RTR_FLAG = 0x40000000

#: The estimate messages this daemon sends, and the signals it fills in each.
OUTPUT_SIGNALS: dict[str, tuple[str, ...]] = {
    "WheelTorqueEstimate": (
        "WheelTorqueEstimate_CRC", "WheelTorqueEstimate_Counter", "TorqueAxle", "TorqueValid",
        "TorqueDegraded", "Torque_FL", "Torque_FR", "Torque_RL", "Torque_RR",
    ),
    "TireForceEstimate": (
        "TireForceEstimate_CRC", "TireForceEstimate_Counter", "ForceAxle", "ForceValid",
        "ForceDegraded", "Force_FL", "Force_FR", "Force_RL", "Force_RR",
    ),
    "VehicleSpeedEstimate": (
        "VehicleSpeedEstimate_CRC", "VehicleSpeedEstimate_Counter", "SpeedValid",
        "SpeedDegraded", "ObserverReset", "VehicleSpeed",
    ),
    "ObserverStatus": (
        "ObserverStatus_CRC", "ObserverStatus_Counter", "StatusPage", "EstimatesValid", "BusUp",
        "WheelSpeedsValid", "WheelLoadsValid", "BrakeStatusValid", "ObserverState",
        "WheelSpeedsAge", "WheelLoadsAge", "BrakeStatusAge", "ResetCount", "OverrunCount",
        "ErrorFrameCount", "UnknownIdCount", "DlcErrorCount", "RangeErrorCount", "E2EErrorCount",
        "TxDropCount", "WheelSpeedsFault", "WheelLoadsFault", "FaultLatched", "CycleMismatch",
        "FaultInput", "FaultReason", "ClockJumpCount", "GridAnchorCount", "CounterIdA",
        "CounterValueA", "CounterIdB", "CounterValueB",
    ),
}
#: Estimate messages an output DBC may carry; the daemon fills them in when it does (older output
#: DBCs and consumers that ignore them keep working).
OPTIONAL_OUTPUT_SIGNALS: dict[str, tuple[str, ...]] = {
    "EstimateConfidence": (
        "EstimateConfidence_CRC", "EstimateConfidence_Counter", "ConfidenceValid",
        "ModelMismatch", "AccelAided", "TorqueSigma_Front", "TorqueSigma_Rear",
        "FrictionScale_Front", "FrictionScale_Rear", "RoadGrade",
    ),
    "EstimateAdaptation": (
        "EstimateAdaptation_CRC", "EstimateAdaptation_Counter", "AdaptationValid",
        "RadiusScale_Front", "RadiusScale_Rear",
    ),
}


class ObserverState(enum.IntEnum):
    """ObserverStatus.ObserverState (the DBC's value table)."""

    STARTING = 0
    RUNNING = 1
    DEGRADED = 2
    INPUT_TIMEOUT = 3
    INVALID_ESTIMATE = 4
    BUS_DOWN = 5


def dbc_path(value: str | None, cfg: Config) -> Path:
    """A configured DBC path: relative to the configuration file; None = the project's DBC."""
    if value is None:
        return PROJECT_DBC
    p = Path(value)
    if not p.is_absolute() and cfg.source:
        p = Path(cfg.source).resolve().parent / p
    return p


def load_dbc(path: Path, key: str) -> Database:
    """Load a DBC strictly (overlapping signals, bad lengths are errors)."""
    try:
        db = cantools.database.load_file(str(path), strict=True)
    except FileNotFoundError as err:
        hint = ""
        if path == PROJECT_DBC:
            hint = (" (the project's DBC is not installed with the package: copy"
                    " dbc/torque_observer.dbc beside the configuration and set can.dbc and"
                    " can.output_dbc to it)")
        raise DbcError(f"{key}: DBC file {path} not found{hint}") from err
    except Exception as err:  # cantools raises a mix of its own, ValueError, and parse errors
        raise DbcError(f"{key}: cannot load DBC {path}: {err}") from err
    if not isinstance(db, Database):
        raise DbcError(f"{key}: {path} is not a CAN database")
    return db


def load_input_dbcs(cfg: Config) -> tuple[Database, dict[str, Path], dict[Path, Database]]:
    """The input DBC(s) of ``can.dbc`` as one database.

    Returns the merged database, each message's file (for error messages) and each file's own
    database. A message name or a frame ID (with its extended flag) defined in two of the files
    is a :class:`ConfigError` naming both (``can.dbc[1]: ...``): which of the two a frame means
    would otherwise depend on the order of the list.
    """
    value = cfg.can.dbc
    names: tuple[str | None, ...] = value if isinstance(value, tuple) else (value,)
    keys = ["can.dbc"] if len(names) == 1 else [f"can.dbc[{i}]" for i in range(len(names))]
    by_path: dict[Path, Database] = {}
    where: dict[str, Path] = {}
    ids: dict[tuple[int, bool], tuple[str, str]] = {}
    messages = []
    errors: list[tuple[str, str]] = []
    for key, name in zip(keys, names, strict=True):
        path = dbc_path(name, cfg)
        db = load_dbc(path, key)
        by_path[path] = db
        for msg in db.messages:
            if msg.name in where:
                errors.append((key, f"message {msg.name} is also in {where[msg.name]}"))
                continue
            k = (msg.frame_id, bool(msg.is_extended_frame))
            if k in ids:
                other, okey = ids[k]
                errors.append((key, f"frame ID {msg.frame_id:#x} ({msg.name}) is also {other} "
                               f"in {okey}"))
                continue
            where[msg.name] = path
            ids[k] = (msg.name, key)
            messages.append(msg)
    if errors:
        raise ConfigError(errors, cfg.source)
    if len(by_path) == 1:
        return next(iter(by_path.values())), where, by_path
    return Database(messages=messages, strict=True), where, by_path


def e2e_data_id(msg: DbcMessage) -> int | None:
    """The message's E2E Profile 2 data ID (its ``E2EDataID``), or None: not protected.

    The one rule, for inputs and outputs: protected when the DBC gives an ``E2EDataID`` and does
    not set ``E2EProfile`` to ``None``.
    """
    attrs = msg.dbc.attributes if msg.dbc is not None else {}
    prof = attrs.get("E2EProfile")
    did = attrs.get("E2EDataID")
    if did is None:
        return None
    if prof is not None and prof.value in (0, "None"):
        return None
    return int(did.value)


#: how a signal's physical value becomes its raw value, as cantools' conversions do it
#: (cantools.database.conversion: Identity, LinearInteger, Linear), and a float signal
#: struct formats of the IEEE float signals by length (cantools' SIG_VALTYPE_ 1 and 2)
_FLOAT_FORMATS = {16: ">e", 32: ">f", 64: ">d"}


def _is_integer(value: float) -> bool:
    return isinstance(value, int) or float(value).is_integer()


@dataclass(frozen=True, slots=True)
class _Field:
    """Where one signal's raw bits lie in a payload, and how they scale.

    The payload is read as one integer, little-endian for Intel signals and big-endian for
    Motorola ones; the raw value is ``(word >> shift) & mask`` in that integer.
    """

    name: str
    big: bool  #: Motorola (big-endian) byte order
    shift: int
    mask: int
    sign: int  #: the sign bit of a signed integer signal, 0 otherwise
    float_format: str | None  #: struct format of a float signal, None for an integer one
    scale: float  #: as the DBC gives it (int or float: scaled as cantools scales)
    offset: float
    kind: int  #: _IDENTITY, _LINEAR, _LINEAR_INT or _FLOAT

    @classmethod
    def of(cls, sig: Any, length: int) -> _Field:
        n = int(sig.length)
        if sig.byte_order == "little_endian":
            big, shift = False, int(sig.start)
        else:  # the DBC's start is the MSB in "sawtooth" numbering: bit 7 of byte 0 is 0
            msb = 8 * (sig.start // 8) + 7 - sig.start % 8
            big, shift = True, 8 * length - msb - n
        if sig.is_float:
            if n not in _FLOAT_FORMATS:
                raise DbcError(f"{sig.name}: a {n}-bit float signal")
            fmt: str | None = _FLOAT_FORMATS[n]
            kind = _FLOAT
        else:
            fmt = None
            if sig.scale == 1 and sig.offset == 0:
                kind = _IDENTITY
            elif _is_integer(sig.scale) and _is_integer(sig.offset):
                kind = _LINEAR_INT
            else:
                kind = _LINEAR
        return cls(sig.name, big, shift, (1 << n) - 1, 1 << (n - 1) if sig.is_signed else 0,
                   fmt, sig.scale, sig.offset, kind)

    def raw(self, word: int) -> int | float:
        """The raw value in payload integer ``word`` (of this field's byte order)."""
        raw = (word >> self.shift) & self.mask
        if self.float_format is not None:
            n = (self.mask.bit_length() + 7) // 8
            return cast(float, struct.unpack(self.float_format, raw.to_bytes(n, "big"))[0])
        if raw & self.sign:
            raw -= self.sign << 1
        return raw

    def to_raw(self, value: float) -> int:
        """The raw bits of physical ``value``, rounded as cantools rounds it (masked)."""
        kind = self.kind
        if kind == _LINEAR:
            raw = round((value - self.offset) / self.scale)
        elif kind == _IDENTITY:
            raw = round(value)
        elif kind == _LINEAR_INT:
            d = value - self.offset
            q, r = divmod(d, self.scale)
            raw = round(q if r == 0 else d / self.scale)
        else:
            assert self.float_format is not None
            f = value if self.scale == 1 and self.offset == 0 else \
                (value - self.offset) / self.scale
            raw = int.from_bytes(struct.pack(self.float_format, f), "big")
        return raw & self.mask


class MessageCodec:
    """One DBC message's signals read from and written into payloads with integer shifts.

    Built from cantools' message (which stays the tests' reference: the same values and bytes
    as its ``decode`` and ``encode``), about 10x faster than its generic path: the daemon's and
    replay's one codec of input and estimate frames. Any byte order, signed, float and
    multiplexed signals; a container message is a :class:`DbcError`.

    ``names``: the signals to read (all of the message's by default).
    """

    def __init__(self, msg: DbcMessage, names: Sequence[str] | None = None) -> None:
        if msg.is_container:
            raise DbcError(f"{msg.name} is a container message, not supported")
        self.name = str(msg.name)
        self.length = int(msg.length)
        self.fields = {s.name: _Field.of(s, self.length) for s in msg.signals}
        self.names = tuple(s.name for s in msg.signals) if names is None else tuple(names)
        wanted = [self.fields[n] for n in self.names]
        self.read = tuple(wanted)  #: the fields of :attr:`names`, in order
        self._little = any(not f.big for f in wanted)
        self._big = self.has_big = any(f.big for f in wanted)  #: a Motorola signal is read
        self._simple = not any(f.float_format or f.sign for f in wanted)
        #: per multiplexer signal reached from the root: (its field, {id: node}) where a node
        #: is (the names it holds, its own multiplexers): cantools' codec tree
        by_parent: dict[str | None, list[Any]] = {}
        for s in msg.signals:
            by_parent.setdefault(s.multiplexer_signal, []).append(s)
        root, self._mux = self._node(by_parent, None, None)
        self._root = root if self._mux else frozenset()
        self.has_mux = bool(self._mux)  #: a multiplexer decides which signals a frame holds

    def _node(self, by_parent: dict[str | None, list[Any]], parent: str | None,
              mux_id: int | None) -> tuple[frozenset[str], tuple[Any, ...]]:
        names = []
        muxes = []
        for s in by_parent.get(parent, []):
            if mux_id is not None and (s.multiplexer_ids is None
                                       or mux_id not in s.multiplexer_ids):
                continue
            names.append(s.name)
            if s.is_multiplexer:
                ids: set[int] = set()
                for c in by_parent.get(s.name, []):
                    ids.update(c.multiplexer_ids or ())
                ids.update((s.choices or {}).keys())
                muxes.append((self.fields[s.name],
                              {i: self._node(by_parent, s.name, i) for i in ids}))
        return frozenset(names), tuple(muxes)

    def raw(self, data: bytes | bytearray) -> list[int | float | None]:
        """The raw values of :attr:`names` in payload ``data`` (of the DBC's length; None: a
        signal its multiplexer leaves out of this frame). A multiplexer value the DBC does not
        know is a :class:`FrameError` (``Drop.DLC``), as cantools refuses the frame."""
        le = int.from_bytes(data, "little") if self._little or self._mux else 0
        be = int.from_bytes(data, "big") if self._big or self._mux else 0
        if self._simple:
            out: list[int | float | None] = [
                ((be if f.big else le) >> f.shift) & f.mask for f in self.read]
        else:
            out = [f.raw(be if f.big else le) for f in self.read]
        if self._mux:
            present = self._present(self._mux, le, be, set(self._root))
            out = [v if n in present else None for n, v in zip(self.names, out, strict=True)]
        return out

    def _present(self, muxes: tuple[Any, ...], le: int, be: int, present: set[str]) -> set[str]:
        for mux_field, nodes in muxes:
            mux = int(mux_field.raw(be if mux_field.big else le))
            node = nodes.get(mux)
            if node is None:
                raise FrameError(Drop.DLC, f"{self.name}: cannot decode: expected multiplexer "
                                 f"id {format_or(sorted(nodes))}, but got {mux}")
            present |= node[0]
            self._present(node[1], le, be, present)
        return present

    def packer(self, names: Sequence[str]) -> Packer:
        """The compiled packer of the values of signals ``names`` (in that order, physical):
        the payload :meth:`pack` gives for them (the estimate and status frames of every tick
        are packed by such packers)."""
        fields = [self.fields[n] for n in names]
        return Packer([(f.big, f.shift, f.mask, f.kind, f.scale, f.offset,
                        f.to_raw if f.kind in (_LINEAR_INT, _FLOAT) else None) for f in fields],
                      self.length)

    def pack(self, values: AbcMapping[str, Any]) -> bytearray:
        """The payload with ``values`` (physical, by signal name; within their raw ranges:
        the caller clamps) and every other bit 0, byte for byte what cantools' ``encode``
        gives for them."""
        le = be = 0
        fields = self.fields
        for name, value in values.items():
            f = fields[name]
            kind = f.kind
            if kind == _LINEAR:
                raw = round((value - f.offset) / f.scale) & f.mask
            elif kind == _IDENTITY:
                raw = round(value) & f.mask
            else:
                raw = f.to_raw(value)
            if f.big:
                be |= raw << f.shift
            else:
                le |= raw << f.shift
        if be:
            le |= int.from_bytes(be.to_bytes(self.length, "big"), "little")
        return bytearray(le.to_bytes(self.length, "little"))


@dataclass(frozen=True)
class InputSpec:
    """One configured input, resolved against the input DBC."""

    name: str  #: wheel_speeds | wheel_loads | brake | acceleration
    key: str  #: its configuration key path, for messages
    message: DbcMessage
    signals: tuple[str, ...]
    factor: float  #: DBC value x factor = SI value (rad/s, N, m/s^2; 1 for the brake)
    limits: tuple[tuple[float, float], ...]  #: per signal: DBC (min, max), +-inf when unset
    cycle_time: float  #: [s]
    timeout: float  #: [s] stale after this long without an accepted frame
    e2e_ids: bytes | None  #: Profile 2 DataIDList when E2E checking is on
    e2e_max_delta: int
    threshold: float
    e2e_data_id: int | None = None  #: the data ID ``e2e_ids`` is built from (for messages)
    #: the configured signals' layout, read without cantools (None only in a partly resolved
    #: spec that never decodes: a configuration error is raised first)
    codec: MessageCodec | None = None
    #: per signal: what makes its raw value invalid (SNA), checked before sign and scaling;
    #: None for float signals (NaN and the range catch theirs)
    raw_checks: tuple[RawCheck | None, ...] = ()
    #: the largest plausible |SI value| (after ``factor``); a larger one drops the frame as out
    #: of range whatever the DBC's range (the acceleration: a foreign DBC's +-16 g sensor)
    bound: float = math.inf
    #: a payload of all 0xFF bytes is the sender's "not available" frame: some signal of the
    #: message (configured or not) means "not available" with all its bits set. Without E2E
    #: nothing else tells that frame from a real one, and a 1-bit flag in it reads "on"
    sna_frame: bool = False

    #: when no configured signal is a float or multiplexed: what :meth:`decode` reads a good
    #: frame with, in compiled code (per signal: big-endian, shift, mask, sign bit, scale,
    #: offset, SNA mask, SNA all-ones pattern or -1, SNA raw values, lo, hi)
    fast: FastDecode | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        codec = self.codec
        if codec is None or codec.has_mux or any(f.float_format for f in codec.read):
            return
        plan = []
        for f, check, (lo, hi) in zip(codec.read, self.raw_checks, self.limits, strict=True):
            cm = 0 if check is None else (1 << check.length) - 1
            ones = cm if check is not None and check.all_ones else -1
            bad = frozenset() if check is None else check.invalid
            plan.append((f.big, f.shift, f.mask, f.sign, f.scale, f.offset, cm, ones, bad,
                         lo, hi))
        object.__setattr__(self, "fast", FastDecode(
            tuple(plan), int(self.message.length), float(self.factor), float(self.bound),
            self.e2e_ids, self.sna_frame, codec.has_big))

    @property
    def frame_id(self) -> int:
        return int(self.message.frame_id)

    def decode(self, data: bytes | bytearray) -> tuple[float, ...]:
        """SI values of the configured signals, or :class:`FrameError`.

        A good frame of plain integer signals is read in one pass by :attr:`fast`; anything
        else (a frame to refuse, floats, multiplexers) takes :meth:`_decode_checked`, which
        says why in the order of its checks."""
        fast = self.fast
        values = None if fast is None else fast.decode(data)
        return self._decode_checked(data) if values is None else values

    def _decode_checked(self, data: bytes | bytearray) -> tuple[float, ...]:
        """:meth:`decode` with every check in order: length, E2E CRC, an all-0xFF frame, each
        signal's SNA raw values, then each signal's presence and range."""
        msg = self.message
        if len(data) != msg.length:
            raise FrameError(Drop.DLC, f"{msg.name}: {len(data)} bytes, DBC says {msg.length}")
        if self.e2e_ids is not None and not e2e.check_crc(data, self.e2e_ids):
            raise FrameError(Drop.E2E, f"{msg.name}: E2E CRC mismatch")
        if self.sna_frame and data.count(0xFF) == len(data):
            raise FrameError(Drop.INVALID, f"{msg.name}: every byte 0xFF, which its DBC marks "
                             f"as {Reject.INVALID_RAW.value}")
        assert self.codec is not None
        values: list[Any] = []
        for i, (raw, f, check) in enumerate(zip(self.codec.raw(data), self.codec.read,
                                                self.raw_checks, strict=True)):
            if raw is None:  # its multiplexer left it out of this frame
                values.append(None)
                continue
            if check is not None and invalid_raw(raw, check):  # type: ignore[arg-type]
                self._invalid(i, raw)
            values.append(raw * f.scale + f.offset)
        out = []
        for name, value, (lo, hi) in zip(self.signals, values, self.limits, strict=True):
            if not isinstance(value, int | float):
                raise FrameError(Drop.DLC, f"{msg.name}.{name} missing from this frame")
            v = float(value)
            if not math.isfinite(v) or v < lo or v > hi:
                raise FrameError(Drop.RANGE, f"{msg.name}.{name} = {v!r} outside [{lo}, {hi}]")
            si = v * self.factor
            if abs(si) > self.bound:
                raise FrameError(Drop.RANGE, f"{msg.name}.{name} = {si:g} beyond the plausible "
                                 f"+-{self.bound:g}")
            out.append(si)
        return tuple(out)

    def _invalid(self, i: int, raw: int | float) -> None:
        name = f"{self.message.name}.{self.signals[i]}"
        bits = int(raw) & ((1 << int(self.message.get_signal_by_name(self.signals[i]).length)) - 1)
        raise FrameError(Drop.INVALID, f"{name}: raw {bits} means {Reject.INVALID_RAW.value}")


@dataclass(frozen=True)
class Mapping:
    """Everything the runtime needs from the DBCs, resolved once at start-up."""

    inputs: tuple[InputSpec, ...]  #: wheel_speeds, wheel_loads[, brake][, acceleration]
    by_id: dict[tuple[int, bool], InputSpec]  #: (frame_id, is_extended) -> input
    encoder: OutputEncoder | None
    #: problems that do not stop the daemon (e.g. a wheel speed that cannot go negative)
    warnings: tuple[KeyPath, ...] = ()

    @property
    def speeds(self) -> InputSpec:
        return self.inputs[0]

    @property
    def loads(self) -> InputSpec:
        return self.inputs[1]

    @property
    def brake(self) -> InputSpec | None:
        return self._named("brake")

    @property
    def acceleration(self) -> InputSpec | None:
        return self._named("acceleration")

    def _named(self, name: str) -> InputSpec | None:
        return next((s for s in self.inputs if s.name == name), None)

    def can_filters(self) -> list[dict[str, Any]]:
        """Kernel receive filters for exactly the input IDs (data frames only)."""
        filters = []
        for spec in self.inputs:
            ext = bool(spec.message.is_extended_frame)
            mask = (0x1FFFFFFF if ext else 0x7FF) | CAN_RTR_FLAG
            filters.append({"can_id": spec.frame_id, "can_mask": mask, "extended": ext})
        return filters


def _check_signal(
    sig: Any, name: str, ic: InputConfig, skey: str, errors: list[tuple[str, str]],
    warnings: list[tuple[str, str]],
) -> None:
    """The DBC's unit string and range of one input signal against what the input needs."""
    if name != "brake":
        dbc_unit = (sig.unit or "").strip()
        norm = "".join(dbc_unit.split()).lower()
        ukey = f"{skey.rsplit('.', 1)[0]}.unit"
        if (norm and norm not in UNIT_SYNONYMS.get(ic.unit, frozenset())
                and all(p != ukey for p, _ in errors)):  # once per input, not per wheel
            errors.append((ukey, f"is {ic.unit!r}, but {sig.name} is in {dbc_unit!r} in the DBC"))
    if name == "wheel_speeds":
        lo = sig.minimum
        if lo is None:  # the raw range of the signal
            lo = sig.offset if not sig.is_signed else -math.inf
        if lo >= 0:
            warnings.append((skey, f"{sig.name} cannot be negative (DBC minimum {lo:g}): the "
                             "observer cannot see the car reverse"))


def _resolve_input(
    db: Database, where: dict[str, Path], name: str, ic: InputConfig, cfg: Config,
    errors: list[tuple[str, str]], warnings: list[tuple[str, str]],
) -> InputSpec | None:
    key = f"can.inputs.{name}"
    dbc_name = where.get(ic.message) or " + ".join(dict.fromkeys(str(p) for p in where.values()))
    try:
        msg = db.get_message_by_name(ic.message)
    except KeyError:
        known = ", ".join(sorted(m.name for m in db.messages)[:12])
        errors.append((f"{key}.message", f"no message {ic.message!r} in {dbc_name} ({known})"))
        return None
    limits = []
    checks: list[RawCheck | None] = []
    for i, sig_name in enumerate(ic.signals):
        skey = f"{key}.signals[{i}]" if len(ic.signals) == 4 else f"{key}.signal"
        try:
            sig = msg.get_signal_by_name(sig_name)
        except KeyError:
            errors.append((skey, f"no signal {sig_name!r} in message {msg.name} of {dbc_name}"))
            limits.append((-math.inf, math.inf))
            checks.append(None)
            continue
        _check_signal(sig, name, ic, skey, errors, warnings)
        _check_sna(sig, ic, f"{key}.sna", errors)
        lo = -math.inf if sig.minimum is None else float(sig.minimum)
        hi = math.inf if sig.maximum is None else float(sig.maximum)
        checks.append(_raw_check(sig, cfg, ic.sna))
        # tolerate the rounding of a scaled raw value at the limits
        eps = 1e-9 * max(1.0, abs(lo), abs(hi))
        limits.append((lo - eps, hi + eps))
    if ic.cycle_time is not None:
        cycle = ic.cycle_time
    elif msg.cycle_time:
        cycle = msg.cycle_time / 1000.0
    else:
        errors.append((f"{key}.cycle_time", f"{msg.name} has no GenMsgCycleTime in {dbc_name}: "
                       "set cycle_time [s]"))
        cycle = math.nan
    if name == "wheel_speeds":
        if ic.unit in SPEED_FACTORS:
            factor = SPEED_FACTORS[ic.unit]
        else:  # km/h or m/s of the wheel circumference over a fixed radius
            radius = ic.radius if ic.radius is not None else cfg.vehicle.free_radius
            factor = (1 / 3.6 if ic.unit == "km/h" else 1.0) / radius
    elif name == "wheel_loads":
        factor = LOAD_FACTORS[ic.unit]
    elif name == "acceleration":
        factor = ACCEL_FACTORS[ic.unit]
    else:
        factor = 1.0
    ids = None
    did = ic.e2e_data_id if ic.e2e_data_id is not None else e2e_data_id(msg)
    if ic.e2e == "auto":  # on where the DBC (or the configuration) gives the message a data ID
        if did is not None and msg.length >= 2:
            ids = e2e.data_id_list(did)
    elif ic.e2e:
        if did is None:
            errors.append((f"{key}.e2e_data_id", f"{msg.name} has no E2EDataID attribute in "
                           f"{dbc_name}: set e2e_data_id"))
        elif msg.length < 2:
            errors.append((f"{key}.e2e", f"{msg.name} is too short for E2E Profile 2"))
        else:
            ids = e2e.data_id_list(did)
    # an all-0xFF payload is the "not available" frame if any signal's all ones (raw -1: every
    # bit set) is: a configured one's as configured, or any other's by the DBC
    others = (_raw_check(sig, cfg) for sig in msg.signals)
    sna_frame = any(c is not None and invalid_raw(-1, c) for c in (*checks, *others))
    codec = None
    have = {sig.name for sig in msg.signals}
    try:
        if all(n in have for n in ic.signals):
            codec = MessageCodec(msg, ic.signals)
    except DbcError as err:
        errors.append((f"{key}.message", f"{err} as an input (in {dbc_name})"))
    return InputSpec(
        name=name, key=key, message=msg, signals=ic.signals, factor=factor,
        limits=tuple(limits), cycle_time=cycle, timeout=ic.timeout_cycles * cycle,
        e2e_ids=ids, e2e_max_delta=ic.e2e_max_delta, threshold=ic.threshold,
        e2e_data_id=did if ids is not None else None, codec=codec,
        raw_checks=tuple(checks), bound=MAX_ACCELERATION if name == "acceleration" else math.inf,
        sna_frame=sna_frame,
    )


def _raw_check(sig: Any, cfg: Config, sna: Sequence[int | str] = ()) -> RawCheck | None:
    """What makes a raw value of DBC signal ``sig`` "not available" (None: a float signal,
    whose NaN and range catch its invalid values): its value table's SNA/invalid entries, the
    configured ``sna`` values, and all ones for an unsigned signal whose DBC range leaves it out
    (``plausibility.sna_all_ones``; for a signed one all ones is -1, and a 1-bit flag's all
    ones is "on": real values) or where ``sna`` says ``all_ones``."""
    if sig.is_float:
        return None
    lo = -math.inf if sig.minimum is None else float(sig.minimum)
    hi = math.inf if sig.maximum is None else float(sig.maximum)
    ones = ((1 << sig.length) - 1) * float(sig.scale) + float(sig.offset)
    by_dbc = cfg.plausibility.sna_all_ones and not sig.is_signed and not lo <= ones <= hi
    return RawCheck.from_choices(
        sig.length, sig.choices, all_ones=by_dbc or ALL_ONES in sna,
        extra=[v for v in sna if isinstance(v, int)])


def _check_sna(sig: Any, ic: InputConfig, key: str, errors: list[tuple[str, str]]) -> None:
    """The configured ``sna`` values against DBC signal ``sig``'s raw range (once per input)."""
    if not ic.sna or any(p == key for p, _ in errors):
        return
    if sig.is_float:
        errors.append((key, f"{sig.name} is a float signal: its NaN and range already mark "
                       "values not available"))
        return
    n = int(sig.length)
    lo, hi = (-(1 << (n - 1)), (1 << (n - 1)) - 1) if sig.is_signed else (0, (1 << n) - 1)
    kind = "signed" if sig.is_signed else "unsigned"
    for v in ic.sna:
        if isinstance(v, int) and not lo <= v <= hi:
            errors.append((key, f"raw {v} is outside {sig.name}'s raw range {lo}..{hi} "
                           f"({n}-bit {kind})"))
            return
    mask = (1 << n) - 1
    marked = {mask if v == ALL_ONES else int(v) & mask for v in ic.sna}
    if len(marked) > mask:
        errors.append((key, f"marks every raw value of the {n}-bit {sig.name} as not "
                       "available"))


def resolve(cfg: Config, *, outputs: bool = True) -> Mapping:
    """Resolve the ``can:`` section against the DBCs; :class:`ConfigError` lists every problem."""
    c = cfg.can
    db, where, by_path = load_input_dbcs(cfg)
    errors: list[tuple[str, str]] = []
    named = [("wheel_speeds", c.inputs.wheel_speeds), ("wheel_loads", c.inputs.wheel_loads)]
    if c.inputs.brake is not None:
        named.append(("brake", c.inputs.brake))
    if c.inputs.acceleration is not None:
        named.append(("acceleration", c.inputs.acceleration))
    warnings: list[tuple[str, str]] = []
    specs = [_resolve_input(db, where, n, ic, cfg, errors, warnings) for n, ic in named]
    by_id: dict[tuple[int, bool], InputSpec] = {}
    for spec in specs:
        if spec is None:
            continue
        k = (spec.frame_id, bool(spec.message.is_extended_frame))
        if k in by_id:
            errors.append((f"{spec.key}.message", f"{spec.message.name} also feeds "
                           f"{by_id[k].key}: each input needs its own message"))
        by_id[k] = spec
    encoder = None
    if outputs:
        out_path = dbc_path(c.output_dbc, cfg)
        out_db = by_path.get(out_path) or load_dbc(out_path, "can.output_dbc")
        try:
            encoder = OutputEncoder(out_db, str(out_path))
        except DbcError as err:
            errors.append(("can.output_dbc", str(err)))
        if encoder is not None:
            for mname, omsg in encoder.messages.items():
                mid = int(omsg.frame_id)
                if any(k[0] == mid for k in by_id):
                    errors.append(("can.output_dbc", f"output ID {mid:#x} is also an input"))
                    continue
                try:  # the input DBC is the car's bus: another ECU's message there clashes
                    other = db.get_message_by_frame_id(mid)
                except KeyError:
                    continue
                if other.name != mname:
                    errors.append(("can.output_dbc", f"output {mname} ({mid:#x}) has the ID of "
                                   f"{other.name} in {where.get(other.name, 'the input DBC')}"))
    if errors:
        raise ConfigError(errors, cfg.source)
    good = tuple(s for s in specs if s is not None)
    return Mapping(inputs=good, by_id=by_id, encoder=encoder,
                   warnings=tuple(KeyPath(p, m) for p, m in warnings))


#: ObserverStatus page 3's counters in CounterId order (the DBC's value table): the
#: :class:`StatusValues` field, or ``rejects[i]`` for the plausibility reject of reason ``i``.
COUNTERS16: tuple[str, ...] = (
    "error_frames", "unknown_ids", "dlc_errors", "range_errors", "e2e_errors", "tx_drops",
    "resets", "overruns", "clock_jumps", "grid_anchors",
    *(f"rejects[{i}]" for i in range(len(Reject))), "grid_backlog",
    "time_invalid", "time_backward", "time_future", "zero_stamps", "time_resets", "frame_faults",
    "estimates_beyond", "rx_overflows", "e2e_sequence",
)


@dataclass
class StatusValues:
    """What ObserverStatus reports (counters are totals; the frame carries them mod 256 on
    pages 0 and 1, mod 65536 on pages 2 and 3)."""

    estimates_valid: bool = False
    bus_up: bool = True
    speeds_fresh: bool = False
    loads_fresh: bool = False
    brake_fresh: bool = True
    state: ObserverState = ObserverState.STARTING
    speeds_age: float = math.inf  #: [s]
    loads_age: float = math.inf
    brake_age: float = math.inf
    resets: int = 0
    overruns: int = 0
    error_frames: int = 0
    unknown_ids: int = 0
    dlc_errors: int = 0
    range_errors: int = 0
    e2e_errors: int = 0
    tx_drops: int = 0
    #: time faults: frames dropped for a non-finite
    #: timestamp, one stepping back on its input, one stamped after its arrival
    time_invalid: int = 0
    time_backward: int = 0
    time_future: int = 0
    zero_stamps: int = 0  #: frames stamped 0.0 (unstamped): timed by their arrival instead
    time_resets: int = 0  #: replay: the log's clock stepped back or jumped, observer restarted
    frame_faults: int = 0  #: frames whose handling raised (a bug): dropped, loop kept going
    #: ticks whose estimate, not degraded, was beyond the car's physics
    #: (plausibility.estimate_beyond), so invalid; not in the ObserverStatus frame
    estimates_beyond: int = 0
    #: frames the kernel dropped from the daemon's full receive queue (SocketCAN's
    #: SO_RXQ_OVFL; busio.FrameIO.dropped), never seen by the daemon
    rx_overflows: int = 0
    #: of ``e2e_errors``, those of the alive counter (repeated or jumped), not of the CRC
    e2e_sequence: int = 0
    cycle_mismatch: bool = False  #: an input's measured cycle is > 20 % off the configured one
    rejects: tuple[int, ...] = (0,) * len(Reject)  #: plausibility rejects, in Reject order
    speeds_fault: bool = False  #: the wheel-speed input is faulted now (qualified)
    loads_fault: bool = False
    fault_latched: bool = False  #: some input was faulted since start
    fault_input: int = 0  #: the last fault's input: 0 none, 1 wheel speeds, 2 wheel loads
    fault_reason: int = 0  #: its reason: 0 none, 1 + the Reject's index
    clock_jumps: int = 0  #: SampleClock re-anchors
    grid_anchors: int = 0  #: PeriodicGrid re-anchors
    grid_backlog: int = 0  #: samples PeriodicGrid placed as a stall's backlog

    def counter16(self, index: int) -> int:
        """Counter ``index`` of :data:`COUNTERS16`, modulo 65536."""
        name = COUNTERS16[index]
        value = self.rejects[int(name[8:-1])] if name.startswith("rejects[") \
            else getattr(self, name)
        return int(value) % 65536


@dataclass(frozen=True, init=False)
class Published:
    """The physical values one tick publishes (after clamping), with their validity.

    Frozen; its ``__init__`` (the dataclass's own signature, fields and defaults:
    ``tests/daemon/test_dbc.py``) writes the fields into the instance's dict: cheaper, at every
    tick, than the frozen dataclass's generated one (an ``object.__setattr__`` per field)."""

    t: float
    valid: bool
    degraded: bool
    reset: bool
    speed: float
    torque: tuple[float, float, float, float]
    force: tuple[float, float, float, float]
    #: how far to trust them (torque_observer.observer.Estimate): 1-sigma torque uncertainty
    #: of one wheel [N m] per axle, friction scales, grade term g sin(grade) [m/s^2], flags
    sigma: tuple[float, float] = (math.nan, math.nan)
    scale: tuple[float, float] = (1.0, 1.0)
    grade: float = 0.0
    mismatch: bool = False
    aided: bool = False
    radius: tuple[float, float] = (1.0, 1.0)  #: adapted free-radius scales (front, rear) [-]

    def __init__(self, t: float, valid: bool, degraded: bool, reset: bool, speed: float,
                 torque: tuple[float, float, float, float],
                 force: tuple[float, float, float, float],
                 sigma: tuple[float, float] = (math.nan, math.nan),
                 scale: tuple[float, float] = (1.0, 1.0), grade: float = 0.0,
                 mismatch: bool = False, aided: bool = False,
                 radius: tuple[float, float] = (1.0, 1.0)) -> None:
        d = self.__dict__
        d["t"], d["valid"], d["degraded"], d["reset"], d["speed"] = \
            t, valid, degraded, reset, speed
        d["torque"], d["force"], d["sigma"], d["scale"], d["grade"] = \
            torque, force, sigma, scale, grade
        d["mismatch"], d["aided"], d["radius"] = mismatch, aided, radius


#: EstimateConfidence's and EstimateAdaptation's signals in the order their positional
#: packers take them (``OutputEncoder._confidence``, ``OutputEncoder._adaptation``)
CONFIDENCE_SIGNALS = ("ConfidenceValid", "ModelMismatch", "AccelAided", "TorqueSigma_Front",
                      "FrictionScale_Front", "TorqueSigma_Rear", "FrictionScale_Rear",
                      "RoadGrade")
ADAPTATION_SIGNALS = ("RadiusScale_Front", "RadiusScale_Rear", "AdaptationValid")
#: ObserverStatus's signals per page (0-3) in the order :meth:`OutputEncoder.status_payloads`
#: gives their values
STATUS_SIGNALS = (
    ("EstimatesValid", "BusUp", "StatusPage", "WheelSpeedsValid", "WheelLoadsValid",
     "BrakeStatusValid", "ObserverState", "WheelSpeedsAge", "WheelLoadsAge", "BrakeStatusAge",
     "ResetCount", "OverrunCount"),
    ("EstimatesValid", "BusUp", "StatusPage", "ErrorFrameCount", "UnknownIdCount",
     "DlcErrorCount", "RangeErrorCount", "E2EErrorCount", "TxDropCount"),
    ("EstimatesValid", "BusUp", "StatusPage", "WheelSpeedsFault", "WheelLoadsFault",
     "FaultLatched", "CycleMismatch", "FaultInput", "FaultReason", "ClockJumpCount",
     "GridAnchorCount"),
    ("EstimatesValid", "BusUp", "StatusPage", "CounterIdA", "CounterValueA", "CounterIdB",
     "CounterValueB"),
)
#: the estimate signals of the front and the rear axle's frame, by quantity
_AXLE_NAMES = {q: ((f"{q}_{WHEELS[0]}", f"{q}_{WHEELS[1]}"),
                   (f"{q}_{WHEELS[2]}", f"{q}_{WHEELS[3]}")) for q in ("Torque", "Force")}


class OutputEncoder:
    """Builds the E2E-protected estimate and status frames; holds the alive counters."""

    def __init__(self, db: Database, name: str = "output DBC") -> None:
        self.messages: dict[str, DbcMessage] = {}
        self.ids: dict[str, bytes] = {}
        self._codecs: dict[str, MessageCodec] = {}
        #: (message, its signals given) -> MessageCodec.packer of them
        self._packers: dict[tuple[str, ...], Packer] = {}
        problems = []
        names = {m.name for m in db.messages}
        wanted = dict(OUTPUT_SIGNALS)
        wanted.update({k: v for k, v in OPTIONAL_OUTPUT_SIGNALS.items() if k in names})
        for mname, sigs in wanted.items():
            try:
                msg = db.get_message_by_name(mname)
            except KeyError:
                problems.append(f"no message {mname}")
                continue
            have = {s.name for s in msg.signals}
            missing = [s for s in sigs if s not in have]
            if missing:
                problems.append(f"{mname} lacks {', '.join(missing)}")
            did = e2e_data_id(msg)
            if did is None:
                problems.append(f"{mname} has no E2EDataID attribute")
                did = 0
            try:
                codec = MessageCodec(msg)
            except DbcError as err:
                problems.append(str(err))
                continue
            self.messages[mname] = msg
            self.ids[mname] = e2e.data_id_list(did)
            self._codecs[mname] = codec
        if problems:
            raise DbcError(f"{name}: " + "; ".join(problems))
        #: per message: its header, alive counter and E2E protection
        self._senders = {n: Sender(int(m.frame_id), bool(m.is_extended_frame), self.ids[n])
                         for n, m in self.messages.items()}
        self._limits = {
            (m.name, s.name): (
                -math.inf if s.minimum is None else float(s.minimum),
                math.inf if s.maximum is None else float(s.maximum),
            )
            for m in self.messages.values()
            for s in m.signals
        }
        self.confidence = "EstimateConfidence" in self.messages
        self.adaptation = "EstimateAdaptation" in self.messages
        #: the estimate tick's clamping and payloads, compiled (made once)
        self.estimates = self._estimate_encoder()
        #: the status pages' packers (positional, made once), by page
        self._status_packs = tuple(self._plan("ObserverStatus", names)
                                   for names in STATUS_SIGNALS)
        #: the status pages packed and sealed, compiled (made once)
        self.status = StatusEncoder(self._status_packs, self._senders["ObserverStatus"],
                                    len(COUNTERS16))

    @property
    def _counter16(self) -> int:
        """The next of :data:`COUNTERS16` that status page 3 carries."""
        return self.status.next

    @_counter16.setter
    def _counter16(self, index: int) -> None:
        self.status.next = index

    @property
    def frame_ids(self) -> list[int]:
        return [int(m.frame_id) for m in self.messages.values()]

    def _frame(self, mname: str, values: dict[str, Any], t: float) -> can.Message:
        """Message ``mname`` with ``values`` (physical, already in range), its alive counter
        and CRC (Profile 2) written, timestamped ``t`` [s]: the by-name path, the reference of
        the positional one (``tests/daemon/test_codec_fast.py``)."""
        key = (mname, *values)
        pack = self._packers.get(key)
        if pack is None:
            pack = self._codecs[mname].packer(key[1:])
            if len(self._packers) < 64:  # the callers' few sets of signals
                self._packers[key] = pack
        return self._send(mname, pack.pack(tuple(values.values())), t)

    def _send(self, mname: str, data: bytearray, t: float) -> can.Message:
        """Payload ``data`` of message ``mname`` with its alive counter and CRC written (as
        :func:`.e2e.protect` writes them), timestamped ``t`` [s]."""
        return DataFrame(t, *self._senders[mname].protect(data))

    def _plan(self, mname: str, names: Sequence[str]) -> Packer:
        """The packer of message ``mname``'s signals ``names`` (positional: a tick's frames
        are packed without building a dict of their values)."""
        return self._codecs[mname].packer(names)

    def clamp_estimate(
        self, t: float, valid: bool, degraded: bool, reset: bool, speed: float,
        torque: Sequence[float], force: Sequence[float], *extra: Any,
    ) -> Published:
        """Clamp to the DBC ranges; any clamped or non-finite value clears ``valid``."""
        ok, sp, tq, fx = self.estimates.clamp(valid, speed, torque, force)
        return Published(t, ok, degraded, reset, sp, cast(tuple[float, float, float, float], tq),
                         cast(tuple[float, float, float, float], fx), *extra)

    def estimate_payloads(self, p: Published) -> list[Payload]:
        """Torque front/rear, force front/rear, confidence, adaptation (where the DBC has them)
        and speed payloads, each ``(arbitration ID, extended, data)``: the same bytes as
        :meth:`_frame` with each frame's values by name."""
        return self.estimates.payloads(p.valid, p.degraded, p.reset, p.speed, p.torque,
                                       p.force, p.sigma, p.scale, p.grade, p.mismatch,
                                       p.aided, p.radius)

    def estimate_frames(self, p: Published) -> list[can.Message]:
        """:meth:`estimate_payloads` as frames timestamped ``p.t`` [s]."""
        t = p.t
        return [DataFrame(t, i, e, d) for i, e, d in self.estimate_payloads(p)]

    def _estimate_encoder(self) -> EstimateEncoder:
        """The compiled encoder of a tick's estimates: packers of the torque and force frames
        per axle (axle, valid, degraded, left, right; one packer for both axles where their
        wheel signals share their bits), of the speed frame (valid, degraded, reset, speed),
        of the confidence and adaptation frames, their senders and the DBC ranges."""
        packs = []
        for mname, q in (("WheelTorqueEstimate", "Torque"), ("TireForceEstimate", "Force")):
            (left, right), (left2, right2) = _AXLE_NAMES[q]
            fields = self._codecs[mname].fields
            front = self._plan(mname, (f"{q}Axle", f"{q}Valid", f"{q}Degraded", left, right))
            apart = any(dataclasses.replace(fields[a], name="") != dataclasses.replace(
                fields[b], name="") for a, b in ((left, left2), (right, right2)))
            rear = self._plan(mname, (f"{q}Axle", f"{q}Valid", f"{q}Degraded", left2, right2)) \
                if apart else front
            packs.append((front, rear))
        speed = self._plan("VehicleSpeedEstimate", ("SpeedValid", "SpeedDegraded",
                                                     "ObserverReset", "VehicleSpeed"))
        lim = self._limits
        none = (-math.inf, math.inf)
        limits = [lim[("VehicleSpeedEstimate", "VehicleSpeed")],
                  *(lim[("WheelTorqueEstimate", f"Torque_{w}")] for w in WHEELS),
                  *(lim[("TireForceEstimate", f"Force_{w}")] for w in WHEELS)]
        for q in ("TorqueSigma", "FrictionScale"):
            limits += [lim.get(("EstimateConfidence", f"{q}_{a}"), none)
                       for a in ("Front", "Rear")]
        limits.append(lim.get(("EstimateConfidence", "RoadGrade"), none))
        limits += [lim.get(("EstimateAdaptation", f"RadiusScale_{a}"), none)
                   for a in ("Front", "Rear")]
        tx = self._senders
        return EstimateEncoder(
            packs[0], packs[1], speed,
            self._plan("EstimateConfidence", CONFIDENCE_SIGNALS) if self.confidence else None,
            self._plan("EstimateAdaptation", ADAPTATION_SIGNALS) if self.adaptation else None,
            (tx["WheelTorqueEstimate"], tx["TireForceEstimate"], tx["VehicleSpeedEstimate"],
             tx.get("EstimateConfidence"), tx.get("EstimateAdaptation")), limits)

    def status_payloads(self, s: StatusValues) -> list[Payload]:
        """The four ObserverStatus pages' payloads, values in :data:`STATUS_SIGNALS` order:
        page 3 carries the next two 16-bit counters of :data:`COUNTERS16` (all of them in 15
        status periods)."""
        out = Frames()
        self.status_into(s, out)
        return out.payloads

    def status_into(self, s: StatusValues, out: Frames) -> None:
        """:meth:`status_payloads`' frames handed to ``out`` in their order (compiled:
        :class:`~torque_observer.encoding.StatusEncoder`)."""
        self.status.seal_into(s, out)

    def status_frames(self, s: StatusValues, t: float) -> list[can.Message]:
        """:meth:`status_payloads` as frames timestamped ``t`` [s]."""
        return [DataFrame(t, i, e, d) for i, e, d in self.status_payloads(s)]


class InputEncoder:
    """The one encoder of input frames: the injector's, the tests' and the benchmarks'.

    Values are SI (rad/s, N), each clamped to its signal's DBC range and rounded to its
    resolution, as a sensor's frame would carry it. E2E follows the daemon's rule
    (:func:`e2e_data_id`: an ``E2EDataID`` and no ``E2EProfile = None``): such a message gets
    Profile 2 protection with its ``NAME_CRC``. A ``NAME_Counter`` signal is the message's alive
    counter: +1 per frame (mod 16); a counter the caller gives is sent instead (the sequence
    still advances).
    """

    def __init__(self, db: Database | None = None) -> None:
        self.db = db if db is not None else load_dbc(PROJECT_DBC, "dbc")
        self.counters: dict[str, int] = {}

    def own_signals(self, name: str) -> tuple[str, ...]:
        """The signals of message ``name`` the encoder fills itself (its CRC and counter)."""
        have = {s.name for s in self.db.get_message_by_name(name).signals}
        return tuple(n for n in (f"{name}_CRC", f"{name}_Counter") if n in have)

    def encode(self, name: str, values: AbcMapping[str, float | int]) -> bytes:
        """The payload of message ``name`` (every signal but :meth:`own_signals` is required)."""
        msg = self.db.get_message_by_name(name)
        crc, counter_name = f"{name}_CRC", f"{name}_Counter"
        out: dict[str, float | int] = {}
        for sig in msg.signals:
            if sig.name not in values:
                continue
            lo = sig.minimum if sig.minimum is not None else -math.inf
            hi = sig.maximum if sig.maximum is not None else math.inf
            v = min(max(float(values[sig.name]), lo), hi)
            out[sig.name] = round((v - sig.offset) / sig.scale) * sig.scale + sig.offset
        own = self.own_signals(name)
        if counter_name in own:
            counter = self.counters.get(name, 0)
            out.setdefault(counter_name, counter)
            self.counters[name] = (counter + 1) % e2e.COUNTER_MODULO
        if crc in own:
            out.setdefault(crc, 0)
        data = bytearray(msg.encode(out, scaling=True, strict=True))
        did = e2e_data_id(msg)
        if did is not None:
            e2e.protect(data, e2e.data_id_list(did), int(out.get(counter_name, 0)))
        return bytes(data)

    def frame(
        self, name: str, values: AbcMapping[str, float | int], t: float = 0.0
    ) -> can.Message:
        """One frame of message ``name`` at timestamp ``t`` [s] (see :meth:`encode`)."""
        msg = self.db.get_message_by_name(name)
        return can.Message(timestamp=t, arbitration_id=msg.frame_id, is_extended_id=False,
                           dlc=msg.length, data=self.encode(name, values))

    def wheel_speeds(self, omega: Sequence[float], t: float = 0.0) -> can.Message:
        return self.frame("WheelSpeeds", {f"WheelSpeed_{w}": float(omega[i])
                                          for i, w in enumerate(WHEELS)}, t)

    def wheel_loads(self, load: Sequence[float], t: float = 0.0) -> can.Message:
        return self.frame("WheelLoads", {f"WheelLoad_{w}": float(load[i])
                                         for i, w in enumerate(WHEELS)}, t)

    def brake_status(self, pressed: bool, pressure: float = 0.0, t: float = 0.0) -> can.Message:
        return self.frame("BrakeStatus", {"BrakePedalActive": int(pressed), "ABSActive": 0,
                                          "BrakePressure": pressure}, t)


def decode_estimates(db: Database, frames: Sequence[can.Message]) -> list[dict[str, Any]]:
    """Merge decoded estimate frames into one row per VehicleSpeedEstimate frame.

    Each row: ``time``, ``valid`` (all frames of the cycle valid), ``speed``, ``torque_FL`` ...
    ``force_RR``, from the most recent frame of each kind, and where the DBC has
    EstimateConfidence ``sigma_front``, ``sigma_rear`` [N m], ``friction_front``,
    ``friction_rear``, ``grade_pct``, ``mismatch``, ``aided``, and where it has
    EstimateAdaptation ``radius_front``, ``radius_rear``. Used by tests and ``evaluate``.
    """
    rows = []
    cur: dict[str, Any] = {}
    valid: dict[str, bool] = {}
    for m in frames:
        try:
            msg = db.get_message_by_frame_id(m.arbitration_id)
        except KeyError:
            continue
        if msg.name not in ("WheelTorqueEstimate", "TireForceEstimate", "VehicleSpeedEstimate",
                            "EstimateConfidence", "EstimateAdaptation"):
            continue
        d = cast(dict[str, Any], msg.decode(bytes(m.data), decode_choices=False))
        if msg.name == "WheelTorqueEstimate":
            for w in WHEELS:
                if f"Torque_{w}" in d:
                    cur[f"torque_{w}"] = d[f"Torque_{w}"]
            valid[f"t{d['TorqueAxle']}"] = bool(d["TorqueValid"])
        elif msg.name == "TireForceEstimate":
            for w in WHEELS:
                if f"Force_{w}" in d:
                    cur[f"force_{w}"] = d[f"Force_{w}"]
            valid[f"f{d['ForceAxle']}"] = bool(d["ForceValid"])
        elif msg.name == "EstimateConfidence":
            cur["sigma_front"] = d["TorqueSigma_Front"]
            cur["sigma_rear"] = d["TorqueSigma_Rear"]
            cur["friction_front"] = d["FrictionScale_Front"]
            cur["friction_rear"] = d["FrictionScale_Rear"]
            cur["grade_pct"] = d["RoadGrade"]
            cur["mismatch"] = bool(d["ModelMismatch"])
            cur["aided"] = bool(d["AccelAided"])
        elif msg.name == "EstimateAdaptation":
            cur["radius_front"] = d["RadiusScale_Front"]
            cur["radius_rear"] = d["RadiusScale_Rear"]
        else:
            row = dict(cur)
            row["time"] = m.timestamp
            row["speed"] = d["VehicleSpeed"]
            row["degraded"] = bool(d["SpeedDegraded"])
            row["valid"] = bool(d["SpeedValid"]) and len(valid) == 4 and all(valid.values())
            rows.append(row)
    return rows
