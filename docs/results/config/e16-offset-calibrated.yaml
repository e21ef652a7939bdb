# A calibrated accelerometer (docs/results.md "The uphill stop's end and coast, traced with
# oracles"): the offset known to 0.02 m/s^2, with the simulator's offset set to 0 on the
# command line (e16_oracle.py --sim sensors.accelerometer.offset=0).
observer:
  accel_offset_sigma: 0.02
