# torque-observer calibrate build/calib/brake-release.log --truth build/calib/brake-release.csv --radius (config /work/main/config/default.yaml)
# fit: RMS mu residual 0.0242 (uncalibrated 0.0919), R^2 0.9923 (uncalibrated 0.8878), 2580 wheel samples
vehicle:
  free_radius: 0.30893  # m, effective R0
tire:
  front: {c1: 2.50000, c2: 9.3965, c3: 0.50311}
  rear: {c1: 1.98275, c2: 9.2038, c3: 0.51119}
