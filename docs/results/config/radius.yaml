# Online radius scale of the driven axle against the undriven one, from the speed loop's bias while both roll nearly free (docs/design.md s.7)
observer:
  radius_time: 2.0   # s: time constant of the adaptation (0 = off)
