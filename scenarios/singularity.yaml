# Paper Sec. V, singularity experiment (Fig. 8): the end effector draws an
# ellipse in the xy plane that reaches out of the workspace, into the region
# near the stretched-arm singularity. The EE task is split (eq. 20-22) into
# its non-singular directions and its singular one, both on level 1; the
# singular part leaves continuously as the manipulability sqrt(det(J J^T))
# falls from w_on to w_off -- or abruptly at w_on with --no-transition.
# The Panda's 6-D manipulability is 0.08 at the start pose and falls to
# about 0.005 at full stretch (q4 at its limit): the buffer is 0.01-0.04
# here (the paper's 0.005-0.02 belong to its robot and units).
name: singularity
robot: panda
rate_hz: 2000
duration: 13.0
initial_q_deg: [0, -45, 0, -135, 0, 90, 45]
solver: native
tasks:
  - name: ee
    type: frame
    frame: panda_hand_tcp
    mode: full
    kp: 400
    kd: 40
    motion: {ellipse_m: [0.28, 0.15], cycles: 1, start: 0.5, duration: 12.0, profile: quintic}
    singularity: {w_off: 0.01, w_on: 0.04, profile: cubic}
  - name: posture
    type: joints
    kp: 25
    kd: 10
stack: [[ee], [posture]]
# The joint velocity bounds are off here: with two of them active near the
# stretched arm, the end-effector task is singular in the joints left free
# (rank 5) and the command chatters (11 N m steps at 5.2 s); the split above
# sees the whole arm's manipulability only. Without them the arm reaches
# 1.8x the URDF velocity limit. The position bounds stay on.
joint_bounds: {velocity: false}
