"""The lean SocketCAN frame I/O against python-can's own SocketCAN code as the reference.

The kernel side (a real vcan0, the kernel's timestamps) is in tests/vcan; here the byte layouts
and the socket calls, on a datagram socket pair standing in for the CAN socket.
"""

from __future__ import annotations

import os
import socket
import struct

import can
import pytest
from can.interfaces.socketcan.socketcan import build_can_frame, dissect_can_frame
from hypothesis import given
from hypothesis import strategies as st

from torque_observer.busio import (
    RX_BUFFER,
    SO_RXQ_OVFL,
    SO_TIMESTAMPNS,
    FrameIO,
    _control,
    pack_frame,
    unpack_frame,
)

FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)


@st.composite
def messages(draw: st.DrawFn) -> can.Message:
    fd = draw(st.booleans())
    extended = draw(st.booleans())
    ident = draw(st.integers(0, 0x1FFFFFFF if extended else 0x7FF))
    if fd:
        n = draw(st.sampled_from(FD_LENGTHS))  # the lengths a CAN FD frame can have
        data = draw(st.binary(min_size=n, max_size=n))
        return can.Message(arbitration_id=ident, is_extended_id=extended, is_fd=True,
                           bitrate_switch=draw(st.booleans()),
                           error_state_indicator=draw(st.booleans()), data=data)
    kind = draw(st.sampled_from(("data", "remote", "error")))
    if kind == "remote":
        return can.Message(arbitration_id=ident, is_extended_id=extended, is_remote_frame=True,
                           dlc=draw(st.integers(0, 8)))
    return can.Message(arbitration_id=ident, is_extended_id=extended,
                       is_error_frame=kind == "error", data=draw(st.binary(max_size=8)))


@given(messages())
def test_pack_writes_what_python_can_writes(msg: can.Message) -> None:
    assert pack_frame(msg) == build_can_frame(msg)


@given(messages(), st.floats(0, 2e9, allow_nan=False), st.booleans())
def test_unpack_reads_what_python_can_reads(msg: can.Message, stamp: float, local: bool) -> None:
    raw = build_can_frame(msg)
    got = unpack_frame(raw, stamp, socket.MSG_DONTROUTE if local else 0, "vcan0")
    can_id, length, _flags, data = dissect_can_frame(raw)
    assert got.arbitration_id == can_id & (0x1FFFFFFF if msg.is_extended_id else 0x7FF)
    assert got.dlc == length == msg.dlc
    assert bytes(got.data) == (b"" if msg.is_remote_frame else data[:length]) == bytes(msg.data)
    assert got.is_fd == msg.is_fd and got.is_extended_id == msg.is_extended_id
    assert got.is_remote_frame == msg.is_remote_frame
    assert got.is_error_frame == msg.is_error_frame
    assert got.bitrate_switch == msg.bitrate_switch
    assert got.error_state_indicator == msg.error_state_indicator
    assert got.is_rx is not local and got.timestamp == stamp and got.channel == "vcan0"
    assert got.equals(msg, timestamp_delta=None, check_channel=False, check_direction=False)
    if msg.is_fd:
        assert len(raw) == 72 and length in FD_LENGTHS


def test_the_kernel_stamp_is_read_from_its_control_message() -> None:
    ts = struct.pack("@ll", 1_765_000_000, 123_456_789)
    assert _control([(socket.SOL_SOCKET, SO_TIMESTAMPNS, ts)])[0] == pytest.approx(
        1_765_000_000.123456789, abs=1e-6)
    assert _control([(socket.SOL_SOCKET, 29, ts)])[0] == 0.0  # not SO_TIMESTAMPNS
    assert _control([]) == (0.0, -1)


class SocketcanBus:  # the name the lean path recognises; one end of a datagram socket pair
    def __init__(self, sock: socket.socket, *, filters=None, kernel_filtered=True) -> None:
        self.socket, self.channel = sock, "vcan0"
        self.filters, self._is_filtered = filters, kernel_filtered

    def send(self, msg, timeout=None):  # pragma: no cover - the lean path must not call it
        raise AssertionError("python-can's send was used")

    def recv(self, timeout=None):  # pragma: no cover
        raise AssertionError("python-can's recv was used")


@pytest.fixture
def pair():
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_DGRAM)
    yield a, b
    a.close()
    b.close()


def test_the_kernels_drop_count_is_read_from_its_control_message() -> None:
    count = struct.pack("@I", 1234)
    ts = struct.pack("@ll", 5, 0)
    assert _control([(socket.SOL_SOCKET, SO_TIMESTAMPNS, ts),
                     (socket.SOL_SOCKET, SO_RXQ_OVFL, count)]) == (5.0, 1234)
    assert _control([(socket.SOL_SOCKET, SO_TIMESTAMPNS, ts)])[1] == -1  # no count: none known
    assert _control([(socket.SOL_SOCKET + 1, SO_RXQ_OVFL, count)])[1] == -1  # another level


def test_the_lean_path_grows_its_receive_queue_and_asks_for_the_drop_count(pair) -> None:
    mine, _ = pair
    before = mine.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
    io = FrameIO(SocketcanBus(mine))
    assert io.dropped == 0
    assert mine.getsockopt(socket.SOL_SOCKET, SO_RXQ_OVFL) == 1
    # the kernel reports twice what was granted; forced (root) it is twice RX_BUFFER, else
    # capped by net.core.rmem_max, never below what the socket had
    assert io.receive_queue == mine.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
    assert io.receive_queue >= before
    if os.geteuid() == 0:
        assert io.receive_queue == 2 * RX_BUFFER


def test_lean_send_and_receive_on_a_datagram_socket(pair) -> None:
    mine, peer = pair
    io = FrameIO(SocketcanBus(mine))
    assert io.lean
    msg = can.Message(arbitration_id=0x200, is_extended_id=False, data=bytes(range(8)))
    io.send(msg)
    assert peer.recv(100) == build_can_frame(msg)
    assert io.recv(0.0) is None  # nothing queued: no wait, no error
    assert io.recv(0.01) is None  # waited, nothing came
    other = can.Message(arbitration_id=0x1ABCDEF, is_extended_id=True, data=b"\x01\x02")
    peer.send(build_can_frame(other))
    peer.send(build_can_frame(msg))
    got = [io.recv(0.0), io.recv(0.5)]
    assert [m.arbitration_id for m in got] == [0x1ABCDEF, 0x200]
    assert got[0].equals(other, timestamp_delta=None, check_channel=False,
                         check_direction=False)


def test_a_full_or_broken_socket_raises_python_cans_error_with_the_errno(pair) -> None:
    mine, peer = pair
    io = FrameIO(SocketcanBus(mine))
    peer.close()
    with pytest.raises(can.CanOperationError) as err:
        io.send(can.Message(arbitration_id=1, data=b"\0"))
    assert err.value.error_code is not None and err.value.error_code > 0
    mine.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1)
    mine.close()
    with pytest.raises(can.CanOperationError):
        io.recv(0.0)


def test_other_buses_and_software_filters_keep_python_can(pair) -> None:
    assert not FrameIO(SocketcanBus(pair[0], filters=[{"can_id": 1, "can_mask": 0x7FF}],
                                    kernel_filtered=False)).lean
    bus = can.Bus(interface="virtual", channel="busio-test")
    peer = can.Bus(interface="virtual", channel="busio-test")
    try:
        io = FrameIO(bus)
        assert not io.lean
        io.send(can.Message(arbitration_id=0x123, data=b"\x05"))
        got = peer.recv(1.0)
        assert got is not None and got.arbitration_id == 0x123
        peer.send(can.Message(arbitration_id=0x124, data=b"\x06"))
        back = io.recv(1.0)
        assert back is not None and back.arbitration_id == 0x124
    finally:
        bus.shutdown()
        peer.shutdown()
