# The simulated car's pitch gradient as the nominal stop's sustained braking shows it (docs/design.md s.6,
# "Nominal braking with the accelerometer"), instead of accelerometer.yaml's 1.84; merge after it with
#   torque-observer evaluate --overlay docs/results/config/accelerometer.yaml --overlay docs/results/config/pitch-gradient-2.5.yaml
vehicle:
  pitch_gradient: 2.5   # deg/g
