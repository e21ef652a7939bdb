# torque-observer calibrate build/calib/brake-release.log --truth build/calib/brake-release.csv --radius-factor (config config/default.yaml + docs/results/config/wheel-speed-lag.yaml)
# fit: RMS mu residual 0.0182 (uncalibrated 0.0987), R^2 0.9956 (uncalibrated 0.8705), 2580 wheel samples
vehicle:
  rolling_radius_factor: 0.3358  # Rr = R0 - factor Fz/kz (eq. 4)
tire:
  front: {c1: 2.50000, c2: 8.5834, c3: 0.49420}
  rear: {c1: 1.78513, c2: 10.4435, c3: 0.50994}
  calibrated_timing: {latency: 0.001, window: 0.005, teeth: 48}  # observer.wheel_speed_timing of the fit
observer:  # for the measured wheel-speed noise 0.0405 rad/s (docs/design.md, "Tuning from the wheel-speed noise")
  theta: 100
  smoothing: 0.05
  smoothing_band: 20
