#!/bin/sh
# p14_seeds.sh WORKTREE OUTDIR [extra evaluate args...]
# uphill/downhill stops with ax and the friction aid (the `lock` run), WITHOUT the level share,
# six seeds plus their flat twins. Summarise with: python docs/results/seeds_sum.py OUTDIR
wt=$1; out=$2; shift 2
cd "$wt" || exit 1
R=docs/results; B="--no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml --overlay $R/config/accelerometer.yaml --overlay $R/config/friction.yaml"
for seed in 7 8 11 21 31 41; do
  nice -n 19 .venv/bin/torque-observer evaluate $B "$@" uphill-stop downhill-stop --seed $seed -o $out/$seed-grade --no-plots -q >/dev/null 2>&1
  nice -n 19 .venv/bin/torque-observer evaluate $B "$@" uphill-stop downhill-stop --seed $seed --scenario-overlay $R/config/flat-road.yaml -o $out/$seed-flat --no-plots -q >/dev/null 2>&1
done
echo done $out
