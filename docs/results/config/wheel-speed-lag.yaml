# The wheel-speed readings' lag, as the simulated ABS unit's spec gives it (docs/design.md s.7,
# "The wheel speeds' lag"); merge with
#   torque-observer evaluate --overlay docs/results/config/wheel-speed-lag.yaml
# and calibrate with it too (calibrate pairs each reading with the reference of its time).
observer:
  wheel_speed_timing:
    latency: 0.001  # s, from the sample to the frame (the simulated bus's sampling latency)
    window: 0.005   # s, the edges in this window before the sample are averaged
    teeth: 48       # tone-wheel teeth: at low speed one tooth period is longer than half the window
