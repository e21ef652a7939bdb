"""The output frames' typed arithmetic against the references it must equal bit for bit.

``encoding.round_half_even`` against Python's ``round``; a native :class:`~torque_observer.
encoding.Packer` (little-endian integer fields, packed as two 32-bit words) against the
codec's field-by-field conversion (``codec._Field.to_raw``, the expressions cantools' encode is
held to in ``test_codec_fast.py``) and against its own big-integer path; ``Sender.seal`` (the
table-driven Profile 2 CRC) against the autosar-e2e library's ``e2e_p02_protect``. Each for the
compiled module and for its pure source.
"""

from __future__ import annotations

import math
import random

import pytest
from e2e.p02 import e2e_p02_protect
from hypothesis import given, settings
from hypothesis import strategies as st

import torque_observer.encoding as compiled_encoding
from torque_observer import codec, e2e
from torque_observer.compiled import load_pure

MODULES = [compiled_encoding, load_pure("encoding")]
IDS = ["compiled", "pure"]

EDGES = [0.0, -0.0, 0.5, -0.5, 1.5, -1.5, 2.5, -2.5, 3.5, 0.49999999999999994,
         -0.49999999999999994, 0.5000000000000001, 1.4999999999999998, 2.0 ** 52 - 0.5,
         2.0 ** 51 + 0.5, -(2.0 ** 51 + 0.5), 2.0 ** 52 + 1.0, 2.0 ** 53, -(2.0 ** 53) - 2.0,
         1e300, -1e300, 1.7976931348623157e308, 5e-324, -5e-324, 32767.5, -32768.5, 65535.5]


@pytest.mark.parametrize("enc", MODULES, ids=IDS)
def test_round_half_even_is_round_on_edge_values(enc):
    for x in EDGES:
        assert enc.round_half_even(x) == round(x), x
        assert type(enc.round_half_even(x)) is int


@pytest.mark.parametrize("enc", MODULES, ids=IDS)
def test_round_half_even_is_round_on_ties_of_any_size(enc):
    rng = random.Random(14)
    for _ in range(20000):
        k = rng.randint(-(1 << rng.randint(1, 52)), 1 << rng.randint(1, 52))
        x = k + 0.5
        if x - 0.5 != k:  # not a tie in doubles any more
            continue
        assert enc.round_half_even(x) == round(x), x
        assert enc.round_half_even(-x) == round(-x), -x


@pytest.mark.parametrize("enc", MODULES, ids=IDS)
@settings(max_examples=2000, deadline=None)
@given(x=st.floats(allow_nan=False, allow_infinity=False))
def test_round_half_even_is_round_on_any_finite_float(enc, x):
    assert enc.round_half_even(x) == round(x)


@pytest.mark.parametrize("enc", MODULES, ids=IDS)
def test_round_half_even_refuses_what_round_refuses(enc):
    for x in (math.inf, -math.inf, math.nan):
        with pytest.raises((ValueError, OverflowError)):
            round(x)
        with pytest.raises((ValueError, OverflowError)):
            enc.round_half_even(x)


@st.composite
def _fields(draw):
    """A little-endian integer signal layout of 1-8 bytes (fields may overlap: each is held
    to the reference on its own bits too), its kinds, scales and offsets as DBCs give them."""
    length = draw(st.integers(1, 8))
    fields = []
    for i in range(draw(st.integers(1, 6))):
        n = draw(st.integers(1, min(32, 8 * length)))
        shift = draw(st.integers(0, 8 * length - n))
        kind = draw(st.sampled_from(["identity", "linear", "linear_int"]))
        if kind == "identity":
            scale, offset, k = 1, 0, codec._IDENTITY
        elif kind == "linear":
            scale = draw(st.sampled_from([0.25, 0.5, 0.005, 0.01, 1e-05, 0.1, 0.03, 3.0, 1]))
            offset = draw(st.sampled_from([0, 1, -3200, 0.5, -1.5, 1000]))
            if scale == 1 and offset in (0, 1, -3200, 1000):
                offset = 0.5
            k = codec._LINEAR
        else:
            scale = draw(st.sampled_from([2, 3, 10, 100]))
            offset = draw(st.sampled_from([0, -7, 40, -1000]))
            k = codec._LINEAR_INT
        fields.append(codec._Field(f"S{i}", False, shift, (1 << n) - 1, 0, None, scale, offset,
                                   k))
    return length, fields


def _value(draw, f):
    """A physical value near the field's range: on raw steps, half steps (ties) and off."""
    raw = draw(st.integers(-2, f.mask + 2))
    frac = draw(st.sampled_from([0.0, 0.5, -0.5, 0.25, 0.49999999999999994, 0.1]))
    as_int = f.kind == codec._IDENTITY and frac == 0.0 and draw(st.booleans())
    if as_int:
        return raw
    return (raw + frac) * f.scale + f.offset


def _reference(length, fields, values):
    le = 0
    for f, v in zip(fields, values, strict=True):
        le |= f.to_raw(v) << f.shift
    return bytes((le & ((1 << (8 * length)) - 1)).to_bytes(length, "little"))


@pytest.mark.parametrize("enc", MODULES, ids=IDS)
@settings(max_examples=400, deadline=None)
@given(layout=_fields(), data=st.data())
def test_a_native_packer_packs_what_the_fields_give(enc, layout, data):
    length, fields = layout
    # one field at a time (overlapping fields OR their bits: the reference would too)
    for f in fields:
        plan = [(f.big, f.shift, f.mask, f.kind, f.scale, f.offset,
                 f.to_raw if f.kind in (codec._LINEAR_INT, codec._FLOAT) else None)]
        packer = enc.Packer(plan, length)
        assert packer.native
        v = _value(data.draw, f)
        assert bytes(packer.pack((v,))) == _reference(length, [f], [v]), (f, v)
    plans = [(f.big, f.shift, f.mask, f.kind, f.scale, f.offset,
              f.to_raw if f.kind in (codec._LINEAR_INT, codec._FLOAT) else None) for f in fields]
    values = [_value(data.draw, f) for f in fields]
    assert bytes(enc.Packer(plans, length).pack(values)) == _reference(length, fields, values)


@pytest.mark.parametrize("enc", MODULES, ids=IDS)
@settings(max_examples=300, deadline=None)
@given(length=st.integers(2, 8), base=st.integers(0, 15), frames=st.integers(1, 40),
       data=st.data())
def test_seal_writes_the_e2e_library_counter_and_crc(enc, length, base, frames, data):
    """``Sender.seal`` over a run of frames (its counter wrapping) gives the bytes of the
    library's protection of the same payloads, for any payload bytes and DataIDList."""
    ids = e2e.data_id_list(16 * base)
    fast, ref = enc.Sender(0x300, False, ids), enc.Sender(0x300, False, ids)
    for _ in range(frames):
        payload = data.draw(st.binary(min_size=length, max_size=length))
        word = int.from_bytes(payload, "little")
        got = fast.seal(word & 0xFFFFFFFF, word >> 32, length)
        buf = bytearray(payload)
        want = ref.protect(buf)
        assert got == want
        assert type(got[2]) is bytearray
        # and the library itself, directly (not through protect)
        lib = bytearray(payload)
        lib[1] = (lib[1] & 0xF0) | ((fast.counter - 1) % 16)
        e2e_p02_protect(lib, ids, length=length, increment_counter=False)
        assert bytes(got[2]) == bytes(lib)
        assert e2e.check_crc(got[2], ids)


@pytest.mark.parametrize("enc", MODULES, ids=IDS)
def test_the_crc_table_is_crc8h2f(enc):
    """The table against a bitwise CRC8H2F: AUTOSAR's check value of "123456789" is 0xDF."""
    table = enc.CRC8H2F_TABLE
    crc = 0xFF
    for b in b"123456789":
        crc = table[crc ^ b]
    assert crc ^ 0xFF == 0xDF
