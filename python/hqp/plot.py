"""Plots of a `hqp run` output directory, the figures a reader of the paper
expects: joint torques, the joint with the largest torque jump with and
without transitions (Fig. 7b, 10b), joint angles against the limits the run
kept, the activation beta of every task that moved and the task errors,
end-effector tracking (Fig. 7c, 8b), the manipulability of split tasks
(Fig. 8b), the obstacle distance against d_ref (Fig. 9c) and, for a floating
base, the contact forces with their activations and the base height.

Usage: python -m hqp.plot DIR [DIR_WITHOUT_TRANSITION [DIR_WITHOUT_AVOIDANCE]]
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(run_dir):
    """(log, summary) of a run: log maps each log.csv column to a numpy array."""
    with open(os.path.join(run_dir, "log.csv")) as f:
        header = f.readline().strip().split(",")
    cols = [i for i, h in enumerate(header) if h != "status"]
    data = np.loadtxt(os.path.join(run_dir, "log.csv"), delimiter=",", skiprows=1, usecols=cols, ndmin=2)
    log = {header[i]: data[:, k] for k, i in enumerate(cols)}
    with open(os.path.join(run_dir, "summary.json")) as f:
        summary = json.load(f)
    return log, summary


def columns(log, prefix):
    return sorted((k for k in log if k.startswith(prefix)), key=lambda k: (len(k), k))


def joint_columns(log, prefix):
    return [k for k in columns(log, prefix) if k[len(prefix):].isdigit()]


def largest_jump_joint(log):
    taus = joint_columns(log, "tau")
    return taus[int(np.argmax([np.abs(np.diff(log[k])).max() if len(log[k]) > 1 else 0.0 for k in taus]))]


def plot_run(run_dir, other=None, no_avoidance=None):
    """Writes the PNGs into run_dir; `other` is the same run without
    transitions, `no_avoidance` without the obstacle task. Returns the paths."""
    log, summary = load(run_dir)
    t = log["time"]
    name = summary["scenario"]
    written = []

    # The URDF's joint names label the curves (q1.. in the log are these joints).
    names = summary.get("joint_names") or []
    label = lambda k, prefix: names[int(k[len(prefix):]) - 1] if int(k[len(prefix):]) <= len(names) else k

    fig, ax = plt.subplots(figsize=(9, 4))
    for k in joint_columns(log, "tau"):
        ax.plot(t, log[k], label=label(k, "tau"))
    ax.set(xlabel="time [s]", ylabel="torque [N m]", title=f"{name}: joint torques")
    ax.legend(ncol=7, fontsize=7)
    written.append(save(fig, run_dir, "torque.png"))

    olog = load(other)[0] if other else None
    if olog is not None:
        fig, ax = plt.subplots(figsize=(9, 4))
        key = largest_jump_joint(olog)
        ax.plot(olog["time"], olog[key], label=f"{label(key, 'tau')} without transition", color="tab:red")
        ax.plot(t, log[key], label=f"{label(key, 'tau')} with transition", color="tab:blue")
        ax.set(xlabel="time [s]", ylabel="torque [N m]", title=f"{name}: the joint with the largest torque jump")
        ax.legend()
        written.append(save(fig, run_dir, "torque_compare.png"))

    fig, ax = plt.subplots(figsize=(9, 4))
    limits = summary.get("joint_limits_deg") or []
    for j, k in enumerate(joint_columns(log, "q")):
        q = np.degrees(log[k])
        line, = ax.plot(t, q, label=label(k, "q"))
        if j < len(limits) and limits[j] is None:  # a continuous joint: no limits
            continue
        if olog is not None and j < len(limits) and summary.get("joint_limit_tasks"):
            lo, hi = limits[j]
            if min(q.min() - lo, hi - q.max()) < 10.0:  # a joint that came near a limit: show it both ways
                ax.plot(olog["time"], np.degrees(olog[k]), "--", color=line.get_color(),
                        label=f"{label(k, 'q')} without transition")
        if j < len(limits):
            for lim in limits[j]:
                if q.min() - 10.0 < lim < q.max() + 10.0:
                    ax.axhline(lim, color=line.get_color(), linestyle=":", linewidth=1)
    ax.set(xlabel="time [s]", ylabel="joint angle [deg]", title=f"{name}: joint angles (dotted: limits)")
    ax.legend(ncol=4, fontsize=7)
    written.append(save(fig, run_dir, "joints.png"))

    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    for k in columns(log, "beta_"):
        if np.ptp(log[k]) > 0:
            a1.plot(t, log[k], label=k[5:])
    a1.set(ylabel="β", title=f"{name}: activation of the tasks that changed, and task errors")
    if a1.lines:
        a1.legend(fontsize=6, ncol=2)
    for k in columns(log, "err_"):
        a2.semilogy(t, np.maximum(log[k], 1e-9), label=k[4:])
    a2.set(xlabel="time [s]", ylabel="task error")
    a2.legend(fontsize=7)
    written.append(save(fig, run_dir, "beta_errors.png"))

    for task in [k[2:] for k in columns(log, "x_")]:
        fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 6))
        for ax, c in zip(axes, "xyz"):
            ax.plot(t, log[f"{c}d_{task}"], "k--", label="desired")
            ax.plot(t, log[f"{c}_{task}"], color="tab:blue", label="actual")
            if olog is not None and f"{c}_{task}" in olog:
                ax.plot(olog["time"], olog[f"{c}_{task}"], color="tab:red", alpha=0.6, label="without transition")
            ax.set(ylabel=f"{c} [m]")
        axes[0].set(title=f"{name}: tracking of '{task}'")
        axes[0].legend(fontsize=7)
        axes[-1].set(xlabel="time [s]")
        written.append(save(fig, run_dir, f"tracking_{task}.png"))

    for key in columns(log, "manipulability_"):
        task = key[len("manipulability_"):]
        fig, a1 = plt.subplots(figsize=(9, 4))
        a1.plot(t, log[key], color="tab:blue", label="manipulability √det(J Jᵀ)")
        a1.set(xlabel="time [s]", ylabel="manipulability", title=f"{name}: '{task}' near the singularity")
        a2 = a1.twinx()
        if f"beta_{task}_s" in log:
            a2.plot(t, log[f"beta_{task}_s"], color="tab:orange", label="β of the singular part")
        a2.set(ylabel="β", ylim=(-0.05, 1.05))
        a1.legend(loc="lower left", fontsize=7)
        a2.legend(loc="lower right", fontsize=7)
        written.append(save(fig, run_dir, f"singularity_{task}.png"))

    contacts = [k[3:] for k in columns(log, "fz_")]
    if contacts:  # a floating base: each contact's normal force and activation, the base's height
        fig, (a1, a2, a3) = plt.subplots(3, 1, sharex=True, figsize=(9, 7))
        for c in contacts:
            line, = a1.plot(t, log[f"fz_{c}"], label=c)
            if f"mjfz_{c}" in log:  # on MuJoCo: what its floor pushed, beside what the controller asked
                a1.plot(t, log[f"mjfz_{c}"], ":", color=line.get_color(), label=f"{c}, MuJoCo's floor")
            if olog is not None and f"fz_{c}" in olog:
                a1.plot(olog["time"], olog[f"fz_{c}"], "--", color=line.get_color(), alpha=0.7,
                        label=f"{c} without transition")
            a2.plot(t, log[f"gamma_{c}"], color=line.get_color(), label=c)
        a1.set(ylabel="normal force [N]", title=f"{name}: contact forces (world z) and activations")
        a1.legend(fontsize=7, ncol=2)
        a2.set(ylabel="γ", ylim=(-0.05, 1.05))
        a3.plot(t, log["base_z"], color="tab:blue", label="base height")
        a3.set(xlabel="time [s]", ylabel="base z [m]")
        written.append(save(fig, run_dir, "contacts.png"))

    if "obstacle_distance" in log:
        fig, ax = plt.subplots(figsize=(9, 4))
        ax.plot(t, log["obstacle_distance"], color="tab:blue", label="with avoidance (transition)")
        if olog is not None and "obstacle_distance" in olog:
            ax.plot(olog["time"], olog["obstacle_distance"], color="tab:red", alpha=0.7,
                    label="with avoidance (no transition)")
        if no_avoidance:
            nlog = load(no_avoidance)[0]
            ax.plot(nlog["time"], nlog["obstacle_distance"], color="k", label="without avoidance")
        if summary.get("obstacle_d_ref_m") is not None:
            ax.axhline(summary["obstacle_d_ref_m"], color="tab:green", linestyle="--", label="d_ref")
        ax.axhline(0.0, color="k", linewidth=0.8)
        ax.set(xlabel="time [s]", ylabel="distance [m]", title=f"{name}: smallest link-obstacle distance")
        ax.legend(fontsize=7)
        written.append(save(fig, run_dir, "obstacle_distance.png"))
    return written


def save(fig, run_dir, name):
    path = os.path.join(run_dir, name)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def main(argv):
    if not argv or len(argv) > 3:
        print(__doc__)
        return 2
    for path in plot_run(*argv):
        print("wrote", path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
