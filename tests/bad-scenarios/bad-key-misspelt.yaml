name: bad
robot: panda
rate_hz: 2000
duration: 4.0
initial_q_deg: [0, -45, 0, -135, 0, 90, 45]
tasks:
  - {name: ee, type: frame, frame: panda_hand_tcp, kp: 400, kd: 40, motion: {offset_m: [0, -0.2, 0], start: 0.5, duration: 2.0}}
  - {name: posture, type: joints, kp: 25, kd: 10}
  - {name: wrist, type: joints, joints: [panda_joint7], kp: 25, kd: 10}
stack: [[ee], [posture]]
transition:
  - {at: 1.0, type: reorder, order: [[posture], [ee]]}
