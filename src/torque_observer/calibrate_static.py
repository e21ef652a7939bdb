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
        ]

    def snippet_lines(self) -> list[str]:
        """The ``static_load`` block, indented for the snippet's ``observer:`` mapping."""
        return [f"  static_load:  # calibrate --static-load: {self.n_quiet} samples not "
                f"accelerating, {self.n_fit} in the fit, level road",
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


def pitch_response(dt: float, f: np.ndarray, hz: float, damping: float) -> np.ndarray:
    """``f`` (uniformly sampled every ``dt`` [s]) through ``H(s) = (w^2 + 2 z w s) / (s^2 +
    2 z w s + w^2)`` (bilinear transform), at rest at ``f[0]`` at the start."""
    from scipy.signal import bilinear, lfilter

    w = 2.0 * math.pi * hz
    b, a = bilinear([2.0 * damping * w, w * w], [1.0, 2.0 * damping * w, w * w], fs=1.0 / dt)
    f0 = float(f[0])
    return f0 + np.asarray(lfilter(b, a, f - f0))


def fit_static_load(s: Samples, cfg: Config, truth: Mapping[str, np.ndarray]) -> StaticLoadFit:
    """The level share ``s0`` and the ratio ``h / L`` of the run ``s`` (module docstring).
    Raises :class:`CalibrationError` when the run has too few samples not accelerating or too
    few with a tyre force."""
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
    return StaticLoadFit(
        front_share=s0, sigma=sigma, share_scatter=sd, n_quiet=nq, transfer=transfer,
        transfer_sigma=t_sigma, transfer_se=se, n_fit=n, n_force=nf,
        force=(float(fg.min()), float(fg.max())),
        residual=float(math.sqrt(float(res @ res) / n)),
        quasi_static_residual=float(math.sqrt(float(qres @ qres) / n)),
        intercept=float(coef[0]), pitch_hz=float(sol.x[0]), pitch_damping=float(sol.x[1]))
