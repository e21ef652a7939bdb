# Creeping to a stop and resting: the observer's slip denominator goes to zero here.
description: "15 km/h, 2 m/s^2 to standstill, then 3 s at rest with the pedal held"
duration: 6.5
seed: 5
initial_speed: 4.1667    # m/s (15 km/h)
surface: dry_asphalt
driver: {type: deceleration, target: 2.0, start: 1.0, ramp: 0.3, hold_pedal: 80.0}
