"""The URDF's joint limits hold by default under demands beyond the torques
(the Panda starting at a limit with the elbow nearly straight; an
end-effector target 2 m away), and the summary says which bounds held; with
--no-joint-bounds the same runs overrun (so the demand is real)."""
import math

import hqp
import pytest

import hqp_cli


SCENARIO = """name: bounds
robot: panda
rate_hz: 2000
duration: 3.0
initial_q_deg: {q0}
tasks:
  - name: ee
    type: frame
    frame: panda_hand_tcp
    kp: 400
    kd: 40
    motion: {{offset_m: {offset}, start: 0.2, duration: 1.0, profile: quintic}}
  - name: posture
    type: joints
    kp: 25
    kd: 10
stack: [[ee], [posture]]
joint_limits:
  buffer_deg: 5
  limits_deg: {{panda_joint1: [-10, 10]}}
"""


def run(tmp_path, q0, offset, *flags):
    path = tmp_path / "s.yaml"
    path.write_text(SCENARIO.format(q0=q0, offset=offset))
    out = tmp_path / ("out" + "".join(flags))
    r = hqp_cli.run(path, out, *flags)
    assert r.returncode == 0, r.stdout + r.stderr
    summary, rows = hqp_cli.outputs(out)
    robot = hqp.RobotModel.load("panda")
    lo, up, vmax = robot.positionLower, robot.positionUpper, robot.velocityLimit
    excess = max(max(lo[j] - float(r[f"q{j + 1}"]), float(r[f"q{j + 1}"]) - up[j]) for r in rows for j in range(7))
    speed = max(abs(float(r[f"dq{j + 1}"])) / vmax[j] for r in rows for j in range(7))
    return summary, math.degrees(excess), speed


@pytest.mark.parametrize("q0, offset", [
    ("[10, -45, 0, -4, 0, 90, 45]", "[0, -0.20, 0]"),   # at a limit, the elbow nearly straight
    ("[0, -45, 0, -135, 0, 90, 45]", "[2.0, 0, 0]"),    # a target out of reach
])
def test_limits_hold_by_default(tmp_path, q0, offset):
    summary, excess, speed = run(tmp_path, q0, offset)
    assert summary["joint_bounds"]["position"] and summary["joint_bounds"]["velocity"]
    assert excess <= 0.5, f"a joint {excess:.2f} deg past its URDF limit"
    assert speed <= 1.05, f"a joint at {speed:.2f} x its URDF velocity limit"
    off, excess_off, speed_off = run(tmp_path, q0, offset, "--no-joint-bounds")
    assert not off["joint_bounds"]["position"] and not off["joint_bounds"]["velocity"]
    assert excess_off > 5.0 or speed_off > 1.5, (excess_off, speed_off)


def test_settings_reach_the_formulations():
    robot = hqp.RobotModel.load("panda")
    s = hqp.IdSettings()
    s.jointBounds.position = False
    s.period = 0.002
    posture = hqp.JointTask("posture", robot)
    idc = hqp.InverseDynamics(robot, [[posture]], settings=s)
    assert idc.jointBounds().rows == 7  # the velocity bounds
    assert idc.period == pytest.approx(0.002)
    s.jointBounds.velocity = False
    assert hqp.InverseDynamics(robot, [[posture]], settings=s).jointBounds().rows == 0
