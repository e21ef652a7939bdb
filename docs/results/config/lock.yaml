# A friction ceiling from a wheel lock, with the accelerometer (docs/design.md s.7)
observer:
  lock_time: 0.1   # s: time constant of the ceiling (0 = off, the default)
