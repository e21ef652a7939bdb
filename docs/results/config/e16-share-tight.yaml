# The level load share taken as known to 0.0002 instead of calibrate's floor of 0.002
# (docs/results.md "The uphill stop's end and coast, traced with oracles"; after
# static-load-calibrated).
observer:
  static_load: {sigma: 0.0002}
