# torque-observer calibrate build/calib/brake-release.log --truth build/calib/brake-release.csv --radius-factor --no-tuning --static-load (config /work/main/config/default.yaml)
# fit: RMS mu residual 0.0210 (uncalibrated 0.0925), R^2 0.9942 (uncalibrated 0.8861), 2580 wheel samples
vehicle:
  rolling_radius_factor: 0.3368  # Rr = R0 - factor Fz/kz (eq. 4)
tire:
  front: {c1: 2.36055, c2: 9.6587, c3: 0.51089}
  rear: {c1: 1.46739, c2: 14.0284, c3: 0.51350}
  calibrated_timing: {latency: 0, window: 0, teeth: 0}  # observer.wheel_speed_timing of the fit
observer:
  static_load:  # calibrate --static-load: 313 samples not accelerating, 795 in the fit, level road (grade +0.01 %)
    front_share: 0.6001  # -, level share at no tyre force
    sigma: 0.0021  # -, 1 sigma, at least 0.002
    transfer: 0.2109  # -, h/L, least squares on the tyre force
    transfer_sigma: 0.0106  # -, 1 sigma, at least 5 %
