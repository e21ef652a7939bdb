# Torque steps both ways at 72 km/h: brake applied and released, throttle applied and released.
description: "72 km/h: brake step on/off, throttle step on/off, lighter brake step on/off"
duration: 9.0
seed: 4
initial_speed: 20.0
surface: dry_asphalt
driver:
  type: script
  pedal:     [[0, 0], [1.0, 0], [1.05, 150], [2.5, 150], [2.55, 0],
              [6.0, 0], [6.05, 90], [7.5, 90], [7.55, 0]]       # N
  throttle:  [[0, 0], [3.5, 0], [3.55, 0.6], [5.0, 0.6], [5.05, 0]]
