"""log.csv keeps one column per field from its first row to its last, also
when requests bring tasks into the stack during the run (a task that enters
later has its β column from the start, at 0 until it enters)."""
import csv
import os

from hqp_cli import run

SCENARIO = """
name: late_tasks
robot: panda
rate_hz: 1000
duration: 2.0
initial_q_deg: [0, -45, 0, -135, 0, 90, 45]
tasks:
  - {name: ee, type: frame, frame: panda_hand_tcp, mode: position, kp: 100, kd: 20}
  - {name: posture, type: joints, kp: 25, kd: 10}
  - {name: wrist, type: joints, joints: [panda_joint6, panda_joint7], kp: 100, kd: 20, offset_deg: [10, -10]}
  - {name: elbow, type: frame, frame: panda_link4, mode: position, kp: 50, kd: 10}
stack: [[ee], [posture]]
transitions:
  - {at: 0.3, type: insert, task: wrist, level: 1, new_level: true, duration: 0.4}
  - {at: 1.0, type: replace, task: posture, with: elbow, duration: 0.4}
"""


def test_every_row_has_the_headers_columns(tmp_path):
    path = os.path.join(tmp_path, "late.yaml")
    with open(path, "w") as f:
        f.write(SCENARIO)
    r = run(path, tmp_path / "out")
    assert r.returncode == 0, r.stderr
    with open(tmp_path / "out" / "log.csv") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    assert {len(row) for row in rows[1:]} == {len(header)}
    col = {name: i for i, name in enumerate(header)}
    assert "beta_wrist" in col and "beta_elbow" in col and header[-1] == "status"
    first, last = rows[1], rows[-1]
    assert float(first[col["beta_wrist"]]) == 0.0 and float(last[col["beta_wrist"]]) == 1.0
    assert float(first[col["beta_elbow"]]) == 0.0 and float(last[col["beta_elbow"]]) == 1.0
    assert float(last[col["beta_posture"]]) == 0.0
    assert all(row[-1] == "optimal" for row in rows[1:])
