# Observer configuration values tuned for the evaluation (docs/results.md says why); merge with
#   torque-observer evaluate --overlay docs/results/config/tuning.yaml
observer:
  theta: 100.0     # 1/s: the lowest established error with the 48-tooth wheel; theta 200 is lower including transients (docs/results/sweep)
  low_speed: 4.0   # m/s: below this the 48-tooth wheel's speed is too coarse for the slip (flag degraded)
  smoothing: 0.05  # s: output smoother, low-passes the tone wheel's pitch-error noise in established phases
  smoothing_band: 20.0  # N m: ... but never lags the observer's own torque by more than this (steps pass)
