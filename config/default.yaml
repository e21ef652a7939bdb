# torque-observer: a typical front-driven passenger car (REFERENCE.md s.2 ranges). SI units.
vehicle:
  mass: 1400.0              # kg, with driver
  wheel_inertia: 1.2        # kg m^2, one number or [FL, FR, RL, RR]
  free_radius: 0.31         # m, unloaded tyre radius R0
  vertical_stiffness: 200000.0  # N/m, tyre vertical stiffness kz
  drivetrain: fwd           # awd | fwd | rwd: which wheels the engine can drive
  drag_area: 0.65           # m^2, Cd*A (0 = neglect drag, as the seed does)
  air_density: 1.2          # kg/m^3
  rolling_resistance: 0.012 # f_r (0 = neglect, as the seed does)

tire:
  surface: dry_asphalt      # a preset, or c1/c2/c3, or front: {...} and rear: {...}

observer:
  theta: 700.0              # 1/s, high-gain tuning (seed: 700)
  rate_hz: 100.0            # Hz, estimate output rate
  v_floor: 0.5              # m/s, slip denominator floor
  low_speed: 1.5            # m/s, estimates flagged degraded below
  speed_feedback: 10.0      # rad/s, bandwidth of the vx / driven-axle force correction from free-rolling wheels
  bias_decay: 0.3           # s, the driven-axle force bias fades with this outside free rolling
  traction_threshold: 30.0  # N m, driven-axle torque above which undriven wheels roll free
  max_gap: 0.5              # s, longer sample gaps re-initialise the observer
