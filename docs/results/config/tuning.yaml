# Observer configuration values tuned for the evaluation (docs/results.md says why); merge with
#   torque-observer evaluate --overlay docs/results/config/tuning.yaml
observer:
  theta: 100.0     # 1/s: the sweep's best at 100-1000 Hz with the 48-tooth wheel (50 Hz: 200; docs/results/sweep)
  low_speed: 4.0   # m/s: below this the 48-tooth wheel's speed is too coarse for the slip (flag degraded)
  smoothing: 0.05  # s: output smoother, low-passes the tone wheel's pitch-error noise in established phases
  smoothing_band: 20.0  # N m: ... but never lags the observer's own torque by more than this (steps pass)
