# A request plan for the fuzzer to mutate: every request type, queued and
# overlapping, on a robot with continuous joints; joint bounds given.
robot: kinova
rate_hz: 1000
duration: 0.03
initial_q_deg: [170, 180, 90, -170, 90, 30]
tasks:
  - {name: ee, type: frame, frame: j2s6s200_end_effector, mode: full, kp: 400, kd: 40,
     motion: {offset_m: [0.1, 0.0, -0.1], start: 0.0, duration: 0.02, profile: cubic},
     singularity: {w_off: 0.01, w_on: 0.04}}
  - {name: posture, type: joints, kp: 25, kd: 10}
  - {name: wrist, type: joints, joints: [j2s6s200_joint_5, j2s6s200_joint_6], offset_deg: [10, -10]}
  - {name: elbow, type: frame, frame: j2s6s200_link_4, mode: position}
stack: [[ee], [posture]]
joint_limits: {buffer_deg: 5, kp: 400, kv: 40}
joint_bounds: {position: true, velocity: true, velocity_horizon: 0.05, position_horizon: 0.02}
transitions:
  - {at: 0.001, type: insert, task: wrist, level: 1, new_level: false, duration: 0.005}
  - {at: 0.002, type: replace, task: posture, with: elbow, duration: 0.004}
  - {at: 0.003, type: reorder, order: [[elbow, wrist], [ee]], duration: 0.003}
  - {at: 0.004, type: remove, task: wrist, duration: 0.002}
  - {at: 0.005, type: insert, task: posture, level: 0, duration: 0.002}
