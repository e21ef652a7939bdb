"""The lean frame I/O's receive queue on a kernel vcan0: its size, and the kernel's count of the
frames a full queue dropped (``SO_RXQ_OVFL``), against what was sent.

The daemon's own socket cannot be inspected from outside; these measure the same calls on a
socket of their own (a python-can SocketcanBus with a kernel filter, as the daemon opens it),
so that what ``busio.FrameIO.dropped`` reports is held to a count the test knows.
"""

from __future__ import annotations

import errno
import socket
import struct
import time

import can
import pytest

from torque_observer.busio import RX_BUFFER, FrameIO

from .vcanlib import CHANNEL, record_figures

pytestmark = pytest.mark.vcan

PROBE_ID = 0x7A5  #: an ID nothing else in the suite sends
SENT = 6000  #: frames sent while nobody reads: more than the forced queue holds


def _sender() -> socket.socket:
    tx = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    tx.bind((CHANNEL,))
    return tx


def _send(tx: socket.socket, n: int, first: int = 0) -> None:
    for k in range(first, first + n):
        frame = struct.pack("=IB3x8s", PROBE_ID, 8, k.to_bytes(8, "little"))
        while True:
            try:
                tx.send(frame)
                break
            except OSError as err:  # the sender's own queue full: wait for vcan to take it
                if err.errno != errno.ENOBUFS:
                    raise
                time.sleep(0.0005)


def _fill(mode: str) -> dict[str, int]:
    """Send :data:`SENT` frames to a bus nobody reads, then read what it kept; one more frame
    after the queue is empty carries the kernel's drop count. ``mode``: "grown" (FrameIO as the
    daemon opens it, root here), "default" (python-can's queue) or "capped" (``SO_RCVBUF`` of
    RX_BUFFER alone: what the daemon gets without CAP_NET_ADMIN, capped at rmem_max)."""
    bus = can.Bus(interface="socketcan", channel=CHANNEL,
                  can_filters=[{"can_id": PROBE_ID, "can_mask": 0x7FF}])
    tx = _sender()
    try:
        sock = bus.socket
        default = sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
        if mode == "capped":
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RX_BUFFER)
        io = FrameIO(bus) if mode == "grown" else None
        queue = sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF) if io is None \
            else io.receive_queue
        _send(tx, SENT)
        time.sleep(0.5)  # vcan delivers in the sender's softirq; let it settle
        if io is None:  # the queue as it was, now read the lean way (the count asked for only
            io = FrameIO(bus)  # now: the kernel counted the drops all along)
        assert io.lean
        kept = []
        while (msg := io.recv(0.0)) is not None:
            kept.append(int.from_bytes(bytes(msg.data), "little"))
        _send(tx, 1, first=SENT)  # the marker: queued after the drain, it carries the count
        while True:  # (a frame the guest delivered late comes before it: kept too)
            msg = io.recv(2.0)
            assert msg is not None, "the frame after the drain never came"
            k = int.from_bytes(bytes(msg.data), "little")
            if k == SENT:
                break
            kept.append(k)
        return {"rcvbuf_default": default, "rcvbuf": queue, "kept": len(kept),
                "first_kept": kept[0] if kept else -1, "last_kept": kept[-1] if kept else -1,
                "dropped_reported": io.dropped}
    finally:
        tx.close()
        bus.shutdown()


def test_the_grown_queue_keeps_more_and_the_kernels_drop_count_is_exact() -> None:
    grown = _fill("grown")
    record_figures("receive queue on vcan0", {"grown": grown})
    # root in the guest: forced to RX_BUFFER, which the kernel reports doubled
    assert grown["rcvbuf"] == 2 * RX_BUFFER, grown
    # a full queue keeps the oldest frames and drops the newest, each dropped one counted
    assert grown["first_kept"] == 0 and grown["last_kept"] == grown["kept"] - 1, grown
    assert grown["kept"] < SENT, f"the queue never filled: send more than {SENT} ({grown})"
    assert grown["dropped_reported"] == SENT - grown["kept"], grown


def test_python_cans_default_queue_keeps_fewer() -> None:
    plain, capped, grown = _fill("default"), _fill("capped"), _fill("grown")
    record_figures("receive queue on vcan0, default and capped",
                   {"default": plain, "capped": capped, "grown": grown})
    assert plain["rcvbuf"] == plain["rcvbuf_default"] < capped["rcvbuf"] < grown["rcvbuf"], (
        plain, capped, grown)
    for got in (plain, capped):
        assert got["kept"] < SENT and got["dropped_reported"] == SENT - got["kept"], got
    # the queue holds frames in proportion to its size (the kernel charges each its truesize)
    assert plain["kept"] < capped["kept"] < grown["kept"], (plain, capped, grown)
    assert grown["kept"] >= 3 * plain["kept"], (plain, grown)
