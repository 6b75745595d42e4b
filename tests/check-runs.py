"""Checks a shortened scenario run with transitions against the same run
without (and, for obstacles, without avoidance): what the paper's experiments
must show. Exit 0 when every check holds; each failure is printed.

  python check-runs.py WITH WITHOUT [--ratio R] [--counted 0|1]
                       [--no-avoidance DIR] [--singular]
"""
import argparse
import math
import os
import sys


sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python", "tests"))
from hqp_cli import outputs as load  # noqa: E402  (summary.json and log.csv of a run)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("with_dir")
    p.add_argument("without_dir")
    p.add_argument("--ratio", type=float, default=10.0)
    p.add_argument("--counted", type=int, default=1)
    p.add_argument("--no-avoidance")
    p.add_argument("--effort", default="87,87,87,87,12,12,12", help="torque limits (N m), the Panda's")
    p.add_argument("--singular", action="store_true", help="a split task: bounded, tracking where not singular")
    a = p.parse_args()
    w, wrows = load(a.with_dir)
    wo, _ = load(a.without_dir)
    failures = []

    def check(ok, what):
        print(("ok   " if ok else "FAIL ") + what)
        if not ok:
            failures.append(what)

    check(w["max_torque_step"] * a.ratio < wo["max_torque_step"],
          f"max torque step {w['max_torque_step']:.4g} (transition) is {a.ratio:g}x below "
          f"{wo['max_torque_step']:.4g} (abrupt)")
    check(w["non_optimal_ticks"] == 0, f"non-optimal ticks with transition: {w['non_optimal_ticks']}")
    if a.counted:
        check(w["heap_allocations_per_tick"] == 0, f"heap allocations per tick: {w['heap_allocations_per_tick']}")
    effort = [float(x) for x in a.effort.split(",")]
    limits = w["joint_limits_deg"]
    worst_tau, worst_q = 0.0, -math.inf
    for r in wrows:
        for j, e in enumerate(effort):
            worst_tau = max(worst_tau, abs(float(r[f"tau{j + 1}"])) / e)
            if limits[j] is None:  # a continuous joint
                continue
            q = math.degrees(float(r[f"q{j + 1}"]))
            worst_q = max(worst_q, limits[j][0] - q, q - limits[j][1])
    check(worst_tau <= 1.0 + 1e-9, f"|tau| within the torque limits (largest |tau_j| / limit_j = {worst_tau:.3f})")
    check(worst_q <= 0.0, f"no joint past its limit (worst excess {worst_q:.3f} deg)")
    if w.get("min_obstacle_distance_m") is not None:
        d_ref = w["obstacle_d_ref_m"]
        check(w["min_obstacle_distance_m"] > d_ref,
              f"obstacle distance {w['min_obstacle_distance_m']:.4f} m stays above d_ref {d_ref} m")
    if a.no_avoidance:
        na, _ = load(a.no_avoidance)
        check(na["min_obstacle_distance_m"] < 0.0,
              f"without the avoidance task the robot collides (distance {na['min_obstacle_distance_m']:.4f} m)")
    if a.singular:
        # Bounded near the singularity: no saturation, no torque spike, and the
        # task's non-singular part keeps tracking.
        check(worst_tau < 0.95, f"no torque saturation near the singularity ({worst_tau:.3f} of the limit)")
        check(w["max_torque_step"] < 2.0, f"max torque step {w['max_torque_step']:.4g} N m < 2 N m")
        low = sum(1 for r in wrows if float(r["beta_ee_s"]) < 0.5)
        check(low > 0, f"the run reached the singular region ({low} ticks with beta_s < 0.5)")
        ns = max(abs(float(r["y_ee"]) - float(r["yd_ee"])) for r in wrows)
        check(ns < 0.03, f"tracking in y (non-singular) within 3 cm throughout (worst {ns:.4f} m)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
