"""Plots of a `hqp run` output directory: torque, joint angles against the
limits that summary.json reports, activation beta of every task, task
errors. Usage: python -m hqp.plot DIR [DIR_WITHOUT_TRANSITION]"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(run_dir):
    with open(os.path.join(run_dir, "log.csv")) as f:
        header = f.readline().strip().split(",")
    cols = [i for i, h in enumerate(header) if h != "status"]
    data = np.loadtxt(os.path.join(run_dir, "log.csv"), delimiter=",", skiprows=1, usecols=cols)
    log = {header[i]: data[:, k] for k, i in enumerate(cols)}
    with open(os.path.join(run_dir, "summary.json")) as f:
        summary = json.load(f)
    return log, summary


def columns(log, prefix):
    return sorted((k for k in log if k.startswith(prefix)), key=lambda k: (len(k), k))


def plot_run(run_dir, other=None):
    log, summary = load(run_dir)
    t = log["time"]
    name = summary["scenario"]
    written = []

    fig, ax = plt.subplots(figsize=(9, 4))
    for k in columns(log, "tau"):
        ax.plot(t, log[k], label=k)
    ax.set(xlabel="time [s]", ylabel="torque [N m]", title=f"{name}: joint torques")
    ax.legend(ncol=7, fontsize=7)
    written.append(save(fig, run_dir, "torque.png"))

    if other:
        olog, _ = load(other)
        fig, ax = plt.subplots(figsize=(9, 4))
        j = int(np.argmax([np.abs(np.diff(olog[k])).max() for k in columns(olog, "tau")]))
        key = columns(log, "tau")[j]
        ax.plot(olog["time"], olog[key], label=f"{key} without transition", color="tab:red")
        ax.plot(t, log[key], label=f"{key} with transition", color="tab:blue")
        ax.set(xlabel="time [s]", ylabel="torque [N m]", title=f"{name}: the joint with the largest torque jump")
        ax.legend()
        written.append(save(fig, run_dir, "torque_compare.png"))

    fig, ax = plt.subplots(figsize=(9, 4))
    for k in columns(log, "q")[:7]:
        if k.startswith("q") and k[1:].isdigit():
            ax.plot(t, np.degrees(log[k]), label=k)
    ax.set(xlabel="time [s]", ylabel="joint angle [deg]", title=f"{name}: joint angles")
    ax.legend(ncol=7, fontsize=7)
    written.append(save(fig, run_dir, "joints.png"))

    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    for k in columns(log, "beta_"):
        if np.ptp(log[k]) > 0 or log[k][0] > 0:
            a1.plot(t, log[k], label=k[5:])
    a1.set(ylabel="β", title=f"{name}: activation and task errors")
    a1.legend(fontsize=7)
    for k in columns(log, "err_"):
        a2.semilogy(t, np.maximum(log[k], 1e-9), label=k[4:])
    a2.set(xlabel="time [s]", ylabel="task error")
    a2.legend(fontsize=7)
    written.append(save(fig, run_dir, "beta_errors.png"))
    return written


def save(fig, run_dir, name):
    path = os.path.join(run_dir, name)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def main(argv):
    if not argv:
        print(__doc__)
        return 2
    for path in plot_run(argv[0], argv[1] if len(argv) > 1 else None):
        print("wrote", path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
