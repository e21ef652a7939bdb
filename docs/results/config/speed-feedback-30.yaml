# 30 rad/s with the tuning's theta 100 is a configuration error since 57de684 (speed_feedback <= theta/5):
# reproduce.sh step 10 checks that it is refused and keeps the message in config/speed-feedback-30-error.txt
observer:
  speed_feedback: 30.0
