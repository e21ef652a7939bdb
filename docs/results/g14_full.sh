#!/bin/sh
# g14_full.sh OUTDIR: the step-12 runs with the accelerometer
out=$1; R=docs/results
B="--no-match-surface --overlay $R/config/calibrated.yaml --overlay $R/config/tuning.yaml"
A="--overlay $R/config/accelerometer.yaml"
F="--overlay $R/config/friction.yaml"
L="--overlay $R/config/static-load.yaml"
ev() { n=$1; shift; nice -n 19 .venv/bin/torque-observer evaluate $B "$@" -o $out/$n --no-plots -q >/dev/null 2>&1; }
ev accel $A --overlay $R/config/no-lock.yaml
ev lock $A $F
ev balance $A $F --overlay $R/config/brake-balance-calibrated.yaml
ev both $A $F --overlay $R/config/no-lock.yaml
ev balance-wrong $A $F --overlay $R/config/brake-balance-wrong.yaml
ev accel-loads $A --overlay $R/config/no-lock.yaml $L
ev lock-loads $A $F $L
echo done $out
