"""The aided filter's split of the accelerometer's offset from the road grade, against a known
truth: a car held at a constant speed by the wheels' speed reference, the accelerometer reading
the truth's specific force plus its offset (docs/design.md s.6 signs).

Below ``min_speed`` the filter takes no force balance, so the kinematics and the speed reference
are all it has: what these tests show is what the two can observe (docs/design.md s.7).
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from torque_observer.model import G
from torque_observer.observer.aided import (
    AidState,
    aided_step,
    flat_posterior,
    grade_force,
    offset_taken,
    start,
)
from torque_observer.observer.params import AidParams, VehicleParams

SPEED = 1.5  # [m/s]: above the standstill test, below the force balance's min_speed
H = 0.01  # [s]
CAR = VehicleParams(
    mass=1500.0, inertia=(1.0,) * 4, r0=0.3, kz=2e5, rr_factor=1.0, c1=(1.2,) * 4,
    c2=(25.0,) * 4, c3=(0.5,) * 4, v_floor=1.0, pitch_gain=0.03,
)


def drive(a: AidParams, grade, offset, duration: float) -> list[tuple[float, AidState]]:
    """Hold the speed on the road ``grade(t)`` [rise over run] with the sensor's ``offset(t)``
    [m/s^2]: the specific force along the road is then ``g sin(grade)``, the sensor reads
    ``(1 + pitch_gain)`` times it plus the offset. Returns the filter's states over time."""
    wr = (SPEED,) * 4
    fz = (3700.0,) * 4
    s = start(a, SPEED, 0.0)
    out = []
    ax_prev = math.nan
    for k in range(1, round(duration / H) + 1):
        t = k * H
        f = G * math.sin(math.atan(grade(t)))
        ax = (1.0 + CAR.pitch_gain) * f + offset(t)
        s = aided_step(CAR, a, s, t, H, ax, ax if ax_prev != ax_prev else ax_prev, wr, fz,
                       (1.0, 1.0), SPEED)
        ax_prev = ax
        out.append((t, s))
    return out


def g_sin(grade: float) -> float:
    return G * math.sin(math.atan(grade))


def rise(t: float) -> float:
    """Flat for 10 s, then a 3 % rise over 3 s, then 3 %."""
    return 0.0 if t < 10.0 else 0.03 if t > 13.0 else 0.01 * (t - 10.0)


def test_a_rise_after_a_flat_start_is_grade_and_the_offset_stays():
    """The flat start's sum of grade and offset is offset; the rise that follows is a change
    of the sum, and goes to the grade (it walks far faster than the offset)."""
    a = AidParams()
    out = drive(a, rise, lambda t: 0.15, 20.0)
    flat = [s for t, s in out if 5.0 < t < 10.0]
    assert all(abs(grade_force(a, s)) < 0.005 and abs(s.off - 0.15 / 1.03) < 0.02 for s in flat)
    end = [s for t, s in out if t > 16.0]
    # the rise is sustained beyond twice grade_band: confirmed, the chassis row takes all of it
    assert all(abs(grade_force(a, s) - g_sin(0.03)) < 0.02 for s in end)
    assert all(abs(s.off - 0.15 / 1.03) < 0.02 for s in end)


def test_an_offset_drifting_while_the_road_rises_reads_as_grade():
    """Not observable within a drive: the sensor's offset drifting (a slow sinusoid as the
    simulator's, 0.1 m/s^2 over 120 s) changes the sum as a grade does; the grade then reads
    the rise plus the offset's change since the start, and the offset keeps the start's level."""
    def drift(t: float) -> float:
        return 0.05 + 0.1 * math.sin(2.0 * math.pi * t / 120.0)
    a = AidParams()
    out = drive(a, rise, drift, 20.0)
    for t, s in out:
        if t > 16.0:
            moved = (drift(t) - drift(0.0)) / 1.03
            assert moved > 0.05  # the case is a real one
            assert abs(grade_force(a, s) - g_sin(0.03) - moved) < 0.03
            assert abs(s.off - drift(0.0) / 1.03) < 0.03


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("against", [True, False])
def test_a_grade_from_the_start_is_grade_but_for_the_offsets_prior_share(sign, against):
    """Not observable: 8 % from the first sample reads as a sum, taken as offset (the road
    taken flat at start). A sum well beyond the offset's bound is not a flat road's: the two
    hypotheses' split (:func:`.aided.offset_taken`) takes the offset at its posterior mean on
    a grade, ~0, so the chassis row's grade is off by about the true offset (here 0.15, of
    either sign to the grade) and the offset's prior share, not by up to twice the bound (0.3)
    as when the bound's extreme was taken."""
    a = AidParams()
    off = (-0.15 if against else 0.15) * sign
    out = drive(a, lambda t: 0.08 * sign, lambda t: off, 5.0)
    s = out[-1][1]
    total = g_sin(0.08 * sign) + off / 1.03
    assert s.gam + s.off == pytest.approx(total, abs=0.02)
    assert flat_posterior(a, s.off) < 0.01
    # off by the true offset plus the offset's prior share of the sum (b^2 / 3 over its
    # variance, 0.08): 0.20 at most here, where the bound's extreme missed by 0.45
    k = a.offset_sigma ** 2 / 3.0 / (a.grade_prior ** 2 + a.grade_band ** 2)
    miss = abs(off) / 1.03 + k * abs(total)
    assert grade_force(a, s) == pytest.approx(g_sin(0.08 * sign), abs=miss + 0.02)


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("against", [True, False])
def test_with_the_level_share_the_start_before_the_loads_is_split_the_same(sign, against):
    """With the car's level load share the loads measure the offset, but not before their
    windows have run (here 0.46 s; the test's loads, constant, would then read a level road,
    so only the states before are looked at). Until then the start's sum is split as without
    them (:func:`.aided.grade_force`): a sum well
    beyond the offset's bound is grade but for the offset's prior share, so the chassis row's
    grade is off by about the true offset, not by the bound's extreme (0.45 here with the
    offset against the grade: the uphill stop's first second, "The grade stops against a
    pedal twin")."""
    a = AidParams(static_share=0.5)
    off = (-0.15 if against else 0.15) * sign
    before = [s for t, s in drive(a, lambda t: 0.08 * sign, lambda t: off, 1.0) if not s.loaded]
    s = before[-1]
    assert a.loads and len(before) >= 30
    total = g_sin(0.08 * sign) + off / 1.03
    assert s.gam + s.off == pytest.approx(total, abs=0.02)
    k = a.offset_sigma ** 2 / 3.0 / (a.grade_prior ** 2 + a.grade_band ** 2)
    miss = abs(off) / 1.03 + k * abs(total)
    assert grade_force(a, s) == pytest.approx(g_sin(0.08 * sign), abs=miss + 0.02)


def test_a_start_within_the_offsets_bound_stays_offset():
    """The flat road's start: a sum within the bound is offset, but for the grade hypothesis'
    small share (at most 0.0005 m/s^2 of grade at the bound itself)."""
    a = AidParams()
    for x in (0.0, 0.1, 0.2, 0.25, 0.3):
        for v in (x, -x):
            assert flat_posterior(a, v) > 0.999
            assert abs(v - offset_taken(a, v)) <= 0.0005
    # and a sum well beyond it is grade but for the offset's prior share (b^2 / 3 of the sum's
    # variance), monotonic in the sum
    taken = [x - offset_taken(a, x) for x in (0.3 + 0.01 * k for k in range(80))]
    assert taken[0] < 0.001 and taken[-1] > 0.9
    assert all(b > c for b, c in zip(taken[1:], taken[:-1], strict=True))
    assert taken[-1] == pytest.approx(1.09 * (1.0 - 0.03 / (0.36 + 0.0025)), abs=0.01)


def test_a_calibrated_offset_gives_the_grade_from_the_start():
    """What a user must do for a grade from the start: calibrate (or carry over) the offset;
    its small uncertainty leaves the grade within it."""
    a = AidParams(offset=0.1, offset_sigma=0.02)
    out = drive(a, lambda t: 0.08, lambda t: 0.1, 5.0)
    assert grade_force(a, out[-1][1]) == pytest.approx(g_sin(0.08), abs=0.03)


def test_a_short_excursion_of_the_sum_is_not_confirmed_as_grade():
    """The flat road's wander: a pitch transient moves the sum by up to 0.16 m/s^2 for at most
    0.6 s (docs/design.md s.7). One of 0.15 m/s^2 for 0.6 s keeps the band: the chassis row
    takes only what is beyond it, and nothing once it is over; the same for 3 s is a grade,
    and the band is released (the chassis row takes it whole)."""
    a = AidParams()

    def bump(length: float):
        return lambda t: 0.1 + (0.15 if 10.0 <= t < 10.0 + length else 0.0)
    short = drive(a, lambda t: 0.0, bump(0.6), 12.0)
    assert max(s.confirm for t, s in short) < 0.75
    assert all(abs(grade_force(a, s)) < 0.15 - a.grade_band + 0.02 for t, s in short)
    assert all(abs(grade_force(a, s)) < 0.005 for t, s in short if t > 11.5)
    long = drive(a, lambda t: 0.0, bump(3.0), 13.0)
    late = [s for t, s in long if 12.0 < t < 13.0]
    assert all(abs(grade_force(a, s) - 0.15 / 1.03) < 0.02 for s in late)


def test_a_grade_held_without_a_reference_is_taken_less_its_walk():
    """Without a speed reference (braking) the grade holds; the chassis row takes it less
    ``grade_rate sqrt(held)``, what it may have changed by since it was last seen."""
    a = AidParams()
    out = drive(a, rise, lambda t: 0.15, 16.0)
    s = out[-1][1]
    assert abs(grade_force(a, s) - g_sin(0.03)) < 0.02
    wr = (SPEED,) * 4
    fz = (3700.0,) * 4
    ax = (1.0 + CAR.pitch_gain) * g_sin(0.03) + 0.15
    t = out[-1][0]
    for k in range(1, 401):  # 4 s without a reference, the speed held by the kinematics
        s = aided_step(CAR, a, s, t + k * H, H, ax, ax, wr, fz, (1.0, 1.0), math.nan)
    assert s.gam == pytest.approx(g_sin(0.03), abs=0.02)
    assert grade_force(a, s) == pytest.approx(s.gam - a.grade_rate * 2.0, abs=0.01)



def _drive_with_loads(a: AidParams, grade: float, offset: float, duration: float
                      ) -> list[AidState]:
    """As :func:`drive` on a constant ``grade`` with a constant ``offset``, the loads the
    truth's: the tyres hold the car on the grade with ``sum Fx = M g sin(grade)``, which moves
    the front axle's share of the loads from the level share by ``-transfer sum Fx / (M g)``
    (the force at the ground, the CG above it). The filter's states while the loads have not
    yet measured the offset."""
    load = CAR.mass * G * math.cos(math.atan(grade))
    front = a.static_share - a.transfer * g_sin(grade) / G
    fz = (0.5 * front * load,) * 2 + (0.5 * (1.0 - front) * load,) * 2
    ax = (1.0 + CAR.pitch_gain) * g_sin(grade) + offset
    s = start(a, SPEED, 0.0)
    out = []
    for k in range(1, round(duration / H) + 1):
        s = aided_step(CAR, a, s, k * H, H, ax, ax, (SPEED,) * 4, fz, (1.0, 1.0), SPEED)
        if s.loaded:
            break
        out.append(s)
    return out

def _icy_lock(a: AidParams, s: AidState, grade: float, offset: float, mu: float) -> float:
    """The ceiling one sample of every wheel sliding at half the speed learns from the filter
    ``s`` on the road ``grade`` [rise over run], the truth's tyres braking at the sliding
    friction ``mu`` [-] of the loads, the sensor with its ``offset`` [m/s^2]: the sensor reads
    the tyres' specific force ``(1 + pitch_gain) sum Fx / M`` plus the offset whatever the
    grade, and the loads move to the front by ``transfer sum Fx / (M g)`` (docs/design.md s.6
    signs). The filter's ``min_speed`` is lowered for this sample so the ceiling is learnt at
    the test's speed (no force balance with the wheels sliding)."""
    load = CAR.mass * G * math.cos(math.atan(grade))
    fx = -mu * load
    front = a.static_share + a.transfer * mu * load / (CAR.mass * G)
    fz = (0.5 * front * load,) * 2 + (0.5 * (1.0 - front) * load,) * 2
    ax = (1.0 + CAR.pitch_gain) * fx / CAR.mass + offset
    wr = (0.5 * SPEED,) * 4
    t = s.t_ref + H
    lock = dataclasses.replace(a, min_speed=0.5 * SPEED)
    out = aided_step(CAR, lock, s, t, H, ax, ax, wr, fz, (1.0, 1.0), math.nan)
    return out.cap


@pytest.mark.parametrize(("grade", "off"), [(0.0, 0.25), (0.0, -0.25), (0.08, 0.0)])
def test_the_icy_ceiling_before_the_loads_takes_the_chassis_rows_offset(grade, off):
    """With the car's level load share, before the loads have measured the offset, the chassis
    row splits the start's sum by the two hypotheses' posterior (:func:`.aided.grade_force`);
    the friction ceiling of an icy lock reads the tyres' force with the same offset
    (:func:`.aided.row_offset`). On a flat road with an offset within its bound the sum is the
    offset, and the ceiling is the truth's sliding friction; on the 8 % grade with none it is off
    by the offset's prior share of the sum in friction. With the filter's own offset within its
    bound (the covariances' share of the sum, 0.2, and the loads' first measurements) the
    ceiling missed the truth's 0.1 by 0.006 on the flat road, by 0.016 on the grade."""
    a = AidParams(static_share=0.5)
    before = _drive_with_loads(a, grade, off, 1.0)
    s = before[-1]
    assert len(before) >= 30
    total = g_sin(grade) + off / 1.03
    assert s.gam + s.off == pytest.approx(total, abs=0.02)
    mu = 0.1
    k = a.offset_sigma ** 2 / 3.0 / (a.grade_prior ** 2 + a.grade_band ** 2)
    miss = (0.0 if grade == 0.0 else k * total) / G
    assert _icy_lock(a, s, grade, off, mu) == pytest.approx(mu, abs=miss + 0.003)


def test_the_flat_prior_decides_how_much_of_a_start_within_the_bound_is_offset():
    """A flat road, the sensor's offset 0.25 m/s^2 within its bound: with the default prior
    (``observer.flat_prior``, 0.999) the start's sum stays offset and the chassis row's grade is
    the truth's 0; with an even prior (0.5) the grade hypothesis takes its posterior share of
    the sum (0.3 of it here), a grade the road does not have."""
    truth = 0.0
    rows = {}
    for prior in (0.999, 0.5):
        a = AidParams(flat_prior=prior)
        s = drive(a, lambda t: truth, lambda t: 0.25, 5.0)[-1][1]
        assert s.off == pytest.approx(0.25 / 1.03, abs=0.01)
        rows[prior] = grade_force(a, s)
    assert rows[0.999] == pytest.approx(g_sin(truth), abs=0.005)
    assert rows[0.5] - g_sin(truth) > 0.05
