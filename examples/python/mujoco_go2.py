"""Runs scenarios/go2_lift_leg.yaml on MuJoCo (its model of the Go2's URDF,
a floor, soft contacts; nothing holds the feet) and on the ABA plant that
holds them, and plots the front-left foot's normal force: the controller's
on both plants and what MuJoCo's floor pushed, to mujoco_go2.png; the
MuJoCo run is also rendered (video.mp4, or video.webp without ffmpeg).
HQP_EXAMPLE_DURATION shortens the runs (s); HQP_EXAMPLE_OUT is where the
runs and the figure go."""
import os

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
import matplotlib.pyplot as plt  # noqa: E402

import hqp  # noqa: E402

root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
out = os.environ.get("HQP_EXAMPLE_OUT", "out/python-mujoco-go2")
duration = float(os.environ.get("HQP_EXAMPLE_DURATION", "0"))
scenario = os.path.join(root, "scenarios", "go2_lift_leg.yaml")

runs = {}
for plant in ("aba", "mujoco"):
    runs[plant] = hqp.run_scenario(scenario, out_dir=os.path.join(out, plant), plant=plant, duration=duration,
                                   video=plant == "mujoco")
    log, s = runs[plant]
    fl = next(c for c in s["contacts"] if c["name"] == "FL")
    line = (f"{plant:6s}: CoM error rms {1000 * s['task_error_rms']['com']:.2f} mm, max torque step "
            f"{s['max_torque_step']:.4f} N m, base height {s['base_height_m']['min']:.3f}-"
            f"{s['base_height_m']['max']:.3f} m, non-optimal ticks {s['non_optimal_ticks']}")
    if "mujoco" in fl:
        line += f", FL: MuJoCo's peak normal force {fl['mujoco']['peak_normal_force_n']:.1f} N"
    print(line)

fig, ax = plt.subplots(figsize=(9, 4))
for plant, style in (("aba", "-"), ("mujoco", "--")):
    log, _ = runs[plant]
    ax.plot(log["time"], log["fz_FL"], style, label=f"controller's, on {plant}")
log, _ = runs["mujoco"]
ax.plot(log["time"], log["mjfz_FL"], ":", color="black", label="MuJoCo's floor")
ax.set(xlabel="time [s]", ylabel="FL normal force [N]", title="go2_lift_leg: the front-left foot lifted and put back")
ax.legend()
fig.tight_layout()
path = os.path.join(out, "mujoco_go2.png")
fig.savefig(path, dpi=90)
print("wrote", path)
