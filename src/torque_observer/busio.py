"""Frame I/O on a python-can bus, with a lean path on SocketCAN.

python-can's :class:`~can.interfaces.socketcan.SocketcanBus` pays, per frame sent, a ``select``
for writability, a ``send`` and two logger calls (``log.getChild("tx")`` and ``debug``), and per
frame received a ``select`` and a ``recvmsg``. On a fast machine that is noise; on a slow in-car
computer, or in the emulated guest the vcan tests run in, the daemon's five estimate frames per
tick made python-can's send the largest cost of the loop (docs/daemon.md, "Frame I/O").

:class:`FrameIO` keeps python-can for opening the socket, its filters, its error-frame mask and
its timestamps (``SO_TIMESTAMPNS``), and for every other interface; on a SocketCAN bus bound to
one interface it sends with one non-blocking ``send`` and receives with one non-blocking
``recvmsg`` (after a ``select`` only when it has to wait: draining a queue costs one system
call per frame). Errors are python-can's:
:class:`can.CanOperationError` with the ``errno`` as ``error_code``; a full transmit queue is
``ENOBUFS`` or ``EAGAIN`` instead of python-can's errno-less "Transmit buffer full".

On the lean path the socket's receive queue is asked for :data:`RX_BUFFER` bytes
(``SO_RCVBUFFORCE`` where the process may, else ``SO_RCVBUF``, which the kernel caps at
``net.core.rmem_max``), and the kernel's count of the frames it dropped because that queue was
full comes with every frame (``SO_RXQ_OVFL``): :attr:`FrameIO.dropped`. A frame the kernel drops
never reaches the daemon, so without that count a lost wheel-speed frame would look like the
sender's fault (an alive-counter jump).

The frame layouts are Linux's ``struct can_frame`` (16 bytes: ``can_id``, ``len``, pad, res,
``len8_dlc``, 8 data bytes) and ``struct canfd_frame`` (72 bytes: ``can_id``, ``len``,
``flags``, two reserved bytes, 64 data bytes), from ``linux/can.h``.
"""

from __future__ import annotations

import contextlib
import select
import socket
import struct
from typing import Any

import can

CAN_EFF_FLAG = 0x80000000
CAN_RTR_FLAG = 0x40000000
CAN_ERR_FLAG = 0x20000000
CANFD_BRS = 0x01
CANFD_ESI = 0x02
CANFD_FDF = 0x04
CAN_MTU = 16
CANFD_MTU = 72
SO_TIMESTAMPNS = 35  #: also SCM_TIMESTAMPNS (asm-generic/socket.h)
SO_RXQ_OVFL = 40  #: the socket's dropped-frame count as a control message (asm-generic/socket.h)
SO_RCVBUFFORCE = 33  #: SO_RCVBUF beyond net.core.rmem_max, with CAP_NET_ADMIN
#: [bytes] the receive queue the lean path asks for: the kernel doubles it for its own
#: bookkeeping and charges each CAN frame ~767 bytes: 2731 frames measured on vcan0, 1.4 s of
#: a 1800 frames/s flood on an input ID (docs/daemon.md, "Flood on SocketCAN")
RX_BUFFER = 1 << 20

_HEADER = struct.Struct("=IBBBB")  # can_id, len, flags (FD) / pad, res0, res1 (len8_dlc)
_TIMESPEC = struct.Struct("@ll")
_DROPS = struct.Struct("@I")
_ANCILLARY = socket.CMSG_SPACE(_TIMESPEC.size) + socket.CMSG_SPACE(_DROPS.size)
_FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)


def pack_frame(msg: can.Message) -> bytes:
    """The SocketCAN bytes of ``msg`` (what python-can's ``build_can_frame`` writes)."""
    can_id = msg.arbitration_id
    if msg.is_extended_id:
        can_id |= CAN_EFF_FLAG
    if msg.is_remote_frame:
        can_id |= CAN_RTR_FLAG
    if msg.is_error_frame:
        can_id |= CAN_ERR_FLAG
    data = bytes(msg.data)
    if msg.is_fd:
        flags = CANFD_FDF | (CANFD_BRS if msg.bitrate_switch else 0) | (
            CANFD_ESI if msg.error_state_indicator else 0)
        length = next(n for n in _FD_LENGTHS if n >= len(data))
        return _HEADER.pack(can_id, length, flags, 0, msg.dlc) + data.ljust(64, b"\0")
    length = msg.dlc if msg.is_remote_frame else len(data)
    return _HEADER.pack(can_id, length, 0, 0, msg.dlc) + data.ljust(8, b"\0")


def unpack_frame(frame: bytes, stamp: float, msg_flags: int = 0,
                 channel: str | None = None) -> can.Message:
    """A :class:`can.Message` of SocketCAN bytes (what python-can's ``capture_message`` builds)."""
    can_id, length, flags, _res0, _res1 = _HEADER.unpack_from(frame)
    extended = bool(can_id & CAN_EFF_FLAG)
    remote = bool(can_id & CAN_RTR_FLAG)
    is_fd = len(frame) == CANFD_MTU
    return can.Message(
        timestamp=stamp, channel=channel,
        arbitration_id=can_id & (0x1FFFFFFF if extended else 0x7FF),
        is_extended_id=extended, is_remote_frame=remote,
        is_error_frame=bool(can_id & CAN_ERR_FLAG), is_fd=is_fd,
        is_rx=not msg_flags & socket.MSG_DONTROUTE,
        bitrate_switch=bool(flags & CANFD_BRS), error_state_indicator=bool(flags & CANFD_ESI),
        dlc=length, data=b"" if remote else frame[8:8 + length],  # a remote frame has none
    )


def _control(ancillary: list[tuple[int, int, bytes]]) -> tuple[float, int]:
    """What a received frame's control messages carry: the kernel's stamp [s] (0.0 without:
    the core's time checks treat it as python-can's default) and the kernel's count of frames
    this socket's full receive queue dropped (``SO_RXQ_OVFL``: a running total since the
    socket opened; -1 without, the kernel sends it only once there was a drop)."""
    stamp, drops = 0.0, -1
    for level, kind, data in ancillary:
        if level != socket.SOL_SOCKET:
            continue
        if kind == SO_TIMESTAMPNS:
            sec, nsec = _TIMESPEC.unpack_from(data)
            stamp = sec + nsec * 1e-9
        elif kind == SO_RXQ_OVFL and len(data) >= _DROPS.size:
            drops = int(_DROPS.unpack_from(data)[0])
    return stamp, drops


def _grow_receive_queue(sock: socket.socket, size: int) -> int:
    """Ask for a ``size``-byte receive queue (forced where permitted); the size the kernel
    gave [bytes], as ``SO_RCVBUF`` reads it (twice the request, or twice rmem_max)."""
    try:
        sock.setsockopt(socket.SOL_SOCKET, SO_RCVBUFFORCE, size)
    except OSError:  # no CAP_NET_ADMIN (the hardened service): capped at net.core.rmem_max
        with contextlib.suppress(OSError):
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, size)
    try:
        return int(sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF))
    except OSError:
        return 0


class FrameIO:
    """``send(msg)`` and ``recv(timeout)`` with :class:`can.BusABC`'s meaning, lean on SocketCAN.

    The lean path needs a SocketCAN bus bound to one interface whose filters, if any, are in
    the kernel (python-can's ``_is_filtered``); anything else goes through the bus unchanged.
    """

    def __init__(self, bus: can.BusABC) -> None:
        self.bus = bus
        sock = getattr(bus, "socket", None)
        self.lean = (
            type(bus).__name__ == "SocketcanBus" and isinstance(sock, socket.socket)
            and bool(getattr(bus, "channel", "")) and (
                getattr(bus, "_is_filtered", False) or not getattr(bus, "filters", None))
        )
        self._sock: Any = sock if self.lean else None
        self._channel = str(getattr(bus, "channel", "")) or None
        #: frames the kernel dropped from the full receive queue since the socket opened (the
        #: latest count a frame carried; 0 until one does, always 0 off the lean path)
        self.dropped = 0
        self.receive_queue = 0  #: [bytes] the receive queue's size (0: not known)
        if self.lean and isinstance(sock, socket.socket):  # (lean implies it; for the types)
            self.receive_queue = _grow_receive_queue(sock, RX_BUFFER)
            with contextlib.suppress(OSError):
                sock.setsockopt(socket.SOL_SOCKET, SO_RXQ_OVFL, 1)

    def send(self, msg: can.Message) -> None:
        if not self.lean:
            self.bus.send(msg, timeout=None)
            return
        data = pack_frame(msg)
        try:
            sent = self._sock.send(data, socket.MSG_DONTWAIT)
        except OSError as err:
            raise can.CanOperationError(f"Failed to transmit: {err.strerror}", err.errno) from err
        if sent != len(data):  # a datagram socket sends all or nothing; never seen
            raise can.CanOperationError(f"Failed to transmit: {sent} of {len(data)} bytes")

    def recv(self, timeout: float | None) -> can.Message | None:
        if not self.lean:
            return self.bus.recv(timeout)
        sock = self._sock
        if timeout is None or timeout > 0:
            try:
                ready, _, _ = select.select([sock], [], [], timeout)
            except OSError as err:
                raise can.CanOperationError(f"Failed to receive: {err.strerror}",
                                            err.errno) from err
            if not ready:
                return None
        try:
            frame, ancillary, flags, _addr = sock.recvmsg(CANFD_MTU, _ANCILLARY,
                                                          socket.MSG_DONTWAIT)
        except BlockingIOError:
            return None
        except OSError as err:
            raise can.CanOperationError(f"Error receiving: {err.strerror}", err.errno) from err
        stamp, drops = _control(ancillary)
        if drops > self.dropped:
            self.dropped = drops
        return unpack_frame(frame, stamp, flags, self._channel)
