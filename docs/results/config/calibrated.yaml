# torque-observer calibrate build/calib/brake-release.log --truth build/calib/brake-release.csv --radius-factor (config /work/main/config/default.yaml)
# fit: RMS mu residual 0.0205 (uncalibrated 0.0923), R^2 0.9944 (uncalibrated 0.8868), 2580 wheel samples
vehicle:
  rolling_radius_factor: 0.3368  # Rr = R0 - factor Fz/kz (eq. 4)
tire:
  front: {c1: 2.33463, c2: 9.7833, c3: 0.51088}
  rear: {c1: 1.45763, c2: 14.1538, c3: 0.51359}
