"""A 3-level IK stack on the Panda (position ≺ orientation ≺ posture) with a
priority swap of position and posture halfway, continuous; plots the joint
velocities and the activation β of every task to ik_swap.png."""
import os

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import hqp  # noqa: E402

robot = hqp.RobotModel.load("panda")
q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
data = robot.createData()
robot.update(data, q, np.zeros(7))

position = hqp.FrameTask("position", robot, "panda_hand_tcp", hqp.FrameTaskMode.Position)
orientation = hqp.FrameTask("orientation", robot, "panda_hand_tcp", hqp.FrameTaskMode.Orientation)
posture = hqp.JointTask("posture", robot)
for task in (position, orientation):
    task.setGains(5.0, 0.0)
    task.setReference(task.currentAsReference(robot, data))
posture.setGains(2.0, 0.0)
posture.setReference(q + np.array([0.4, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0]))
target = position.reference()
target.position = target.position + np.array([0.0, -0.15, 0.05])
position.setReference(target)

ik = hqp.InverseKinematics(robot, [[position], [orientation], [posture]])
dt, T = 0.005, 4.0
times, dq, betas = [], [], []
for k in range(int(T / dt)):
    t = k * dt
    if k == int(2.0 / dt):  # halfway: the posture takes priority over the position, over 1 s
        ik.reorder([[posture], [orientation], [position]], t, 1.0)
    ik.step(q, np.zeros(7), t)
    v = ik.velocity
    q = q + dt * v
    times.append(t)
    dq.append(v)
    betas.append([p.beta for p in ik.transitions().progress(t)])
dq, betas = np.array(dq), np.array(betas)
names = [p.name for p in ik.transitions().progress(T)]
print("order at the end:", ik.order())
print("largest change of dq between ticks: %.4f rad/s" % np.abs(np.diff(dq, axis=0)).max())

fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
a1.plot(times, dq)
a1.set_ylabel("joint velocity [rad/s]")
a1.legend([f"q{j + 1}" for j in range(7)], ncol=7, fontsize=7)
a2.plot(times, betas)
a2.set_ylabel("β")
a2.set_xlabel("time [s]")
a2.legend(names)
a1.set_title("Panda IK: position ≺ orientation ≺ posture, swapped at 2 s over 1 s")
out = os.path.join(os.environ.get("HQP_EXAMPLE_OUT", "."), "ik_swap.png")
fig.savefig(out, dpi=100)
print("wrote", out)
