# A small scenario for the fuzzer to mutate: every section, briefly.
robot: panda
duration: 0.02
tasks:
  - {name: ee, type: frame, frame: panda_hand, mode: position, motion: {offset_m: [0.0, 0.05, 0.0], duration: 0.01}}
  - {name: posture, type: joints}
stack: [[ee], [posture]]
joint_limits: {buffer_deg: 5, limits_deg: {panda_joint1: [-10, 10]}}
obstacles:
  - {shape: sphere, radius_m: 0.05, position_m: [0.3, 0.3, 0.5], velocity_mps: [0, -0.1, 0]}
obstacle_avoidance: {links: [panda_link5], d_ref_m: 0.1, buffer_m: 0.05}
transitions:
  - {at: 0.002, type: reorder, order: [[posture], [ee]], duration: 0.004}
  - {at: 0.012, type: remove, task: posture, duration: 0.002}
