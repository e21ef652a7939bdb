"""How far the mass read from the wheel loads' sum wanders on the simulator's scenarios
(docs/design.md s.7, "The mass from the loads"; 2026-12-18).

    python docs/results/m16_mass_wander.py [--scenario-overlay docs/results/config/payload.yaml]

For each scenario: the truth's loads (no sensor noise), their sum over g (the grade taken
level, as the observer without the accelerometer does), low-passed with the observer's
``vehicle.mass_from_loads`` time constant (5 s) from the first sample; printed, the truth's
mass and the low-pass's largest departure from the first sample and from the truth [kg, %].
"""

from __future__ import annotations

import argparse

import numpy as np

from torque_observer.config import read_yaml
from torque_observer.model import G
from torque_observer.sim import list_scenarios, load_scenario
from torque_observer.sim.vehicle import simulate


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario-overlay", default=None)
    ap.add_argument("--tau", type=float, default=5.0)
    a = ap.parse_args()
    over = read_yaml(a.scenario_overlay) if a.scenario_overlay else None
    print("| scenario | truth mass [kg] | first sample [kg] | low-pass max departure from it [kg] "
          "| from the truth [kg] | % of the truth |")
    print("|---|---|---|---|---|---|")
    for name, _ in list_scenarios():
        sc = load_scenario(name, over)
        r = simulate(sc.vehicle, sc.driver_model(), sc.duration, sc.initial_speed)
        meas = r.load.sum(axis=1) / G
        h = np.diff(r.time, prepend=r.time[0])
        m = np.empty_like(meas)
        m[0] = meas[0]
        for i in range(1, len(meas)):
            m[i] = m[i - 1] + min(h[i] / a.tau, 1.0) * (meas[i] - m[i - 1])
        truth = sc.vehicle.chassis.mass
        d0 = np.max(np.abs(m - m[0]))
        dt = np.max(np.abs(m - truth))
        print(f"| {name} | {truth:.0f} | {m[0]:.1f} | {d0:.1f} | {dt:.1f} | {100 * dt / truth:.2f} |")


if __name__ == "__main__":
    main()
