name: bad
robot: panda
rate_hz: 2000
duration: 4.0
tasks:
  - {name: ee, type: frame, frame: panda_hand_tcp, kp: 400, kd: 40, singularity: {w_off: 0.01, w_on: 0.04}}
  - {name: posture, type: joints, kp: 25, kd: 10}
stack: [[ee], [posture]]
transitions:
  - {at: 1.0, type: reorder, order: [[posture], [ee]]}
