# The seed's Fig. 5 manoeuvre: 100 km/h, 6 m/s^2 held by the driver through the pedal, to standstill.
description: "100 km/h, driver holds 6 m/s^2 by pedal to standstill, dry asphalt (seed Fig. 5)"
duration: 7.5            # s
seed: 1
initial_speed: 27.7778   # m/s (100 km/h)
surface: dry_asphalt
driver:
  type: deceleration
  target: 6.0            # m/s^2
  start: 1.0             # s
  ramp: 0.3              # s
sensors:                 # realistic but modest; every block can be switched off (enabled: false)
  wheel_speed: {enabled: true, teeth: 48, timer_resolution: 1.0e-6, pitch_error: 0.001,
                min_speed: 1.5, window: 0.005, noise: 0.0}
  load: {enabled: true, noise: 20.0}
  frames: {enabled: true, jitter: 1.0e-4, drop_rate: 0.001, latency: 0.001}
