#!/bin/sh
# The 8 % grade stops with the accelerometer and the level load share, on six seeds (7 8 11 21
# 31 41), and the same stops on a level road (their flat twins; docs/results.md "The grade stops
# against their flat twins"). Run from the repository's root with torque-observer on PATH:
#   sh docs/results/seeds_grade.sh OUTDIR [more evaluate arguments, e.g. --overlay FILE]
#   python docs/results/seeds_sum.py OUTDIR [OUTDIR ...]
# LEVEL=FILE takes another level load share overlay; LEVEL= (empty) none (p14_seeds.sh).
set -eu
out=$1; shift
R=docs/results
LEVEL=${LEVEL-$R/config/static-load.yaml}
B="--no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml${LEVEL:+ --overlay $LEVEL}"
for seed in 7 8 11 21 31 41; do
  torque-observer evaluate $B "$@" uphill-stop downhill-stop --seed $seed -o "$out/$seed-grade" --no-plots -q
  torque-observer evaluate $B "$@" uphill-stop downhill-stop --seed $seed --scenario-overlay $R/config/flat-road.yaml -o "$out/$seed-flat" --no-plots -q
done
echo "done: $out"
