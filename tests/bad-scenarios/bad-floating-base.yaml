name: bad
robot: go2
rate_hz: 1000
duration: 1.0
tasks:
  - {name: posture, type: joints, kp: 25, kd: 10}
stack: [[posture]]
