"""`hqp run` on a floating-base robot: the actuated joints as the log's
joints (initial_q_deg, joint limits), the base and contact columns, a
centroidal-momentum task, and the refusals that name what is wrong."""
import math
import os

from hqp_cli import ROOT, outputs, run

GO2 = open(os.path.join(ROOT, "scenarios", "go2_lift_leg.yaml")).read()
START = [0, 45, -90, 0, 45, -90, 0, 45, -90, 0, 45, -90]


def scenario(tmp_path, text, name="go2.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_floating_base_logs_its_actuated_joints_base_and_contacts(tmp_path):
    text = GO2.replace("duration: 8.0", f"duration: 0.3\ninitial_q_deg: {START}\njoint_limits: {{buffer_deg: 5}}")
    text = text.replace("  - {name: posture, type: joints, kp: 25, kd: 10}",
                        "  - {name: posture, type: joints, kp: 25, kd: 10}\n  - {name: spin, type: momentum, kd: 10}")
    text = text.replace("[[FL_hold, FR_hold, RL_hold, RR_hold], [com], [base], [posture]]",
                        "[[FL_hold, FR_hold, RL_hold, RR_hold], [com], [spin], [base], [posture]]")
    text = text[:text.index("transitions:")]
    done = run(scenario(tmp_path, text), tmp_path / "out")
    assert done.returncode == 0, done.stderr
    summary, rows = outputs(tmp_path / "out")
    assert summary["floating_base"] and summary["non_optimal_ticks"] == 0
    assert len(summary["joint_names"]) == 12 and "root_joint" not in summary["joint_names"]
    assert summary["joint_limit_tasks_skipped"] == []  # the free flyer is not a joint of the log
    assert len(summary["peak_joint_deg"]) == 12 and len(summary["joint_limits_deg"]) == 12
    first = rows[0]
    for j, deg in enumerate(START):  # q1.. are the actuated joints, from initial_q_deg
        assert math.isclose(float(first[f"q{j + 1}"]), math.radians(deg), abs_tol=1e-5)  # log.csv: 6 digits
    assert "q13" not in first and "tau13" not in first
    for key in ("base_x", "base_z", "base_yaw", "gamma_FL", "fz_FL", "x_com", "xd_com", "err_spin",
                "beta_limit_FL_hip_joint"):
        assert key in first, key
    weight = sum(float(first[f"fz_{c}"]) for c in ("FL", "FR", "RL", "RR"))
    assert weight > 100.0  # the feet carry the robot (Go2: about 150 N)
    assert [c["name"] for c in summary["contacts"]] == ["FL", "FR", "RL", "RR"]


def test_floating_base_files_are_refused_by_name(tmp_path):
    cases = {
        "initial_q_deg": (GO2.replace("duration: 8.0", "duration: 1.0\ninitial_q_deg: [0, 0, 0]"), "12"),
        "friction": (GO2.replace("{name: FL, frame: FL_foot, friction: 0.7}", "{name: FL, frame: FL_foot, friction: -1}"),
                     "contacts[0]"),
        "frame": (GO2.replace("{name: FL, frame: FL_foot, friction: 0.7}", "{name: FL, frame: FL_toe, friction: 0.7}"),
                  "FL_toe"),
        "type": (GO2.replace("{name: FL, frame: FL_foot, friction: 0.7}", "{name: FL, frame: FL_foot, type: disc}"),
                 "expected point, surface or wrench"),
        "twice": (GO2.replace("{name: FR, frame: FR_foot, friction: 0.7}", "{name: FR, frame: FL_foot, friction: 0.7}"),
                  "already has a contact"),
        "momentum mode": (GO2.replace("  - {name: posture, type: joints, kp: 25, kd: 10}",
                                      "  - {name: posture, type: joints, kp: 25, kd: 10}\n"
                                      "  - {name: spin, type: momentum, mode: linear}"), "expected angular or full"),
    }
    for what, (text, expected) in cases.items():
        done = run(scenario(tmp_path, text, what.replace(" ", "_") + ".yaml"), tmp_path / "out")
        assert done.returncode == 2, (what, done.stdout, done.stderr)
        assert expected in done.stderr, (what, done.stderr)


def test_a_contact_change_that_waits_reports_its_wait(tmp_path):
    # The place comes while the lift still runs (shift 2.6-3.6 s, release to
    # 4.1 s, task swap to 4.3 s): it waits, starts once the lift has ended,
    # and the summary says how long.
    text = GO2.replace("{at: 6.4, type: place", "{at: 3.0, type: place").replace("duration: 8.0", "duration: 6.0")
    done = run(scenario(tmp_path, text), tmp_path / "out")
    assert done.returncode == 0, done.stderr
    summary, _ = outputs(tmp_path / "out")
    assert summary["requests_waited"] == 1
    assert len(summary["request_waits_s"]) == 1
    assert 1.2 < summary["request_waits_s"][0] < 1.5, summary["request_waits_s"]
    assert summary["contact_placements"] == 1 and not summary["contact_changes_dropped"]
    assert all(c["activation_at_end"] == 1.0 for c in summary["contacts"])
