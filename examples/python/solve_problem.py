"""Solve a problem file and print the per-level residuals."""
import os
import sys

import hqp

here = os.path.dirname(os.path.abspath(__file__))
path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "problems", "panda-like-7dof.json")
problem = hqp.readProblemFile(path)
for name in ["native", "eiquadprog", "proxqp", "qpoases"]:
    sol = hqp.makeSolver(name).solve(problem)
    print(f"{name:>10}: {sol.status}, {sol.qpSolves} QPs")
    for k, lv in enumerate(sol.levels):
        level = problem.level(k)
        print(f"    {level.name:<14} residual {lv.residual:.3e}  rank {lv.rank}  {lv.status}")
print("x =", " ".join(f"{v:+.4f}" for v in sol.x))
