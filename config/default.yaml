# torque-observer: a typical front-driven passenger car (docs/design.md s.2 ranges). SI units.
vehicle:
  mass: 1400.0              # kg, with driver
  wheel_inertia: 1.2        # kg m^2, one number or [FL, FR, RL, RR]
  free_radius: 0.31         # m, unloaded tyre radius R0
  vertical_stiffness: 200000.0  # N/m, tyre vertical stiffness kz
  drivetrain: fwd           # awd | fwd | rwd: which wheels the engine can drive
  drag_area: 0.65           # m^2, Cd*A (0 = neglect drag, as the seed does)
  air_density: 1.2          # kg/m^3
  rolling_resistance: 0.012 # f_r (0 = neglect, as the seed does)
  mass_from_loads: 5.0      # s, time constant of the mass read from the loads' sum (0 = mass as set)

tire:
  surface: dry_asphalt      # a preset, or c1/c2/c3, or front: {...} and rear: {...}

observer:
  theta: 100.0              # 1/s, high-gain tuning (seed: 700); calibrate recommends one from the measured wheel-speed noise
  rate_hz: 100.0            # Hz, estimate output rate
  v_floor: 0.5              # m/s, slip denominator floor
  low_speed: 4.0            # m/s, estimates flagged degraded below (seed: 1.5; below ~4 m/s one 48-tooth reading spans a tooth period)
  speed_feedback: 10.0      # rad/s, bandwidth of the vx / driven-axle force correction from free-rolling wheels (<= theta/5 and <= 0.2 rate_hz)
  feedback_speed: 1.0       # m/s, free-rolling undriven wheels are a speed reference above this
  bias_decay: 0.3           # s, the driven-axle force bias fades with this outside free rolling
  traction_threshold: 30.0  # N m, driven-axle torque above which undriven wheels roll free
  free_delay: 0.1           # s, free rolling must last this long before it corrects the speed (brake release lag)
  max_gap: 0.5              # s, longer sample gaps re-initialise the observer
  smoothing: 0.05           # s, output smoother time constant (0 = off, as the seed; docs/results.md)
  smoothing_band: 20.0      # N m, the smoothed torque stays within this of the observer's own
  flat_prior: 0.999         # -, with the accelerometer: the prior probability (0..1, exclusive) that a cold start's road is flat, its sum of grade and offset the offset within accel_offset_sigma, against a grade; splits that sum until the loads (static_load) have measured the offset (docs/design.md s.7, "The start's split without the level share")
  brake_balance: null       # optional: the car's brake balance, e.g. {front_share: 0.70, sigma: 0.02, max_decel: 4.0, time: 0.2}: the front axle's share of the brake torque at equal line pressure (2 x front gain / (2 x front + 2 x rear), N m/bar per wheel), its 1 sigma, the deceleration [m/s^2] up to which it holds (EBD above), the axles' friction scales' time constant [s] (docs/design.md s.7)
  static_load: null         # optional: the car's level-road load share, e.g. {front_share: 0.60, sigma: 0.002, transfer: 0.21, transfer_sigma: 0.02}: the front axle's share of the four load sensors standing or cruising on a level road (as the car is loaded for the drive), its 1 sigma, the load transfer ratio CG height / wheelbase and its 1 sigma; with the accelerometer the loads then measure its offset, so a grade present from the start is told from it (docs/design.md s.7, "The loads' offset")

plausibility:               # every wheel-speed and load sample is checked before the observer sees it (docs/daemon.md)
  enabled: true             # false: no physical checks (SNA raw values and classic/FD mismatches are still dropped)
  max_brake_torque: [2790.0, 1188.0]  # N m, the largest brake torque of one front, one rear wheel
  max_drive_torque: 1351.0  # N m, the largest drive torque of one driven wheel
  mu_max: 1.2               # highest road friction coefficient: the road's most on a wheel
  max_speed: 70.0           # m/s, top speed (the wheel-speed ceiling adds 50 % spin)
  load_factor: 0.6          # one wheel's largest load, share of M g
  load_band: 0.25           # the load sum may depart this much from M g
  frozen_cycles: 4          # identical payloads in a row while moving = frozen sender (no alive counter)
  fault_n: 3                # an input is faulted (estimates invalid) after fault_n rejects of its last fault_m samples
  fault_m: 5
  clear_after: 5            # and clears after this many accepted samples in a row
  sna_all_ones: true        # all ones of an unsigned signal whose DBC range leaves it out = not available

can:                        # the daemon: bus, DBC files, signal mapping (docs/daemon.md)
  interface: socketcan      # python-can interface, passed explicitly to can.Bus; -i overrides
  channel: vcan0            # -c overrides
  # dbc: my_car.dbc         # input DBC or a list ([car.dbc, loads.dbc]), relative to this file (default: the project's dbc/torque_observer.dbc)
  # output_dbc: ...         # DBC of the estimate frames (default: the project's)
  receive_filters: auto     # kernel ID filters: auto (= on for socketcan), true, false
  send: true                # false = listen only
  dejitter: true            # wheel-speed sample times on the sender's periodic grid, not raw receive times
  inputs:
    wheel_speeds:
      message: WheelSpeeds
      signals: [WheelSpeed_FL, WheelSpeed_FR, WheelSpeed_RL, WheelSpeed_RR]
      unit: rad/s           # rad/s | rpm | km/h | m/s (km/h, m/s: divided by radius, default vehicle.free_radius)
      timeout_cycles: 5     # stale after 5 x GenMsgCycleTime without a frame (cycle_time: s overrides the DBC)
      e2e: auto             # AUTOSAR E2E Profile 2 CRC and counter check: auto (= on when the DBC gives the message an E2EDataID), true, false
    wheel_loads:
      message: WheelLoads
      signals: [WheelLoad_FL, WheelLoad_FR, WheelLoad_RL, WheelLoad_RR]
      unit: N               # N | kN | kg
      timeout_cycles: 5
      e2e: auto
    brake:                  # optional: "brake: null" when the car has no brake signal
      message: BrakeStatus
      signal: BrakePedalActive
      threshold: 0.5        # pressed when the value exceeds this (e.g. a pressure in bar)
      timeout_cycles: 5
      e2e: auto
    acceleration: null      # optional longitudinal accelerometer, e.g. {message: Acceleration, signal: LongitudinalAcceleration, unit: m/s^2, timeout_cycles: 5, e2e: auto} (unit m/s^2 | g; forward positive, docs/configuration.md); not yet used by the estimator
