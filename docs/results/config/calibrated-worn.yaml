# torque-observer calibrate build/calib/worn-front-tires.log --truth build/calib/worn-front-tires.csv --radius-factor (config /work/main/config/default.yaml)
# fit: RMS mu residual 0.0163 (uncalibrated 0.1770), R^2 0.9957 (uncalibrated 0.4912), 1728 wheel samples
vehicle:
  rolling_radius_factor: 0.3279  # Rr = R0 - factor Fz/kz (eq. 4)
tire:
  front: {c1: 0.71375, c2: 41.1634, c3: 0.56218}
  rear: {c1: 0.72162, c2: 55.6747, c3: 0.56392}
