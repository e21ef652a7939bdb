description: "80 km/h on wet asphalt, 5 m/s^2 by pedal to standstill"
duration: 7.0
seed: 6
initial_speed: 22.2222   # m/s (80 km/h)
surface: wet_asphalt
driver: {type: deceleration, target: 5.0, start: 1.0, ramp: 0.3}
