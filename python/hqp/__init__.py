"""hqp: hierarchical quadratic programming for robot whole-body control,
with continuous task transitions. The names mirror the C++ library's."""

import json as _json
import math as _math
import os as _os
import tempfile as _tempfile

from ._hqp import *  # noqa: F401,F403
from ._hqp import __doc__  # noqa: F401
from ._hqp import RunOptions as _RunOptions
from ._hqp import runScenario as _runScenario
from ._hqp import runScenarioText as _runScenarioText

del runScenario, runScenarioText  # noqa: F821 (run_scenario below is the one entry point)


def _yaml_number(x):
    # JSON has no NaN or infinities; YAML spells them .nan, .inf (then refused, named).
    if isinstance(x, float) and not _math.isfinite(x):
        return ".nan" if _math.isnan(x) else (".inf" if x > 0 else "-.inf")
    return None


def _to_text(value):
    # JSON text (JSON is YAML), with YAML's spellings of non-finite numbers.
    if isinstance(value, dict):
        return "{" + ", ".join(_json.dumps(str(k)) + ": " + _to_text(v) for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_to_text(v) for v in value) + "]"
    special = _yaml_number(value)
    return special if special is not None else _json.dumps(value)


def run_scenario(scenario, out_dir=None, no_transition=False, no_avoidance=False, duration=0.0, progress=False,
                 plots=False, no_joint_bounds=False, dump_at=(), solver=None, plant=None, video=False):
    """Runs a scenario and returns (log, summary).

    scenario: a path to a scenario file (YAML, see the README), or a dict
    with the same keys (an in-memory scenario). out_dir: where log.csv and
    summary.json go (default: a new temporary directory). duration > 0
    simulates only that long (s). log maps every log.csv column (time, q1..,
    dq1.., tau1.., beta_<task>, err_<task>, ...) to a numpy array; summary is
    summary.json as a dict. plots=True also writes the PNGs (hqp.plot).
    no_joint_bounds turns the URDF's joint bounds off. solver: a solver name
    instead of the scenario's. plant: 'aba' or 'mujoco' instead of the
    scenario's. video=True renders the run offscreen with MuJoCo (hqp.video:
    out_dir/video.mp4, or video.webp without ffmpeg, and still.png). dump_at: times (s)
    whose tick's problems are written to out_dir/problems/t=TIME/ (files
    for `hqp solve` and hqp.readProblemFile). A dict is checked as
    a file is (no temporary file is written). Raises hqp.ScenarioError (a
    ValueError) naming the line and field of a bad file, or the field of a
    bad dict, before the first tick; hqp.RunError (a RuntimeError) naming the
    simulated time of a run that fails on the way.
    """
    if out_dir is None:
        out_dir = _tempfile.mkdtemp(prefix="hqp-run-")
    _os.makedirs(out_dir, exist_ok=True)
    opt = _RunOptions()
    opt.outDir = out_dir
    opt.noTransition = no_transition
    opt.noAvoidance = no_avoidance
    opt.noJointBounds = no_joint_bounds
    opt.duration = duration
    opt.progress = progress
    opt.dumpAt = [float(t) for t in dump_at]
    opt.solver = solver or ""
    opt.plant = plant or ""
    opt.videoFps = 25.0 if video else 0.0
    if isinstance(scenario, dict):
        _runScenarioText(_to_text(scenario), "<scenario dict>", opt)
    else:
        _runScenario(_os.fspath(scenario), opt)
    from . import plot as _plot

    if plots:
        _plot.plot_run(out_dir)
    if video and _os.path.exists(_os.path.join(out_dir, "frames.csv")):
        # In a process of its own: MuJoCo picks its OpenGL backend once per
        # process (hqp.video wants EGL offscreen, this one may want a window).
        import subprocess as _subprocess
        import sys as _sys

        _subprocess.run([_sys.executable, "-m", "hqp.video", out_dir], check=True,
                        stdout=None if progress else _subprocess.DEVNULL)
    return _plot.load(out_dir)
