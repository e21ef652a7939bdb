# torque-observer calibrate build/calib/nominal-braking.log --truth build/calib/nominal-braking.csv --radius-factor (config /work/main/config/default.yaml)
# fit: RMS mu residual 0.0199 (uncalibrated 0.0974), R^2 0.9936 (uncalibrated 0.8464), 1724 wheel samples
vehicle:
  rolling_radius_factor: 0.3279  # Rr = R0 - factor Fz/kz (eq. 4)
tire:
  front: {c1: 0.65345, c2: 96.0102, c3: 0.61497}
  rear: {c1: 0.71199, c2: 58.7006, c3: 0.56565}
