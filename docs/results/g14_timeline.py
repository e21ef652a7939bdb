"""The aided filter against the simulator's truth every TSTEP s (default 0.05) up to TEND
(default 1.2): its speed error, sum of grade and offset and its error, the kinematics' sum's
error, its offset against the sensor's, the offset the balance reads with, the balance's
residual at the truth's speed [N] and the 1 sigmas (docs/results.md "The coasting's force
balance").

    TEND=1.2 TSTEP=0.05 python docs/results/g14_timeline.py downhill-stop [--flat] [seed=N]

EXTRA="friction" merges further docs/results/config overlays; G14_PURE=1 runs the pure sources.
"""
import sys

import numpy as np

sys.path.insert(0, "docs/results")
import os

import g14_coast as gc

from torque_observer.compiled import load_pure
from torque_observer.config import parse_config, read_yaml
from torque_observer.inject import generate
from torque_observer.merge import merge

Observer = load_pure("observer").Observer if os.environ.get("G14_PURE") else __import__("torque_observer.observer", fromlist=["Observer"]).Observer
from torque_observer.observer.core import _radii
from torque_observer.replay import replay_samples
from torque_observer.sim import load_scenario

scen = sys.argv[1]; over = {}
for x in sys.argv:
    if x.startswith("seed="): over["seed"] = int(x[5:])
if "--flat" in sys.argv: over["grade"] = 0.0
extra = [x for x in sys.argv[2:] if x.endswith(".yaml")]
tree = read_yaml(gc.CAR)
for n in ("calibrated", "tuning", "accelerometer", "static-load") + tuple(os.environ.get("EXTRA", "").split()):
    tree = merge(tree, read_yaml(gc.OVERLAYS / f"{n}.yaml"))
for e in extra: tree = merge(tree, read_yaml(e))
cfg = parse_config(tree, str(gc.CAR))
tr = generate(load_scenario(scen, over or None)); truth = tr.truth
tt = np.asarray(truth["time"], float)
at = lambda k, t: float(np.interp(t, tt, np.asarray(truth[k], float)))
obs = Observer(cfg); m = obs.params.vehicle; a = obs.params.aid; c = 1/(1+m.pitch_gain)
nxt = 0.0
for s in replay_samples(cfg, tr.messages):
    obs.update(s.t, s.omega, s.load, s.brake, s.ax)
    st = obs.state; ad = st.aid
    if ad is None or s.t < nxt: continue
    nxt = s.t + float(os.environ.get("TSTEP", "0.05"))
    if s.t > float(os.environ.get("TEND", "1.2")): break
    v = at("vx", s.t); fz = tuple(float(x) for x in s.load)
    _, wr = _radii(m, st.radius, tuple(s.omega), list(fz))
    sumt = s.ax*c - at("dvx_dt", s.t); offt = (s.ax - at("specific_force", s.t))*c
    rt = m.mass*(s.ax - a.offset - ad.off_l)*c + m.drag_k*v*abs(v) - gc._law(m, v, wr, fz, st.scale)
    print(f"{s.t:5.2f} ref={ad.t_ref==s.t:d} ld={ad.loaded:d} dv={ad.vx-v:+.4f} S={ad.gam+ad.off:+.3f} err={ad.gam+ad.off-sumt:+.3f} kin_err={ad.kin_sum-sumt:+.3f} off={ad.off:+.3f}/{offt:+.3f} offl={ad.off_l:+.3f} r_true={rt:+6.0f} sdv={ad.p_vv**.5:.4f} sS={(ad.p_gg+2*ad.p_gb+ad.p_bb)**.5:.3f}")
