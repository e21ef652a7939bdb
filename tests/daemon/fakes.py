"""A scripted bus on a fake monotonic clock: the live loop, deterministic and without sleeping."""

from __future__ import annotations

import errno
from collections.abc import Callable

import can


class FakeClock:
    def __init__(self) -> None:
        self.ns = 1_000_000_000

    def __call__(self) -> int:
        return self.ns

    @property
    def s(self) -> float:
        return self.ns / 1e9


class FakeBus:
    """``recv(timeout)`` advances the fake clock to the next scripted frame or by ``timeout``.

    ``frames`` are (t [s, fake monotonic], message or exception); exceptions are raised by recv.
    ``send_fault(t, frame)`` may return an exception for send to raise.
    """

    channel_info = "fake0"

    def __init__(self, clock: FakeClock, frames, send_fault: Callable | None = None) -> None:
        self.clock = clock
        self.script = sorted(frames, key=lambda e: e[0])
        self.sent: list[tuple[float, can.Message]] = []
        self.send_fault = send_fault
        self.closed = False

    def recv(self, timeout: float | None = None) -> can.Message | None:
        now = self.clock.ns
        limit = now + int((timeout or 0.0) * 1e9)
        if self.script and int(self.script[0][0] * 1e9) <= limit:
            t, item = self.script.pop(0)
            self.clock.ns = max(now, int(t * 1e9))
            if isinstance(item, BaseException):
                raise item
            item.timestamp = t + 1e6  # a realtime-like kernel timestamp, offset from monotonic
            return item
        self.clock.ns = limit
        return None

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if self.send_fault is not None:
            err = self.send_fault(self.clock.s, msg)
            if err is not None:
                raise err
        self.sent.append((self.clock.s, msg))

    def shutdown(self) -> None:
        self.closed = True


def op_error(code: int, what: str = "Failed to receive") -> can.CanOperationError:
    return can.CanOperationError(f"{what}: {errno.errorcode[code]}", code)
