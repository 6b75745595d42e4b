"""Requests that cannot start at once wait and start in order: scenario runs
with overlapping requests while avoidance tasks are partly on end with every
request done, no abort, and no allocation outside the ticks that start one."""
import os

import pytest

import hqp_cli


def _run(tmp_path, base, extra, duration):
    with open(os.path.join(hqp_cli.ROOT, "scenarios", base)) as f:
        text = f.read()
    text = text.replace("duration: 4.0\n", f"duration: {duration}\n", 1).replace("duration: 6.0\n", f"duration: {duration}\n", 1)
    path = tmp_path / "scenario.yaml"
    path.write_text(text + extra)
    out = tmp_path / "out"
    r = hqp_cli.run(path, out)
    assert r.returncode == 0, r.stdout + r.stderr
    summary, rows = hqp_cli.outputs(out)
    return summary, rows, r.stdout


@pytest.mark.parametrize(
    "base, extra, duration",
    [
        # Joint 1 sits in its buffer from about 1.3 s; the second reorder comes
        # while the first still rebases the limit's reference.
        ("joint_limit.yaml",
         "transitions:\n"
         "  - {at: 3.0, type: reorder, order: [[posture], [ee]], duration: 1.0}\n"
         "  - {at: 5.0, type: reorder, order: [[ee], [posture]], duration: 1.0}\n", 8.0),
        # Two swaps while the obstacle task is on, the second during the first.
        ("obstacle.yaml",
         "transitions:\n"
         "  - {at: 2.0, type: reorder, order: [[posture], [ee]], duration: 1.5}\n"
         "  - {at: 2.5, type: reorder, order: [[ee], [posture]], duration: 1.0}\n", 7.0),
    ],
)
def test_overlapping_requests_wait_and_all_finish(tmp_path, base, extra, duration):
    summary, rows, stdout = _run(tmp_path, base, extra, duration)
    assert summary["ticks"] == round(duration * summary["rate_hz"])
    assert summary["requests_waited"] >= 1 and "waits" in stdout
    assert summary["requests_dropped"] == []
    assert summary["heap_allocations_per_tick"] == 0.0
    assert summary["non_optimal_ticks"] == 0
    # The last reorder ran: ee rose again after it, and every task ends settled.
    last_at = float(extra.strip().splitlines()[-1].split("at: ")[1].split(",")[0])
    after = [r for r in rows if float(r["time"]) > last_at]
    assert min(float(r["beta_ee"]) for r in after) < 0.5
    assert float(rows[-1]["beta_ee"]) == 1.0 and float(rows[-1]["beta_posture"]) == 1.0
