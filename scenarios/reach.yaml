# The reach demo (`hqp demo`): the Panda's hand 20 cm to the side over 2 s,
# inverse dynamics at 2 kHz (torque limits, the URDF's joint bounds, then
# ee 6-D > posture); at 2.5 s the posture rises above the end effector over
# 1 s, at 4 s it goes back below over 1 s.
name: reach
robot: panda
rate_hz: 2000
duration: 5.5
initial_q_deg: [0, -45, 0, -135, 0, 90, 45]
solver: native
tasks:
  - name: ee
    type: frame
    frame: panda_hand_tcp
    mode: full
    kp: 400
    kd: 40
    motion: {offset_m: [0, -0.20, 0], start: 0.0, duration: 2.0, profile: quintic}
  - name: posture
    type: joints
    kp: 25
    kd: 10
stack: [[ee], [posture]]
transitions:
  - {at: 2.5, type: reorder, order: [[posture], [ee]], duration: 1.0}
  - {at: 4.0, type: reorder, order: [[ee], [posture]], duration: 1.0}
