"""Checks a floating-base scenario run (contacts, a foot lifted and put back
by `lift` and `place` requests) against the same run without transitions.
Exit 0 when every check holds; each failure is printed.

  python check-legged-runs.py WITH WITHOUT --places N [--ratio R] [--counted 0|1]
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python", "tests"))
from hqp_cli import outputs as load  # noqa: E402  (summary.json and log.csv of a run)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("with_dir")
    p.add_argument("without_dir")
    p.add_argument("--places", type=int, required=True, help="place requests in the scenario")
    p.add_argument("--ratio", type=float, default=10.0)
    p.add_argument("--counted", type=int, default=1)
    a = p.parse_args()
    failures = []

    def check(ok, what):
        print(("ok   " if ok else "FAIL ") + what)
        if not ok:
            failures.append(what)

    runs = {"transition": load(a.with_dir), "abrupt": load(a.without_dir)}
    w, wo = runs["transition"][0], runs["abrupt"][0]
    check(w["floating_base"] and wo["floating_base"], "a floating base")
    for step in ("max_torque_step", "max_contact_force_step_n"):
        check(w[step] * a.ratio < wo[step],
              f"{step} {w[step]:.4g} (transition) is {a.ratio:g}x below {wo[step]:.4g} (abrupt)")
    for how, (s, rows) in runs.items():
        check(s["non_optimal_ticks"] == 0, f"{how}: non-optimal ticks {s['non_optimal_ticks']}")
        check(len(rows) == s["ticks"], f"{how}: {len(rows)} log rows for {s['ticks']} ticks")
        for c in s["contacts"]:
            check(c["min_cone_margin_n"] > -1e-6,
                  f"{how}: {c['name']}'s forces inside the friction cone (margin {c['min_cone_margin_n']:.3g} N)")
            check(c["activation_at_end"] == 1.0, f"{how}: {c['name']} on again at the end")
        check(s["contact_placements"] == a.places, f"{how}: {s['contact_placements']} of {a.places} placements")
        check(s["max_placement_offset_m"] < 1e-3,
              f"{how}: a placed contact within 1 mm of where it was lifted ({s['max_placement_offset_m']:.3g} m)")
        check(not s["contact_changes_dropped"], f"{how}: no contact change dropped {s['contact_changes_dropped']}")
        if a.counted:
            check(s["heap_allocations_per_tick"] == 0, f"{how}: {s['heap_allocations_per_tick']} allocations per tick")
        z = [float(r["base_z"]) for r in rows]
        check(max(z) - min(z) < 0.03, f"{how}: the base height stays within 3 cm ({min(z):.4f} .. {max(z):.4f} m)")
        # Every position tracked while its task is fully on (x_TASK vs xd_TASK; a hold task is not once lifted).
        for task in [k[2:] for k in rows[0] if k.startswith("x_")]:
            worst = max((max(abs(float(r[f"{c}_{task}"]) - float(r[f"{c}d_{task}"])) for c in "xyz")
                         for r in rows if float(r[f"beta_{task}"]) == 1.0), default=0.0)
            check(worst < 5e-3, f"{how}: '{task}' within 5 mm of its reference ({worst * 1e3:.3g} mm)")
        lifted = [k for k in rows[0] if k.startswith("gamma_") and min(float(r[k]) for r in rows) == 0.0]
        check(len(lifted) >= 1, f"{how}: a contact was off for a while ({lifted})")
        for k in lifted:
            f = [float(r["fz_" + k[6:]]) for r, g in zip(rows, (float(r[k]) for r in rows)) if g == 0.0]
            check(max(abs(x) for x in f) < 1e-6, f"{how}: {k[6:]} carries nothing while off ({max(f):.3g} N)")
    print("all checks passed" if not failures else f"{len(failures)} check(s) failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
