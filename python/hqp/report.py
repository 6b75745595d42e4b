"""out/report.md: our runs of the paper's four experiments beside the
paper's figures (Kim et al., RA-L 2019, Sec. V), and the legged runs (a
foot lifted and put back on a floating base). Reads the summary.json of
every run `make demo` wrote: DIR/<scenario> (with transitions),
DIR/<scenario>_no_transition and DIR/obstacle_no_avoidance.

Usage: python -m hqp.report DIR
"""
import json
import os
import platform
import sys

SCENARIOS = ["joint_limit", "singularity", "obstacle", "swap"]
LEGGED = ["talos_lift_foot", "go2_lift_leg"]

# What the paper reports (text of Sec. V and Figs. 7-10); None: not given as a number.
PAPER = {
    "joint_limit": {"peak": "9.1° (7.2° without)", "distance": "–", "step": "jump without (vibration heard)"},
    "singularity": {"peak": "–", "distance": "–", "step": "bounded; tracking lost only along the singular direction"},
    "obstacle": {"peak": "–", "distance": "> 16 cm (d_ref 15 cm); collision without the task", "step": "–"},
    "swap": {"peak": "–", "distance": "–", "step": "continuous; without: robot shut down on torque"},
}
PAPER_TIME = "0.37 ± 0.13 ms per tick during the swap, 0.23 ± 0.14 ms plain (qpOASES, i7 4.2 GHz)"


def load(path):
    try:
        with open(os.path.join(path, "summary.json")) as f:
            return json.load(f)
    except FileNotFoundError:
        return None


def fmt(v, unit="", digits=4):
    return "–" if v is None else f"{v:.{digits}g}{unit}"


def ratio(a, b):
    return "–" if not a or b is None else f"{b / a:.0f}×"


def plots(out, name):
    d = os.path.join(out, name)
    return sorted(f for f in os.listdir(d) if f.endswith(".png")) if os.path.isdir(d) else []


def video_links(out, run, still=True):
    """' · video' and the still (embedded) of a run rendered by hqp.video, or ''."""
    d = os.path.join(out, run)
    clip = next((f for f in ("video.mp4", "video.webp") if os.path.exists(os.path.join(d, f))), None)
    if clip is None:
        return ""
    text = f" · [video]({run}/{clip})"
    if still and os.path.exists(os.path.join(d, "still.png")):
        text += f"\n\n  ![{run}]({run}/still.png)"
    return text


def paper_rows(out, suffix=""):
    """The table rows and details of the paper's runs DIR/<scenario><suffix>..."""
    rows, details = [], []
    for name in SCENARIOS:
        run = name + suffix
        w, wo = load(os.path.join(out, run)), load(os.path.join(out, run + "_no_transition"))
        if w is None:
            continue
        peak_q1 = w["peak_joint_deg"][0]
        peak = f"{peak_q1:.2f}° ({wo['peak_joint_deg'][0]:.2f}° without)" if wo else f"{peak_q1:.2f}°"
        if not w.get("joint_limit_tasks"):
            peak = "–"  # q1 is limited (and compared with the paper) in joint_limit only
        dist = "–"
        if w.get("min_obstacle_distance_m") is not None:
            dist = f"{100 * w['min_obstacle_distance_m']:.1f} cm (d_ref {100 * w['obstacle_d_ref_m']:.0f} cm)"
            na = load(os.path.join(out, run + "_no_avoidance"))
            if na:
                hit = "collision" if na["min_obstacle_distance_m"] < 0 else "no collision"
                contact = na.get("mujoco_obstacle_contact")
                if contact is not None:  # on the controller's model; MuJoCo's meshes say whether they touched
                    hit = "on the controller's collision model; MuJoCo: " + (
                        f"contact in {contact['ticks']} ticks, deepest {1000 * contact['max_penetration_m']:.1f} mm"
                        if contact["ticks"] else "no contact")
                dist += f"; without the task {100 * na['min_obstacle_distance_m']:.1f} cm ({hit})"
        step = f"{fmt(w['max_torque_step'])} vs {fmt(wo['max_torque_step']) if wo else '–'} N·m"
        step += f" ({ratio(w['max_torque_step'], wo['max_torque_step'] if wo else None)} smaller)"
        st, sto = w["solve_time_us"], (wo or {}).get("solve_time_us")
        time = f"{st['median']:.1f} / {st['p99']:.1f} µs"
        if sto:
            time += f" (without: {sto['median']:.1f} / {sto['p99']:.1f})"
        rows.append(f"| {name} | {peak} | {dist} | {step} | {fmt(w['max_abs_torque'], ' N·m')} | {time} |")
        if not suffix:
            rows.append(f"| *paper* | *{PAPER[name]['peak']}* | *{PAPER[name]['distance']}* | *{PAPER[name]['step']}* "
                        "| | |")
        figs = " · ".join(f"[{p[:-4]}]({run}/{p})" for p in plots(out, run) if p != "still.png")
        figs += video_links(out, run)
        allocs = w.get("heap_allocations_per_tick")
        details.append(
            f"- **{run}**: {w['ticks']} ticks at {w['rate_hz']:.0f} Hz, solver {w.get('solver', '?')}, "
            f"plant {w.get('plant', 'aba')}, problems solved per tick median {w['solves_per_tick']['median']:.0f} "
            f"max {w['solves_per_tick']['max']:.0f}, heap allocations per tick {fmt(allocs)}, "
            f"non-optimal ticks {w.get('non_optimal_ticks', '?')}. Plots: {figs}")
    return rows, details


def plant_comparison(out):
    """ABA beside MuJoCo, scenario by scenario: what differs and by how much."""
    rows = []
    for name in SCENARIOS:
        a, m = load(os.path.join(out, name)), load(os.path.join(out, name + "_mujoco"))
        if a is None or m is None:
            continue
        err = lambda j: "; ".join(f"{k} {v:.2g}" for k, v in sorted(j["task_error_rms"].items()))
        dist = lambda j: "–" if j.get("min_obstacle_distance_m") is None else f"{100 * j['min_obstacle_distance_m']:.1f} cm"
        rows.append(f"| {name} | {a['peak_joint_deg'][0]:.2f}° / {m['peak_joint_deg'][0]:.2f}° | "
                    f"{dist(a)} / {dist(m)} | {fmt(a['max_torque_step'])} / {fmt(m['max_torque_step'])} N·m | "
                    f"{fmt(a['max_abs_torque'])} / {fmt(m['max_abs_torque'])} N·m | {err(a)} / {err(m)} |")
    return rows


TABLE_HEAD = [
    "| scenario | peak \\|q1\\| (joint limit ±10°) | min obstacle distance | max torque step, with vs without "
    "transition | max \\|τ\\| | solve time per tick, median / p99 |",
    "|---|---|---|---|---|---|",
]


def write_report(out):
    rows, details = paper_rows(out)
    mj_rows, mj_details = paper_rows(out, "_mujoco")
    comparison = plant_comparison(out)
    legged = []
    for name in LEGGED:
        w, wo = load(os.path.join(out, name)), load(os.path.join(out, name + "_no_transition"))
        if w is None:
            continue
        both = lambda key, unit: (f"{fmt(w[key])} vs {fmt(wo[key]) if wo else '–'} {unit} "
                                  f"({ratio(w[key], wo[key] if wo else None)} smaller)")
        margin = min(c["min_cone_margin_n"] for c in w["contacts"])
        st = w["solve_time_us"]
        figs = " · ".join(f"[{p[:-4]}]({name}/{p})" for p in plots(out, name) if p != "still.png")
        figs += video_links(out, name, still=False)
        legged.append(f"| {name} | {w['robot']} | {both('max_torque_step', 'N·m')} | "
                      f"{both('max_contact_force_step_n', 'N')} | {margin:.2g} N | "
                      f"{fmt(w['task_error_rms'].get('com'), ' m', 2)} | {w['non_optimal_ticks']} | "
                      f"{st['median']:.1f} / {st['p99']:.1f} µs | {figs} |")
    legged_mj = []
    for name in LEGGED:
        w, wo = load(os.path.join(out, name + "_mujoco")), load(os.path.join(out, name + "_mujoco_no_transition"))
        if w is None:
            continue
        settled = lambda j: (j or {}).get("max_torque_step_settled", {}).get("n_m")
        steps = (f"{fmt(settled(w))} vs {fmt(settled(wo))} N·m ({ratio(settled(w), settled(wo))} smaller; "
                 f"from {w.get('max_torque_step_settled', {}).get('after_s', 0):g} s on; all ticks: "
                 f"{fmt(w['max_torque_step'])} vs {fmt(wo['max_torque_step']) if wo else '–'})")
        mj = [c.get("mujoco", {}) for c in w["contacts"]]
        margins = [c["min_cone_margin_n"] for c in mj if c.get("min_cone_margin_n") is not None]
        slip = max(c.get("max_slip_mps", 0.0) for c in mj)
        peak = max(c.get("peak_normal_force_n", 0.0) for c in mj)
        z = w.get("base_height_m") or {}
        st = w["solve_time_us"]
        legged_mj.append(f"| {name} | {w['robot']} | {fmt(z.get('min'), ' m', 3)} – {fmt(z.get('max'), ' m', 3)} | "
                         f"{fmt(w['task_error_rms'].get('com'), ' m', 2)} | "
                         f"{fmt(min(margins) if margins else None, ' N', 2)} | {fmt(peak, ' N', 3)} | "
                         f"{fmt(1000 * slip, ' mm/s', 2)} | {steps} | "
                         f"{w['non_optimal_ticks']} | {st['median']:.1f} / {st['p99']:.1f} µs |"
                         f"{video_links(out, name + '_mujoco', still=False).lstrip(' ·')} |")
    legged_stills = [f"![{n}]({n}/still.png)" for n in LEGGED if os.path.exists(os.path.join(out, n, "still.png"))]
    if not rows and not legged and not mj_rows:
        raise SystemExit(f"no runs found in {out}: run `make demo`")
    text = [
        "# hqp: the paper's four experiments on a simulated Panda",
        "",
        "Kim et al., *Continuous Task Transition Approach for Robot Controller based on Hierarchical "
        "Quadratic Programming*, RA-L 2019, Sec. V, reproduced with `make demo`: inverse dynamics at 2 kHz, "
        "Pinocchio's ABA as the plant, the Panda of example-robot-data. Each scenario runs with continuous "
        "transitions and again with the same changes made abruptly (`--no-transition`); the obstacle "
        "scenario also runs without its avoidance task (`--no-avoidance`). Paper figures in italics.",
        "",
        *TABLE_HEAD,
        *rows,
        "",
        f"Paper timing: {PAPER_TIME}. Ours: this machine ({platform.machine()}, {platform.system()}), "
        "Release build; the tick time is the whole control step (dynamics, tasks, transitions, every QP).",
        "",
        "Distances are between surfaces: the Panda's collision spheres and cylinders (9 cm radius on the "
        "arm links) and the obstacle; the paper measures to its own link model, so its 16 cm and ours "
        "are not the same quantity.",
        "",
        *details,
        "",
    ]
    if mj_rows:
        text += [
            "## The same experiments on MuJoCo",
            "",
            f"MuJoCo ({(load(os.path.join(out, SCENARIOS[0] + '_mujoco')) or {}).get('mujoco_version', '?')}) as "
            "the plant (`--plant mujoco`): its model of the same URDF (collision meshes, the URDF's joint damping, "
            "joint limits as constraints, the obstacles as geoms the arm collides with), stepped at 2 kHz with "
            "the commanded torques through motors at the effort limits. The controller is unchanged: it was "
            "not written against this model.",
            "",
            *TABLE_HEAD,
            *mj_rows,
            "",
            "ABA / MuJoCo, scenario by scenario (with transitions):",
            "",
            "| scenario | peak \\|q1\\| | min obstacle distance | max torque step | max \\|τ\\| | task error rms |",
            "|---|---|---|---|---|---|",
            *comparison,
            "",
            "Where they differ: MuJoCo applies the URDF's joint damping (0.003 N·m·s/rad), which the "
            "controller's model (and the ABA plant) leaves out; on the light wrist joints that is a few "
            "hundredths of a rad/s² at the speeds of these runs, and the end effector's error grows "
            "accordingly. The obstacle distance is measured on the controller's collision model (spheres and "
            "cylinders); MuJoCo's arm is its meshes, slimmer than those: MuJoCo's own contacts with the "
            "obstacle are counted beside it.",
            "",
            *mj_details,
            "",
        ]
    if legged:
        text += [
            "## Beyond the paper: a foot lifted and put back",
            "",
            "Floating-base robots on a plant that holds the feet (Pinocchio's contact dynamics), 1 kHz: the "
            "centre of mass 5 cm sideways and back, then over the support that stays; one foot sheds its load, "
            "lifts and comes down again (`lift` and `place` requests: shift, γ ramp, task swap), takes its load "
            "back, and the centre of mass returns. The same run with γ and the task swaps made at once "
            "(`--no-transition`) beside it.",
            "",
            "| scenario | robot | max torque step, with vs without | max contact-force step | worst friction "
            "margin | centre of mass error (rms) | non-optimal ticks | solve median / p99 | plots |",
            "|---|---|---|---|---|---|---|---|---|",
            *legged,
            "",
            " ".join(legged_stills),
            "",
        ]
    if legged_mj:
        text += [
            "### The legged runs on MuJoCo",
            "",
            "The same requests with MuJoCo as the plant: nothing holds the feet, they stand on its floor "
            "(friction 1, soft contacts) and leave it and meet it again by contact; the forces below are "
            "MuJoCo's (the floor on each foot), their margin against the controller's friction cone "
            "(μ f_n − |f_t| while a foot carries load), and the slip is the foot frame's horizontal speed then.",
            "",
            "| scenario | robot | base height | centre of mass error (rms) | worst friction margin | largest "
            "normal force | largest slip | max torque step, with vs without | non-optimal ticks | solve median / "
            "p99 | video |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
            *legged_mj,
            "",
            "Surface contacts stand on MuJoCo's floor on boxes of their sole's size (`mujoco: {soles: true}`, "
            "the default: box on plane gives the four corners the controller's model has). The torque steps "
            "are counted from the time given on: before it the robot settles into MuJoCo's soft floor.",
            "",
        ]
    path = os.path.join(out, "report.md")
    with open(path, "w") as f:
        f.write("\n".join(text))
    return path


def main(argv):
    if len(argv) != 1:
        print(__doc__)
        return 2
    print("wrote", write_report(argv[0]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
