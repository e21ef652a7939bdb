"""Shared fixtures of the daemon tests: the default configuration, the DBC, virtual buses."""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterator

import can
import pytest

from torque_observer.codec import PROJECT_DBC, InputEncoder, load_dbc, resolve
from torque_observer.config import DEFAULT_CONFIG, Config, load_config

_channels = itertools.count()


@pytest.fixture(scope="session")
def cfg() -> Config:
    return load_config(DEFAULT_CONFIG)


@pytest.fixture(scope="session")
def db():
    return load_dbc(PROJECT_DBC, "dbc")


@pytest.fixture
def mapping(cfg):
    return resolve(cfg)


@pytest.fixture
def inputs(db) -> InputEncoder:
    return InputEncoder(db)


@pytest.fixture
def channel() -> str:
    """A virtual-bus channel name no other test uses."""
    return f"to-test-{os.getpid()}-{next(_channels)}"


@pytest.fixture
def vbus(channel) -> Iterator[can.BusABC]:
    bus = can.Bus(interface="virtual", channel=channel)
    yield bus
    bus.shutdown()


@pytest.fixture(autouse=True)
def _no_leaked_virtual_channels():
    """Every virtual bus a test opens must be shut down by its end (python-can's leak check)."""
    from can.interfaces import virtual

    before = set(virtual.channels)
    yield
    leaked = {c for c in set(virtual.channels) - before if str(c).startswith("to-test-")}
    assert not leaked, f"virtual buses left open: {leaked}"
