# Talos (floating base, both soles as surface contacts) on the contact plant:
# the centre of mass 5 cm sideways and back, then over the right sole; the
# left sole sheds its load and lifts 4 cm while the left hand reaches 10 cm
# forward; the foot comes down and takes its load back, the centre of mass
# returns between the feet.
name: talos_lift_foot
robot: talos
rate_hz: 1000
duration: 8.5
contacts:
  - {name: left_sole, frame: left_sole_link, type: surface, half_length_m: 0.08, half_width_m: 0.04, friction: 0.7}
  - {name: right_sole, frame: right_sole_link, type: surface, half_length_m: 0.08, half_width_m: 0.04, friction: 0.7}
tasks:
  - {name: left_foot, type: frame, frame: left_sole_link, mode: full, kp: 0, kd: 40}   # held still: no slip
  - {name: right_foot, type: frame, frame: right_sole_link, mode: full, kp: 0, kd: 40}
  - {name: com, type: com, kp: 100, kd: 20,
     motion: [{offset_m: [0, 0.05, 0], start: 0.5, duration: 1.0}, {offset_m: [0, 0, 0], start: 1.5, duration: 1.0}]}
  - {name: base, type: frame, frame: root_joint, mode: orientation, kp: 100, kd: 20}
  - {name: left_swing, type: frame, frame: left_sole_link, mode: full, kp: 400, kd: 40,
     motion: [{offset_m: [0, 0, 0.04], start: 4.5, duration: 0.8}, {offset_m: [0, 0, 0], start: 5.8, duration: 0.8}]}
  - {name: hand, type: frame, frame: gripper_left_base_link, mode: position, kp: 100, kd: 20,
     motion: [{offset_m: [0.10, 0, 0], start: 4.5, duration: 1.0}, {offset_m: [0, 0, 0], start: 5.6, duration: 1.0}]}
  - {name: posture, type: joints, kp: 25, kd: 10}
stack: [[left_foot, right_foot], [com], [base], [hand], [posture]]
transitions:
  # shift 2.6-3.6 s over the right sole, the load off 3.6-4.1 s, left_foot -> left_swing 4.1-4.3 s
  - {at: 2.6, type: lift, contact: left_sole, hold: left_foot, free: left_swing,
     shift_duration: 1.0, duration: 0.5, task_duration: 0.2}
  # left_swing -> left_foot and the load back 6.8-7.3 s, the centre of mass between the feet 7.3-8.3 s
  - {at: 6.8, type: place, contact: left_sole, free: left_swing, hold: left_foot,
     shift_duration: 1.0, duration: 0.5, task_duration: 0.2}
