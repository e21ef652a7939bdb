"""The car's level-road load share and load transfer ratio from a run with a reference speed
(``calibrate --static-load``).

Not in the seed. The tyres' forces act at the ground, the CG ``h`` above it, so on a level
road the front axle's share of the four wheel loads is, quasi-statically,

    share = s0 - (h / L) u,    u = sum Fx / (M g) = (dvx/dt + F_aero(vx) / M) / g

(``observer.static_load``: ``front_share`` = ``s0``, ``transfer`` = ``h / L``; docs/design.md
s.7, "The loads' offset"). The tyres' total force is what moves the load, not ``dvx/dt``: the
rolling resistance is a tyre force (in ``dvx/dt`` already), the drag acts on the body, so it is
added back (``0.5 rho CdA vx |vx|`` of the configured car). ``dvx/dt`` is the reference speed's
Savitzky-Golay derivative (:data:`DERIV_WINDOW`) on the truth table's own grid; the share is the
measured loads' (the daemon's input path, as the tyre fit reads them).

The body's pitch mode carries the load transfer with an overshoot and a rebound that last about a
second after every step of force (fitted 1.37 Hz, damping 0.4 on the simulated car): a run of
braking and releases has little time where the share is the quasi-static one. So the share is
fitted against ``y``, the force ``u`` through the suspension's response
``H(s) = (w^2 + 2 z w s) / (s^2 + 2 z w s + w^2)`` (a spring and damper carry the load: unit
gain at rest), on every sample after the first :data:`SETTLE` (the log's unknown start):
``share = s0 - (h/L) y``, ``s0`` and ``h/L`` by linear least squares for each ``(w, z)``, and
``(w, z)`` by nonlinear least squares on the residual (:func:`fit_static_load`).

* ``transfer``: the fit's ``h/L``; its sigma the least squares' standard error in quadrature
  with :data:`TRANSFER_FLOOR` of the ratio.
* ``front_share``: the samples where the car is not accelerating (``|dvx/dt| <=`` :data:`QUIET`:
  standing, cruising, coasting), each share corrected by ``h/L y`` (the drag, the rolling
  resistance and the pitch's rebound), averaged; its sigma their scatter over ``sqrt(n)``, the
  ratio's sigma times their mean ``|y|``, and :data:`SHARE_FLOOR`, in quadrature.

A run with fewer than :data:`MIN_QUIET` quiet samples, or fewer than :data:`MIN_FORCE` samples
beyond :data:`FORCE_LEVEL` of tyre force, is refused with what is missing.

The road must be level: a grade's ``g sin(grade)`` is a tyre force the speed's derivative does
not show, so it moves the share by ``-(h/L) sin(grade)`` unseen (docs/design.md s.7, "Its
condition"). The known torques see it (:func:`road_grade`): the wheels' force balance
``sum Fx / M - dvx/dt - F_aero / M = g sin(grade)``, ``Fx`` from the wheel equation as the tyre fit
computes it, read where the car moves outside torque transients and carried to the other samples
along the path travelled (a standing car stands where it stopped). The run is refused
(:meth:`StaticLoadFit.level_error`) when the grade so measured would move the share by more than
:data:`GRADE_SHARE` or ``h/L`` by more than :data:`GRADE_TRANSFER` of itself: the biases the linear
fit above makes of the grade's share term ``-(h/L) g sin(grade) / g``, computed, not corrected.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .calibrate import Samples, wheel_acceleration
from .config import Config
from .errors import CalibrationError
from .model import G

#: [s] window of the reference speed's derivative (quadratic Savitzky-Golay)
DERIV_WINDOW = 0.1
#: [s] the fit leaves out the log's first this long: the body's state there is unknown
SETTLE = 1.0
#: [Hz] the pitch mode's frequency is fitted within this range ...
PITCH_HZ = (0.3, 5.0)
#: ... and its damping ratio within this one
PITCH_DAMPING = (0.05, 2.0)
#: [m/s^2] the car is not accelerating: ``|dvx/dt|`` at most this (a coasting car's 0.23)
QUIET = 0.3
#: [m/s^2] the ratio needs samples with ``|u| g`` beyond this (a braking or an acceleration) ...
FORCE_LEVEL = 1.0
#: ... this many of them (0.4 s at 100 Hz)
MIN_FORCE = 40
#: the share needs this many samples not accelerating (0.4 s at 100 Hz)
MIN_QUIET = 40
#: [-] the least 1 sigma of the share the snippet states: what one drive cannot see, the load
#: sensors' zero drift between drives (temperature) and the level of the calibration road; the
#: figure the simulated car's hand-typed share states (docs/results/config/static-load.yaml).
#: It does not cover a payload or fuel change (up to ~0.03 on a passenger car): re-calibrate
SHARE_FLOOR = 0.002
#: [-] the least relative 1 sigma of the ratio: the CG height moves with payload and fuel (a few
#: cm of 0.55 m), and the suspension's compliance bends the quasi-static relation by a few %
TRANSFER_FLOOR = 0.05
#: [m/s] the force balance reads the grade where the reference speed is at least this
GRADE_SPEED = 2.0
#: [s] the grade read is a running mean over this long (the wheel equation's noise, 0.01 m/s^2)
GRADE_SMOOTH = 0.2
#: [m/s^2] the mass's (or the torques' scale's) error is fitted when the read samples' ``dvx/dt``
#: spreads by at least this (standard deviation; the simulated runs': 0.9-2.6)
GRADE_SPREAD = 0.3
#: the grade needs this many samples read (0.4 s at 100 Hz)
MIN_GRADE = 40
#: [-] a run is refused when its grade moves the share by more than this: half the share's floor
#: (0.47 % of grade under the samples not accelerating, at the simulated car's h/L)
GRADE_SHARE = 0.001
#: [-] ... or ``h/L`` by more than this share of itself: half the ratio's floor
GRADE_TRANSFER = 0.025


@dataclass
class StaticLoadFit:
    """A level-road load share and load transfer ratio measured on one run."""

    front_share: float  #: [-] s0
    sigma: float  #: [-] its stated 1 sigma
    share_scatter: float  #: [-] the quiet samples' corrected shares' standard deviation
    n_quiet: int  #: samples not accelerating
    transfer: float  #: [-] h / L
    transfer_sigma: float  #: [-] its stated 1 sigma
    transfer_se: float  #: [-] the least squares' standard error
    n_fit: int  #: samples in the ratio's fit
    n_force: int  #: ... of them beyond FORCE_LEVEL
    force: tuple[float, float]  #: [m/s^2] the fitted samples' ``u g`` range
    residual: float  #: [-] RMS of the fit's share residual
    quasi_static_residual: float  #: [-] the same without the pitch mode (``y = u``)
    intercept: float  #: [-] the fit's own intercept (s0 from every fitted sample)
    pitch_hz: float  #: [Hz] the fitted pitch mode
    pitch_damping: float  #: [-] its damping ratio
    #: [-] the road's grade (rise over run, from the force balance's :func:`road_grade`) averaged
    #: over the samples not accelerating: what the share reads
    grade: float = 0.0
    grade_range: tuple[float, float] = (0.0, 0.0)  #: [-] its least and most over the fit
    n_grade: int = 0  #: samples the force balance read it on
    #: [-] the force balance's ``e``: the car's mass over the configured, or the torques' scale,
    #: less 1 (:func:`road_grade`)
    grade_scale: float = 0.0
    grade_share: float = 0.0  #: [-] the share's bias the grade makes
    grade_transfer: float = 0.0  #: [-] the ratio's bias the grade makes

    @property
    def transfer_bias_pct(self) -> float:
        """[%] the ratio's bias the grade makes, of the ratio (inf for a zero ratio)."""
        if self.transfer == 0.0:
            return math.copysign(math.inf, self.grade_transfer)
        return 100.0 * self.grade_transfer / self.transfer

    def level_error(self) -> str | None:
        """Why the run is no level road for the share (one line), or None."""
        if self.n_grade < MIN_GRADE:
            return (f"static load: only {self.n_grade} samples to check the road's level on "
                    f"(need {MIN_GRADE}: moving at {GRADE_SPEED:g} m/s or more, outside torque "
                    "steps): record a level run with them, or leave out --static-load")
        if (abs(self.grade_share) <= GRADE_SHARE
                and abs(self.grade_transfer) <= GRADE_TRANSFER * abs(self.transfer)):
            return None
        return (f"static load: the road is not level: the known torques' force balance reads "
                f"a grade of {100 * self.grade:+.2f} % under the samples not accelerating "
                f"({100 * self.grade_range[0]:+.2f} to {100 * self.grade_range[1]:+.2f} % over "
                f"the fit), which moves the share by {self.grade_share:+.4f} (at most "
                f"{GRADE_SHARE:g}) and h/L by {self.transfer_bias_pct:+.1f} % "
                f"(at most {100 * GRADE_TRANSFER:g} %): record a run on a level road, or leave "
                "out --static-load")

    def summary(self) -> list[str]:
        """The lines ``calibrate`` prints."""
        return [
            f"static load on {self.n_quiet} samples not accelerating (|dvx/dt| <= {QUIET:g} "
            f"m/s^2): front share {self.front_share:.4f}, sigma {self.sigma:.4f} (their scatter "
            f"{self.share_scatter:.2g} over sqrt(n); at least {SHARE_FLOOR:g})",
            f"  load transfer on {self.n_fit} samples ({self.n_force} beyond {FORCE_LEVEL:g} "
            f"m/s^2; tyre force {self.force[0]:+.2f} to {self.force[1]:+.2f} m/s^2): h/L "
            f"{self.transfer:.4f}, sigma {self.transfer_sigma:.4f} (standard error "
            f"{self.transfer_se:.2g}; at least {100 * TRANSFER_FLOOR:g} %); the fit's intercept "
            f"{self.intercept:.4f}",
            f"  pitch mode {self.pitch_hz:.2f} Hz, damping {self.pitch_damping:.2f}: share "
            f"residual RMS {self.residual:.4f} (quasi-static {self.quasi_static_residual:.4f})",
            f"  road level: grade {100 * self.grade:+.2f} % under the samples not accelerating "
            f"({100 * self.grade_range[0]:+.2f} to {100 * self.grade_range[1]:+.2f} % over the "
            f"fit; the known torques' force balance on {self.n_grade} samples; the mass (or the "
            f"torques' scale) {100 * self.grade_scale:+.1f} % from the configured): share bias "
            f"{self.grade_share:+.4f}, h/L bias {self.transfer_bias_pct:+.1f} "
            f"% (at most {GRADE_SHARE:g}, {100 * GRADE_TRANSFER:g} %)",
        ]

    def snippet_lines(self) -> list[str]:
        """The ``static_load`` block, indented for the snippet's ``observer:`` mapping."""
        return [f"  static_load:  # calibrate --static-load: {self.n_quiet} samples not "
                f"accelerating, {self.n_fit} in the fit, level road (grade "
                f"{100 * self.grade:+.2f} %)",
                f"    front_share: {self.front_share:.4f}  # -, level share at no tyre force",
                f"    sigma: {self.sigma:.4f}  # -, 1 sigma, at least {SHARE_FLOOR:g}",
                f"    transfer: {self.transfer:.4f}  # -, h/L, least squares on the tyre force",
                f"    transfer_sigma: {self.transfer_sigma:.4f}  # -, 1 sigma, at least "
                f"{100 * TRANSFER_FLOOR:g} %"]


def tyre_force(s: Samples, cfg: Config, truth: Mapping[str, np.ndarray]) -> tuple[
        np.ndarray, np.ndarray, np.ndarray, float]:
    """``(time, u g, dvx/dt, shift)`` on the truth table's grid [s, m/s^2, m/s^2, s]: the tyres'
    total force over the mass from the reference speed's derivative plus the configured drag
    (module docstring); ``shift`` the samples' time less the table's."""
    tt = np.asarray(truth["time"], dtype=float)
    vx = np.asarray(truth["vx"], dtype=float)
    dv = wheel_acceleration(tt, vx, DERIV_WINDOW)
    veh = cfg.vehicle
    drag = 0.5 * veh.air_density * veh.drag_area * vx * np.abs(vx) / veh.mass
    shift = 0.0 if s.truth_t is None else float(s.truth_t[0] - tt[0])
    return tt, dv + drag, dv, shift


def _rise(sin: float) -> float:
    """The grade (rise over run) of a road whose ``sin(angle)`` is ``sin``."""
    return math.tan(math.asin(max(-1.0, min(1.0, sin))))


def road_grade(s: Samples, cfg: Config, f: np.ndarray, dv: np.ndarray) -> tuple[
        np.ndarray, np.ndarray, float]:
    """``(g sin(grade) [m/s^2] (n,), read (n,), scale)`` at the samples ``s``: the wheels' force
    balance ``sum Fx / M - f`` (``f``, ``dv`` (n,) [m/s^2] the tyre force the speed's derivative
    and the drag give, and that derivative: :func:`tyre_force`), ``Fx = (T - Iw domega/dt -
    M_rr) / Rl`` of the known torques (the tyre fit's wheel equation), read where the reference
    speed is at least :data:`GRADE_SPEED` outside torque transients (``read``).

    A configured mass (or a torque reference) off by ``e`` reads ``e dvx/dt`` more grade: 0.25
    m/s^2 at 5 % in a 5 m/s^2 braking, the grade under a standing car read just before it
    stopped. So ``scale`` (``e``) is fitted with a constant grade on the read samples, ``sum
    Fx / M - f = c + e dvx/dt`` (least squares; 0 when their ``dvx/dt`` spreads less than
    :data:`GRADE_SPREAD`), and the grade is ``(sum Fx / M - f - e dvx/dt) / (1 + e)``, a
    running mean over :data:`GRADE_SMOOTH`, carried to every other sample along the path
    travelled (held beyond the first and the last read). All zeros when fewer than
    :data:`MIN_GRADE` samples are read."""
    from .calibrate import _rr_factor, _slip_mu, usable

    v = cfg.vehicle
    _, mu = _slip_mu(s, wheel_acceleration(s.t, s.omega), cfg, v.free_radius,
                     v.vertical_stiffness, _rr_factor(cfg))
    gam = (mu * np.maximum(s.load, 1.0)).sum(axis=1) / v.mass - f
    read = usable(s, GRADE_SPEED).all(axis=1) & np.isfinite(gam)
    n = int(read.sum())
    if n < MIN_GRADE:
        return np.zeros(len(s.t)), read, 0.0
    scale = 0.0
    if float(dv[read].std()) >= GRADE_SPREAD:
        coef, *_ = np.linalg.lstsq(np.column_stack([np.ones(n), dv[read]]), gam[read],
                                   rcond=None)
        scale = float(coef[1])
    gam = (gam - scale * dv) / (1.0 + scale)
    dt = float(np.median(np.diff(s.t)))
    box = np.ones(max(1, round(GRADE_SMOOTH / dt)))
    g_read = (np.convolve(gam[read], box, mode="same")
              / np.convolve(np.ones(n), box, mode="same"))
    path = np.concatenate([[0.0], np.cumsum(0.5 * (np.abs(s.vx[1:]) + np.abs(s.vx[:-1]))
                                            * np.diff(s.t))])
    return np.interp(path, path[read], g_read), read, scale


def pitch_response(dt: float, f: np.ndarray, hz: float, damping: float) -> np.ndarray:
    """``f`` (uniformly sampled every ``dt`` [s]) through ``H(s) = (w^2 + 2 z w s) / (s^2 +
    2 z w s + w^2)`` (bilinear transform), at rest at ``f[0]`` at the start."""
    from scipy.signal import bilinear, lfilter

    w = 2.0 * math.pi * hz
    b, a = bilinear([2.0 * damping * w, w * w], [1.0, 2.0 * damping * w, w * w], fs=1.0 / dt)
    f0 = float(f[0])
    return f0 + np.asarray(lfilter(b, a, f - f0))


def fit_static_load(s: Samples, cfg: Config, truth: Mapping[str, np.ndarray], *,
                    check_level: bool = True) -> StaticLoadFit:
    """The level share ``s0`` and the ratio ``h / L`` of the run ``s`` (module docstring).
    Raises :class:`CalibrationError` when the run has too few samples not accelerating or too
    few with a tyre force, or (``check_level``) when its road is not level
    (:meth:`StaticLoadFit.level_error`)."""
    from .extras import require

    require("scipy", what="calibrate --static-load")
    from scipy.optimize import least_squares

    tt, f_tab, dv_tab, shift = tyre_force(s, cfg, truth)
    at = s.t - shift
    total = s.load.sum(axis=1)
    good = ((at >= tt[0]) & (at <= tt[-1]) & (total > 0.0) & (s.load > 0.0).all(axis=1)
            & (s.t - s.t[0] >= SETTLE))
    share = (s.load[:, 0] + s.load[:, 1]) / np.where(total > 0.0, total, 1.0)
    f = np.interp(at, tt, f_tab)
    dv = np.interp(at, tt, dv_tab)
    quiet = good & (np.abs(dv) <= QUIET)
    loaded = good & (np.abs(f) >= FORCE_LEVEL)
    nq, nf = int(quiet.sum()), int(loaded.sum())
    if nq < MIN_QUIET:
        raise CalibrationError(
            f"static load: only {nq} samples not accelerating (need {MIN_QUIET}: standing, "
            f"cruising or coasting, |dvx/dt| <= {QUIET:g} m/s^2, after the log's first "
            f"{SETTLE:g} s): record a level run with them, or leave out --static-load")
    if nf < MIN_FORCE:
        raise CalibrationError(
            f"static load: only {nf} samples beyond {FORCE_LEVEL:g} m/s^2 of tyre force (need "
            f"{MIN_FORCE}: a braking or an acceleration) for the load transfer: record a level "
            "run with one, or leave out --static-load")
    y_share = share[good]
    at_good = at[good]
    # the truth's grid from SETTLE before the first fitted sample: the response starts at rest
    dt = float(np.median(np.diff(tt)))
    t_grid = np.arange(max(float(tt[0]), float(at_good[0]) - SETTLE), float(tt[-1]) + dt, dt)
    f_grid = np.interp(t_grid, tt, f_tab)

    def linear(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        y = np.interp(at_good, t_grid, pitch_response(dt, f_grid, float(x[0]),
                                                      float(x[1]))) / G
        a = np.column_stack([np.ones(len(y)), -y])
        coef, *_ = np.linalg.lstsq(a, y_share, rcond=None)
        return coef, y_share - a @ coef, a

    sol = least_squares(lambda x: linear(x)[1], np.array([1.2, 0.3]),
                        bounds=([PITCH_HZ[0], PITCH_DAMPING[0]], [PITCH_HZ[1], PITCH_DAMPING[1]]),
                        x_scale=np.array([1.0, 0.1]))
    coef, res, a = linear(sol.x)
    n = len(y_share)
    cov = np.linalg.inv(a.T @ a) * float(res @ res) / max(n - 4, 1)
    transfer = float(coef[1])
    se = float(math.sqrt(cov[1, 1]))
    t_sigma = math.hypot(se, TRANSFER_FLOOR * abs(transfer))
    uq = -a[:, 1][quiet[good]]
    corrected = y_share[quiet[good]] + transfer * uq
    s0 = float(corrected.mean())
    sd = float(corrected.std(ddof=1))
    sigma = math.sqrt((sd / math.sqrt(nq)) ** 2 + (t_sigma * float(np.abs(uq).mean())) ** 2
                      + SHARE_FLOOR ** 2)
    fg = f[good]
    qs = np.column_stack([np.ones(n), -fg / G])
    qcoef, *_ = np.linalg.lstsq(qs, y_share, rcond=None)
    qres = y_share - qs @ qcoef
    # the grade's share term, -(h/L) g sin(grade) / g, through the same linear fit: the biases
    # it makes of the ratio and of the corrected quiet shares' mean
    gam, read, scale = road_grade(s, cfg, f, dv)
    d = -transfer * gam[good] / G
    bias, *_ = np.linalg.lstsq(a, d, rcond=None)
    grade_share = float(d[quiet[good]].mean() + bias[1] * uq.mean())
    sin_q = gam[quiet] / G
    fit = StaticLoadFit(
        front_share=s0, sigma=sigma, share_scatter=sd, n_quiet=nq, transfer=transfer,
        transfer_sigma=t_sigma, transfer_se=se, n_fit=n, n_force=nf,
        force=(float(fg.min()), float(fg.max())),
        residual=float(math.sqrt(float(res @ res) / n)),
        quasi_static_residual=float(math.sqrt(float(qres @ qres) / n)),
        intercept=float(coef[0]), pitch_hz=float(sol.x[0]), pitch_damping=float(sol.x[1]),
        grade=_rise(float(sin_q.mean())), grade_range=(_rise(float(gam[good].min() / G)),
                                                       _rise(float(gam[good].max() / G))),
        n_grade=int(read.sum()), grade_scale=scale, grade_share=grade_share,
        grade_transfer=float(bias[1]))
    why = fit.level_error() if check_level else None
    if why is not None:
        raise CalibrationError(why)
    return fit
