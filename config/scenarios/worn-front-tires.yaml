# The seed's section 5: the same stop with the front tyres' friction at 70 % in the truth only.
description: "nominal-braking with worn front tyres (front friction 70 % in the truth only)"
duration: 7.5
seed: 2
initial_speed: 27.7778
surface: dry_asphalt
friction_scale: {front: 0.7, rear: 1.0}
driver: {type: deceleration, target: 6.0, start: 1.0, ramp: 0.3}
