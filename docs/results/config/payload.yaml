# Scenario overlay (evaluate --scenario-overlay): the same scenario with the car carrying an
# unannounced payload of 300 kg (truth only; the observer keeps vehicle.mass = 1400 kg).
# The payload (docs/results.md "An unannounced payload", 2026-12-18), x behind the front axle,
# z above the ground, on the simulated car (wheelbase 2.6 m, CG 1.04 m behind the front axle,
# 0.55 m high):
#   front passenger   75 kg  x 1.15 m  z 0.65 m   (seated: hip point ~0.5 m, torso above)
#   two rear seats   150 kg  x 2.05 m  z 0.65 m   (just ahead of the rear axle)
#   luggage           75 kg  x 3.20 m  z 0.60 m   (the boot, 0.6 m behind the rear axle)
#   payload          300 kg  x 2.11 m  z 0.64 m
# The loaded car: mass 1700 kg; CG x = (1400 1.04 + 300 2.1125) / 1700 = 1.229 m, so the
# front share 1 - 1.229 / 2.6 = 0.527 (from 0.600); CG height (1400 0.55 + 300 0.64) / 1700 =
# 0.566 m; pitch inertia 2100 + sum m (x - 1.229)^2 over the car and the payload = 2540 kg m^2.
# The springs and dampers are the car's (the simulator settles the body on them at the start).
chassis:
  mass: 1700.0
  front_weight: 0.527
  cg_height: 0.566
  pitch_inertia: 2540.0
