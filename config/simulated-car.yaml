# The simulator's car (torque_observer.sim defaults) as a user would configure it after
# calibrating on a run with known torques: config/default.yaml, with the tyre law and the
# rolling-radius factor fitted by `torque-observer calibrate` on the brake-release scenario
# (docs/results/config/calibrated.yaml) and the evaluation's tuning (docs/results/config/tuning.yaml).
# Used by `make demo`. Regenerate both with docs/results/reproduce.sh.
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
  rolling_radius_factor: 0.3368  # fitted (the seed's 0.28 after Ellis)

tire:                       # fitted by torque-observer calibrate on the simulator's brake-release run
  front: {c1: 2.36055, c2: 9.6587, c3: 0.51089}
  rear: {c1: 1.46739, c2: 14.0284, c3: 0.51350}
  calibrated_timing: {latency: 0, window: 0, teeth: 0}  # fitted without a wheel-speed lag (observer.wheel_speed_timing)

observer:
  theta: 100.0              # 1/s, the sweep's best with the 48-tooth wheel (docs/results.md)
  rate_hz: 100.0            # Hz, estimate output rate
  v_floor: 0.5              # m/s, slip denominator floor
  low_speed: 4.0            # m/s, below this one sensor reading spans a tooth: degraded
  speed_feedback: 10.0      # rad/s, bandwidth of the vx / driven-axle force correction from free-rolling wheels (<= theta/5 and <= 0.2 rate_hz)
  feedback_speed: 1.0       # m/s, free-rolling undriven wheels are a speed reference above this
  bias_decay: 0.3           # s, the driven-axle force bias fades with this outside free rolling
  traction_threshold: 30.0  # N m, driven-axle torque above which undriven wheels roll free
  free_delay: 0.1           # s, free rolling must last this long before it corrects the speed (brake release lag)
  max_gap: 0.5              # s, longer sample gaps re-initialise the observer
  smoothing: 0.05           # s, output smoother time constant (0 = off; docs/results.md)
  smoothing_band: 20.0      # N m, the smoothed torque stays within this of the observer's own
  flat_prior: 0.999         # -, with the accelerometer: the prior probability (0..1, exclusive) that a cold start's road is flat, its sum of grade and offset the offset within accel_offset_sigma, against a grade; splits that sum until the loads (static_load) have measured the offset (docs/design.md s.7, "The start's split without the level share")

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
  # dbc: my_car.dbc         # input DBC, relative to this file (default: the project's dbc/torque_observer.dbc)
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
    acceleration: null      # optional longitudinal accelerometer (as config/default.yaml); not yet used by the estimator
