"""Continuous joints (nq != nv: q holds cos, sin): the Kinova arm's scenario
takes one angle in degrees per joint, its joint-limit tasks skip the
joints without limits (and say so), and the log, summary and plots show one
angle per joint, named by the URDF."""
import math

import hqp

import hqp_cli


SCENARIO = """name: kinova
robot: kinova
rate_hz: 1000
duration: 1.5
initial_q_deg: {q0}
tasks:
  - {{name: ee, type: frame, frame: j2s6s200_end_effector, mode: position, kp: 400, kd: 40,
     motion: {{offset_m: [0.1, 0.1, -0.1], start: 0.2, duration: 1.0}}}}
  - {{name: posture, type: joints, kp: 25, kd: 10}}
stack: [[ee], [posture]]
joint_limits: {{buffer_deg: 5}}
transitions:
  - {{at: 0.5, type: reorder, order: [[posture], [ee]], duration: 0.5}}
"""


def run(tmp_path, q0):
    path = tmp_path / "k.yaml"
    path.write_text(SCENARIO.format(q0=q0))
    out = tmp_path / "out"
    return hqp_cli.run(path, out, plots=True), out


def test_angles_in_degrees_one_per_joint(tmp_path):
    r, out = run(tmp_path, "[170, 180, 90, -170, 90, 30]")
    assert r.returncode == 0, r.stdout + r.stderr
    summary, rows = hqp_cli.outputs(out)
    robot = hqp.RobotModel.load("kinova")
    names = [j for j in summary["joint_names"]]
    assert names == [f"j2s6s200_joint_{k}" for k in range(1, 7)]
    assert summary["joint_limit_tasks_skipped"] == ["j2s6s200_joint_1", "j2s6s200_joint_4", "j2s6s200_joint_6"]
    assert summary["joint_limits_deg"][0] is None and summary["joint_limits_deg"][1] is not None
    first = rows[0]
    # The log holds angles (not cos/sin): the start, one column per joint.
    assert [round(math.degrees(float(first[f"q{j}"]))) for j in range(1, 7)] == [170, 180, 90, -170, 90, 30]
    assert "q7" not in first
    assert (out / "joints.png").exists()
    # The continuous joints stay angles across ±180°: no jump of 360° in the log.
    for j in (1, 4, 6):
        qs = [float(row[f"q{j}"]) for row in rows]
        assert max(abs(a - b) for a, b in zip(qs, qs[1:])) < 0.1


def test_wrong_count_is_refused(tmp_path):
    r, _ = run(tmp_path, "[0, 0, 0, 0, 0, 0, 0, 0, 0]")  # nine zeros (raw cos, sin): refused
    assert r.returncode == 2
    assert "initial_q_deg" in r.stderr and "expected 6 numbers, got 9" in r.stderr


def test_joint_task_on_continuous_joints():
    robot = hqp.RobotModel.load("kinova")
    posture = hqp.JointTask("posture", robot)  # every joint, continuous ones included
    assert posture.dim == 6
