"""The key C++ properties checked again through the Python module."""
import gc
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import hqp
from hqp import video  # before mujoco is imported anywhere: it sets MuJoCo's OpenGL backend (EGL, offscreen)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def nullspace_solution(As, bs):
    """Least-norm solution of an equality hierarchy by the recursive
    null-space projection (paper eq. 3), written with numpy only."""
    n = As[0].shape[1]
    x = np.zeros(n)
    N = np.eye(n)
    for A, b in zip(As, bs):
        AN = A @ N
        x = x + N @ np.linalg.pinv(AN, rcond=1e-10) @ (b - A @ x)
        # orthonormal basis of null(AN)
        u, s, vt = np.linalg.svd(AN)
        r = int((s > 1e-9 * max(1.0, s[0] if s.size else 0.0)).sum())
        N = N @ vt[r:].T
    return x


@pytest.mark.parametrize("solver", ["native", "eiquadprog", "proxqp", "qpoases"])
def test_equality_hierarchies_match_nullspace_projection(solver):
    rng = np.random.default_rng(7)
    s = hqp.makeSolver(solver)
    for trial in range(10):
        n = 7
        rows = [3, 2, n]
        ranks = [3, 1 + trial % 2, n]
        h = hqp.Hierarchy(n)
        As, bs = [], []
        for k, (m, r) in enumerate(zip(rows, ranks)):
            A = rng.normal(size=(m, r)) @ rng.normal(size=(r, n))
            b = rng.normal(size=m)
            h.addLevel(f"l{k}", A, b, b)
            As.append(A)
            bs.append(b)
        sol = s.solve(h)
        assert sol.status == hqp.SolveStatus.Optimal
        ref = nullspace_solution(As, bs)
        assert np.linalg.norm(sol.x - ref) < 1e-5 * (1 + np.linalg.norm(ref))


def plain(stack, structure, n):
    h = hqp.Hierarchy(n)
    for lv in structure:
        A = np.vstack([stack.taskRows(i).A for i in lv])
        lo = np.concatenate([stack.taskRows(i).lower for i in lv])
        up = np.concatenate([stack.taskRows(i).upper for i in lv])
        h.addLevel("l", A, lo, up)
    return hqp.makeSolver("eiquadprog").solve(h).x


def test_transition_endpoints_are_exact():
    rng = np.random.default_rng(3)
    n = 6
    s = hqp.TransitionStack(n)
    ids = []
    for i in range(3):
        ids.append(s.addTask(f"t{i}", 2))
        L = s.taskRows(ids[-1])
        L.A = rng.normal(size=(2, n))
        c = rng.normal(size=2)
        L.lower, L.upper = c, c
    s.setOrder([[ids[0]], [ids[1]]])
    s.insert(ids[2], 0, True, 0.0, 1.0, hqp.Profile.Quintic)
    s.tick(0.0)
    x0 = plain(s, [[ids[0]], [ids[1]]], n)
    assert np.linalg.norm(s.x - x0) < 1e-5 * (1 + np.linalg.norm(x0))
    s.tick(1.0)
    x1 = plain(s, [[ids[2]], [ids[0]], [ids[1]]], n)
    assert np.linalg.norm(s.x - x1) < 1e-5 * (1 + np.linalg.norm(x1))
    assert s.order() == [[ids[2]], [ids[0]], [ids[1]]]
    s.reorder([[ids[1]], [ids[0]], [ids[2]]], 1.0, 0.5)
    phases = {p.name: p.phase for p in s.progress(1.0)}
    # The default rule: the tasks that gain rise from the old order, the others keep their bounds.
    assert phases["t1"] == hqp.TaskPhase.Rising and phases["t0"] == hqp.TaskPhase.Rising
    assert phases["t2"] == hqp.TaskPhase.Settled
    assert s.order() == [[ids[1]], [ids[0]], [ids[2]]]
    x_old = s.x.copy()
    s.tick(1.0)
    assert np.linalg.norm(s.x - x_old) < 1e-5 * (1 + np.linalg.norm(x_old))
    s.tick(1.5)
    x2 = plain(s, [[ids[1]], [ids[0]], [ids[2]]], n)
    assert np.linalg.norm(s.x - x2) < 1e-5 * (1 + np.linalg.norm(x2))


def _stack_mid_reorder():
    rng = np.random.default_rng(8)
    s = hqp.TransitionStack(5)
    for i in range(3):
        L = s.taskRows(s.addTask(f"t{i}", 2))
        L.A = rng.normal(size=(2, 5))
        c = rng.normal(size=2)
        L.lower, L.upper = c - 0.1, c + 0.1
    s.setOrder([[0], [1], [2]])
    s.tick(0.0)
    s.reorder([[2], [0], [1]], 0.0, 1.0)
    s.tick(0.2)
    return s


@pytest.mark.parametrize(
    "spoil, message",
    [
        (lambda L: setattr(L, "A", np.full((2, 5), np.nan)), "task 't1': A[0][0] is not finite"),
        (lambda L: setattr(L, "lower", np.array([np.nan, 0.0])), "task 't1': bound of row 0 is NaN"),
        (lambda L: (setattr(L, "lower", np.array([2.0, 0.0])), setattr(L, "upper", np.array([1.0, 1.0]))),
         "task 't1': lower[0] = 2 > upper[0] = 1"),
        (lambda L: setattr(L, "upper", np.array([-np.inf, 1.0])), "task 't1': upper[0] is -inf"),
    ],
)
def test_bad_rows_raise_and_leave_the_stack_as_it_was(spoil, message):
    a, b = _stack_mid_reorder(), _stack_mid_reorder()
    L = a.taskRows(1)
    good = (L.A.copy(), L.lower.copy(), L.upper.copy())
    spoil(L)
    with pytest.raises(ValueError, match=re.escape(message)):
        a.tick(0.4)
    L.A, L.lower, L.upper = good
    for t in (0.4, 0.7, 1.2):
        assert a.tick(t) == b.tick(t)
        assert np.array_equal(a.x, b.x)


def test_bad_times_and_row_counts_raise():
    s = _stack_mid_reorder()
    x = s.x.copy()
    with pytest.raises(ValueError, match="t is not finite"):
        s.tick(float("nan"))
    with pytest.raises(ValueError, match="rows must be >= 0"):
        s.setHardRows(-1)
    assert s.hardRows().rows == 0
    assert np.array_equal(s.x, x)


def test_requests_that_cannot_start_yet_wait():
    s = _stack_mid_reorder()  # a reorder runs from 0 to 1 s
    s.remove(2, 0.2, 0.5)  # the rising task: waits for the reorder's end
    assert s.queuedRequests() == 1
    assert {p.name: p.queued for p in s.progress(0.2)}["t2"] == 1
    started = None
    t = 0.2
    while started is None and t < 3.0:
        t += 1e-3
        s.tick(t)
        if s.tookUpQueue():
            started = t
    assert started is not None and started >= 1.0
    assert s.queuedRequests() == 0 and s.droppedRequests() == []
    assert s.phase(2) == hqp.TaskPhase.Removing


def test_the_papers_reorder_rule_is_an_option():
    settings = hqp.TransitionSettings()
    assert settings.reorderRule == hqp.ReorderRule.RiseFromOld
    settings.reorderRule = hqp.ReorderRule.Paper
    s = hqp.TransitionStack(4, settings=settings)
    a, b, c = (s.addTask(name, 1) for name in "abc")
    s.setOrder([[a], [b], [c]])
    with pytest.raises(ValueError, match="one task per level"):
        s.reorder([[c], [a, b]], 0.0, 1.0)
    s.reorder([[c], [b], [a]], 0.0, 1.0)
    phases = {p.name: p.phase for p in s.progress(0.0)}
    assert phases == {"a": hqp.TaskPhase.Falling, "b": hqp.TaskPhase.Falling, "c": hqp.TaskPhase.Rising}


def test_inverse_dynamics_torque_reproduces_acceleration():
    robot = hqp.RobotModel.load("panda")
    ee = hqp.FrameTask("ee", robot, "panda_hand_tcp")
    posture = hqp.JointTask("posture", robot)
    posture.setReference(READY)
    ctrl = hqp.InverseDynamics(robot, [[ee], [posture]])
    data = robot.createData()
    v = np.zeros(7)
    robot.update(data, READY, v)
    ref = ee.currentAsReference(robot, data)
    ref.position = ref.position + np.array([0.0, 0.0, -0.02])
    ee.setReference(ref)
    assert ctrl.step(READY, v, 0.0) == hqp.SolveStatus.Optimal
    a = robot.forwardDynamics(data, READY, v, ctrl.torque)
    assert np.linalg.norm(a - ctrl.acceleration) < 1e-7 * (1 + np.linalg.norm(a))
    assert np.all(np.abs(ctrl.torque) <= robot.effortLimit + 1e-6)


def test_a_controller_takes_a_damping_and_uses_it():
    """damping= reaches the controller's solver: its command is the damped
    solve of its own problem, not the strict one; a negative damping is refused."""
    robot = hqp.RobotModel.load("panda")
    q = READY.copy()
    q[3] = -0.1  # the elbow nearly straight: a near-singular end-effector level
    for cls in (hqp.InverseDynamics, hqp.InverseKinematics):
        ee = hqp.FrameTask("ee", robot, "panda_hand_tcp")
        posture = hqp.JointTask("posture", robot)
        data = robot.createData()
        robot.update(data, q, np.zeros(7))
        ref = ee.currentAsReference(robot, data)
        ref.position = ref.position + np.array([0.3, 0.0, 0.0])  # out of reach
        ee.setReference(ref)
        ctrl = cls(robot, [[ee], [posture]], damping=0.1)
        assert ctrl.step(q, np.zeros(7), 0.0) == hqp.SolveStatus.Optimal
        x = ctrl.acceleration if cls is hqp.InverseDynamics else ctrl.velocity
        damped, strict = (hqp.makeSolver("native", damping=d).solve(ctrl.problem()).x for d in (0.1, 0.0))
        assert np.linalg.norm(x - damped) < 1e-8 * (1 + np.linalg.norm(damped))
        assert np.linalg.norm(damped - strict) > 1e-3 * (1 + np.linalg.norm(strict))
        with pytest.raises(ValueError, match="damping"):
            cls(robot, [[ee], [posture]], damping=-1.0)


def test_violation_slack_reaches_every_solver():
    """A violated row x0 + 1e-4 x1 >= 5 (x0 held in [-1, 1]) above x1 = -2: with
    no slack it walls x1 off at the value its level reached; with the default
    (1 %) the level below gets its x1 (damped). A negative slack is refused."""
    h = hqp.Hierarchy(3)
    h.addLevel("box", np.eye(3), np.array([-1.0, -3.0, -3.0]), np.array([1.0, 3.0, 3.0]), True)
    h.addLevel("wall", np.array([[1.0, 1e-4, 0.0]]), np.array([5.0]), np.array([np.inf]))
    h.addLevel("below", np.array([[0.0, 1.0, 0.0]]), np.array([-2.0]), np.array([-2.0]))
    for name in ("native", "eiquadprog", "qpoases"):
        walled = hqp.makeSolver(name, damping=0.05, violation_slack=0.0).solve(h).x
        free = hqp.makeSolver(name, damping=0.05).solve(h).x
        assert walled[1] > -0.01, name
        assert abs(free[1] + 2.0) < 0.01, name
    with pytest.raises(ValueError, match="violation_slack"):
        hqp.makeSolver("native", damping=0.05, violation_slack=-1.0)


def test_soft_hold_reaches_every_solver():
    """A level that barely weighs x0 (0.01 x0 = 0.01, damping 0.05) above
    x0 = -2: held exactly (soft_hold=0) the level below cannot move x0 from the
    value the damped level reached; held softly (the default, 2) it takes x0
    nearly to -2. A negative soft hold is refused."""
    h = hqp.Hierarchy(2)
    h.addLevel("weak", np.array([[0.01, 0.0]]), np.array([0.01]), np.array([0.01]))
    h.addLevel("pull", np.array([[1.0, 0.0]]), np.array([-2.0]), np.array([-2.0]))
    reached = 0.01 * 0.01 / (0.01**2 + 0.05**2)
    for name in ("native", "eiquadprog", "qpoases"):
        exact = hqp.makeSolver(name, damping=0.05, soft_hold=0.0).solve(h).x
        soft = hqp.makeSolver(name, damping=0.05).solve(h).x
        assert abs(exact[0] - reached) < 1e-6, name
        assert soft[0] < -1.8, name
    with pytest.raises(ValueError, match="soft_hold"):
        hqp.makeSolver("native", damping=0.05, soft_hold=-1.0)


@pytest.mark.parametrize("name", ["talos", "go2"])
def test_floating_base_robots_load_and_fall_freely(name):
    robot = hqp.RobotModel.load(name)
    assert robot.floatingBase and robot.nq == robot.nv + 1 and robot.actuatedDofs == robot.nv - 6
    assert name in hqp.RobotModel.knownRobots()
    q = robot.defaultConfiguration()
    assert abs(np.linalg.norm(q[3:7]) - 1.0) < 1e-12
    assert "neutral" in robot.configurationNames()
    with pytest.raises(ValueError, match="known"):
        robot.configuration("crouching")
    posture = hqp.JointTask("posture", robot)
    assert posture.dim == robot.actuatedDofs
    ctrl = hqp.InverseDynamics(robot, [[posture]])
    v = np.zeros(robot.nv)
    assert ctrl.step(q, v, 0.0) == hqp.SolveStatus.Optimal
    assert np.all(ctrl.torque[:6] == 0.0)
    data = robot.createData()
    a = robot.forwardDynamics(data, q, v, ctrl.torque)
    assert np.linalg.norm(a - ctrl.acceleration) < 1e-6 * (1 + np.linalg.norm(a))
    assert ctrl.acceleration[2] < -9.0  # no contact: the base falls


def _go2_standing(**contact_fields):
    """A Go2 at its standing configuration: the four feet as point contacts
    (ContactSettings fields from contact_fields), each held by a FrameTask."""
    robot = hqp.RobotModel.load("go2")
    q, v = robot.defaultConfiguration(), np.zeros(robot.nv)
    data = robot.createData()
    robot.update(data, q, v)
    settings, feet, contacts = hqp.IdSettings(), [], []
    for name in ["FL_foot", "FR_foot", "RL_foot", "RR_foot"]:
        c = hqp.ContactSettings()
        c.name, c.frame = name, name
        for field, value in contact_fields.items():
            setattr(c, field, value)
        contacts.append(c)
        foot = hqp.FrameTask(name, robot, name, hqp.FrameTaskMode.Position)
        foot.setReference(foot.currentAsReference(robot, data))
        foot.setGains(0.0, 0.0)
        feet.append(foot)
    settings.contacts = contacts
    return robot, q, v, data, settings, feet


def test_standing_on_contacts_carries_the_weight():
    robot, q, v, data, settings, feet = _go2_standing(friction=0.6)
    ctrl = hqp.InverseDynamics(robot, [feet, [hqp.JointTask("posture", robot)]], settings=settings)
    assert ctrl.step(q, v, 0.0) == hqp.SolveStatus.Optimal
    total = sum(ctrl.contactForce(n) for n in ["FL_foot", "FR_foot", "RL_foot", "RR_foot"])
    assert abs(total[2] - robot.mass * 9.81) < 1e-3 * robot.mass * 9.81
    assert ctrl.contactForces.shape == (12,)
    ctrl.setContactActivation("FL_foot", 0.0)
    assert ctrl.contactActivation("FL_foot") == 0.0
    ctrl.step(q, v, 0.0)
    assert np.linalg.norm(ctrl.contactForce("FL_foot")) < 1e-9 * robot.mass * 9.81
    with pytest.raises(ValueError, match="no contact named"):
        ctrl.contactForce("tail")
    with pytest.raises(ValueError, match="activation"):
        ctrl.setContactActivation("FR_foot", 2.0)
    # A release over 0.1 s from the current load: gamma falls to 0 with the force.
    ctrl.setContactActivation("FL_foot", 1.0)
    ctrl.step(q, v, 0.0)
    loaded = ctrl.contactForce("FL_foot")[2]
    assert loaded > 0.05 * robot.mass * 9.81
    ctrl.releaseContact("FL_foot", 0.0, 0.1, hqp.Profile.Linear)
    ctrl.step(q, v, 0.05)
    assert ctrl.contactChanging("FL_foot") and abs(ctrl.contactActivation("FL_foot") - 0.5) < 1e-12
    assert ctrl.contactForce("FL_foot")[2] <= 0.5 * loaded + 1e-6
    ctrl.step(q, v, 0.1)
    assert not ctrl.contactChanging("FL_foot") and ctrl.contactActivation("FL_foot") == 0.0
    com = hqp.CenterOfMassTask("com", robot)
    assert com.dim == 3 and np.all(np.isfinite(com.currentAsReference(robot, data).position))


def test_soles_as_wrenches_carry_the_weight_with_the_pressure_inside():
    robot = hqp.RobotModel.load("g1")
    q, v = robot.defaultConfiguration(), np.zeros(robot.nv)
    data = robot.createData()
    robot.update(data, q, v)
    settings, feet, contacts = hqp.IdSettings(), [], []
    for name in ["left_ankle_roll_link", "right_ankle_roll_link"]:
        c = hqp.ContactSettings()
        c.name, c.frame, c.surface, c.wrench = name, name, True, True
        c.halfLength, c.halfWidth = 0.08, 0.04
        contacts.append(c)
        foot = hqp.FrameTask(name, robot, name, hqp.FrameTaskMode.Full)
        foot.setReference(foot.currentAsReference(robot, data))
        foot.setGains(0.0, 0.0)
        feet.append(foot)
    assert "wrench" in repr(contacts[0])
    settings.contacts = contacts
    ctrl = hqp.InverseDynamics(robot, [feet, [hqp.JointTask("posture", robot)]], settings=settings)
    assert ctrl.step(q, v, 0.0) == hqp.SolveStatus.Optimal
    assert ctrl.contactForces.shape == (12,)  # force and moment of each sole
    weight = robot.mass * 9.81
    assert abs(sum(ctrl.contactForce(n)[2] for n in ["left_ankle_roll_link", "right_ankle_roll_link"]) - weight) \
        < 1e-3 * weight
    for i, name in enumerate(["left_ankle_roll_link", "right_ankle_roll_link"]):
        w = ctrl.contactForces[6 * i:6 * i + 6]
        rotation = robot.framePose(data, robot.frameId(name)).rotation
        moment = rotation.T @ w[3:]
        assert abs(moment[0]) <= 0.04 * w[2] + 1e-9 and abs(moment[1]) <= 0.08 * w[2] + 1e-9
    bad = hqp.ContactSettings()
    bad.name = bad.frame = "left_ankle_roll_link"
    bad.wrench = True  # no surface
    settings.contacts = [bad]
    with pytest.raises(ValueError, match="a wrench needs a surface"):
        hqp.InverseDynamics(robot, [feet[:1]], settings=settings)


def test_a_contact_lift_and_placement_as_one_request_each():
    robot, q, v, data, settings, holds = _go2_standing()
    feet = ["FL_foot", "FR_foot", "RL_foot", "RR_foot"]
    com = hqp.CenterOfMassTask("com", robot)
    com.setReference(com.currentAsReference(robot, data))
    ctrl = hqp.InverseDynamics(robot, [holds, [com], [hqp.JointTask("posture", robot)]], settings=settings)
    swing = hqp.FrameTask("swing", robot, "FL_foot", hqp.FrameTaskMode.Position)
    swing.setReference(swing.currentAsReference(robot, data))
    how = hqp.ContactChange()
    how.com, how.shiftDuration, how.duration, how.taskDuration = com, 0.1, 0.05, 0.02
    assert ctrl.step(q, v, 0.0) == hqp.SolveStatus.Optimal
    ctrl.liftContact("FL_foot", holds[0], swing, 0.0, how)
    phases = set()
    for k in range(1, 250):
        ctrl.step(q, v, k * 1e-3)
        phases.add(ctrl.contactPhase("FL_foot"))
    assert {hqp.ContactPhase.Shifting, hqp.ContactPhase.Releasing, hqp.ContactPhase.Freeing} <= phases
    assert ctrl.contactPhase("FL_foot") == hqp.ContactPhase.Idle and ctrl.contactActivation("FL_foot") == 0.0
    tripod = np.mean([robot.framePose(data, robot.frameId(f)).translation[:2] for f in feet[1:]], axis=0)
    assert np.allclose(com.reference().position[:2], tripod)
    assert "swing" in ctrl.order()[0] and "FL_foot" not in ctrl.order()[0]
    with pytest.raises(ValueError, match="is off"):
        ctrl.liftContact("FL_foot", swing, holds[0], 0.25, how)
    ctrl.placeContact("FL_foot", swing, holds[0], 0.25, how)
    for k in range(250, 500):
        ctrl.step(q, v, k * 1e-3)
    assert ctrl.contactActivation("FL_foot") == 1.0 and ctrl.contactPhase("FL_foot") == hqp.ContactPhase.Idle
    assert "FL_foot" in ctrl.order()[0] and "swing" not in sum(ctrl.order(), [])
    # A second lift while the first runs waits; at its turn the foot is off: dropped, with the reason.
    ctrl.liftContact("FL_foot", holds[0], swing, 0.5, how)
    ctrl.liftContact("FL_foot", holds[0], swing, 0.5, how)
    assert ctrl.queuedContactChanges("FL_foot") == 1
    for k in range(500, 800):
        ctrl.step(q, v, k * 1e-3)
    assert ctrl.queuedContactChanges("FL_foot") == 0
    assert len(ctrl.droppedContactChanges()) == 1 and "is off" in ctrl.droppedContactChanges()[0]


def test_a_hard_level_that_cannot_hold_names_its_rows():
    # Two rows that contradict each other (x0 + x1 <= -1 and x0 + x1 >= 1) among
    # rows that hold: every solver says hard_infeasible, the conflict names them.
    h = hqp.Hierarchy(3)
    A = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    hard = h.addLevel("limits", A, np.array([-np.inf, 1.0, -5.0]), np.array([-1.0, np.inf, 5.0]), hard=True)
    hard.rowNames = ["upper_sum", "lower_sum", "box_z"]
    h.addLevel("goal", np.eye(3), np.ones(3), np.ones(3))
    for name in ["native", "eiquadprog", "qpoases"]:
        sol = hqp.makeSolver(name).solve(h)
        assert sol.status == hqp.SolveStatus.HardInfeasible, name
        c = hqp.hardConflict(h, sol.x)
        assert c.certified and sorted(c.names()) == ["lower_sum", "upper_sum"], (name, c.names())
        assert all(abs(r.violation) > 0.9 for r in c.rows)
    h.level(0).rowNames = ["one"]
    with pytest.raises(ValueError, match="rowNames"):
        h.validate()
    # A controller names its hard rows: feet that cannot carry a Go2.
    robot, q, v, data, settings, feet = _go2_standing(maxNormalForce=0.02 * hqp.RobotModel.load("go2").mass * 9.81)
    settings.accelerationLimit = np.full(robot.nv, 0.5)
    ctrl = hqp.InverseDynamics(robot, [feet, [hqp.JointTask("posture", robot)]], settings=settings)
    assert ctrl.step(q, v, 0.0) == hqp.SolveStatus.HardInfeasible
    names = ctrl.hardConflict().names()
    assert "base_dynamics.force_z" in names and "contact.FL_foot.normal_force" in names
    assert ctrl.problem().level(0).rowNames[6].startswith("torque_limit.")


def test_bad_input_raises_clearly():
    robot = hqp.RobotModel.load("panda")
    data = robot.createData()
    with pytest.raises(ValueError, match=r"q: expected shape \(7,\), got \(6,\)"):
        robot.update(data, np.zeros(6), np.zeros(7))
    with pytest.raises(TypeError):
        robot.update(data, "not an array", np.zeros(7))
    with pytest.raises(ValueError, match="unknown frame 'gripper'"):
        hqp.FrameTask("ee", robot, "gripper")
    with pytest.raises(ValueError, match="unknown robot"):
        hqp.RobotModel.load("atlas")
    with pytest.raises(hqp.ProblemFileError, match="levels"):
        hqp.parseProblem('{"format": "hqp-problem/1", "n": 2}')
    h = hqp.Hierarchy(2)
    with pytest.raises(ValueError, match="expected shape"):
        h.addLevel("bad", np.zeros((1, 3)), np.zeros(1), np.zeros(1))
    lv = h.addLevel("ok", np.eye(2), np.ones(2), np.zeros(2))  # lower > upper
    with pytest.raises(ValueError, match=r"lower\[0\] = 1 > upper\[0\] = 0"):
        h.validate()
    with pytest.raises(ValueError, match="Level.A: expected shape"):
        lv.A = np.zeros((3, 2))
    with pytest.raises(ValueError, match="unknown solver 'gurobi'"):
        hqp.makeSolver("gurobi")


def test_iteration_and_time_limits():
    # Twelve violated one-sided rows: the native solver needs a working-set
    # change per row, so one allowed change ends in iteration_limit; the
    # default bound solves it. The same keyword reaches the cascades.
    rng = np.random.default_rng(5)
    h = hqp.Hierarchy(4)
    h.addLevel("rows", rng.standard_normal((12, 4)), np.ones(12), np.full(12, np.inf))
    h.addLevel("posture", np.eye(4), np.zeros(4), np.zeros(4))
    assert hqp.makeSolver("native", max_iterations=1).solve(h).status == hqp.SolveStatus.IterationLimit
    assert hqp.makeSolver("native").solve(h).status == hqp.SolveStatus.Optimal
    assert hqp.makeSolver("eiquadprog", max_iterations=1).solve(h).status == hqp.SolveStatus.IterationLimit
    # A time budget that runs out at once: time_limit, and the levels called
    # solved are (here none or the first, whose residual then matches).
    sol = hqp.makeSolver("native", time_budget=1e-9).solve(h)
    full = hqp.makeSolver("native").solve(h)
    assert sol.status == hqp.SolveStatus.TimeLimit
    k = sol.solvedLevels()
    assert k < 2 and full.solvedLevels() == 2
    assert [l.status for l in sol.levels[k:]] == [hqp.LevelStatus.TimeLimit] * (2 - k)
    for a, b in zip(sol.levels[:k], full.levels[:k]):
        assert abs(a.residual - b.residual) < 1e-9
    with pytest.raises(ValueError, match="native solver only"):
        hqp.makeSolver("eiquadprog", time_budget=0.01)
    # Damping (every solver): a task row turning parallel to another stays bounded.
    t = hqp.Hierarchy(2)
    t.addLevel("task", np.array([[1.0, 0.0], [1.0, 1e-4]]), np.array([0.5, 0.6]), np.array([0.5, 0.6]))
    for name in ("native", "eiquadprog"):
        assert np.linalg.norm(hqp.makeSolver(name).solve(t).x) > 100.0
        assert np.linalg.norm(hqp.makeSolver(name, damping=0.05).solve(t).x) < 2.0
    assert np.allclose(hqp.makeSolver("native", damping=0.05).solve(t).x,
                       hqp.makeSolver("eiquadprog", damping=0.05).solve(t).x, atol=1e-7)
    with pytest.raises(ValueError, match="damping must be >= 0"):
        hqp.makeSolver("native", damping=-1.0)
    settings = hqp.TransitionSettings()
    settings.rebaseDuration = 0.1
    assert settings.rebaseDuration == 0.1


def make_controller(robot):
    # The tasks exist only inside this function: the controller must keep them alive.
    ee = hqp.FrameTask("ee", robot, "panda_hand_tcp", hqp.FrameTaskMode.Position)
    posture = hqp.JointTask("posture", robot)
    return hqp.InverseKinematics(robot, [[ee], [posture]])


def test_controller_keeps_its_tasks_alive():
    robot = hqp.RobotModel.load("panda")
    ctrl = make_controller(robot)
    gc.collect()
    for _ in range(10):
        assert ctrl.step(READY, np.zeros(7), 0.0) == hqp.SolveStatus.Optimal
    assert ctrl.order() == [["ee"], ["posture"]]
    extra = hqp.JointTask("elbow", robot, ["panda_joint4"])
    ctrl.insert(extra, 1, True, 0.0, 0.1)
    del extra
    gc.collect()
    for k in range(300):
        ctrl.step(READY, np.zeros(7), k * 1e-3)
    assert ctrl.order() == [["ee"], ["elbow"], ["posture"]]


def test_problem_files_round_trip(tmp_path):
    h = hqp.readProblemFile(os.path.join(ROOT, "examples", "problems", "panda-like-7dof.json"))
    path = str(tmp_path / "p.json")
    hqp.writeProblemFile(h, path)
    a = hqp.makeSolver("eiquadprog").solve(h)
    b = hqp.makeSolver("proxqp").solve(hqp.readProblemFile(path))
    assert np.linalg.norm(a.x - b.x) < 1e-5


@pytest.mark.parametrize("example", ["solve_problem.py", "ik_swap.py", "swap_scenario.py", "quadruped_lift.py",
                                     "mujoco_go2.py"])
def test_examples_run(example, tmp_path):
    duration = "2.0" if example == "mujoco_go2.py" else "6.5"  # a MuJoCo run and its video: the shift only
    env = dict(os.environ, MPLBACKEND="Agg", HQP_EXAMPLE_OUT=str(tmp_path), HQP_EXAMPLE_DURATION=duration)
    out = subprocess.run([sys.executable, os.path.join(ROOT, "examples", "python", example)], env=env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    if example == "ik_swap.py":
        assert os.path.getsize(tmp_path / "ik_swap.png") > 10000
    if example == "swap_scenario.py":
        assert os.path.getsize(tmp_path / "swap_torque.png") > 10000
        steps = [float(line.split("max torque step ")[1].split()[0]) for line in out.stdout.splitlines()
                 if "max torque step" in line]
        assert len(steps) == 2 and steps[0] * 10 < steps[1], out.stdout
    if example == "mujoco_go2.py":
        assert os.path.getsize(tmp_path / "mujoco_go2.png") > 10000
        assert any((tmp_path / "mujoco" / f).exists() for f in ("video.mp4", "video.webp"))
        lines = [line for line in out.stdout.splitlines() if "non-optimal ticks 0" in line]
        assert len(lines) == 2 and "MuJoCo's peak normal force" in lines[1], out.stdout
    if example == "quadruped_lift.py":
        assert os.path.getsize(tmp_path / "quadruped_lift.png") > 10000
        worst = float(out.stdout.split("worst CoM error ")[1].split()[0])
        height = float(out.stdout.split(" up to ")[1].split()[0])
        assert worst < 5.0 and height > 3.5, out.stdout


def test_joint_limit_task_holds_its_limit_in_a_short_run():
    # The C++ JointLimitExperiment, through Python: every joint has its limit
    # task at the top (state-driven), joint 1 narrowed to [-10, 10] degrees,
    # the EE moves -20 cm in y over 2 s.
    robot = hqp.RobotModel.load("panda")
    ee = hqp.FrameTask("ee", robot, "panda_hand_tcp")
    ee.setGains(400.0, 40.0)
    posture = hqp.JointTask("posture", robot)
    posture.setGains(25.0, 10.0)
    posture.setReference(READY)
    ctrl = hqp.InverseDynamics(robot, [[ee], [posture]])
    for j, joint in enumerate(robot.jointNames()):
        lo, up = (np.radians(-10.0), np.radians(10.0)) if j == 0 else (np.inf, np.inf)
        ctrl.insertStateDriven(hqp.JointLimitTask(f"limit{j + 1}", robot, joint, hqp.JointLimitSettings(), lo, up),
                               0, j == 0)
    plant = hqp.Plant(robot, READY, np.zeros(7))
    data = robot.createData()
    robot.update(data, READY, np.zeros(7))
    start = ee.currentAsReference(robot, data)
    p0, R0 = start.position, start.rotation
    peak = 0.0
    ref = hqp.FrameReference()  # a C++ object: write into it, do not alias `start`
    ref.rotation = R0
    for k in range(5000):
        t = k * 5e-4
        ref.position = p0 + np.array([0.0, -0.2 * hqp.shape(hqp.Profile.Quintic, min(1.0, t / 2.0)), 0.0])
        ee.setReference(ref)
        assert ctrl.step(plant.q, plant.v, t) == hqp.SolveStatus.Optimal
        assert plant.step(ctrl.torque)
        peak = max(peak, abs(np.degrees(plant.q[0])))
    assert 5.0 < peak < 10.0


def test_obstacle_distance_and_task_through_python():
    robot = hqp.RobotModel.load("panda")
    data = robot.createData()
    robot.update(data, READY, np.zeros(7))
    collision = hqp.CollisionModel(robot, ["panda_link0"])
    g = next(i for i in range(collision.size) if collision.kind(i) == "sphere")
    centre, radius = collision.placement(data, g).translation, collision.radius(g)
    ball = hqp.Obstacle.sphere("ball", 0.05)
    ball.setPose(centre + np.array([0.0, 0.0, radius + 0.05 + 0.17]))
    # Analytic: 17 cm between the surfaces, normal from the ball to the robot.
    p = collision.distance(data, g, ball)
    assert abs(p.distance - 0.17) < 1e-6 and np.allclose(p.normal, [0, 0, -1], atol=1e-6)
    task = hqp.ObstacleTask("avoid", robot, collision, g, ball)
    del collision, ball  # the task keeps both alive
    gc.collect()
    task.compute(robot, data, 0.0, hqp.Derivative.Acceleration)
    beta = task.activation(robot, data)
    assert 0.0 < beta < 1.0  # 17 cm: inside the 15-20 cm buffer
    assert task.J.shape == (1, 7) and np.isinf(task.upper[0])
    with pytest.raises(ValueError, match="position: expected shape \\(3,\\), got \\(2,\\)"):
        hqp.Obstacle.sphere("b", 0.1).setPose(np.zeros(2))
    with pytest.raises(ValueError, match="panda_link42"):
        hqp.CollisionModel(robot, ["panda_link42"])


def tiny_scenario(duration, **more):
    """A Panda moving its hand 5 cm in y over the run, above its posture."""
    return {
        "name": "tiny", "robot": "panda", "rate_hz": 1000, "duration": duration,
        "initial_q_deg": [0, -45, 0, -135, 0, 90, 45],
        "tasks": [{"name": "ee", "type": "frame", "frame": "panda_hand_tcp",
                   "motion": {"offset_m": [0, 0.05, 0], "start": 0.0, "duration": min(duration, 0.4)}},
                  {"name": "posture", "type": "joints"}],
        "stack": [["ee"], ["posture"]], **more}


def test_in_memory_scenario_runs_and_bad_ones_name_the_field(tmp_path):
    scenario = tiny_scenario(0.2, **{
        "obstacles": [{"name": "ball", "shape": "sphere", "radius_m": 0.05, "position_m": [-0.6, 0, 0.55]}]})
    log, summary = hqp.run_scenario(scenario, out_dir=str(tmp_path / "ok"))
    assert summary["ticks"] == 200 and log["time"].shape == (200,)
    assert summary["min_obstacle_distance_m"] > 0.2 and summary["non_optimal_ticks"] == 0
    # A damped run: the same task, a different (damped) command; a negative damping is refused.
    damped_log, damped = hqp.run_scenario(dict(scenario, damping=0.5), out_dir=str(tmp_path / "damped"))
    assert damped["ticks"] == 200 and damped["non_optimal_ticks"] == 0
    taus = [k for k in log if k.startswith("tau")]
    assert taus and max(np.abs(damped_log[k] - log[k]).max() for k in taus) > 1e-3
    with pytest.raises(hqp.ScenarioError, match="damping: must be finite and >= 0"):
        hqp.run_scenario(dict(scenario, damping=-1.0), out_dir=str(tmp_path / "neg"))
    assert not (tmp_path / "ok" / "scenario.yaml").exists()  # a dict is read directly, not through a file
    # Checked as a file is: non-finite numbers, misspelt keys, the request plan.
    bad = dict(scenario, tasks=[dict(scenario["tasks"][0], kp=float("nan")), scenario["tasks"][1]])
    with pytest.raises(hqp.ScenarioError, match="tasks\\[0\\].kp: is not finite"):
        hqp.run_scenario(bad, out_dir=str(tmp_path / "nan"))
    with pytest.raises(hqp.ScenarioError, match="transition: unknown key \\(did you mean 'transitions'\\?\\)"):
        hqp.run_scenario(dict(scenario, transition=[]), out_dir=str(tmp_path / "key"))
    plan = dict(scenario, transitions=[{"at": 0.1, "type": "reorder", "order": [["posture"]]}])
    with pytest.raises(hqp.ScenarioError, match="must hold exactly the tasks of the stack"):
        hqp.run_scenario(plan, out_dir=str(tmp_path / "plan"))
    scenario["obstacles"][0]["shape"] = "cone"
    with pytest.raises(hqp.ScenarioError, match="obstacles\\[0\\].shape: unknown shape 'cone'"):
        hqp.run_scenario(scenario, out_dir=str(tmp_path / "bad"))


def test_scenarios_run_on_mujoco_and_its_keys_are_checked(tmp_path):
    scenario = tiny_scenario(0.5, plant="mujoco", mujoco={"substeps": 2, "integrator": "implicitfast", "floor": True})
    log, summary = hqp.run_scenario(scenario, out_dir=str(tmp_path / "mj"))
    assert summary["plant"] == "mujoco" and summary["mujoco_version"] == hqp.MujocoPlant.version()
    assert summary["ticks"] == 500 and summary["non_optimal_ticks"] == 0
    # The same run on the ABA plant: the end effector tracks on both, the joints end close.
    on_aba = {k: v for k, v in scenario.items() if k != "mujoco"} | {"plant": "aba"}
    aba_log, aba = hqp.run_scenario(on_aba, out_dir=str(tmp_path / "aba"))
    assert aba["plant"] == "aba" and "mujoco_version" not in aba
    assert summary["task_error_rms"]["ee"] < 2e-3 and aba["task_error_rms"]["ee"] < 2e-3
    q_end = np.array([log[f"q{i}"][-1] for i in range(1, 8)])
    q_aba = np.array([aba_log[f"q{i}"][-1] for i in range(1, 8)])
    assert np.abs(q_end - q_aba).max() < 0.05
    # The option overrides the file; bad values and misplaced keys name the field.
    _, over = hqp.run_scenario(scenario, out_dir=str(tmp_path / "over"), plant="aba", duration=0.05)
    assert over["plant"] == "aba"
    with pytest.raises(hqp.ScenarioError, match="plant: 'bullet': expected aba or mujoco"):
        hqp.run_scenario(dict(scenario, plant="bullet"), out_dir=str(tmp_path / "b1"))
    with pytest.raises(hqp.ScenarioError, match="mujoco.substeps: must be a whole number"):
        hqp.run_scenario(dict(scenario, mujoco={"substeps": 0.5}), out_dir=str(tmp_path / "b2"))
    with pytest.raises(hqp.ScenarioError, match="mujoco.integrator: 'verlet'"):
        hqp.run_scenario(dict(scenario, mujoco={"integrator": "verlet"}), out_dir=str(tmp_path / "b3"))
    with pytest.raises(hqp.ScenarioError, match="mujoco.floor_friction: must be finite and > 0"):
        hqp.run_scenario(dict(scenario, mujoco={"floor_friction": 0}), out_dir=str(tmp_path / "b4"))
    with pytest.raises(hqp.ScenarioError, match="mujoco.cone: 'round'"):
        hqp.run_scenario(dict(scenario, mujoco={"cone": "round"}), out_dir=str(tmp_path / "b8"))
    with pytest.raises(hqp.ScenarioError, match="mujoco.contact_time_constant: must be finite and at least two"):
        hqp.run_scenario(dict(scenario, mujoco={"contact_time_constant": 1e-4}), out_dir=str(tmp_path / "b9"))
    with pytest.raises(hqp.ScenarioError, match="mujoco.soles"):
        hqp.run_scenario(dict(scenario, mujoco={"soles": [1]}), out_dir=str(tmp_path / "b10"))
    with pytest.raises(hqp.ScenarioError, match="did you mean 'substeps'"):
        hqp.run_scenario(dict(scenario, mujoco={"substep": 2}), out_dir=str(tmp_path / "b5"))
    with pytest.raises(hqp.ScenarioError, match="applies to `plant: mujoco` only"):
        hqp.run_scenario(dict(scenario, plant="aba"), out_dir=str(tmp_path / "b6"))
    with pytest.raises(ValueError, match="--plant ode: expected aba or mujoco"):
        hqp.run_scenario(scenario, out_dir=str(tmp_path / "b7"), plant="ode")


def test_the_mujoco_plant_from_python():
    import mujoco

    robot = hqp.RobotModel.load("go2")
    q0 = robot.defaultConfiguration()
    plant = hqp.MujocoPlant(robot, q0, np.zeros(robot.nv))
    model = mujoco.MjModel.from_xml_string(plant.modelXml())
    assert model.nv == robot.nv and model.nq == robot.nq and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor") >= 0
    v = np.random.default_rng(3).uniform(-1, 1, robot.nv)
    qpos, qvel = plant.toMujoco(q0, v)
    q1, v1 = plant.fromMujoco(qpos, qvel)
    assert np.allclose(q1, q0) and np.allclose(v1, v)
    assert np.allclose(qpos[3:7], [q0[6], q0[3], q0[4], q0[5]])  # MuJoCo's quaternion is (w, x, y, z)
    for _ in range(300):
        assert plant.step(np.zeros(robot.nv))
    feet = sum(plant.floorForce(f)[2] for f in ("FL_foot", "FR_foot", "RL_foot", "RR_foot"))
    assert feet > 0 and plant.obstacleContact() == -1.0 and plant.droppedMeshes() == []
    with pytest.raises(ValueError, match="qpos"):
        plant.fromMujoco(np.zeros(3), qvel)
    with pytest.raises(ValueError, match="nowhere"):
        plant.floorForce("nowhere")


def test_a_run_renders_with_the_robot_in_the_picture(tmp_path):
    for plant in ("aba", "mujoco"):
        out = tmp_path / plant
        _, summary = hqp.run_scenario(tiny_scenario(0.2, plant=plant), out_dir=str(out), video=True)
        assert (out / "mujoco.xml").exists() and (out / "still.png").exists()
        clip = next(p for p in (out / "video.mp4", out / "video.webp") if p.exists())
        assert clip.stat().st_size > 1000
        frames = video._read_csv(str(out / "frames.csv"))
        assert len(frames["time"]) == 5  # 25 per simulated second over 0.2 s
        # Pixel statistics against the same camera on the empty scene (floor, sky, no robot).
        with_robot = video.FrameRenderer(str(out), 160, 120)
        empty = video.FrameRenderer(str(out), 160, 120, show_robot=False)
        try:
            a, b = with_robot.frame(2).astype(float), empty.frame(2).astype(float)
        finally:
            with_robot.close()
            empty.close()
        changed = np.abs(a - b).max(axis=2) > 30
        assert 0.03 < changed.mean() < 0.6  # the robot covers part of the picture
        rows, cols = np.nonzero(changed)
        assert abs(rows.mean() - 60) < 40 and abs(cols.mean() - 80) < 50  # around the middle, where the camera looks
        # The robot moves: the first and last frames differ where it is.
        r = video.FrameRenderer(str(out), 160, 120)
        try:
            assert np.abs(r.frame(0).astype(float) - r.frame(4).astype(float)).max() > 30
        finally:
            r.close()
    if clip.suffix == ".webp":
        from PIL import Image

        assert Image.open(clip).n_frames == 5
    # A legged run: the controller's contact forces are drawn as arrows at the feet.
    legged = tmp_path / "go2"
    hqp.run_scenario(os.path.join(ROOT, "scenarios", "go2_lift_leg.yaml"), out_dir=str(legged), duration=0.12,
                     video=True)
    r = video.FrameRenderer(str(legged), 160, 120)
    try:
        assert len(r.contacts) == 4 and all(np.linalg.norm(f[1]) > 10 for _, f in r.contacts)  # N, each foot loaded
        with_arrows = r.frame(1).astype(float)
        r.contacts = []
        assert (np.abs(with_arrows - r.frame(1).astype(float)).max(axis=2) > 30).sum() > 20
    finally:
        r.close()


def test_type_stubs_are_generated_with_the_module():
    stub = os.path.join(os.path.dirname(hqp.__file__), "_hqp.pyi")
    text = open(stub).read()
    for name in ("class RobotModel", "class InverseDynamics", "class ObstacleTask", "def runScenario"):
        assert name in text, name
    assert os.path.exists(os.path.join(os.path.dirname(hqp.__file__), "py.typed"))


def test_binding_overhead_benchmark_runs():
    import hqp.bench

    median, p99 = hqp.bench.python_ticks(200)
    assert 0.0 < median <= p99 < 1e5


def test_bad_requests_to_a_controller_raise_and_change_nothing():
    robot = hqp.RobotModel.load("panda")
    q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    v = np.zeros(7)

    def controller():
        ee = hqp.FrameTask("ee", robot, "panda_hand_tcp")
        posture = hqp.JointTask("posture", robot)
        return hqp.InverseDynamics(robot, [[ee], [posture]]), ee, posture

    a, ee, posture = controller()
    b, _, _ = controller()
    stranger = hqp.JointTask("stranger", robot)
    with pytest.raises(ValueError, match="the new order must hold exactly the tasks of order"):
        a.reorder([[posture]], 0.0, 0.5)  # not a permutation
    with pytest.raises(ValueError, match="level 5 out of range"):
        a.insert(stranger, 5, True, 0.0, 0.5)
    with pytest.raises(ValueError, match="'other' is not part of this controller"):
        a.remove(hqp.JointTask("other", robot), 0.0, 0.5)
    with pytest.raises(ValueError, match="q or v is not finite"):
        a.step(np.full(7, np.nan), v, 0.0)
    for k in range(5):
        a.step(q, v, k * 1e-3)
        b.step(q, v, k * 1e-3)
        assert np.array_equal(a.torque, b.torque)
    assert a.order() == [["ee"], ["posture"]]
    # The refused insert left 'stranger' unknown: a new task may take its name.
    again = hqp.JointTask("stranger", robot)
    a.insert(again, 2, True, 0.01, 0.0)
    a.step(q, v, 0.01)
    assert a.order() == [["ee"], ["posture"], ["stranger"]]
    with pytest.raises(ValueError, match="'stranger' is not part of this controller"):
        a.remove(stranger, 0.02, 0.0)
