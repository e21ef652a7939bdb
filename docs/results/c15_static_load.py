"""``calibrate --static-load`` on simulated runs against the simulator's own car.

The table of docs/results.md "The level load share, calibrated" comes from this script:

    python docs/results/c15_static_load.py

Per scenario and seed: the injector's log and truth (as ``inject --log --truth`` writes them,
the load sensors' noise as the scenario has it), read as ``calibrate`` reads them (the default
configuration, its drag), and :func:`~torque_observer.calibrate_static.fit_static_load`'s share
and ratio with their stated sigmas, against the scenario's car: ``front_weight`` and
``cg_height / wheelbase``. The 8 % uphill stop is no level road: it shows what a grade does
(fitted without the level check, which refuses it: its row says so; docs/results/k16_level.py
has the check's figures).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from torque_observer.calibrate import (
    Samples,
    read_log_inputs,
    read_truth_csv,
    reading_lags,
    samples_from,
)
from torque_observer.calibrate_static import fit_static_load
from torque_observer.config import DEFAULT_CONFIG, Config, load_config
from torque_observer.errors import CalibrationError
from torque_observer.inject import Traffic, generate, write_log, write_truth_csv
from torque_observer.sim import load_scenario

RUNS = [("brake-release", None), ("brake-release", 7), ("brake-release", 21),
        ("nominal-braking", None), ("low-speed-stop", None), ("full-acceleration", None),
        ("wet-mixed-drive", None), ("uphill-stop", None)]


def run_samples(cfg: Config, traffic: Traffic, tmp: Path, name: str) -> tuple[
        Samples, dict[str, np.ndarray]]:
    """A scenario's ``traffic`` through a log and a truth CSV in ``tmp`` (as ``calibrate`` reads
    them): the calibration's samples of it, with the readings' lag of ``cfg``, and the truth."""
    log, csv = tmp / f"{name}.log", tmp / f"{name}.csv"
    write_log(traffic, log)
    write_truth_csv(traffic, csv)
    t, omega, load = read_log_inputs(cfg, log)
    truth = read_truth_csv(csv)
    return samples_from(t, omega, load, truth, lag=reading_lags(cfg, omega)), truth


def main() -> None:
    cfg = load_config(DEFAULT_CONFIG)
    print("| run | seed | quiet / fitted samples | share (sigma) | - truth | h/L (sigma) | "
          "- truth | pitch mode | residual (quasi-static) |")
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, seed in RUNS:
            sc = load_scenario(name, None if seed is None else {"seed": seed})
            s, truth = run_samples(cfg, generate(sc), Path(tmp), name)
            ch = sc.vehicle.chassis
            ratio = ch.cg_height / ch.wheelbase
            try:
                r = fit_static_load(s, cfg, truth, check_level=False)
            except CalibrationError as err:
                print(f"| {name} | {sc.seed} | refused: {err} |")
                continue
            label = f"{name} (refused: not level)" if r.level_error() else name
            print(f"| {label} | {sc.seed} | {r.n_quiet} / {r.n_fit} | {r.front_share:.4f} "
                  f"({r.sigma:.4f}) | {r.front_share - ch.front_weight:+.4f} | {r.transfer:.4f} "
                  f"({r.transfer_sigma:.4f}) | {r.transfer - ratio:+.4f} | {r.pitch_hz:.2f} Hz, "
                  f"{r.pitch_damping:.2f} | {r.residual:.4f} ({r.quasi_static_residual:.4f}) |")


if __name__ == "__main__":
    main()
