"""Runs scenarios/swap.yaml (the paper's Fig. 10 priority swaps) with and
without continuous transitions and plots the torque of the joint that jumps
most without them, to swap_torque.png. HQP_EXAMPLE_DURATION shortens the run
(s); HQP_EXAMPLE_OUT is where the runs and the figure go."""
import os

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import hqp  # noqa: E402

root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
out = os.environ.get("HQP_EXAMPLE_OUT", "out/python-swap")
duration = float(os.environ.get("HQP_EXAMPLE_DURATION", "0"))
scenario = os.path.join(root, "scenarios", "swap.yaml")

runs = {}
for label, abrupt in (("with transitions", False), ("without", True)):
    runs[label] = hqp.run_scenario(scenario, out_dir=os.path.join(out, "abrupt" if abrupt else "smooth"),
                                   no_transition=abrupt, duration=duration)
    log, summary = runs[label]
    print(f"{label:17s}: max torque step {summary['max_torque_step']:.4f} N m, "
          f"solve median {summary['solve_time_us']['median']:.1f} us over {summary['ticks']} ticks")

log, _ = runs["without"]
taus = [k for k in log if k.startswith("tau")]
joint = max(taus, key=lambda k: np.abs(np.diff(log[k])).max())
fig, ax = plt.subplots(figsize=(9, 4))
for label, color in (("without", "tab:red"), ("with transitions", "tab:blue")):
    log, _ = runs[label]
    ax.plot(log["time"], log[joint], color=color, label=label)
ax.set(xlabel="time [s]", ylabel=f"{joint} [N m]", title="swap.yaml: torque with and without transitions")
ax.legend()
fig.tight_layout()
path = os.path.join(out, "swap_torque.png")
fig.savefig(path, dpi=90)
print("wrote", path)
