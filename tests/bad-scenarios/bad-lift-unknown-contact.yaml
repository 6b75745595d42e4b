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
  - {name: com, type: com, motion: {offset_m: [0, 0.02, 0], start: 0.5, duration: 1.0}}
  - {name: posture, type: joints}
stack: [[FL_hold], [com], [posture]]
transitions:
  - {at: 2.0, type: lift, contact: FX, hold: FL_hold, free: FL_swing}
