# Go2 (floating base, four point feet) on the contact plant: the centre of
# mass 5 cm sideways and back, then over the three feet that stay; the
# front-left foot sheds its load, lifts 5 cm and comes down again; it takes
# its load back and the centre of mass returns over all four.
name: go2_lift_leg
robot: go2
rate_hz: 1000
duration: 8.0
contacts:
  - {name: FL, frame: FL_foot, friction: 0.7}
  - {name: FR, frame: FR_foot, friction: 0.7}
  - {name: RL, frame: RL_foot, friction: 0.7}
  - {name: RR, frame: RR_foot, friction: 0.7}
tasks:
  - {name: FL_hold, type: frame, frame: FL_foot, mode: position, kp: 0, kd: 40}  # held still: no slip
  - {name: FR_hold, type: frame, frame: FR_foot, mode: position, kp: 0, kd: 40}
  - {name: RL_hold, type: frame, frame: RL_foot, mode: position, kp: 0, kd: 40}
  - {name: RR_hold, type: frame, frame: RR_foot, mode: position, kp: 0, kd: 40}
  - {name: com, type: com, kp: 100, kd: 20,
     motion: [{offset_m: [0, 0.05, 0], start: 0.5, duration: 1.0}, {offset_m: [0, 0, 0], start: 1.5, duration: 1.0}]}
  - {name: base, type: frame, frame: root_joint, mode: orientation, kp: 100, kd: 20}
  - {name: FL_swing, type: frame, frame: FL_foot, mode: position, kp: 400, kd: 40,
     motion: [{offset_m: [0, 0, 0.05], start: 4.4, duration: 0.8}, {offset_m: [0, 0, 0], start: 5.5, duration: 0.8}]}
  - {name: posture, type: joints, kp: 25, kd: 10}
stack: [[FL_hold, FR_hold, RL_hold, RR_hold], [com], [base], [posture]]
transitions:
  # shift 2.6-3.6 s over FR, RL, RR; the load off 3.6-4.1 s; FL_hold -> FL_swing 4.1-4.3 s
  - {at: 2.6, type: lift, contact: FL, hold: FL_hold, free: FL_swing, shift_duration: 1.0, duration: 0.5, task_duration: 0.2}
  # FL_swing -> FL_hold and the load back 6.4-6.9 s, the centre of mass over all four 6.9-7.9 s
  - {at: 6.4, type: place, contact: FL, free: FL_swing, hold: FL_hold, shift_duration: 1.0}
