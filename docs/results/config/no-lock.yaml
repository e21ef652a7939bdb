# Without the friction ceiling a wheel lock proves (docs/design.md s.7): the figures before it
observer:
  lock_time: 0   # s: 0 = off (the default is 0.1)
