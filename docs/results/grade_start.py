"""The first second of a grade stop, sample by sample: the aided filter's grade and offset, the
grade the chassis row takes, the drivetrain loop's bias and the FL torque against the truth.

The figures of docs/results.md "The grade stops against their flat twins" (why the start cost
the fronts) come from this script:

    python docs/results/grade_start.py uphill-stop --overlay static-load
    python docs/results/grade_start.py uphill-stop --overlay static-load --flat

The car is ``config/simulated-car.yaml`` with the overlays of docs/results/config/ named
(``accelerometer`` always); each wheel-speed sample of the daemon's replay path is fed to an
:class:`~torque_observer.observer.Observer` whose state is read after it (as
``docs/results/rear_scale.py`` does). ``--flat``: the scenario on a level road.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from torque_observer.config import parse_config, read_yaml
from torque_observer.inject import generate
from torque_observer.merge import merge
from torque_observer.observer import Observer
from torque_observer.observer.aided import grade_force
from torque_observer.replay import replay_samples
from torque_observer.sim import load_scenario

REPO = Path(__file__).resolve().parents[2]
CAR = REPO / "config" / "simulated-car.yaml"
OVERLAYS = REPO / "docs" / "results" / "config"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--overlay", action="append", default=[], help="docs/results/config name")
    ap.add_argument("--flat", action="store_true", help="the scenario on a level road")
    ap.add_argument("--seed", type=int, default=None, help="the scenario's random seed")
    ap.add_argument("--until", type=float, default=1.2, help="last time printed [s]")
    ap.add_argument("--every", type=float, default=0.05, help="print period [s]")
    a = ap.parse_args(argv)
    tree = read_yaml(CAR)
    for name in ["accelerometer", *a.overlay]:
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    cfg = parse_config(tree, str(CAR))
    over: dict[str, object] = {"grade": 0.0} if a.flat else {}
    if a.seed is not None:
        over["seed"] = a.seed
    traffic = generate(load_scenario(a.scenario, over or None))
    samples = replay_samples(cfg, traffic.messages)
    truth = traffic.truth
    tt = np.asarray(truth["time"], dtype=float)
    obs = Observer(cfg)
    flat = " (flat)" if a.flat else ""
    print(f"{a.scenario}{flat}, overlays accelerometer {' '.join(a.overlay)}")
    print("| t [s] | filter grade g sin | filter offset | chassis row's grade | loads' offset "
          "known | loop bias [N] | FL torque est / truth [N m] | speed error [m/s] |")
    print("|---|---|---|---|---|---|---|---|")
    step = max(1, round(a.every * cfg.observer.rate_hz))
    for k, s in enumerate(samples):
        est = obs.update(s.t, s.omega, s.load, s.brake, s.ax)
        st = obs.state
        if s.t > a.until:
            break
        if st is None or st.aid is None or k % step:
            continue
        aid = st.aid
        print(f"| {s.t:.2f} | {aid.gam:+.3f} | {aid.off:+.3f} | "
              f"{grade_force(obs.params.aid, aid):+.3f} | {'yes' if aid.loaded else 'no'} | "
              f"{st.loop.bias:+.0f} | {est.torque[0]:+.1f} / "
              f"{float(np.interp(s.t, tt, truth['torque_FL'])):+.1f} | "
              f"{st.vx - float(np.interp(s.t, tt, truth['vx'])):+.3f} |")


if __name__ == "__main__":
    main()
