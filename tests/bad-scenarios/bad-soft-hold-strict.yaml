name: bad
robot: panda
rate_hz: 1000
duration: 1.0
soft_hold: 4
tasks:
  - {name: posture, type: joints, kp: 25, kd: 10}
stack: [[posture]]
