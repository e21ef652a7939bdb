# observer speed/bias loop gain for the stability check in docs/results.md (default 10 rad/s; must be <= theta/5)
observer:
  speed_feedback: 15.0
