"""A Go2 on the contact plant: it shifts its centre of mass over three feet,
lifts the fourth with a continuous contact release, holds it 4 cm up, puts
it down with a continuous engagement and shifts back. Plots the centre-of-
mass error, the feet's normal forces and the lifted foot's height to
quadruped_lift.png. HQP_EXAMPLE_OUT is where the figure goes,
HQP_EXAMPLE_DURATION shortens the run (s)."""
import os

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import hqp  # noqa: E402

FEET = ["FL_foot", "FR_foot", "RL_foot", "RR_foot"]
LIFTED = FEET[0]
DT = 1e-3


def quintic(s):
    """The quintic profile (value, slope, curvature) at s in [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    p = hqp.Profile.Quintic
    return hqp.shape(p, s), hqp.shapeSlope(p, s), hqp.shapeCurvature(p, s)


robot = hqp.RobotModel.load("go2")
q0, v0 = robot.defaultConfiguration(), np.zeros(robot.nv)
data = robot.createData()
robot.update(data, q0, v0)
weight = robot.mass * 9.81

settings = hqp.IdSettings()
contacts = []
for name in FEET:
    c = hqp.ContactSettings()
    c.name, c.frame, c.friction, c.maxNormalForce = name, name, 0.7, weight
    contacts.append(c)
settings.contacts = contacts
holds = {}
for name in FEET:  # each foot kept still while it is a contact
    t = hqp.FrameTask(name, robot, name, hqp.FrameTaskMode.Position)
    t.setReference(t.currentAsReference(robot, data))
    t.setGains(0.0, 0.0)
    holds[name] = t
com = hqp.CenterOfMassTask("com", robot)
start = com.currentAsReference(robot, data)
com.setGains(100.0, 20.0)
posture = hqp.JointTask("posture", robot)
ctrl = hqp.InverseDynamics(robot, [list(holds.values()), [com], [posture]], settings=settings)
lift = hqp.FrameTask("lift", robot, LIFTED, hqp.FrameTaskMode.Position)
lift.setGains(400.0, 40.0)
foot0 = holds[LIFTED].reference()

plant_settings = hqp.PlantSettings()
plant_settings.dt = DT
plant = hqp.Plant(robot, q0, v0, plant_settings)
for name in FEET:
    plant.hold(name, False)

over = np.mean([robot.framePose(data, robot.frameId(f)).translation[:2] for f in (FEET[1], FEET[2])], axis=0)
way = over - start.position[:2]
duration = float(os.environ.get("HQP_EXAMPLE_DURATION", "7.0"))
log = {"t": [], "com_error": [], "height": [], **{f: [] for f in FEET}}
for k in range(int(round(duration / DT))):
    t = k * DT
    target = hqp.CenterOfMassReference()
    target.position = start.position.copy()
    s_go, s_back = quintic(t - 1.0), quintic(t - 5.5)  # over the tripod over 1-2 s, back over 5.5-6.5 s
    target.position[:2] += (s_go[0] - s_back[0]) * way
    vel, acc = np.zeros(3), np.zeros(3)
    vel[:2] = (s_go[1] * (1.0 < t < 2.0) - s_back[1] * (5.5 < t < 6.5)) * way
    acc[:2] = (s_go[2] * (1.0 < t < 2.0) - s_back[2] * (5.5 < t < 6.5)) * way
    target.velocity, target.acceleration = vel, acc
    com.setReference(target)
    if k == int(round(2.0 / DT)):
        ctrl.releaseContact(LIFTED, t, 0.5)
    if k == int(round(2.5 / DT)):  # released: the plant lets go, the foot follows its own task
        plant.release(LIFTED)
        ctrl.replace(holds[LIFTED], lift, t, 0.2)
    if 2.5 <= t < 5.0:
        up, down = quintic(t - 2.5), quintic(t - 4.0)
        ref = hqp.FrameReference()
        ref.position = foot0.position + np.array([0.0, 0.0, 0.04 * (up[0] - down[0])])
        ref.velocity = np.array([0, 0, 0.04 * (up[1] * (t < 3.5) - down[1] * (t > 4.0)), 0, 0, 0])
        ref.acceleration = np.array([0, 0, 0.04 * (up[2] * (t < 3.5) - down[2] * (t > 4.0)), 0, 0, 0])
        lift.setReference(ref)
    if k == int(round(5.0 / DT)):  # down again: held, the bounds open
        plant.hold(LIFTED, False)
        ctrl.replace(lift, holds[LIFTED], t, 0.2)
        ctrl.engageContact(LIFTED, t, 0.5)
    status = ctrl.step(plant.q, plant.v, t)
    assert status == hqp.SolveStatus.Optimal, f"t = {t}: {status}"
    assert plant.step(ctrl.torque), f"the plant diverged at t = {t}"
    robot.update(data, plant.q, plant.v)
    log["t"].append(t)
    log["com_error"].append(1e3 * np.linalg.norm(com.currentAsReference(robot, data).position - target.position))
    log["height"].append(100 * (robot.framePose(data, robot.frameId(LIFTED)).translation[2] - foot0.position[2]))
    for f in FEET:
        log[f].append(ctrl.contactForce(f)[2])

fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
for f in FEET:
    ax[0].plot(log["t"], log[f], label=f)
ax[0].set_ylabel("normal force [N]")
ax[0].legend(ncol=4, fontsize=8)
ax[1].plot(log["t"], log["height"])
ax[1].set_ylabel(f"{LIFTED} height [cm]")
ax[2].plot(log["t"], log["com_error"])
ax[2].set_ylabel("CoM error [mm]")
ax[2].set_xlabel("t [s]")
fig.tight_layout()
out = os.path.join(os.environ.get("HQP_EXAMPLE_OUT", "."), "quadruped_lift.png")
fig.savefig(out, dpi=100)
print(f"{len(log['t'])} ticks; worst CoM error {max(log['com_error']):.2f} mm; "
      f"{LIFTED} up to {max(log['height']):.1f} cm; figure: {out}")
