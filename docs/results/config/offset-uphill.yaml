# The accelerometer's offset as a user would calibrate it standing on the flat (or carry it over
# from earlier drives): the simulated sensor's offset at the start of uphill-stop (seed 7, also
# icy-road's), 0.19 m/s^2, to the 0.02 m/s^2 a calibration gives (docs/design.md s.7).
observer:
  accel_offset: 0.19
  accel_offset_sigma: 0.02
