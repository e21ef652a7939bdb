#!/bin/sh
# Regenerates every figure and table of docs/results.md (a few minutes on 2 idle cores).
# Run from the repository root with the venv's torque-observer on PATH:
#   PATH=$PWD/.venv/bin:$PATH sh docs/results/reproduce.sh
# Logs and truth tables of the calibration runs go to build/ (not committed). Markdown tables,
# metrics and the calibration outputs are kept in docs/results/; of the PNG figures only those a
# document under docs/ shows stay there (the last step moves the others to build/results/), so
# git only ever sees the few figures a reader is shown.
set -eu
R=docs/results
mkdir -p build/calib
# 1. calibration runs with known torques, and the fits (seed s.4.3, Figs. 3, 6-7)
torque-observer inject --scenario brake-release --log build/calib/brake-release.log --truth build/calib/brake-release.csv
mkdir -p $R/calibration $R/calibration-worn build/calib/worn-plots
torque-observer calibrate build/calib/brake-release.log --truth build/calib/brake-release.csv --radius-factor -o $R/config/calibrated.yaml --plots $R/calibration > $R/calibration/calibrate.txt 2>&1
cat $R/calibration/calibrate.txt
# the car's brake balance from the same run (docs/design.md s.7, "The brake balance"): the share
# and sigma measured; max_decel stated, the simulator's brakes have no EBD
torque-observer calibrate build/calib/brake-release.log --truth build/calib/brake-release.csv --radius-factor --no-tuning --brake-balance --max-decel 10 -o $R/config/brake-balance-calibrated.yaml > $R/calibration/calibrate-balance.txt 2>&1
# the car's level-road load share and h/L from the same run (docs/design.md s.7, "The loads'
# offset", "Measured by calibrate")
torque-observer calibrate build/calib/brake-release.log --truth build/calib/brake-release.csv --radius-factor --no-tuning --static-load -o $R/config/static-load-calibrated.yaml > $R/calibration/calibrate-static.txt 2>&1
# the same run fitted with R0 instead of the factor, and with no radius term (fit figures only)
torque-observer calibrate build/calib/brake-release.log --truth build/calib/brake-release.csv --radius -o build/calib/calibrated-radius.yaml > $R/calibration/calibrate-radius.txt 2>&1
torque-observer calibrate build/calib/brake-release.log --truth build/calib/brake-release.csv -o build/calib/calibrated-no-radius.yaml > $R/calibration/calibrate-no-radius.txt 2>&1
torque-observer inject --scenario worn-front-tires --seed 12 --log build/calib/worn-front-tires.log --truth build/calib/worn-front-tires.csv
torque-observer calibrate build/calib/worn-front-tires.log --truth build/calib/worn-front-tires.csv --radius-factor -o $R/config/calibrated-worn.yaml --plots build/calib/worn-plots > $R/calibration-worn/calibrate.txt 2>&1
cat $R/calibration-worn/calibrate.txt
# 1b. a calibration from one braking operating point only, evaluated on the others
torque-observer inject --scenario nominal-braking --seed 21 --log build/calib/nominal-braking.log --truth build/calib/nominal-braking.csv
torque-observer calibrate build/calib/nominal-braking.log --truth build/calib/nominal-braking.csv --radius-factor -o $R/config/calibrated-nominal.yaml
torque-observer evaluate brake-release full-acceleration worn-front-tires nominal-braking --overlay $R/config/calibrated-nominal.yaml --overlay $R/config/tuning.yaml -o $R/calibrated-nominal --no-plots
# 2. the seed's cases as the seed ran them: preset tyre law, theta 700 1/s, 100 Hz (the seed's
#    tuning is an overlay since config/default.yaml carries the evaluation's)
torque-observer evaluate --seed-cases --overlay $R/config/seed-tuning.yaml -o $R/seed-default
# 3. the same with the brake-release calibration and the evaluation tuning (theta 100, low_speed 4)
torque-observer evaluate --seed-cases --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml -o $R/seed-calibrated
# 4. the calibration's effect alone: the preset with the same tuning, on the other scenarios
torque-observer evaluate nominal-braking worn-front-tires full-acceleration --overlay $R/config/tuning.yaml -o $R/preset-tuned --no-plots
# 5. worn tyres, recalibrated on a run of the worn car (another seed)
torque-observer evaluate worn-front-tires --overlay $R/config/calibrated-worn.yaml --overlay $R/config/tuning.yaml -o $R/worn-recalibrated
# 6. nominal braking with extra wheel-speed noise
torque-observer evaluate nominal-braking --noise 0.05 --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml -o $R/nominal-noise-0.05 --no-plots
# 7. nominal braking with exactly periodic frames (the tick's publishing age)
torque-observer evaluate nominal-braking --scenario-overlay $R/config/no-frame-jitter.yaml --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml -o $R/nominal-no-jitter --no-plots
# 8. every scenario, preset law (following each scenario's surface) with the tuning
torque-observer evaluate --overlay $R/config/tuning.yaml -o $R/all-scenarios --no-plots
# 9. the sweep: theta x noise x bus rate
python tools/sweep.py -o $R/sweep --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml
# 10. the speed/bias loop gain (default 10 rad/s; since the third-order loop it must be
#     <= min(theta/5, 0.2 rate_hz)): 15 and 20 (the bound at theta 100, 100 Hz), theta 200 at 10 for
#     reference; 40 at theta 200 (0.4 rad per sample, diverged before the bound) is refused
for g in 15 20; do
  torque-observer evaluate full-acceleration --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/speed-feedback-$g.yaml -o $R/speed-feedback-$g --no-plots
done
torque-observer evaluate full-acceleration --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/theta-200.yaml -o $R/theta-200 --no-plots
if torque-observer evaluate full-acceleration --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/speed-feedback-40-theta-200.yaml -o build/speed-feedback-40 --no-plots > $R/config/speed-feedback-40-error.txt 2>&1; then
  echo "speed_feedback 40 at 100 Hz was accepted: expected a configuration error" >&2; exit 1
fi
cat $R/config/speed-feedback-40-error.txt
# 11. time profiles (when the errors happen): nominal stop, fwd launch, the launch with low_speed 1.5
mkdir -p $R/profiles
python $R/profile.py nominal-braking --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml > $R/profiles/nominal-braking.md
python $R/profile.py full-acceleration --drivetrain fwd --until 3 --step 0.1 --from-speed 4 --mae-from 2.5 --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml > $R/profiles/launch-fwd.md
python $R/profile.py full-acceleration --drivetrain fwd --until 3 --step 0.1 --from-speed 4 --mae-from 2.5 --overlay $R/config/tuning.yaml > $R/profiles/launch-fwd-preset.md
python $R/profile.py full-acceleration --drivetrain fwd --until 3 --step 0.1 --from-speed 4 --low-speed 1.5 --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml > $R/profiles/launch-fwd-low-speed-1.5.md
python $R/profile.py full-acceleration --drivetrain fwd --step 1 --from-speed 4 --overlay $R/config/seed-tuning.yaml > $R/profiles/full-acceleration-fwd-seed-default.md
python $R/profile.py full-acceleration --drivetrain fwd --until 3 --step 0.1 --overlay $R/config/calibrated-nominal.yaml --overlay $R/config/tuning.yaml > $R/profiles/launch-fwd-calibrated-nominal.md
python $R/profile.py full-acceleration --drivetrain fwd --step 1 --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml > $R/profiles/full-acceleration-fwd.md
# 12. aiding, adaptation and confidence (docs/design.md s.7): every scenario with the calibrated law,
#     the observer not told about the road; without and with the accelerometer and the friction scale
mkdir -p $R/aiding
torque-observer evaluate --no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml -o $R/aiding/base --no-plots
torque-observer evaluate --no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml --overlay $R/config/no-lock.yaml -o $R/aiding/accel --no-plots
torque-observer evaluate --no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/friction.yaml -o $R/aiding/friction --no-plots
torque-observer evaluate --no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml --overlay $R/config/friction.yaml --overlay $R/config/no-lock.yaml -o $R/aiding/both --no-plots
torque-observer evaluate --no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml --overlay $R/config/friction.yaml -o $R/aiding/lock --no-plots
#     the same with the car's brake balance known (docs/design.md s.7, "The brake balance"; the
#     one calibrate measured, step 1: the same figures as brake-balance.yaml's), and with it set
#     wrong by +0.05
torque-observer evaluate --no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml --overlay $R/config/friction.yaml --overlay $R/config/brake-balance-calibrated.yaml -o $R/aiding/balance --no-plots
torque-observer evaluate --no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml --overlay $R/config/friction.yaml --overlay $R/config/brake-balance-wrong.yaml -o $R/aiding/balance-wrong --no-plots
torque-observer evaluate --no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/brake-balance-calibrated.yaml -o $R/aiding/balance-noax --no-plots
#     the same as balance, with the car's level load share as calibrate --static-load measured it
torque-observer evaluate --no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml --overlay $R/config/friction.yaml --overlay $R/config/brake-balance-calibrated.yaml --overlay $R/config/static-load-calibrated.yaml -o $R/aiding/balance-level --no-plots
# the 8 % stops against their flat twins (docs/results.md "The grade stops against their flat twins")
B="--no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml"
for L in "" "--overlay $R/config/static-load.yaml"; do
  N=$([ -n "$L" ] && echo loads || echo accel)
  torque-observer evaluate $B $L uphill-stop downhill-stop -o build/twin/$N-grade --no-plots
  torque-observer evaluate $B $L uphill-stop downhill-stop --scenario-overlay $R/config/flat-road.yaml -o build/twin/$N-flat --no-plots
done
#     nominal braking's error budget with the accelerometer, and the pitch gradient the stop shows
{ printf '# Nominal braking with the accelerometer: the error budget (2026-12-17)\n\n```sh\npython docs/results/nominal_budget.py --overlay docs/results/config/calibrated.yaml --overlay docs/results/config/tuning.yaml --overlay docs/results/config/accelerometer.yaml\n```\n\n'
  python $R/nominal_budget.py --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml; } > $R/profiles/nominal-braking-budget.md
torque-observer evaluate --no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml --overlay $R/config/friction.yaml --overlay $R/config/no-lock.yaml --overlay $R/config/pitch-gradient-2.5.yaml -o build/aiding-pitch-2.5 --no-plots
#     the wheel speeds' lag (docs/results.md "The wheel speeds' lag"): the law calibrated with the
#     sensor's timing, its budget, and the aiding runs with both (to build/)
torque-observer calibrate build/calib/brake-release.log --truth build/calib/brake-release.csv --radius-factor --overlay $R/config/wheel-speed-lag.yaml -o $R/config/calibrated-lag.yaml
{ printf '# Nominal braking with the wheel-speed lag aligned (2026-12-17)\n\n```sh\npython docs/results/nominal_budget.py --overlay docs/results/config/calibrated-lag.yaml --overlay docs/results/config/tuning.yaml --overlay docs/results/config/accelerometer.yaml --overlay docs/results/config/wheel-speed-lag.yaml\n```\n\n'
  python $R/nominal_budget.py --overlay $R/config/calibrated-lag.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml --overlay $R/config/wheel-speed-lag.yaml; } > $R/profiles/nominal-braking-budget-lag.md
#     the front's error with the lag aligned, split (docs/results.md "Nominal braking: the front's
#     error is the readings', not the law's"); the law fitted on a stop, and on brake-release plus
#     that stop; the evaluation tuning with theta 60 (measured, not taken)
{ printf '# Nominal braking with the wheel-speed lag aligned: the front'"'"'s error, split (2026-12-17)\n\n```sh\npython docs/results/nominal_rest.py --overlay docs/results/config/calibrated-lag.yaml --overlay docs/results/config/tuning.yaml --overlay docs/results/config/accelerometer.yaml --overlay docs/results/config/wheel-speed-lag.yaml\n```\n\n'
  python $R/nominal_rest.py --overlay $R/config/calibrated-lag.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml --overlay $R/config/wheel-speed-lag.yaml; } > $R/profiles/nominal-braking-rest.md
torque-observer calibrate build/calib/nominal-braking.log --truth build/calib/nominal-braking.csv --radius-factor --overlay $R/config/wheel-speed-lag.yaml -o build/calib/calibrated-lag-stop.yaml
mkdir -p build/calib/two && cp build/calib/brake-release.log build/calib/nominal-braking.log build/calib/two/ && cp build/calib/brake-release.csv build/calib/two/brake-release.truth.csv && cp build/calib/nominal-braking.csv build/calib/two/nominal-braking.truth.csv
torque-observer calibrate --logs build/calib/two/brake-release.log build/calib/two/nominal-braking.log --radius-factor --overlay $R/config/wheel-speed-lag.yaml --out-dir build/calib/two-fit
for L in build/calib/calibrated-lag-stop.yaml build/calib/two-fit/calibrate.yaml; do
  python $R/nominal_budget.py --overlay $L --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml --overlay $R/config/wheel-speed-lag.yaml > $L.budget.md
done
LAG="--overlay $R/config/calibrated-lag.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml"
torque-observer evaluate --no-match-surface $LAG --overlay $R/config/no-lock.yaml --overlay $R/config/wheel-speed-lag.yaml -o build/lag/accel --no-plots
torque-observer evaluate --no-match-surface $LAG --overlay $R/config/friction.yaml --overlay $R/config/wheel-speed-lag.yaml -o build/lag/lock --no-plots
torque-observer evaluate uphill-stop icy-road --no-match-surface $LAG --overlay $R/config/offset-uphill.yaml --overlay $R/config/wheel-speed-lag.yaml -o build/lag/offset-up --no-plots
torque-observer evaluate downhill-stop --no-match-surface $LAG --overlay $R/config/offset-downhill.yaml --overlay $R/config/wheel-speed-lag.yaml -o build/lag/offset-down --no-plots
for T in accel lock base; do
  case $T in accel) X="$LAG --overlay $R/config/no-lock.yaml";; lock) X="$LAG --overlay $R/config/friction.yaml";;
    base) X="--overlay $R/config/calibrated-lag.yaml --overlay $R/config/tuning.yaml";; esac
  torque-observer evaluate --no-match-surface $X --overlay $R/config/wheel-speed-lag.yaml -o build/lag/$T-before --no-plots
  torque-observer evaluate --no-match-surface $X --overlay $R/config/wheel-speed-lag.yaml --overlay $R/config/tuning-theta-60.yaml -o build/lag/$T-theta-60 --no-plots
done
#     the wheel loads as an accelerometer, and the totals they would check (docs/results.md
#     "Honest without the accelerometer")
{ printf '# The wheel loads as an accelerometer, and the totals they would check (2026-12-17)\n\n```sh\npython docs/results/load_transfer.py\n```\n\n'
  python $R/load_transfer.py; } > $R/profiles/load-transfer.md
#     the accelerometer's offset against the grade: the 8 % stops with a calibrated offset
torque-observer evaluate uphill-stop icy-road --no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml --overlay $R/config/offset-uphill.yaml -o $R/aiding/offset-up --no-plots
torque-observer evaluate downhill-stop --no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml --overlay $R/config/offset-downhill.yaml -o $R/aiding/offset-down --no-plots
#     and the driven axle's radius scale (docs/results.md, "The driven axle's rolling radius")
torque-observer evaluate --no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/radius.yaml -o $R/aiding/radius --no-plots
python tools/radius_adaptation.py --overlay $R/config/radius.yaml
python tools/radius_adaptation.py worn-front-radius --overlay $R/config/radius.yaml --radius-time 5
python tools/radius_adaptation.py worn-front-radius --overlay $R/config/accelerometer.yaml --radius-time 2
python tools/radius_adaptation.py wet-mixed-drive brake-release worn-front-drive --radius-time 2
python tools/radius_adaptation.py wet-mixed-drive brake-release worn-front-drive --radius-time 5
python tools/radius_adaptation.py wet-mixed-drive --overlay $R/config/accelerometer.yaml --radius-time 2
# 13. figures: keep under docs/results/ only the PNGs a document shows; move the others to
#     build/results/ and drop their links from the generated results.md
python - <<'PY'
import re
from pathlib import Path
root = Path("docs/results")
shown = set()
for doc in Path("docs").glob("*.md"):
    for ref in re.findall(r"\(results/([^)\s]+\.png)\)", doc.read_text()):
        shown.add(root / ref)
for png in sorted(root.rglob("*.png")):
    if png in shown:
        continue
    dest = Path("build/results") / png.relative_to(root)
    dest.parent.mkdir(parents=True, exist_ok=True)
    png.replace(dest)
    md = png.parent / "results.md"
    if md.exists():
        link = re.compile(r"^!\[[^\]]*\]\(" + re.escape(png.name) + r"\)\n\n?", re.M)
        md.write_text(link.sub("", md.read_text()))
    print(f"not shown by docs/: {png} -> {dest}")
PY
