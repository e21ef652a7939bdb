"""Accuracy evaluation: scenarios -> CAN frames -> the daemon's replay path -> metrics and plots.

One evaluated run goes exactly the way the daemon's data goes: the injector generates the
scenario's input frames (:func:`torque_observer.inject.generate`: sensors, quantisation to the DBC,
jitter, drops), :func:`torque_observer.replay.run_replay` drives the daemon's own
:class:`~torque_observer.runtime.Core` with them on the log's clock, and the estimate frames it
emits are decoded with the DBC (:func:`torque_observer.codec.decode_estimates`). Nothing bypasses
the codec: the estimates carry the output DBC's resolution (0.25 N m, 0.5 N, 0.005 m/s) and the
tick's sample-and-hold, as a consumer on the bus would see them.

Alignment: each decoded estimate row is stamped with its frame time (the tick); the truth (1 kHz)
is interpolated linearly at those times. No latency is compensated: the error includes the input
latency, the wheel-speed sensor's window and the hold until the next tick, because a consumer of
the frames gets exactly that.

Definitions (docs/results.md repeats them): valid (scored) and established samples, the torque
and speed errors and % of peak are :mod:`torque_observer.metrics`' (the one definition the demo
and the tests share). On top of them, the evaluation reports:

* force errors: estimate - truth [N], per wheel, over the established samples (``mae``, ``peak``,
  ``bias``), as for the torques.
* time to converge: seconds from the first estimate until the speed error is within 0.1 m/s and
  every wheel's torque error within 5 % of its peak (at least 20 N m) for :data:`CONVERGE_HOLD` s.
* phantom torque: on the wheels the *truth* powertrain does not drive (rear for a front-driven
  car), over the valid samples with the truth brake released, the largest and the mean of
  ``max(0, |estimate| - |truth|)`` (the truth there is ~0); and the largest over the established
  such samples only (gear shifts out), and over the second half of the valid samples (the
  seed reports its fwd phantom "after 5th gear").
* time to converge starts at the first estimate: where a run starts coasting (torque ~0) and the
  observer initialises with zero torque, it is 0 by construction.
"""

from __future__ import annotations

import copy
import logging
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import metrics
from .config import Config, config_tree, merge_tree, parse_config
from .errors import ConfigError
from .files import display, output_dir, save_png, write_text
from .metrics import START_SKIP, error_stats, scored_mask
from .model import SURFACES, WHEELS

log = logging.getLogger(__name__)

CONVERGE_HOLD = 0.2  #: [s]
CONVERGE_SPEED = 0.1  #: [m/s]
CONVERGE_TORQUE = 0.05  #: of the wheel's peak torque
CONVERGE_TORQUE_MIN = 20.0  #: [N m]

#: The seed paper's figures for its cases (docs/design.md s.1), for the side-by-side table.
SEED_FIGURES: dict[str, str] = {
    "nominal-braking": "speed err ~0.1 m/s; force err ~5 daN front, -12 daN rear; "
    "torque err 'a few N m' (of ~1200-1250 N m front)",
    "worn-front-tires": "~250 N m torque underestimation (front c1 at 70 %)",
    "full-acceleration@awd": "~400 N m phantom torque on the rear wheels",
    "full-acceleration@fwd": "rear torque error <= 50 N m after 5th gear (front torques only)",
}


# ------------------------------------------------------------------------------ configuration


def requested_cases(
    names: Sequence[str], *, seed: bool = False, overlays: Sequence[str | Path] = ()
) -> list[Case]:
    """The cases to evaluate: the seed's (``seed``), the named scenarios (names or YAML paths),
    or every scenario; each with the scenario overlays merged under its own overrides (by
    :func:`merge_tree`, as configuration overlays)."""
    from .sim import list_scenarios

    scen_over: dict[str, Any] = {}
    for path in overlays:
        scen_over = merge_tree(scen_over, config_tree(path)[0])
    if seed:
        cases = seed_cases()
    else:
        names = list(names) or [n for n, _ in list_scenarios()]
        cases = [Case(n, Path(n).stem if n.endswith((".yaml", ".yml")) else n) for n in names]
    for case in cases:
        case.overrides = merge_tree(scen_over, case.overrides)
    if not cases:
        raise ConfigError([("", "no scenarios to evaluate")], None)
    return cases


def make_config(
    tree: Mapping[str, Any],
    source: str | None = None,
    *,
    drivetrain: str | None = None,
    theta: float | None = None,
    rate: float | None = None,
    surface: str | None = None,
    tire: Mapping[str, Any] | None = None,
) -> Config:
    """A validated :class:`Config` from a YAML tree with evaluation overrides applied.

    ``surface`` replaces the tyre law only when the tree names a single preset (``tire.surface``):
    explicit or per-axle coefficients (e.g. a calibration) are kept. ``tire`` replaces the whole
    ``tire`` section.
    """
    data = copy.deepcopy(dict(tree))
    if drivetrain is not None:
        data.setdefault("vehicle", {})["drivetrain"] = drivetrain
    obs = data.setdefault("observer", {}) or {}
    data["observer"] = obs
    if theta is not None:
        obs["theta"] = float(theta)
    if rate is not None:
        obs["rate_hz"] = float(rate)
    if tire is not None:
        data["tire"] = copy.deepcopy(dict(tire))
    elif (surface is not None and surface in SURFACES
          and set((data.get("tire") or {}).keys()) == {"surface"}):
        data["tire"] = {"surface": surface}
    return parse_config(data, source)


def scenario_overrides(
    rate: float | None = None, noise: float | None = None, seed: int | None = None,
    duration: float | None = None, extra: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Scenario-YAML overrides: wheel-speed/load frame rate [Hz], wheel-speed noise [rad/s]."""
    over: dict[str, Any] = copy.deepcopy(dict(extra or {}))
    sensors = over.setdefault("sensors", {})
    if rate is not None:
        period = 1.0 / float(rate)
        frames = sensors.setdefault("frames", {})
        frames.setdefault("cycle_times", {}).update({"WheelSpeeds": period, "WheelLoads": period})
    if noise is not None:
        sensors.setdefault("wheel_speed", {})["noise"] = float(noise)
    if not sensors:
        del over["sensors"]
    if seed is not None:
        over["seed"] = int(seed)
    if duration is not None:
        over["duration"] = float(duration)
    return over


# ------------------------------------------------------------------------------------ a run


@dataclass
class Run:
    """Decoded estimates beside the truth interpolated at their times. Order FL, FR, RL, RR.

    ``t`` [s]; ``speed``/``ref_speed`` [m/s]; ``torque``/``ref_torque`` [N m] and
    ``force``/``ref_force`` [N] as ``(n, 4)``; ``valid``, ``degraded``, ``brake`` (truth) bool.
    ``truth`` is the whole truth table (1 kHz) for plots.
    """

    label: str
    scenario: str
    t: np.ndarray
    speed: np.ndarray
    torque: np.ndarray
    force: np.ndarray
    valid: np.ndarray
    degraded: np.ndarray
    ref_speed: np.ndarray
    ref_torque: np.ndarray
    ref_force: np.ndarray
    brake: np.ndarray
    truth: dict[str, np.ndarray]
    undriven: tuple[bool, bool, bool, bool]  #: wheels the truth powertrain does not drive
    config: Config | None = None
    info: dict[str, Any] = field(default_factory=dict)
    #: EstimateConfidence (NaN / False where the output DBC has none): torque sigma [N m] and
    #: friction scale per axle (n, 2), the mismatch flag (n,)
    sigma: np.ndarray | None = None
    friction: np.ndarray | None = None
    mismatch: np.ndarray | None = None
    #: EstimateAdaptation (NaN where the output DBC has none): free-radius scales (n, 2)
    radius: np.ndarray | None = None


def radius_ratio_error(run: Run) -> np.ndarray:
    """The observer's front/rear rolling-radius ratio against the truth's, less 1 [-], at each
    estimate (n,): the configured radii (eq. 4) at the true loads, times the adapted free-radius
    scales, against the simulator's ``rolling_radius_*``; NaN without those or a config."""
    n = len(run.t)
    if run.config is None or run.radius is None or "rolling_radius_FL" not in run.truth:
        return np.full(n, math.nan)
    v = run.config.vehicle
    tt = run.truth["time"]

    def at(key: str) -> np.ndarray:
        return np.interp(run.t, tt, np.asarray(run.truth[key], dtype=float))

    def mean(a: str, b: str) -> np.ndarray:
        return 0.5 * (at(a) + at(b))

    rr_f = run.radius[:, 0] * v.free_radius - v.rolling_radius_factor * mean(
        "load_FL", "load_FR") / v.vertical_stiffness
    rr_r = run.radius[:, 1] * v.free_radius - v.rolling_radius_factor * mean(
        "load_RL", "load_RR") / v.vertical_stiffness
    true = mean("rolling_radius_FL", "rolling_radius_FR") / mean(
        "rolling_radius_RL", "rolling_radius_RR")
    return np.asarray((rr_f / rr_r) / true - 1.0)


def align(
    label: str, scenario: str, rows: Sequence[Mapping[str, Any]], truth: Mapping[str, np.ndarray],
    undriven: Sequence[bool] = (False, False, False, False), config: Config | None = None,
) -> Run:
    """Decoded estimate rows (:func:`~torque_observer.codec.decode_estimates`) vs the truth."""
    t = np.array([float(r["time"]) for r in rows])
    nan = math.nan

    def col(key: str) -> np.ndarray:
        return np.array([float(r.get(key, nan)) for r in rows])

    torque = np.column_stack([col(f"torque_{w}") for w in WHEELS]) if rows else np.zeros((0, 4))
    force = np.column_stack([col(f"force_{w}") for w in WHEELS]) if rows else np.zeros((0, 4))
    valid = np.array([bool(r.get("valid", False)) for r in rows], dtype=bool)
    degraded = np.array([bool(r.get("degraded", False)) for r in rows], dtype=bool)
    tt = np.asarray(truth["time"], dtype=float)

    def at(key: str) -> np.ndarray:
        return np.interp(t, tt, np.asarray(truth[key], dtype=float))

    brake_col = truth.get("brake")
    brake = (np.interp(t, tt, np.asarray(brake_col, dtype=float)) > 0.5 if brake_col is not None
             else np.zeros(len(t), dtype=bool))
    return Run(
        label=label, scenario=scenario, t=t, speed=col("speed"), torque=torque, force=force,
        valid=valid & np.isfinite(torque).all(axis=1) & np.isfinite(force).all(axis=1),
        degraded=degraded,
        ref_speed=at("vx"),
        ref_torque=np.column_stack([at(f"torque_{w}") for w in WHEELS]),
        ref_force=np.column_stack([at(f"force_{w}") for w in WHEELS]),
        brake=brake, truth={k: np.asarray(v) for k, v in truth.items()},
        undriven=tuple(bool(u) for u in undriven),  # type: ignore[arg-type]
        config=config,
        sigma=np.column_stack([col("sigma_front"), col("sigma_rear")]) if rows
        else np.zeros((0, 2)),
        friction=np.column_stack([col("friction_front"), col("friction_rear")]) if rows
        else np.zeros((0, 2)),
        mismatch=np.array([bool(r.get("mismatch", False)) for r in rows], dtype=bool),
        radius=np.column_stack([col("radius_front"), col("radius_rear")]) if rows
        else np.zeros((0, 2)),
    )


def replay_traffic(cfg: Config, messages: Iterable[Any]) -> list[dict[str, Any]]:
    """Input frames through the daemon's replay path; the estimate frames decoded with the DBC."""
    from .codec import dbc_path, decode_estimates, load_dbc
    from .replay import run_replay

    out: list[Any] = []
    run_replay(cfg, messages, out.append)
    db = load_dbc(dbc_path(cfg.can.output_dbc, cfg), "can.output_dbc")
    return decode_estimates(db, out)


def run_scenario(
    scenario: str | Path,
    cfg: Config,
    *,
    overrides: Mapping[str, Any] | None = None,
    label: str | None = None,
    traffic: Any = None,
) -> Run:
    """Generate a scenario's traffic (or reuse ``traffic``), replay it with ``cfg``, align."""
    from .inject import generate
    from .sim import load_scenario

    if traffic is None:
        sc = load_scenario(scenario, overrides)
        traffic = generate(sc)
    sc = traffic.scenario
    rows = replay_traffic(cfg, traffic.messages)
    dt = sc.vehicle.powertrain.drivetrain
    undriven = {"fwd": (False, False, True, True), "rwd": (True, True, False, False)}.get(
        dt, (False, False, False, False))
    run = align(label or sc.name, sc.name, rows, traffic.truth, undriven, cfg)
    run.info.update(
        drivetrain=cfg.vehicle.drivetrain, theta=cfg.observer.theta, rate=cfg.observer.rate_hz,
        car=dt, seed=traffic.seed, noise=sc.sensors.wheel_speed.noise,
        input_period=traffic.cycle_times.get("WheelSpeeds"),
    )
    return run


# ---------------------------------------------------------------------------------- metrics


def valid_mask(run: Run, start_skip: float = START_SKIP) -> np.ndarray:
    """The run's scored samples (:func:`torque_observer.metrics.scored_mask`)."""
    return scored_mask(run.t, run.valid, run.degraded, start_skip)


def established_mask(run: Run, start_skip: float = START_SKIP) -> np.ndarray:
    """The run's established samples (:func:`torque_observer.metrics.established_mask`)."""
    return metrics.established_mask(run.t, run.valid, run.degraded, run.truth, start_skip)


def convergence_time(
    t: np.ndarray, ok: np.ndarray, t_first: float, hold: float = CONVERGE_HOLD
) -> float:
    """Seconds from ``t_first`` until ``ok`` holds without a break for ``hold`` s (NaN: never)."""
    t = np.asarray(t, dtype=float)
    ok = np.asarray(ok, dtype=bool)
    start = None
    for k in range(len(t)):
        if t[k] < t_first:
            continue
        if ok[k]:
            if start is None:
                start = t[k]
            if t[k] - start >= hold:
                return float(start - t_first)
        else:
            start = None
    return math.nan


@dataclass(frozen=True)
class WheelMetrics(metrics.WheelAccuracy):
    """A wheel's torque figures (:class:`torque_observer.metrics.WheelAccuracy`) and forces."""

    force_mae: float  #: [N] established
    force_peak_err: float  #: [N] established
    force_bias: float  #: [N]


@dataclass
class Metrics:
    label: str
    scenario: str
    info: dict[str, Any]
    speed_max: float  #: [m/s]
    speed_rms: float  #: [m/s]
    converge: float  #: [s]
    wheels: list[WheelMetrics]
    phantom_max: float  #: [N m] over valid samples; NaN when every wheel is driven or never free
    phantom_mean: float  #: [N m]
    phantom_est_max: float  #: [N m] the same over established samples only
    phantom_late_max: float  #: [N m] over the valid samples of the run's second half
    n_valid: int
    n_established: int
    accuracy: metrics.Accuracy | None = field(default=None, repr=False)  #: the shared figures
    #: per axle (front, rear) over the scored samples: share [%] of wheel errors beyond 2 sigma,
    #: and RMS sigma over RMS error; share [%] of samples flagged mismatch; last friction scales
    beyond_2sigma: tuple[float, float] = (math.nan, math.nan)
    sigma_ratio: tuple[float, float] = (math.nan, math.nan)
    mismatch_pct: float = math.nan
    friction_end: tuple[float, float] = (math.nan, math.nan)

    @property
    def worst_torque_pct(self) -> float:
        vals = [w.torque_pct for w in self.wheels if math.isfinite(w.torque_pct)]
        return max(vals) if vals else math.nan


def compute_metrics(run: Run) -> Metrics:
    """All the metrics of one run: :func:`torque_observer.metrics.score` and the evaluation's
    own (forces, convergence, phantom torque; the module docstring)."""
    sp_err = run.speed - run.ref_speed
    tq_err = run.torque - run.ref_torque
    fx_err = run.force - run.ref_force
    acc = metrics.score(run.t, sp_err, tq_err, run.valid, run.degraded, run.truth)
    vm, em = acc.scored, acc.established
    wheels = []
    peaks = []
    for i, wa in enumerate(acc.wheels):
        peaks.append(wa.peak_torque)
        fmae, fpk, _ = error_stats(fx_err[:, i], em)
        fbias = float(np.mean(fx_err[em, i])) if em.any() else math.nan
        wheels.append(WheelMetrics(**wa.__dict__, force_mae=fmae, force_peak_err=fpk,
                                   force_bias=fbias))
    tol = np.maximum(CONVERGE_TORQUE * np.array(peaks), CONVERGE_TORQUE_MIN)
    ok = run.valid & (np.abs(sp_err) <= CONVERGE_SPEED) & \
        (np.abs(np.nan_to_num(tq_err, nan=np.inf)) <= tol).all(axis=1)
    t_first = float(run.t[run.valid][0]) if run.valid.any() else math.nan
    conv = convergence_time(run.t, ok, t_first) if math.isfinite(t_first) else math.nan
    ph_max = ph_mean = ph_est = ph_late = math.nan
    und = [i for i, u in enumerate(run.undriven) if u]
    free = vm & ~run.brake
    if und and free.any():
        ph = np.abs(run.torque[free][:, und]) - np.abs(run.ref_torque[free][:, und])
        ph = np.maximum(ph, 0.0)
        ph_max, ph_mean = float(ph.max()), float(ph.mean())
        free_est = em[free]
        if free_est.any():
            ph_est = float(ph[free_est].max())
        tv = run.t[vm]
        late = run.t[free] >= 0.5 * (tv[0] + tv[-1])
        if late.any():
            ph_late = float(ph[late].max())
    beyond, ratio, mism, fric = _confidence_figures(run, tq_err, vm)
    return Metrics(
        beyond_2sigma=beyond, sigma_ratio=ratio, mismatch_pct=mism, friction_end=fric,
        label=run.label, scenario=run.scenario, info=dict(run.info), speed_max=acc.speed_max,
        speed_rms=acc.speed_rms, converge=conv, wheels=wheels, phantom_max=ph_max,
        phantom_mean=ph_mean, phantom_est_max=ph_est, phantom_late_max=ph_late,
        n_valid=int(vm.sum()),
        n_established=int(em.sum()), accuracy=acc,
    )


def _confidence_figures(
    run: Run, tq_err: np.ndarray, mask: np.ndarray
) -> tuple[tuple[float, float], tuple[float, float], float, tuple[float, float]]:
    """Is the reported uncertainty honest? Per axle over ``mask``: the share [%] of the two
    wheels' torque errors beyond 2 sigma, and RMS sigma / RMS error; the mismatch share [%];
    the friction scales of the last estimate."""
    nan2 = (math.nan, math.nan)
    if run.sigma is None or run.friction is None or run.mismatch is None or not mask.any() \
            or not np.isfinite(run.sigma[mask]).all():
        return nan2, nan2, math.nan, nan2
    beyond = []
    ratio = []
    for axle in range(2):
        err = np.abs(tq_err[mask][:, 2 * axle:2 * axle + 2])
        sig = run.sigma[mask, axle][:, None]
        ok = np.isfinite(err)
        beyond.append(100.0 * float(np.mean((err > 2.0 * sig)[ok])) if ok.any() else math.nan)
        rms_e = float(np.sqrt(np.mean(err[ok] ** 2))) if ok.any() else math.nan
        rms_s = float(np.sqrt(np.mean(sig ** 2)))
        ratio.append(rms_s / rms_e if rms_e > 0 else math.nan)
    fric = run.friction[mask][-1]
    return ((beyond[0], beyond[1]), (ratio[0], ratio[1]),
            100.0 * float(np.mean(run.mismatch[mask])), (float(fric[0]), float(fric[1])))


def confidence_table(metrics: Sequence[Metrics]) -> str:
    """One Markdown line per run: how honest the reported torque uncertainty is."""
    lines = ["| run | error beyond 2 sigma, % (front rear) | RMS sigma / RMS error (front rear) "
             "| mismatch flagged, % | friction scale at the end (front rear) |",
             "|" + "---|" * 5]
    for m in metrics:
        lines.append(
            f"| {m.label} | {_f(m.beyond_2sigma[0])} {_f(m.beyond_2sigma[1])} | "
            f"{_f(m.sigma_ratio[0], '.2f')} {_f(m.sigma_ratio[1], '.2f')} | "
            f"{_f(m.mismatch_pct)} | {_f(m.friction_end[0], '.3f')} "
            f"{_f(m.friction_end[1], '.3f')} |")
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------------- output


def _f(x: float, fmt: str = ".1f") -> str:
    return "-" if x is None or not math.isfinite(x) else format(x, fmt)


def summary_table(metrics: Sequence[Metrics]) -> str:
    """One Markdown line per run: speed, worst wheel torque MAE %, phantom, convergence."""
    head = ("| run | drivetrain | theta [1/s] | rate [Hz] | speed err max / RMS [m/s] | "
            "torque MAE established, % of peak (FL FR RL RR) | worst % | phantom max / mean "
            "[N m] | phantom max established / 2nd half [N m] | converge [s] |")
    lines = [head, "|" + "---|" * 10]
    for m in metrics:
        pct = " ".join(_f(w.torque_pct, ".2f") for w in m.wheels)
        theta, rate = m.info.get("theta", math.nan), m.info.get("rate", math.nan)
        lines.append(
            f"| {m.label} | {m.info.get('drivetrain', '')} | {_f(theta, 'g')}"
            f" | {_f(rate, 'g')} | {_f(m.speed_max, '.3f')} / "
            f"{_f(m.speed_rms, '.3f')} | {pct} | {_f(m.worst_torque_pct, '.2f')} | "
            f"{_f(m.phantom_max)} / {_f(m.phantom_mean)} | {_f(m.phantom_est_max)} / "
            f"{_f(m.phantom_late_max)} | "
            f"{_f(m.converge, '.2f')} |")
    return "\n".join(lines) + "\n"


def wheel_table(metrics: Sequence[Metrics]) -> str:
    """One Markdown line per run and wheel: torque and force errors in N m / N and %."""
    head = ("| run | wheel | peak torque [N m] | torque MAE [N m] | % of peak | torque peak err "
            "[N m] | % | bias [N m] | MAE incl. transients [N m] | force MAE [N] | force peak "
            "err [N] | force bias [N] |")
    lines = [head, "|" + "---|" * 12]
    for m in metrics:
        for w, wm in zip(WHEELS, m.wheels, strict=True):
            lines.append(
                f"| {m.label} | {w} | {_f(wm.peak_torque, '.0f')} | {_f(wm.torque_mae)} | "
                f"{_f(wm.torque_pct, '.2f')} | {_f(wm.torque_peak_err)} | "
                f"{_f(wm.torque_peak_pct, '.1f')} | {_f(wm.torque_bias, '+.1f')} | "
                f"{_f(wm.torque_mae_all)} | {_f(wm.force_mae, '.0f')} | "
                f"{_f(wm.force_peak_err, '.0f')} | {_f(wm.force_bias, '+.0f')} |")
    return "\n".join(lines) + "\n"


def metrics_dict(m: Metrics) -> dict[str, Any]:
    """A plain tree of the metrics (for JSON)."""
    return {
        "label": m.label, "scenario": m.scenario, "info": m.info, "speed_max": m.speed_max,
        "speed_rms": m.speed_rms, "converge": m.converge, "phantom_max": m.phantom_max,
        "phantom_mean": m.phantom_mean, "phantom_est_max": m.phantom_est_max,
        "phantom_late_max": m.phantom_late_max,
        "n_valid": m.n_valid, "n_established": m.n_established,
        "wheels": {w: {**wm.__dict__, "torque_pct": wm.torque_pct}
                   for w, wm in zip(WHEELS, m.wheels, strict=True)},
    }


def _strict(obj: Any) -> Any:
    """A tree for strict JSON: non-finite floats become None (``null``), numpy scalars plain."""
    if isinstance(obj, dict):
        return {str(k): _strict(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_strict(v) for v in obj]
    if isinstance(obj, np.integer | np.bool_):
        return obj.item()
    if isinstance(obj, float | np.floating):
        return float(obj) if math.isfinite(obj) else None
    return obj


def _plt() -> Any:
    from .extras import require

    require("matplotlib", what="the evaluation's plots (or give --no-plots)")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _shade(ax: Any, run: Run, mask: np.ndarray) -> None:
    """Grey bands where samples are not established (start, transients, degraded)."""
    t = run.t
    if len(t) == 0:
        return
    out = ~mask
    k = 0
    while k < len(t):
        if out[k]:
            j = k
            while j + 1 < len(t) and out[j + 1]:
                j += 1
            ax.axvspan(t[k], t[j], color="0.85", lw=0, zorder=0)
            k = j + 1
        else:
            k += 1


def _steady_limits(ax: Any, values: Sequence[np.ndarray], zero: bool = False) -> None:
    """Set ``ax``'s y-range from the steady samples in ``values`` (0.5-99.5 percentiles, 10 %
    margin), so an oscillation at standstill or an initial transient does not squash them."""
    v = np.concatenate([np.asarray(x, dtype=float).ravel() for x in values])
    v = v[np.isfinite(v)]
    if v.size < 10:
        return
    lo, hi = (float(x) for x in np.percentile(v, [0.5, 99.5]))
    if zero:
        lo, hi = min(lo, 0.0), max(hi, 0.0)
    pad = 0.1 * (hi - lo) if hi > lo else max(1.0, abs(hi)) * 0.1
    ax.set_ylim(lo - pad, hi + pad)


def plot_run(run: Run, directory: str | Path, stem: str | None = None) -> list[Path]:
    """Seed-style figures (its Figs. 6-12): reference vs estimate and the error, per wheel.

    Writes ``STEM_speed.png`` (vehicle speed), ``STEM_torque.png`` and ``STEM_force.png`` (4 rows
    FL, FR, RL, RR; left: reference and estimate, right: error, grey where not established).
    """
    plt = _plt()
    d = output_dir(directory)
    stem = stem or run.label
    em = established_mask(run)
    vm = valid_mask(run)
    theta, rate = run.info.get("theta", math.nan), run.info.get("rate", math.nan)
    title = (f"{run.label}: observer {run.info.get('drivetrain', '?')}, theta "
             f"{_f(theta, 'g')} 1/s, {_f(rate, 'g')} Hz (car {run.info.get('car', '?')})")
    if run.config is not None:
        title += (f"\nconfig {display(run.config.source or '-')}; tyre law "
                  f"{run.config.tire.describe()}")
    tt = run.truth["time"]
    paths = []

    fig, ax = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    ax[0].plot(tt, run.truth["vx"], "k", lw=1.2, label="reference vx")
    sp = np.where(run.valid, run.speed, np.nan)
    ax[0].plot(run.t, sp, "r--", lw=1.0, label="estimate")
    ax[0].set_ylabel("speed [m/s]")
    ax[0].legend(loc="upper right", fontsize=8)
    err = np.where(vm, run.speed - run.ref_speed, np.nan)
    _shade(ax[1], run, vm)
    ax[1].plot(run.t, err, "b", lw=0.8)
    ax[1].set_ylabel("speed error [m/s]")
    ax[1].set_xlabel("time [s]")
    _steady_limits(ax[1], [err[em]], zero=True)
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    paths.append(save_png(plt, fig, d / f"{stem}_speed.png"))

    for key, est, unit, name in (("torque", run.torque, "N m", "torque"),
                                 ("force", run.force, "N", "force Fx")):
        fig, ax = plt.subplots(4, 2, figsize=(11, 9), sharex=True)
        for i, w in enumerate(WHEELS):
            a = ax[i, 0]
            a.plot(tt, run.truth[f"{key}_{w}"], "k", lw=1.2, label="reference")
            a.plot(run.t, np.where(run.valid, est[:, i], np.nan), "r--", lw=1.0,
                   label="estimate")
            a.set_ylabel(f"{w} {name} [{unit}]", fontsize=8)
            a.grid(True, alpha=0.3)
            e = ax[i, 1]
            _shade(e, run, em)
            ref = run.ref_torque if key == "torque" else run.ref_force
            _steady_limits(a, [run.truth[f"{key}_{w}"], est[em, i]], zero=True)
            e.plot(run.t, np.where(vm, est[:, i] - ref[:, i], np.nan), "b", lw=0.8)
            _steady_limits(e, [est[em, i] - ref[em, i]], zero=True)
            e.axhline(0.0, color="k", lw=0.5)
            e.set_ylabel(f"{w} error [{unit}]", fontsize=8)
            e.grid(True, alpha=0.3)
        ax[0, 0].legend(loc="best", fontsize=8)
        ax[0, 1].set_title("estimate - reference (grey: not established)", fontsize=8)
        ax[-1, 0].set_xlabel("time [s]")
        ax[-1, 1].set_xlabel("time [s]")
        fig.suptitle(title, fontsize=9)
        fig.tight_layout()
        paths.append(save_png(plt, fig, d / f"{stem}_{key}.png"))
    return paths


# ------------------------------------------------------------------------------ the command


@dataclass
class Case:
    """One evaluated run: a scenario with scenario overrides and observer-config overrides."""

    scenario: str
    label: str
    drivetrain: str | None = None
    overrides: dict[str, Any] = field(default_factory=dict)


def seed_cases() -> list[Case]:
    """The seed's cases (docs/design.md s.1): nominal stop, worn fronts, full throttle awd / fwd."""
    return [
        Case("nominal-braking", "nominal-braking"),
        Case("worn-front-tires", "worn-front-tires"),
        Case("full-acceleration", "full-acceleration@awd", drivetrain="awd"),
        Case("full-acceleration", "full-acceleration@fwd", drivetrain="fwd"),
    ]


def evaluate_cases(
    cases: Sequence[Case],
    tree: Mapping[str, Any],
    source: str | None,
    *,
    theta: float | None = None,
    rate: float | None = None,
    drivetrain: str | None = None,
    match_surface: bool = True,
    seed: int | None = None,
    noise: float | None = None,
    out_dir: str | Path | None = None,
    plots: bool = True,
    command: str | None = None,
) -> list[tuple[Run, Metrics]]:
    """Run every case; write plots and tables to ``out_dir`` when given."""
    from .sim import load_scenario

    results = []
    for case in cases:
        over = scenario_overrides(rate=rate, noise=noise, seed=seed, extra=case.overrides)
        sc = load_scenario(case.scenario, over)
        cfg = make_config(
            tree, source, drivetrain=case.drivetrain or drivetrain, theta=theta, rate=rate,
            surface=sc.vehicle.surface if match_surface else None,
        )
        run = run_scenario(case.scenario, cfg, overrides=over, label=case.label)
        m = compute_metrics(run)
        results.append((run, m))
        log.info("%s: worst torque %.2f %% of peak, speed max %.3f m/s", case.label,
                 m.worst_torque_pct, m.speed_max)
        if out_dir is not None and plots:
            plot_run(run, out_dir, case.label.replace("@", "_"))
    if out_dir is not None:
        write_results(results, out_dir, source, command)
    return results


def _rel(path: str | None) -> str:
    """A path relative to the working directory when it lies below it (stable across machines)."""
    if path is None:
        return "-"
    p = Path(path).resolve()
    try:
        return str(p.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def write_results(
    results: Sequence[tuple[Run, Metrics]], out_dir: str | Path, source: str | None = None,
    command: str | None = None,
) -> Path:
    """``results.md`` (summary, per-wheel table, the figures) and ``metrics.json``."""
    import json

    d = output_dir(out_dir)
    ms = [m for _, m in results]
    parts = ["# Evaluation results\n"]
    if command:
        parts.append(f"Reproduce: `{command}`\n")
    parts.append(f"Observer configuration: `{_rel(source)}`. Definitions: "
                 "`torque_observer.evaluate` (docs/results.md).\n")
    parts.append("## Summary\n")
    parts.append(summary_table(ms))
    parts.append("\n## Confidence\n")
    parts.append(confidence_table(ms))
    parts.append("\n## Per wheel\n")
    parts.append(wheel_table(ms))
    parts.append("\n## Figures\n")
    for m in ms:
        stem = m.label.replace("@", "_")
        for k in ("speed", "torque", "force"):
            if (d / f"{stem}_{k}.png").exists():
                parts.append(f"![{m.label} {k}]({stem}_{k}.png)\n")
    p = d / "results.md"
    write_text(p, "\n".join(parts))
    # strict JSON: an undefined figure (no established samples) is null, never NaN
    write_text(d / "metrics.json",
               json.dumps(_strict([metrics_dict(m) for m in ms]), indent=1, allow_nan=False))
    return p
