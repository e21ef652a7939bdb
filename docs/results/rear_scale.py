"""The undriven rear's friction scale in braking, against the simulator's truth (with ax).

The figures of docs/results.md "The undriven rear's scale in braking: not observable without
the brake split" and of docs/design.md s.7 ("The undriven rear's scale once the driven one is
learnt") come from this script:

    python docs/results/rear_scale.py

The car is ``config/simulated-car.yaml`` (the calibrated law and the tuning) with the overlays
of the ``lock`` run (docs/results/config/accelerometer.yaml, friction.yaml), the observer not
told about the road; each wheel-speed sample of the daemon's replay path is fed to an
:class:`~torque_observer.observer.Observer` whose state is read after it. "The law" below is
the calibrated law (scale 1) at the *true* speed and the measured wheel speeds and loads, what
the observer would have with a perfect speed; the truth's axle force over it is the road's
scale against the law, per axle.

1. Per phase of the wet mixed drive (``lock``, and the accelerometer alone with
   ``no-lock.yaml``, ``--alone``): the observer's scales at the phase's end, the truth's scale
   per axle (where the law's force is above 500 N) and the mean torque error (FL, RL).
2. In the first second after each brake onset (0.2-0.7 and 0.7-1.2 s) of the wet mixed drive
   and of worn front tyres with traction: the rear scale the braking total gives (the truth's
   summed force: a perfect accelerometer) with the learnt front scale, and with the front at
   the truth's own traction ratio; how far the law's total misses the truth's with the rear at
   1 and with the rear moved with the front; at the true speed and at the witness's (the
   speed integrated from the accelerometer since the last reference, ``AidState.v_kin``).
3. The icy road's light braking before the first lock: the law's total at the true speed
   against the road's, the speed shift that would explain it, and the witness's and the aided
   filter's speed errors.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from torque_observer.config import parse_config, read_yaml
from torque_observer.inject import generate
from torque_observer.merge import merge
from torque_observer.model import burckhardt
from torque_observer.observer import Observer
from torque_observer.replay import replay_samples
from torque_observer.sim import load_scenario

REPO = Path(__file__).resolve().parents[2]
CAR = REPO / "config" / "simulated-car.yaml"
OVERLAYS = REPO / "docs" / "results" / "config"
WHEELS = ("FL", "FR", "RL", "RR")
PHASES = (
    (0.0, 2.05, "cruise"), (2.05, 4.05, "traction"), (4.05, 6.05, "coast"),
    (6.05, 7.55, "brake"), (7.55, 9.05, "release, coast"), (9.05, 10.55, "traction"),
    (10.55, 11.55, "coast"), (11.55, 14.0, "brake, above 6.5 m/s"), (14.0, 15.5, "brake, the stop"),
)
#: scenario, its brake onsets [s], a window of its traction [s] (the truth's front ratio there)
ONSETS = (
    ("wet-mixed-drive", (6.05, 11.55), (2.55, 4.0)),
    ("worn-front-drive", (8.55,), (2.0, 3.5)),
)


def observe(scenario: str, overlays: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The observer's state at each sample of ``scenario`` beside the truth there."""
    tree = read_yaml(CAR)
    for name in overlays:
        tree = merge(tree, read_yaml(OVERLAYS / f"{name}.yaml"))
    cfg = parse_config(tree, str(CAR))
    traffic = generate(load_scenario(scenario))
    samples = replay_samples(cfg, traffic.messages)
    obs = Observer(cfg)
    torque, scale, v_kin, v_aid = [], [], [], []
    for s in samples:
        torque.append(obs.update(s.t, s.omega, s.load, s.brake, s.ax).torque)
        st = obs.state
        scale.append(st.scale)
        v_kin.append(np.nan if st.aid is None else st.aid.v_kin)
        v_aid.append(np.nan if st.aid is None else st.aid.vx)
    t = np.array([s.t for s in samples])
    truth = traffic.truth
    tt = np.asarray(truth["time"], dtype=float)

    def at(key: str) -> np.ndarray:
        return np.interp(t, tt, np.asarray(truth[key], dtype=float))

    out = {
        "t": t, "torque": np.array(torque), "scale": np.array(scale), "v_kin": np.array(v_kin),
        "v_aid": np.array(v_aid), "vx": at("vx"),
        "force": np.column_stack([at(f"force_{w}") for w in WHEELS]),
        "true_torque": np.column_stack([at(f"torque_{w}") for w in WHEELS]),
    }
    # the calibrated law (scale 1) per axle, at the true speed, the witness's, and 0.01 above
    m, tire = cfg.vehicle, cfg.tire
    coef = [(tire.front.c1, tire.front.c2, tire.front.c3)] * 2 + [
        (tire.rear.c1, tire.rear.c2, tire.rear.c3)] * 2
    om = np.array([s.omega for s in samples])
    fz = np.array([s.load for s in samples])
    wr = om * (m.free_radius - m.rolling_radius_factor * fz / m.vertical_stiffness)
    for key, v in (("law", out["vx"]), ("law_kin", out["v_kin"]), ("law_up", out["vx"] + 0.01)):
        law = np.zeros_like(wr)
        for i in range(4):
            for j in range(len(t)):
                g = (wr[j, i] - v[j]) / max(abs(v[j]), 0.5)
                law[j, i] = burckhardt(g, *coef[i])[0] * fz[j, i]
        out[key] = np.column_stack([law[:, 0] + law[:, 1], law[:, 2] + law[:, 3]])
    return out


def axles(force: np.ndarray) -> np.ndarray:
    """Per-wheel forces (n, 4) as per-axle sums (n, 2)."""
    return np.column_stack([force[:, 0] + force[:, 1], force[:, 2] + force[:, 3]])


def phases(r: dict[str, np.ndarray], title: str) -> None:
    """Table 1 for one run."""
    print(f"\n{title}\n")
    print("| window [s] | phase | scales at its end (front rear) | truth / law (front rear) "
          "| mean torque error FL, RL [N m] |")
    print("|---|---|---|---|---|")
    t, f, law = r["t"], axles(r["force"]), r["law"]
    err = r["torque"] - r["true_torque"]
    for a, b, name in PHASES:
        w = (t >= a) & (t < b)
        end = np.nonzero(w)[0][-1]
        ratio = [
            f"{f[w, k].sum() / law[w, k].sum():.2f}" if abs(law[w, k].mean()) >= 500.0 else "-"
            for k in (0, 1)]
        e = err[w].mean(axis=0)
        print(f"| {a}-{b} | {name} | {r['scale'][end, 0]:.3f} {r['scale'][end, 1]:.3f} | "
              f"{' '.join(ratio)} | {e[0]:+.0f} {e[2]:+.0f} |")


def onsets() -> None:
    """Table 2."""
    print("\n| case, window after the onset | speed | speed error [m/s] | learnt front scale "
          "| truth / law (front rear) | rear from the total: front learnt; front at the "
          "truth's traction ratio | the total missed: rear at 1; rear with the front |")
    print("|---|---|---|---|---|---|---|")
    for name, ons, trac in ONSETS:
        r = observe(name, ("accelerometer", "friction"))
        t, f = r["t"], axles(r["force"])
        total = f[:, 0] + f[:, 1]
        s = (t > trac[0]) & (t < trac[1])
        k_trac = float(f[s, 0].mean() / r["law"][s, 0].mean())
        print(f"| {name}: the truth's front ratio in traction {trac[0]}-{trac[1]} s "
              f"{k_trac:.3f} | | | | | | |")
        for on in ons:
            for a, b in ((0.2, 0.7), (0.7, 1.2)):
                w = (t > on + a) & (t < on + b)
                kf = float(r["scale"][w, 0].mean())
                truth = (f"{f[w, 0].mean() / r['law'][w, 0].mean():.3f} "
                         f"{f[w, 1].mean() / r['law'][w, 1].mean():.3f}")
                for label, key, v in (("true", "law", r["vx"]), ("witness", "law_kin", r["v_kin"])):
                    lf, lr = float(r[key][w, 0].mean()), float(r[key][w, 1].mean())
                    tot = float(total[w].mean())
                    dv = float((v - r["vx"])[w].mean())
                    print(f"| onset {on} s + {a}-{b} s | {label} | {dv:+.3f} | {kf:.3f} "
                          f"| {truth} | "
                          f"{(tot - kf * lf) / lr:.3f}; {(tot - k_trac * lf) / lr:.3f} | "
                          f"{100 * ((kf * lf + lr) / tot - 1):+.1f} %; "
                          f"{100 * (kf * (lf + lr) / tot - 1):+.1f} % |")


def icy() -> None:
    """Table 3."""
    r = observe("icy-road", ("accelerometer", "friction"))
    t = r["t"]
    total = r["force"].sum(axis=1)
    law = r["law"].sum(axis=1)
    slope = (r["law_up"].sum(axis=1) - law) / 0.01
    print("\n| window [s] | the road's total [N] | the law's at the true speed [N] | ratio "
          "| shift that explains it [m/s] | witness's speed error [m/s] | aided filter's [m/s] |")
    print("|---|---|---|---|---|---|---|")
    for a in np.arange(1.2, 4.2, 0.5):
        w = (t >= a) & (t < a + 0.5)
        tot, lw, d = total[w].mean(), law[w].mean(), slope[w].mean()
        print(f"| {a:.1f}-{a + 0.5:.1f} | {tot:.0f} | {lw:.0f} | {lw / tot:.2f} | "
              f"{(tot - lw) / d:+.4f} | {(r['v_kin'] - r['vx'])[w].mean():+.4f} | "
              f"{(r['v_aid'] - r['vx'])[w].mean():+.4f} |")


def main(argv: list[str]) -> None:
    phases(observe("wet-mixed-drive", ("accelerometer", "friction")),
           "wet-mixed-drive, accelerometer and friction scale (lock)")
    if "--alone" in argv:
        phases(observe("wet-mixed-drive", ("accelerometer", "no-lock")),
               "wet-mixed-drive, the accelerometer alone")
    onsets()
    icy()


if __name__ == "__main__":
    main(sys.argv[1:])
