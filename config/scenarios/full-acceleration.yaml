# The seed's Fig. 12: full throttle from standstill, front-driven, through the gears (~25 s).
description: "full throttle from standstill, front-driven, gear shifts 1-5, 25 s (seed Fig. 12)"
duration: 25.0
seed: 3
initial_speed: 0.0
surface: dry_asphalt
powertrain: {drivetrain: fwd, traction_control: true}
driver: {type: throttle, throttle: 1.0, start: 0.5}
