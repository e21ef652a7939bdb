# Worn front tyres against new rear ones: the front free radius is 2 % smaller in the truth only
# (a worn tread, ~6 mm), so the observer's one configured radius is 2 % too large on the driven
# front axle. The front is the axle that wears on a front-driven car, and the one whose radius
# the observer can learn: the free-rolling undriven rear gives the speed (the reference axle),
# so only the ratio between the axles is observable without an accelerometer (docs/design.md
# s.7). 12 s of cruise on a light throttle (both axles nearly free), then traction, a coast and
# a brake to a stop.
description: "worn front tyres (2 % smaller radius, truth only): 12 s cruise, traction, coast, brake to a stop"
duration: 22.0
seed: 12
initial_speed: 20.0
surface: dry_asphalt
radius_scale: {front: 0.98, rear: 1.0}
driver:
  type: script
  throttle: [[0, 0.12], [12.0, 0.12], [12.05, 0.6], [14.0, 0.6], [14.05, 0]]   # cruise, traction, coast
  pedal:    [[0, 0], [16.0, 0], [16.05, 110], [22.0, 110]]                    # brake to a stop
