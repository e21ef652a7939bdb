# the speed/bias loop at 40 rad/s needs theta >= 200 1/s (speed_feedback <= theta/5): stability check in docs/results.md
observer:
  theta: 200.0
  speed_feedback: 40.0
