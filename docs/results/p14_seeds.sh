#!/bin/sh
# p14_seeds.sh WORKTREE OUTDIR [extra evaluate args...]
# uphill/downhill stops with ax and the friction aid (the `lock` run), WITHOUT the level share,
# six seeds plus their flat twins: seeds_grade.sh in WORKTREE with its venv, at low priority.
# Summarise with: python docs/results/seeds_sum.py OUTDIR
wt=$1; out=$2; shift 2
cd "$wt" || exit 1
PATH=$PWD/.venv/bin:$PATH LEVEL= exec nice -n 19 sh docs/results/seeds_grade.sh "$out" --overlay docs/results/config/friction.yaml "$@"
