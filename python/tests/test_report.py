"""out/report.md from `make demo`'s run directories: the legged runs get
their own table (torque and force steps both ways, friction margin)."""
import os

from hqp import report
from hqp_cli import ROOT, run


def test_the_report_lists_a_legged_run_beside_its_abrupt_twin(tmp_path):
    scenario = os.path.join(ROOT, "scenarios", "go2_lift_leg.yaml")
    for suffix, flags in (("", ()), ("_no_transition", ("--no-transition",))):
        done = run(scenario, tmp_path / f"go2_lift_leg{suffix}", "--duration", "0.2", *flags)
        assert done.returncode == 0, done.stderr
    text = open(report.write_report(str(tmp_path))).read()
    assert "## Beyond the paper: a foot lifted and put back" in text
    row = next(line for line in text.splitlines() if line.startswith("| go2_lift_leg | go2 |"))
    assert "N·m" in row and " N (" in row and "µs" in row, row
