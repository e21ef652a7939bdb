"""The wheel loads as an accelerometer, and the totals they would check (no accelerometer).

The figures of docs/results.md "Honest without the accelerometer" and of docs/design.md s.7
("Without the accelerometer: the bias held, and what the loads cannot tell") come from this
script:

    python docs/results/load_transfer.py

1. Per scenario, the front axle's share of the *measured* loads (the injector's load-sensor
   samples, noise included) against the tyres' specific force ``sum Fx / M`` of the truth:
   the least-squares ``share = s0 - (h / L) f / g`` unfiltered and with both low-passed over
   0.5 s (the pitch mode's, ``observer.aided.PITCH_TIME``), the residual in m/s^2 of specific
   force, and the delay of the unfiltered share behind the force that fits best.
2. For the 8 % uphill stop and worn front tyres braking only, through the evaluation's path
   with ``config/simulated-car.yaml`` (the calibrated law and the tuning, no accelerometer):
   the observer's total tyre force against the truth's, and each axle's force error, in time
   windows: what a total-force witness from the loads would be compared with.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from torque_observer.config import parse_config, read_yaml
from torque_observer.evaluate import run_scenario
from torque_observer.inject import generate
from torque_observer.model import G
from torque_observer.sim import load_scenario

SCENARIOS = (
    "brake-release", "downhill-stop", "full-acceleration", "icy-road", "low-speed-stop",
    "nominal-braking", "uphill-stop", "wet-mixed-drive", "wet-road", "worn-front-drive",
    "worn-front-radius", "worn-front-tires",
)
WHEELS = ("FL", "FR", "RL", "RR")
CAR = Path(__file__).resolve().parents[2] / "config" / "simulated-car.yaml"
WINDOWS = ((0.5, 1.0), (1.8, 2.5), (2.5, 3.5), (3.5, 4.5))


def low_pass(x: np.ndarray, t: np.ndarray, tau: float) -> np.ndarray:
    """First-order low-pass with time constant ``tau`` [s], from the first sample."""
    y = np.empty_like(x)
    y[0] = x[0]
    for i in range(1, len(x)):
        h = t[i] - t[i - 1]
        y[i] = y[i - 1] + h / (tau + h) * (x[i] - y[i - 1])
    return y


def fit(share: np.ndarray, f: np.ndarray, moving: np.ndarray) -> tuple[float, float, np.ndarray]:
    """``s0``, ``h / L`` and the residual share of ``share = s0 - (h / L) f / g``."""
    a = np.column_stack([np.ones_like(f), f / G])
    coef, *_ = np.linalg.lstsq(a[moving], share[moving], rcond=None)
    return float(coef[0]), float(-coef[1]), share[moving] - a[moving] @ coef


def loads(name: str) -> str:
    """One row of table 1 for scenario ``name``."""
    sc = load_scenario(name)
    tr = generate(sc)
    s = tr.samples["WheelLoads"]
    t = s["sample_time"]
    keys = [k for k in s if k not in ("frame_time", "sample_time", "sent")][:4]
    fz = np.column_stack([s[k] for k in keys])
    share = (fz[:, 0] + fz[:, 1]) / fz.sum(axis=1)
    truth = tr.truth
    f = np.interp(t, truth["time"], sum(truth[f"force_{w}"] for w in WHEELS)) / (
        sc.vehicle.chassis.mass)
    moving = np.interp(t, truth["time"], truth["vx"]) > 1.0
    s0, hl, res = fit(share, f, moving)
    best = min(np.arange(0.0, 0.16, 0.01),
               key=lambda lag: float(np.std(fit(share, np.interp(t - lag, t, f), moving)[2])))
    s0f, hlf, resf = fit(low_pass(share, t, 0.5), low_pass(f, t, 0.5), moving)
    return (f"| {name} | {s0:.3f} {hl:.3f} | {np.std(res) * G / hl:.2f} | {s0f:.3f} {hlf:.3f} | "
            f"{np.std(resf) * G / hlf:.2f} / {np.abs(resf).max() * G / hlf:.2f} | {best:.2f} |")


def totals(name: str) -> list[str]:
    """Table 2's rows for scenario ``name``."""
    cfg = parse_config(read_yaml(CAR), str(CAR))
    run = run_scenario(name, cfg)
    rows = []
    for a, b in WINDOWS:
        m = (run.t >= a) & (run.t < b) & np.isfinite(run.ref_force).all(axis=1)
        est, ref = run.force[m], run.ref_force[m]
        front = (est[:, :2].sum(1) - ref[:, :2].sum(1)).mean()
        rear = (est[:, 2:].sum(1) - ref[:, 2:].sum(1)).mean()
        rows.append(f"| {name} | {a:.1f}-{b:.1f} | {est.sum(1).mean():.0f} | "
                    f"{ref.sum(1).mean():.0f} | {front:+.0f} | {rear:+.0f} |")
    return rows


def main() -> None:
    print("| scenario | s0, h/L (unfiltered) | residual RMS [m/s^2] | s0, h/L (0.5 s low-pass) "
          "| residual RMS / max [m/s^2] | delay [s] |")
    print("|---|---|---|---|---|---|")
    for name in SCENARIOS:
        print(loads(name), flush=True)
    print()
    print("| scenario | window [s] | observer's total [N] | truth's total [N] | front error [N] "
          "| rear error [N] |")
    print("|---|---|---|---|---|---|")
    for name in ("uphill-stop", "worn-front-tires"):
        for row in totals(name):
            print(row, flush=True)


if __name__ == "__main__":
    main()
