"""Per-tick overhead of the Python binding: the Panda inverse-dynamics tick
of `hqp bench` (case panda-id/steady: posture, joints 1 and 4, end effector,
7 joint-limit tasks, native solver; the plant steps between ticks, untimed)
driven from Python, against
the same tick driven from C++ in the same run (`hqp bench`).

Usage: python -m hqp.bench [--ticks N] [--hqp PATH_TO_HQP_TOOL]
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

import hqp

READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def python_ticks(ticks, solver="native"):
    """Median and p99 (us) of one controller tick (references, step, reading tau) from Python."""
    robot = hqp.RobotModel.load("panda")
    posture = hqp.JointTask("T1_posture", robot)
    posture.setGains(25.0, 10.0)
    posture.setReference(READY)
    joints = hqp.JointTask("T3_joints", robot, ["panda_joint1", "panda_joint4"])
    joints.setGains(100.0, 20.0)
    joints.setReference(READY[[0, 3]])
    ee = hqp.FrameTask("T2_ee", robot, "panda_hand_tcp")
    ee.setGains(400.0, 40.0)
    data = robot.createData()
    robot.update(data, READY, np.zeros(7))
    start = ee.currentAsReference(robot, data)
    ee.setReference(start)
    ctrl = hqp.InverseDynamics(robot, [[posture], [joints], [ee]], solver)
    for j, name in enumerate(robot.jointNames()):
        ctrl.insertStateDriven(hqp.JointLimitTask("limit_" + name, robot, name), 0, j == 0)
    plant = hqp.Plant(robot, READY, np.zeros(7))
    ref = hqp.FrameReference()
    ref.rotation = start.rotation
    p0 = start.position
    times = []
    for k in range(ticks):
        t = k * 5e-4
        if k > 0:
            plant.step(ctrl.torque)  # the simulated robot moves between ticks, untimed (as in hqp bench)
        t0 = time.perf_counter()
        ref.position = p0 + np.array([0.05 * math.sin(0.5 * t), 0.0, 0.0])
        ee.setReference(ref)
        ctrl.step(plant.q, plant.v, t)
        tau = ctrl.torque
        times.append(time.perf_counter() - t0)
    assert np.all(np.isfinite(tau))
    us = np.array(times) * 1e6
    return float(np.median(us)), float(np.percentile(us, 99))


def cpp_ticks(tool):
    out = subprocess.run([tool, "bench", "--filter", "panda-id/steady/native", "--json"], capture_output=True,
                         text=True, check=True).stdout
    r = next(x for x in json.loads(out[out.index("["):]) if x["solver"] == "native")  # the filter also matches native-damped
    return r["median_us"], r["p99_us"]


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ticks", type=int, default=2000)
    p.add_argument("--hqp", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bin", "hqp"))
    a = p.parse_args(argv)
    py = python_ticks(a.ticks)
    print(f"python tick: median {py[0]:.2f} us, p99 {py[1]:.2f} us ({a.ticks} ticks)")
    if os.path.exists(a.hqp):
        cpp = cpp_ticks(a.hqp)
        print(f"c++ tick:    median {cpp[0]:.2f} us, p99 {cpp[1]:.2f} us")
        print(f"binding overhead per tick: median {py[0] - cpp[0]:.2f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
