# Paper Sec. V, obstacle experiment (Fig. 9): the end effector moves +20 cm
# in y while a ball closes in on the upper arm (panda_link3) from behind.
# One avoidance task per (link geometry, obstacle) pair enters the top of the
# stack as the pair comes within d_ref + buffer (state-driven), so the arm
# leans away through its redundancy and the end effector keeps tracking --
# or abruptly with --no-transition; --no-avoidance only watches the distance.
# Distances are between surfaces: the Panda's collision spheres and cylinders
# (radius 9 cm on links 3-5) and the ball.
name: obstacle
robot: panda
rate_hz: 2000
duration: 6.0
initial_q_deg: [0, -45, 0, -135, 0, 90, 45]
solver: native
tasks:
  - name: ee
    type: frame
    frame: panda_hand_tcp
    mode: full
    kp: 400
    kd: 40
    motion: {offset_m: [0, 0.20, 0], start: 0.5, duration: 2.0, profile: quintic}
  - name: posture
    type: joints
    kp: 25
    kd: 10
stack: [[ee], [posture]]
obstacles:
  - name:# perPa Sec. V, singularity experts singular one, both on level 1; the
# singular part leaves continuously as the manipulability sqrt(det(J J^T))
# falls from w_on to w_o# Pa bpea