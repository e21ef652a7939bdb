"""Tyre calibration from a run with known torques (the seed's s.4.3 and Fig. 3), and the
open-loop model check (its Figs. 6-7).

Input: the measured wheel speeds and loads (a CAN log of the input frames, read through the
daemon's own input path: :func:`read_log_inputs`) and a table of the known wheel torques
and the reference vehicle speed (``time, vx, torque_FL .. torque_RR``; the injector's truth CSV, or
a test-rig run with torque hubs and an optical speed sensor). For each wheel-speed sample
(order FL, FR, RL, RR):

* wheel acceleration ``domega/dt`` from the measured speeds (Savitzky-Golay derivative);
* tyre force from the wheel equation (eq. 1/7), as the observer computes it:
  ``Fx = (T - Iw domega/dt - M_rr) / Rl``, ``Rl = R0 - Fz/kz`` (eq. 2), so ``mu = Fx / Fz``;
* slip (the corrected eq. 3) ``g = (omega Rr - vx) / max(|vx|, v_floor)``, ``Rr = R0 - 0.28 Fz/kz``
  (eq. 4) with the reference ``vx``.

:func:`fit` then fits the odd simplified Burckhardt law (eq. 6) per axle, ``c1, c2, c3`` front and
rear, and optionally the effective free radius ``R0`` (which shifts ``Rr`` and ``Rl``; ``kz`` is
kept, as it would move the lever arm ``Rl`` five times more than ``Rr``) and/or the rolling-radius
factor ``f`` of eq. 4 (which moves ``Rr`` only, in proportion to the load), with
``scipy.optimize.least_squares`` (soft-L1 loss) on the mu residual. Samples below ``min_speed``
(slip ill-conditioned), degraded wheel speeds (0 = below the sensor's range) and torque transients
(where the tyre's relaxation makes force lag slip: the evaluation's definition) are left out.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .config import Config, WheelSpeedTiming
from .errors import CalibrationError, TorqueObserverError
from .files import save_png
from .model import (
    ROLLING_RADIUS_FACTOR,
    WHEELS,
    Burckhardt,
    VehicleModel,
    friction_array,
    loaded_radius,
    radii_array,
    reading_lag,
    rolling_moment_array,
    slip_array,
)
from .tuning import Tuning, recommend, wheel_speed_noise

AXLES = ("front", "rear")
AXLE_OF = (0, 0, 1, 1)  #: wheel index -> axle index


@dataclass
class Samples:
    """Measured wheel speeds and loads with the known torques, at the wheel-speed sample times.

    ``t`` (n,) [s]; ``omega``, ``load``, ``torque`` (n, 4) [rad/s, N, N m]; ``vx`` (n,) [m/s]
    reference speed.
    """

    t: np.ndarray
    omega: np.ndarray
    load: np.ndarray
    torque: np.ndarray
    vx: np.ndarray
    truth_t: np.ndarray | None = None  #: the torque table's own times (transient detection)
    truth_torque: np.ndarray | None = None


#: a fit is refused below this many usable wheel samples (2 s of four wheels at 100 Hz, above
#: the speed floor and outside torque steps: fewer leave the three coefficients per axle to the
#: prior and to noise)
MIN_USED = 200
#: a fit whose law explains less of the measured mu's variance than this is refused: the data
#: do not follow a tyre law (corrupted log, truth of another run); a clean simulator run gives
#: 0.99, the uncalibrated preset on it 0.89
MIN_R2 = 0.8
#: a log whose input frames were dropped (wrong length, out of range, E2E) or whose lines were
#: unparsable beyond this share is refused: what is left is not the run the truth describes
MAX_DROPPED = 0.02


#: a truth table must span this share of the log's samples (it is held constant outside)
MIN_TRUTH_COVER = 0.95


@dataclass
class LogQuality:
    """What the daemon's input path refused while reading a calibration log."""

    #: frames read, less those of IDs the configuration does not map (other ECUs' frames, an
    #: accelerometer it does not use): they must not dilute the share of refused inputs
    frames: int = 0
    dropped: int = 0  #: input frames dropped (DLC, range, E2E) and error frames
    skipped_lines: int = 0  #: unparsable candump text lines

    @property
    def dropped_share(self) -> float:
        total = self.frames + self.skipped_lines
        return (self.dropped + self.skipped_lines) / total if total else 0.0


def read_truth_csv(path: str | Path) -> dict[str, np.ndarray]:
    """A truth table (CSV with a header) as column -> array."""
    p = Path(path)
    try:
        with p.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as err:
        reason = err.strerror if isinstance(err, OSError) else "not UTF-8 text"
        raise CalibrationError(f"cannot read {p}: {reason or err}") from err
    except csv.Error as err:
        raise CalibrationError(f"{p}: not a CSV table: {err}") from err
    if len(rows) < 3:
        raise CalibrationError(f"{p}: needs a header and at least two rows")
    head = rows[0]
    need = ["time", "vx", *(f"torque_{w}" for w in WHEELS)]
    missing = [c for c in need if c not in head]
    if missing:
        raise CalibrationError(f"{p}: missing column(s) {', '.join(missing)}")
    values = []
    for n, r in enumerate(rows[1:], start=2):
        if not r:
            continue
        if len(r) != len(head):
            raise CalibrationError(f"{p}: row {n} has {len(r)} cells, the header {len(head)}")
        try:
            values.append([float(x) for x in r])
        except ValueError as err:
            raise CalibrationError(f"{p}: row {n}: {err}") from err
    data = np.array(values, dtype=float)
    return {c: data[:, i] for i, c in enumerate(head)}


def read_log_inputs(
    cfg: Config, path: str | Path, quality: LogQuality | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The wheel-speed samples the daemon's observer gets from a CAN log, as replay feeds them.

    The log drives the daemon's :class:`~torque_observer.runtime.Core` through
    :func:`~torque_observer.replay.run_replay`, so decoding, E2E checks, the sample clock and the
    de-jitter are the daemon's own. Returns ``(t (n,) [s], omega (n, 4) [rad/s], load (n, 4)
    [N])``: each sample with the latest accepted loads (samples before the first load frame, and
    frames the daemon drops, give none). ``quality``, when given, receives what was refused.
    """
    from .codec import resolve
    from .errors import FileError
    from .files import LogStats
    from .replay import log_frames, run_replay
    from .runtime import Core, Sample

    p = Path(path)
    if not p.exists():
        raise CalibrationError(f"log {p} not found")
    samples: list[Sample] = []
    cores: list[Core] = []
    stats = LogStats()

    def on_tick(core: Core, _: Any) -> None:
        if not cores:
            cores.append(core)

    try:
        mapping = resolve(cfg)
        res = run_replay(cfg, log_frames(p, mapping, stats), lambda frame: None,
                         on_sample=samples.append, on_tick=on_tick, mapping=mapping)
    except FileError as err:
        raise CalibrationError(str(err)) from err
    except TorqueObserverError:
        raise  # the configuration's own errors keep their key paths
    except (OSError, ValueError) as err:
        raise CalibrationError(f"cannot read the log {p}: {err}") from err
    if quality is not None:
        quality.frames = res.frames_in
        quality.skipped_lines = stats.skipped
        if cores:
            st = cores[0].stats
            quality.frames -= st.unknown_ids
            quality.dropped = st.dlc_errors + st.range_errors + st.e2e_errors + st.error_frames
    if len(samples) < 10:
        raise CalibrationError(f"{p}: fewer than 10 wheel-speed samples with loads")
    return (np.array([s.t for s in samples]), np.array([s.omega for s in samples]),
            np.array([s.load for s in samples]))


def check_trust(result: Fit, quality: LogQuality | None = None) -> None:
    """Raise :class:`CalibrationError` with the reason when the fit cannot be trusted: too few
    usable samples (:data:`MIN_USED`), R^2 below :data:`MIN_R2`, or a log with more than
    :data:`MAX_DROPPED` of its input frames refused."""
    if quality is not None and quality.dropped_share > MAX_DROPPED:
        raise CalibrationError(
            f"not trusted: {100 * quality.dropped_share:.1f} % of the log's frames were refused "
            f"({quality.dropped} dropped, {quality.skipped_lines} unparsable lines; at most "
            f"{100 * MAX_DROPPED:g} %)")
    if result.n_used < MIN_USED:
        raise CalibrationError(f"not trusted: only {result.n_used} usable wheel samples (need "
                               f"{MIN_USED}): record a longer run above the speed floor")
    if not result.r2 >= MIN_R2:
        raise CalibrationError(f"not trusted: R^2 {result.r2:.4f} < {MIN_R2:g} (the measured mu "
                               f"does not follow a tyre law: a corrupted log, or the truth of "
                               f"another run?)")


def reading_lags(cfg: Config, omega: np.ndarray) -> np.ndarray:
    """``(n,)`` [s] how long before its time stamp each wheel-speed sample (``omega`` (n, 4)
    [rad/s]) was the wheels' speed, by ``observer.wheel_speed_timing`` (the observer's own
    :func:`~torque_observer.model.reading_lag` at the wheels' mean speed; zeros by default)."""
    o = cfg.observer.wheel_speed_timing
    mean = np.abs(np.asarray(omega, dtype=float)).mean(axis=1)
    return np.array([reading_lag(float(w), o.latency, o.window, o.teeth) for w in mean])


def samples_from(
    t: np.ndarray, omega: np.ndarray, load: np.ndarray, truth: Mapping[str, np.ndarray],
    time_offset: float = 0.0, lag: np.ndarray | None = None,
) -> Samples:
    """Pair measured samples with the torque table (interpolated at ``t - time_offset``, less
    each sample's ``lag`` [s] (:func:`reading_lags`) when given: a reading then meets the speed
    and torques of the time it describes, as the observer's published speed does)."""
    tt = np.asarray(truth["time"], dtype=float)
    inside = float(np.mean((t - time_offset >= tt.min()) & (t - time_offset <= tt.max())))
    if inside < MIN_TRUTH_COVER:
        raise CalibrationError(
            f"the truth covers {100 * inside:.0f} % of the log's samples (t {tt.min():.2f}-"
            f"{tt.max():.2f} s; the log {float(t[0]):.2f}-{float(t[-1]):.2f} s): not the same run?")
    tq_tab = np.column_stack([np.asarray(truth[f"torque_{w}"], dtype=float) for w in WHEELS])
    at = t - time_offset if lag is None else t - time_offset - lag
    tq = np.column_stack([np.interp(at, tt, tq_tab[:, i]) for i in range(4)])
    vx = np.interp(at, tt, np.asarray(truth["vx"], dtype=float))
    return Samples(t=np.asarray(t, dtype=float), omega=np.asarray(omega, dtype=float),
                   load=np.asarray(load, dtype=float), torque=tq, vx=vx,
                   truth_t=tt + time_offset, truth_torque=tq_tab)


def wheel_acceleration(t: np.ndarray, omega: np.ndarray, window: float = 0.05) -> np.ndarray:
    """``domega/dt`` [rad/s^2] (n, 4): Savitzky-Golay (quadratic) over ~``window`` seconds
    (any signal sampled at ``t`` along its first axis: also the reference speed's ``dvx/dt``,
    :func:`.calibrate_static.tyre_force`)."""
    from scipy.signal import savgol_filter

    dt = float(np.median(np.diff(t)))
    n = max(5, round(window / dt) | 1)
    if n >= len(t):
        return np.gradient(omega, t, axis=0)
    return np.asarray(savgol_filter(omega, n, 2, deriv=1, delta=dt, axis=0))


@dataclass
class Fit:
    """A calibration result."""

    front: Burckhardt
    rear: Burckhardt
    free_radius: float  #: [m]
    vertical_stiffness: float  #: [N/m]
    rms: float  #: RMS of the mu residual over the used samples [-]
    r2: float  #: coefficient of determination of mu [-]
    rms_axle: tuple[float, float]
    r2_axle: tuple[float, float]
    n_used: int
    fit_radius: bool
    prior_rms: float  #: the same residual with the configuration's own law (uncalibrated)
    prior_r2: float
    rolling_radius_factor: float = ROLLING_RADIUS_FACTOR  #: [-] of eq. 4
    fit_factor: bool = False
    #: the ``observer.wheel_speed_timing`` the readings were paired with (None: the drives' differ)
    timing: WheelSpeedTiming | None = None
    # for plots
    slip: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 4)))
    mu: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 4)))
    used: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 4), dtype=bool))

    def snippet(self, comment: str = "", tuning: Tuning | None = None,
                observer: Sequence[str] = ()) -> str:
        """A YAML snippet for the observer configuration (merge into the vehicle and tire keys,
        and with ``tuning`` the observer's theta and smoother recommended for the run's
        wheel-speed noise; ``observer``: more lines of its ``observer:`` mapping, indented,
        e.g. :meth:`.calibrate_balance.BalanceFit.snippet_lines`)."""
        lines = [f"# {c}" for c in comment.splitlines()] if comment else []
        lines.append(f"# fit: RMS mu residual {self.rms:.4f} (uncalibrated {self.prior_rms:.4f}), "
                     f"R^2 {self.r2:.4f} (uncalibrated {self.prior_r2:.4f}), "
                     f"{self.n_used} wheel samples")
        if self.fit_radius or self.fit_factor:
            lines.append("vehicle:")
        if self.fit_radius:
            lines.append(f"  free_radius: {self.free_radius:.5f}  # m, effective R0")
        if self.fit_factor:
            lines.append(f"  rolling_radius_factor: {self.rolling_radius_factor:.4f}"
                         "  # Rr = R0 - factor Fz/kz (eq. 4)")
        lines.append("tire:")
        for name, law in (("front", self.front), ("rear", self.rear)):
            lines.append(f"  {name}: {{c1: {law.c1:.5f}, c2: {law.c2:.4f}, c3: {law.c3:.5f}}}")
        if self.timing is not None:
            t = self.timing
            lines.append(f"  calibrated_timing: {{latency: {t.latency:g}, window: {t.window:g}, "
                         f"teeth: {t.teeth}}}  # observer.wheel_speed_timing of the fit")
        if tuning is not None:
            lines += [f"observer:  # for the measured wheel-speed noise {tuning.sigma:.4f} rad/s "
                      f"(docs/design.md, \"Tuning from the wheel-speed noise\")",
                      f"  theta: {tuning.theta:g}",
                      f"  smoothing: {tuning.smoothing:g}",
                      f"  smoothing_band: {tuning.smoothing_band:g}"]
        if observer:
            lines += ([] if tuning is not None else ["observer:"]) + list(observer)
        return "\n".join(lines) + "\n"


def _rr_factor(cfg: Config) -> float:
    return float(getattr(cfg.vehicle, "rolling_radius_factor", ROLLING_RADIUS_FACTOR))


def _prior_residuals(x: np.ndarray, laws: Any, weight: float) -> np.ndarray:
    """The prior's residuals: each axle's ``c1``, ``c2`` (relative, in log) and ``c3`` from the
    configuration's laws ``laws[axle]``, times ``weight``; ``x`` starts with the six of them."""
    pr = []
    for a in (0, 1):
        c1, c2, c3 = x[3 * a: 3 * a + 3]
        p0 = laws[a]
        pr += [math.log(c1 / p0.c1), math.log(c2 / p0.c2), c3 - p0.c3]
    return weight * np.array(pr)


def _slip_mu(
    s: Samples, domega: np.ndarray, cfg: Config, r0: float, kz: float, factor: float
) -> tuple[np.ndarray, np.ndarray]:
    """(slip, measured mu) per sample and wheel for an effective R0 [m], kz [N/m], eq. 4 factor."""
    v = cfg.vehicle
    iw = np.asarray(v.wheel_inertia, dtype=float)
    fz = np.maximum(s.load, 1.0)
    rl, rr = radii_array(r0, fz, kz, factor)
    m_rr = rolling_moment_array(s.omega, fz, rl, v.rolling_resistance)
    fx = (s.torque - iw * domega - m_rr) / rl
    g = slip_array(s.omega, rr, s.vx, cfg.observer.v_floor)
    return g, fx / fz


def usable(s: Samples, min_speed: float = 3.0) -> np.ndarray:
    """(n, 4) mask: moving, wheel speed measured (> 0), outside torque transients."""
    from .metrics import transient_mask

    ok = (np.abs(s.vx) >= min_speed)[:, None] & (s.omega > 0.0) & np.isfinite(s.torque)
    if s.truth_t is not None and s.truth_torque is not None:
        ok &= ~transient_mask(s.t, s.truth_t, s.truth_torque)[:, None]
    # the first and last samples' derivative is one-sided
    ok[:3] = False
    ok[-3:] = False
    return ok


def _r2(res: np.ndarray, y: np.ndarray) -> float:
    ss = float(np.sum((y - y.mean()) ** 2))
    return 1.0 - float(np.sum(res**2)) / ss if ss > 0 else math.nan


def fit(
    s: Samples, cfg: Config, *, fit_radius: bool = False, fit_factor: bool = False,
    min_speed: float = 5.0,
    max_slip: float = 0.5, prior_weight: float = 0.3,
) -> Fit:
    """Fit ``c1, c2, c3`` per axle (and optionally ``R0`` and the eq. 4 factor) to the run ``s``.

    One run usually covers a few operating points (a steady stop: zero and one braking slip), where
    the three coefficients are not separately identifiable; a weak prior towards the configured
    law (``prior_weight`` per coefficient, on log c1, log c2 and c3) decides what the data leave
    open, and costs next to nothing where the data speak.
    """
    return fit_drives([(s, cfg, 1.0)], cfg, fit_radius=fit_radius, fit_factor=fit_factor,
                      min_speed=min_speed, max_slip=max_slip, prior_weight=prior_weight)


def fit_drives(
    drives: Sequence[tuple[Samples, Config, float]], prior: Config, *,
    fit_radius: bool = False, fit_factor: bool = False, min_speed: float = 5.0,
    max_slip: float = 0.5, prior_weight: float = 0.3,
) -> Fit:
    """One law per axle (and optionally one relative ``R0`` and one eq. 4 factor) over several
    drives: the one fitter, which :func:`fit` calls with one drive.

    ``drives``: each drive's samples, its configuration (its car's radius, inertia, rolling
    resistance) and its weight. A drive's residuals are scaled so that its share of the fit is
    its weight's share, whatever its length (with one drive the scale is 1: the single-drive
    fit). The prior pulls towards ``prior``'s law; the returned RMS and R^2 are over all used
    samples, unweighted; ``slip``, ``mu`` and ``used`` are the drives' stacked.
    """
    from .extras import require

    require("scipy", what="calibrate")
    from scipy.optimize import least_squares

    if not drives:
        raise CalibrationError("no drive to fit")
    prep = []
    for s, cfg, w in drives:
        domega = wheel_acceleration(s.t, s.omega)
        base = usable(s, min_speed)
        g0, mu0 = _slip_mu(s, domega, cfg, cfg.vehicle.free_radius,
                           cfg.vehicle.vertical_stiffness, _rr_factor(cfg))
        base &= np.abs(g0) <= max_slip
        prep.append((s, cfg, w, domega, base, g0, mu0))
    n_all = sum(int(p[4].sum()) for p in prep)
    if n_all < 20:
        which = "the run needs" if len(drives) == 1 else "the drives need"
        raise CalibrationError(f"only {n_all} usable wheel samples (need 20): {which} more "
                               f"time above {min_speed:g} m/s outside torque steps")
    w_all = sum(p[2] for p in prep if p[4].any())
    scale = [math.sqrt(p[2] / w_all * n_all / int(p[4].sum())) if p[4].any() else 0.0
             for p in prep]
    laws = (prior.tire.front, prior.tire.rear)
    fa_0 = _rr_factor(prior)
    x0 = [laws[0].c1, laws[0].c2, laws[0].c3, laws[1].c1, laws[1].c2, laws[1].c3]
    lo = [0.05, 1.0, 0.0] * 2
    hi = [2.5, 500.0, 1.5] * 2
    if fit_radius:
        x0, lo, hi = [*x0, 1.0], [*lo, 0.97], [*hi, 1.03]
    if fit_factor:
        x0, lo, hi = [*x0, fa_0], [*lo, 0.0], [*hi, 1.0]

    Vector = Sequence[float] | np.ndarray

    def unpack(x: Vector) -> tuple[Burckhardt, Burckhardt, float, float | None]:
        k = 6
        rel = 1.0
        fa = None
        if fit_radius:
            rel, k = float(x[k]), k + 1
        if fit_factor:
            fa = float(x[k])
        return Burckhardt(x[0], x[1], x[2]), Burckhardt(x[3], x[4], x[5]), rel, fa

    def slip_mu(x: Vector, p: tuple[Any, ...]) -> tuple[np.ndarray, np.ndarray]:
        s, cfg, _, domega, _, g0, mu0 = p
        if not (fit_radius or fit_factor):
            return g0, mu0
        _, _, rel, fa = unpack(x)
        return _slip_mu(s, domega, cfg, cfg.vehicle.free_radius * rel,
                        cfg.vehicle.vertical_stiffness, _rr_factor(cfg) if fa is None else fa)

    def drive_residuals(x: Vector, p: tuple[Any, ...]) -> list[np.ndarray]:
        f, r, _, _ = unpack(x)
        g, mu = slip_mu(x, p)
        base = p[4]
        return [friction_array(g[base[:, i], i], f if AXLE_OF[i] == 0 else r)
                - mu[base[:, i], i] for i in range(4)]

    def residuals(x: np.ndarray) -> np.ndarray:
        out = [sc * e for p, sc in zip(prep, scale, strict=True)
               for e in drive_residuals(x, p)]
        if prior_weight > 0:
            out.append(_prior_residuals(x, laws, prior_weight))
        return np.concatenate(out)

    x0a = np.clip(np.array(x0, dtype=float), lo, hi)
    sol = least_squares(residuals, x0a, bounds=(lo, hi), loss="soft_l1", f_scale=0.02,
                        x_scale="jac")
    f, r, rel, fa = unpack(sol.x)
    per = [drive_residuals(sol.x, p) for p in prep]
    mus = []
    for p in prep:
        _, mu = slip_mu(sol.x, p)
        mus.append([mu[p[4][:, i], i] for i in range(4)])
    res_all = np.concatenate([e for d in per for e in d])
    mu_used = np.concatenate([m for d in mus for m in d])
    prior_res = np.concatenate([
        friction_array(p[5][p[4][:, i], i], laws[AXLE_OF[i]]) - p[6][p[4][:, i], i]
        for p in prep for i in range(4)])
    mu0_used = np.concatenate([p[6][p[4][:, i], i] for p in prep for i in range(4)])
    rms_axle, r2_axle = [], []
    for a in (0, 1):
        ra = np.concatenate([d[i] for d in per for i in range(4) if AXLE_OF[i] == a])
        ya = np.concatenate([m[i] for m in mus for i in range(4) if AXLE_OF[i] == a])
        rms_axle.append(float(np.sqrt(np.mean(ra**2))) if ra.size else math.nan)
        r2_axle.append(_r2(ra, ya) if ra.size else math.nan)
    stacked = [slip_mu(sol.x, p) for p in prep]
    timings = {c.observer.wheel_speed_timing for _, c, _ in drives}
    return Fit(
        front=f, rear=r, free_radius=prior.vehicle.free_radius * rel,
        vertical_stiffness=prior.vehicle.vertical_stiffness,
        rms=float(np.sqrt(np.mean(res_all**2))), r2=_r2(res_all, mu_used),
        rms_axle=(rms_axle[0], rms_axle[1]), r2_axle=(r2_axle[0], r2_axle[1]),
        n_used=n_all, fit_radius=fit_radius,
        rolling_radius_factor=fa_0 if fa is None else fa, fit_factor=fit_factor,
        prior_rms=float(np.sqrt(np.mean(prior_res**2))), prior_r2=_r2(prior_res, mu0_used),
        slip=np.vstack([g for g, _ in stacked]), mu=np.vstack([m for _, m in stacked]),
        used=np.vstack([p[4] for p in prep]),
        timing=timings.pop() if len(timings) == 1 else None,
    )


def recommend_tuning(s: Samples, min_speed: float = 5.0) -> tuple[Tuning | None, int]:
    """The observer tuning for the run's wheel-speed noise (:mod:`.tuning`), measured on the
    samples the fit uses (above ``min_speed`` [m/s], outside torque steps), and the number of
    second differences behind it; ``None`` when too few qualify or the speeds show no noise."""
    sigma, n = wheel_speed_noise(s.t, s.omega, usable(s, min_speed))
    return (recommend(sigma) if sigma > 0 else None), n


def apply_fit(tree: Mapping[str, Any], result: Fit) -> dict[str, Any]:
    """The configuration tree with the fitted tyre laws (and radius) in place."""
    import copy

    data = copy.deepcopy(dict(tree))
    data["tire"] = {
        "front": {"c1": result.front.c1, "c2": result.front.c2, "c3": result.front.c3},
        "rear": {"c1": result.rear.c1, "c2": result.rear.c2, "c3": result.rear.c3},
    }
    if result.timing is not None:
        t = result.timing
        data["tire"]["calibrated_timing"] = {"latency": t.latency, "window": t.window,
                                             "teeth": t.teeth}
    veh = dict(data.get("vehicle") or {})
    if result.fit_radius:
        veh["free_radius"] = result.free_radius
    if result.fit_factor:
        veh["rolling_radius_factor"] = result.rolling_radius_factor
    data["vehicle"] = veh
    return data


# ------------------------------------------------------------------------ open-loop check


@dataclass
class OpenLoop:
    """The seed's model driven by the known torques and measured loads (no observer feedback)."""

    t: np.ndarray
    omega: np.ndarray  #: (n, 4) [rad/s]
    vx: np.ndarray  #: [m/s]
    force: np.ndarray  #: (n, 4) [N]


def open_loop(
    model: VehicleModel, s: Samples, t0: float, t1: float, max_step: float = 0.005
) -> OpenLoop:
    """Integrate eq. 7 from the measured state at ``t0`` to ``t1`` with the known torques.

    Stiff (the tyre slope over vx): Radau. Starts from the reference ``vx`` and the measured wheel
    speeds at ``t0``; the loads are the measured ones, interpolated.
    """
    from scipy.integrate import solve_ivp

    tq_t, tq = s.t, s.torque
    k0 = int(np.searchsorted(s.t, t0))
    y0 = [*s.omega[k0], float(s.vx[k0])]

    def inputs(t: float) -> tuple[list[float], list[float]]:
        fz = [float(np.interp(t, s.t, s.load[:, i])) for i in range(4)]
        trq = [float(np.interp(t, tq_t, tq[:, i])) for i in range(4)]
        return fz, trq

    def rhs(t: float, y: np.ndarray) -> list[float]:
        fz, trq = inputs(t)
        dom, dvx = model.derivatives(list(y[:4]), float(y[4]), fz, trq)
        return [*dom, dvx]

    te = s.t[(s.t >= s.t[k0]) & (s.t <= t1)]
    sol = solve_ivp(rhs, (float(te[0]), float(te[-1])), y0, method="Radau", t_eval=te,
                    rtol=1e-6, atol=1e-6, max_step=max_step)
    t = sol.t
    omega = sol.y[:4].T
    vx = sol.y[4]
    force = np.array([model.forces(omega[k], float(vx[k]), inputs(float(t[k]))[0])
                      for k in range(len(t))])
    return OpenLoop(t=t, omega=omega, vx=vx, force=force)


@dataclass
class OpenLoopCheck:
    """The open-loop check of a configured and a fitted law over one run (the seed's Figs. 6-7)."""

    runs: dict[str, OpenLoop]  #: label -> the model's run
    rms: dict[str, float]  #: label -> wheel-speed RMS error against the measured [rad/s]
    t0: float  #: [s] start
    t1: float  #: [s] end
    truth_force: np.ndarray | None  #: (n, 4) [N] the reference forces at the samples, if known


def open_loop_check(
    cfg: Config, fitted: Config, s: Samples, truth: Mapping[str, np.ndarray], until: float
) -> OpenLoopCheck:
    """Both laws' models driven by the known torques from the 4th sample until the reference
    speed last falls below ``until`` [m/s]; ``truth`` gives ``force_FL`` .. when it has them."""
    moving = np.nonzero(s.vx >= until)[0]
    t0, t1 = float(s.t[3]), float(s.t[moving[-1]]) if len(moving) else float(s.t[-1])
    runs = {
        "model, configured law": open_loop(cfg.model(), s, t0, t1),
        "model, fitted law": open_loop(fitted.model(), s, t0, t1),
    }
    rms = {}
    for name, ol in runs.items():
        k = np.clip(np.searchsorted(s.t, ol.t), 0, len(s.t) - 1)
        rms[name] = float(np.sqrt(np.mean((ol.omega - s.omega[k]) ** 2)))
    tf = None
    if all(f"force_{w}" in truth for w in WHEELS):
        tf = np.column_stack([np.interp(s.t, truth["time"], truth[f"force_{w}"]) for w in WHEELS])
    return OpenLoopCheck(runs, rms, t0, t1, tf)


def _plt() -> Any:
    from .extras import require

    require("matplotlib", what="calibrate --plots")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt: Any, fig: Any, path: str | Path, title: str) -> Path:
    """Title, lay out, write (80 dpi) and close a figure."""
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return save_png(plt, fig, Path(path))


def plot_fit(result: Fit, cfg: Config, path: str | Path, title: str = "") -> Path:
    """The seed's Fig. 3: measured mu vs slip per axle, the fitted law and the preset."""
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    laws = (result.front, result.rear)
    prior = (cfg.tire.front, cfg.tire.rear)
    for a in (0, 1):
        wi = [i for i in range(4) if AXLE_OF[i] == a]
        g = np.concatenate([result.slip[result.used[:, i], i] for i in wi])
        mu = np.concatenate([result.mu[result.used[:, i], i] for i in wi])
        ax[a].plot(g * 100, mu, ".", ms=2, alpha=0.4, color="0.4", label="measured")
        lo, hi = (float(g.min()), float(g.max())) if g.size else (-0.1, 0.1)
        span = max(abs(lo), abs(hi), 0.02) * 1.2
        gg = np.linspace(-span, span, 400)
        ax[a].plot(gg * 100, friction_array(gg, laws[a]), "r", lw=1.5,
                   label=f"fit c1={laws[a].c1:.3f} c2={laws[a].c2:.1f} c3={laws[a].c3:.3f}")
        ax[a].plot(gg * 100, friction_array(gg, prior[a]), "b--", lw=1.0,
                   label=f"config c1={prior[a].c1:.3f} c2={prior[a].c2:.1f} c3={prior[a].c3:.3f}")
        ax[a].set_xlabel("slip [%]")
        ax[a].set_ylabel("mu = Fx / Fz [-]")
        ax[a].set_title(f"{AXLES[a]} axle: RMS {result.rms_axle[a]:.4f}, "
                        f"R^2 {result.r2_axle[a]:.4f}", fontsize=9)
        ax[a].grid(True, alpha=0.3)
        ax[a].legend(fontsize=7, loc="best")
    return _save(plt, fig, path, title or "tyre fit (seed Fig. 3)")


def plot_open_loop(
    s: Samples, runs: Mapping[str, OpenLoop], path: str | Path, truth_force: np.ndarray | None,
    cfg: Config, title: str = "",
) -> Path:
    """The seed's Figs. 6-7: model wheel speeds and forces (known torques) vs measured.

    Per wheel (rows FL, FR, RL, RR): wheel speeds, their model - measured difference, and the tyre
    forces against the reference (or, without one, the force the known torque implies through
    the configured car's wheel equation: ``(T - Iw domega/dt) / Rl``, eq. 1 and 2).
    """
    plt = _plt()
    fig, ax = plt.subplots(4, 3, figsize=(14, 9), sharex=True)
    styles = ["r--", "b:", "g-."]
    ref_force = truth_force
    if ref_force is None:
        domega = wheel_acceleration(s.t, s.omega)
        v = cfg.vehicle
        rl = loaded_radius(v.free_radius, np.maximum(s.load, 1.0), v.vertical_stiffness)
        ref_force = (s.torque - np.asarray(v.wheel_inertia, dtype=float) * domega) / rl
    for i, w in enumerate(WHEELS):
        ax[i, 0].plot(s.t, s.omega[:, i], "k", lw=1.0, label="measured")
        ax[i, 2].plot(s.t, ref_force[:, i], "k", lw=1.0,
                      label="reference" if truth_force is not None else "from torque")
        for (name, ol), st in zip(runs.items(), styles, strict=False):
            k = np.clip(np.searchsorted(s.t, ol.t), 0, len(s.t) - 1)
            ax[i, 0].plot(ol.t, ol.omega[:, i], st, lw=1.0, label=name)
            ax[i, 1].plot(ol.t, ol.omega[:, i] - s.omega[k, i], st, lw=1.0, label=name)
            ax[i, 2].plot(ol.t, ol.force[:, i], st, lw=1.0, label=name)
        ax[i, 0].set_ylabel(f"{w} wheel speed [rad/s]", fontsize=8)
        ax[i, 1].set_ylabel(f"{w} model - measured [rad/s]", fontsize=8)
        ax[i, 2].set_ylabel(f"{w} force Fx [N]", fontsize=8)
        ax[i, 1].axhline(0.0, color="k", lw=0.5)
        for a in ax[i]:
            a.grid(True, alpha=0.3)
    for j in range(3):
        ax[0, j].legend(fontsize=7)
        ax[-1, j].set_xlabel("time [s]")
    return _save(plt, fig, path, title or "open-loop model check (seed Figs. 6-7)")

