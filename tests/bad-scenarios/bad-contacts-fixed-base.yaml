name: bad
robot: panda
rate_hz: 1000
duration: 1.0
contacts:
  - {name: hand, frame: panda_hand_tcp}
tasks:
  - {name: posture, type: joints}
stack: [[posture]]
