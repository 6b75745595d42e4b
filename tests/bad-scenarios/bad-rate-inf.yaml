# Paper Sec. V, joint-limit experiment (Fig. 7): the end effector moves
# -20 cm in y while joint 1 is limited to [-10, 10] degrees with a 5 degree
# buffer; the limit tasks enter the top of the stack as the joints reach
# their buffers (state-driven) -- or abruptly with --no-transition.
name: joint_limit
robot: panda
rate_hz: .inf
duration: 4.0
initial_q_deg: [0, -45, 0, -135, 0, 90, 45]
solver: native
tasks:
  - name: ee
    type: frame
    frame: panda_hand_tcp
    mode: full
    kp: 400
    kd: 40
    motion: {offset_m: [0, -0.20, 0], start: 0.5, duration: 2.0, profile: quintic}
  - name: posture
    type: joints
    kp: 25
    kd: 10
stack: [[ee], [posture]]
joint_limits:
  buffer_deg: 5
  kp: 400
  kv: 40
  limits_deg: {panda_joint1: [-10, 10]}
