# The simulated car's brake balance (docs/design.md s.7, "The brake balance"): 15.5 and 6.6 N m/bar
# per wheel at the same line pressure, so the front axle carries 15.5 / (15.5 + 6.6) of the brake
# torque; the simulator models no EBD or ABS, so the split holds at every deceleration.
observer:
  brake_balance:
    front_share: 0.7014  # -, 2 x 15.5 / (2 x 15.5 + 2 x 6.6)
    sigma: 0.01          # -, 1 sigma (the simulator's gains are exact; a real car's pads: ~0.02)
    max_decel: 10.0      # m/s^2: no EBD in the simulator (a real car: ~4, where EBD acts)
