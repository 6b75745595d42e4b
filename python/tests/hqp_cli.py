"""Runs the `hqp` tool of this build on a scenario, for the tests that check
what a user of `hqp run` gets (exit code, messages, log.csv, summary.json)."""
import csv
import json
import os
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HQP = os.path.join(ROOT, "build", "bin", "hqp")


def run(scenario_path, out, *flags, plots=False):
    """`hqp run` on a file; returns the CompletedProcess (stdout, stderr as text)."""
    args = [HQP, "run", str(scenario_path), "--out", str(out), *flags]
    if not plots:
        args.append("--no-plots")
    return subprocess.run(args, capture_output=True, text=True)


def outputs(out):
    """summary.json as a dict and log.csv as a list of rows (dicts of strings)."""
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(out, "log.csv")) as f:
        rows = list(csv.DictReader(f))
    return summary, rows
