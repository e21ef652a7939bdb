"""The Magic Formula presets against the observer's Burckhardt presets: close, but not the same."""

from __future__ import annotations

import math

import numpy as np
import pytest

from torque_observer.model import SURFACES as BURCKHARDT
from torque_observer.sim.tyre import SURFACES, peak


def burckhardt_peak(name: str) -> tuple[float, float]:
    b = BURCKHARDT[name]
    g = np.linspace(0.0, 1.0, 20001)[1:]
    mu = b.c1 * (1 - np.exp(-b.c2 * g)) - b.c3 * g
    i = int(np.argmax(mu))
    if mu[i] - mu[-1] < 0.02 * mu[i]:  # no real maximum (ice): where 98 % is reached
        i = int(np.argmax(mu >= 0.98 * mu[i]))
    return float(mu.max()), float(g[i])


def test_same_surface_names() -> None:
    assert set(SURFACES) == set(BURCKHARDT)


@pytest.mark.parametrize("name", sorted(BURCKHARDT))
def test_peak_within_10_percent_of_burckhardt(name: str) -> None:
    mu_b, slip_b = burckhardt_peak(name)
    mu_m, slip_m = peak(SURFACES[name])
    assert mu_m == pytest.approx(mu_b, rel=0.10)
    assert slip_m == pytest.approx(slip_b, rel=0.10)


@pytest.mark.parametrize("name", sorted(BURCKHARDT))
def test_a_different_law(name: str) -> None:
    """The low-slip stiffness differs by more than 10 %: the mismatch is real."""
    b = BURCKHARDT[name]
    mf = SURFACES[name]
    k_mf = mf.slip_stiffness(mf.fz0) / mf.fz0
    assert abs(k_mf / (b.c1 * b.c2 - b.c3) - 1.0) > 0.10


def test_odd_and_saturating() -> None:
    mf = SURFACES["dry_asphalt"]
    for k in (0.01, 0.1, 0.5, 1.0):
        assert mf.force(-k, 4000.0) == pytest.approx(-mf.force(k, 4000.0))
    forces = [mf.force(k, 4000.0) for k in np.linspace(0, 1, 101)]
    assert max(forces) < 1.2 * 4000.0
    assert all(math.isfinite(f) for f in forces)


def test_load_dependence() -> None:
    """Peak mu falls slightly with load; the force still grows with load; scale scales it."""
    mf = SURFACES["dry_asphalt"]
    mu_lo, _ = peak(mf, 2500.0)
    mu_hi, _ = peak(mf, 6000.0)
    assert mu_hi < mu_lo
    assert mf.force(0.1, 6000.0) > mf.force(0.1, 2500.0)
    assert mf.force(0.1, 4000.0, 0.7) == pytest.approx(0.7 * mf.force(0.1, 4000.0))
