"""The force balance's own speed (the law's forces equal to the truth's, solved for the speed)
against the truth's, per window over 0.15-1.0 s and its slope over 0.3-1.0 s, from the measured
wheel speeds, the true ones and the true radii too; the rears' raw reference; the filter's speed;
then the corrected reference (docs/results.md "The coasting's force balance").

    python docs/results/g14_lawspeed.py downhill-stop [--flat] [seed=N]
"""
import sys

import numpy as np

sys.path.insert(0, "docs/results")
import g14_coast as gc

from torque_observer.config import parse_config, read_yaml
from torque_observer.inject import generate
from torque_observer.merge import merge
from torque_observer.model import rolling_radius
from torque_observer.observer import Observer
from torque_observer.observer.core import _radii
from torque_observer.replay import replay_samples
from torque_observer.sim import load_scenario

scen = sys.argv[1]; over = {}
if "--flat" in sys.argv: over["grade"] = 0.0
for x in sys.argv:
    if x.startswith("seed="): over["seed"] = int(x[5:])
tree = read_yaml(gc.CAR)
for n in ("calibrated", "tuning", "accelerometer", "static-load"):
    tree = merge(tree, read_yaml(gc.OVERLAYS / f"{n}.yaml"))
cfg = parse_config(tree, str(gc.CAR))
tr = generate(load_scenario(scen, over or None)); truth = tr.truth
tt = np.asarray(truth["time"], float)
at = lambda k, t: float(np.interp(t, tt, np.asarray(truth[k], float)))
obs = Observer(cfg); m = obs.params.vehicle; a = obs.params.aid; c = 1/(1+m.pitch_gain)
W = gc.WHEELS
rows = []
def solve(meas, wr, fz, v0, scale):
    v = v0
    for _ in range(20):
        f = gc._law(m, v, wr, fz, scale) - m.drag_k*v*abs(v) - meas
        d = (gc._law(m, v+1e-4, wr, fz, scale) - m.drag_k*(v+1e-4)**2 - meas - f)/1e-4
        v -= f/d
    return v
def replayed(t0, t1):
    """A fresh observer through the run: at each aided sample within [t0, t1], the sample, the
    observer's state, the true speed, the measured loads and the loaded radii and surface speeds
    of the state's radii."""
    obs = Observer(cfg)
    for s in replay_samples(cfg, tr.messages):
        obs.update(s.t, s.omega, s.load, s.brake, s.ax)
        st = obs.state
        if st.aid is None or not t0 <= s.t <= t1: continue
        fz = tuple(float(x) for x in s.load)
        rl, wr = _radii(m, st.radius, tuple(s.omega), list(fz))
        yield s, st, at("vx", s.t), fz, rl, wr
for s, st, v, fz, _, wr in replayed(0.15, 1.0):
    om_t = [at(f"omega_{w}", s.t) for w in W]; fz_t = [at(f"load_{w}", s.t) for w in W]
    wr_t = [om_t[i]*rolling_radius(m.r0, fz_t[i], m.kz, m.rr_factor) for i in range(4)]
    wr_r = [om_t[i]*at(f"rolling_radius_{w}", s.t) for i, w in enumerate(W)]
    sfx = sum(at(f"force_{w}", s.t) for w in W)
    # the measured force with the true offset, noise-free: the truth's sum Fx less aero
    meas_true = sfx - m.drag_k*v*abs(v)
    rows.append((s.t, v, solve(meas_true, wr, fz, v, st.scale)-v, solve(meas_true, wr_t, fz_t, v, st.scale)-v,
                 solve(meas_true, wr_r, fz_t, v, st.scale)-v, 0.5*(wr[2]+wr[3])-v, st.aid.vx - v))
A = np.array(rows)
for t0, t1 in ((0.15, 0.4), (0.4, 0.6), (0.6, 0.8), (0.8, 1.0)):
    k = (A[:,0]>=t0)&(A[:,0]<t1)
    print(f"{t0:.2f}-{t1:.2f}: v_law-v: meas wr {A[k,2].mean():+.4f}, true omega {A[k,3].mean():+.4f}, true radii {A[k,4].mean():+.4f}; rear ref-v {A[k,5].mean():+.4f}; filter-v {A[k,6].mean():+.4f}")
k = (A[:,0]>=0.3)
sl = [np.polyfit(A[k,0], A[k,i], 1)[0] for i in (2,3,4,5,6)]
print("slopes 0.3-1.0 [m/s^2]: v_law meas %+.4f, true omega %+.4f, true radii %+.4f; rear ref %+.4f; filter %+.4f" % tuple(sl))
# the corrected reference against the law's speed
from torque_observer.observer.drivetrain import free_speed

rows = []
for s, st, v, fz, rl, wr in replayed(0.3, 1.0):
    sfx = sum(at(f"force_{w}", s.t) for w in W)
    meas_true = sfx - m.drag_k*v*abs(v)
    vl = solve(meas_true, wr, fz, v, st.scale)
    vr = 0.5*(wr[2]+wr[3])
    vc = free_speed(m, vr, tuple(s.omega), tuple(wr), fz, tuple(rl), st.scale, (False, False, True, True), obs.params.drivetrain, at("dvx_dt", s.t))
    rows.append((vl - v, vr - v, vc - v, (meas_true - gc._law(m, vc, wr, fz, st.scale) + m.drag_k*vc*abs(vc) - m.drag_k*v*abs(v)) ))
A = np.array(rows).mean(axis=0)
print(f"0.3-1.0 s: law speed - v {A[0]:+.4f}; raw ref - v {A[1]:+.4f}; corrected ref - v {A[2]:+.4f}; row residual at the corrected ref (true offset) {A[3]:+.1f} N = {A[3]/m.mass:+.4f} m/s^2")
