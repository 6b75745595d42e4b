"""hqp: hierarchical quadratic programming for robot whole-body control,
with continuous task transitions. The names mirror the C++ library's."""

import json as _json
import os as _os
import tempfile as _tempfile

from ._hqp import *  # noqa: F401,F403
from ._hqp import __doc__  # noqa: F401
from ._hqp import RunOptions as _RunOptions
from ._hqp import runScenario as _runScenario


def run_scenario(scenario, out_dir=None, no_transition=False, no_avoidance=False, duration=0.0, progress=False,
                 plots=False):
    """Runs a scenario and returns (log, summary).

    scenario: a path to a scenario file (YAML, see the README), or a dict
    with the same keys (an in-memory scenario). out_dir: where log.csv and
    summary.json go (default: a new temporary directory). duration > 0
    simulates only that long (s). log maps every log.csv column (time, q1..,
    dq1.., tau1.., beta_<task>, err_<task>, ...) to a numpy array; summary is
    summary.json as a dict. plots=True also writes the PNGs (hqp.plot).
    Raises hqp.ScenarioError (a ValueError) naming the line and field of a
    bad file.
    """
    if out_dir is None:
        out_dir = _tempfile.mkdtemp(prefix="hqp-run-")
    _os.makedirs(out_dir, exist_ok=True)
    if isinstance(scenario, dict):
        path = _os.path.join(out_dir, "scenario.yaml")
        with open(path, "w") as f:
            _json.dump(scenario, f, indent=1)  # JSON is YAML
    else:
        path = _os.fspath(scenario)
    opt = _RunOptions()
    opt.outDir = out_dir
    opt.noTransition = no_transition
    opt.noAvoidance = no_avoidance
    opt.duration = duration
    opt.progress = progress
    _runScenario(path, opt)
    from . import plot as _plot

    if plots:
        _plot.plot_run(out_dir)
    return _plot.load(out_dir)
