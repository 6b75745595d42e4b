# Paper Sec. V, swapping experiment (Fig. 10): T1 posture (7-D), T2 end
# effector +10 cm in x (6-D), T3 joints 1 and 4 (2-D), reordered three
# times, the first one non-adjacent: T1<T3<T2 -> T2<T3<T1 (0-5 s),
# -> T3<T2<T1 (6-16 s), -> T1<T3<T2 (18-28 s).
name: swap
robot: panda
rate_hz: 2000
duration: 30.0
initial_q_deg: [0, -45, 0, -135, 0, 90, 45]
solver: native
tasks:
  - name: T1_posture
    type: joints
    kp: 25
    kd: 10
    offset_deg: [20, 0, 0, 10, 0, 0, 0]
  - name: T2_ee
    type: frame
    frame: panda_hand_tcp
    mode: full
    kp: 400
    kd: 40
    motion: {offset_m: [0.10, 0, 0], start: 0.0, duration: 3.0, profile: quintic}
  - name: T3_joints
    type: joints
    joints: [panda_joint1, panda_joint4]
    kp: 100
    kd: 20
    offset_deg: [-15, -10]
stack: [[T1_posture], [T3_joints], [T2_ee]]
transitions:
  - {at: 0.0, type: reorder, order: [[T2_ee], [T3_joints], [T1_posture]], duration: 5.0}
  - {at: 6.0, type: reorder, order: [[T3_joints], [T2_ee], [T1_posture]], duration: 10.0}
  - {at: 18.0, type: reorder, order: [[T1_posture], [T3_joints], [T2_ee]], duration: 10.0}
