# Scenario overlay (evaluate --scenario-overlay): frames exactly periodic, none dropped.
sensors:
  frames: {jitter: 0.0, drop_rate: 0.0}
