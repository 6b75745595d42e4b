name: bad
robot: talos
rate_hz: 1000
duration: 1.0
contacts:
  - {name: left_sole, frame: left_sole_link, type: wrench, half_length_m: 0.08, half_width_m: 0.04}
  - {name: right_sole, frame: right_sole_link, type: wrench, facets: 6}
tasks:
  - {name: posture, type: joints}
stack: [[posture]]
