# Observer overlay: the configured vehicle.mass always, not the mass read from the wheel loads'
# sum (docs/design.md s.7, "The mass from the loads"): the observer before 2026-12-18.
vehicle:
  mass_from_loads: 0.0
