# Scenario overlay (evaluate --scenario-overlay): the same scenario with the road level, its
# seed, speed, driver and sensors unchanged: the uphill and downhill stops' flat twins.
grade: 0.0
