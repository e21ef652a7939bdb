# The simulated car's brake balance set WRONG by +0.05 (0.7514 against the truth's 0.7014)
observer:
  brake_balance:
    front_share: 0.7514
    sigma: 0.01
    max_decel: 10.0
