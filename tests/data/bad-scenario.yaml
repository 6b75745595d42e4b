name: bad
robot: panda
duration: 1.0
tasks:
  - {name: ee, type: frame, frame: panda_hand_tcp}
stack: [[ee], [posture]]
