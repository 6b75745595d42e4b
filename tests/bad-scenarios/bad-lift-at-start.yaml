name: bad
robot: go2
rate_hz: 1000
duration: 4.0
contacts:
  - {name: FL, frame: FL_foot}
  - {name: FR, frame: FR_foot}
  - {name: RL, frame: RL_foot}
  - {name: RR, frame: RR_foot}
tasks:
  - {name: FL_hold, type: frame, frame: FL_foot, mode: position, kp: 0, kd: 0}
  - {name: FL_swing, type: frame, frame: FL_foot, mode: position}
  - {name: com, type: com}
  - {name: posture, type: joints}
stack: [[FL_hold], [com], [posture]]
transitions:
  - {at: 0, type: lift, contact: FL, hold: FL_hold, free: FL_swing}
