# The simulated car's level-road load share and load transfer ratio, as a user would measure
# them (docs/design.md s.7, "The loads' offset"): the front axle's share of the four load
# sensors standing or cruising on a level road (config/simulated-car's front_weight 0.60; to the
# 0.002 a parked-level reading gives with the driver aboard), and CG height over wheelbase
# (0.55 / 2.6; to the 10 % a tilt or a braking fit gives). Merge with
#   torque-observer evaluate ... --overlay docs/results/config/static-load.yaml
observer:
  static_load: {front_share: 0.60, sigma: 0.002, transfer: 0.2115, transfer_sigma: 0.02}
