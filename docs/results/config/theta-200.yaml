# theta 200 1/s with the default speed_feedback 10 rad/s: the reference for speed-feedback-40-theta-200 in docs/results.md
observer:
  theta: 200.0
