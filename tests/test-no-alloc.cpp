// The control step (tasks + formulation + solve) allocates no heap memory
// after setup: every allocation of the process is counted over 1000 ticks
// of the Panda inverse-dynamics stack, simulated by ABA.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>

#include "hqp/diagnostics/alloc-counter.hpp"
#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/formulations/inverse-kinematics.hpp"
#include "hqp/sim/plant.hpp"
#include "hqp/solvers/backends.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/solvers/native-solver.hpp"
#include "hqp/tasks/center-of-mass-task.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-task.hpp"
#include "hqp/tasks/momentum-task.hpp"
#include "hqp/transitions/transition-stack.hpp"

#include <random>

using namespace hqp;

namespace {

struct Counts {
  std::size_t firstTick, laterTicks;
};

Counts countIdTicks(const std::string& solver, int ticks) {
  const RobotModel robot = RobotModel::load("panda");
  auto ee = std::make_shared<FrameTask>("ee", robot, "panda_hand_tcp");
  auto posture = std::make_shared<JointTask>("posture", robot);
  InverseDynamics id(robot, {{ee}, {posture}}, solverFactory(solver));
  RobotData sim = robot.createData();
  Eigen::VectorXd q(7), v = Eigen::VectorXd::Zero(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  posture->setReference(q);
  robot.update(sim, q, v);
  FrameReference ref = ee->currentAsReference(robot, sim);
  const double y0 = ref.position.y(), dt = 5e-4;
  AbaPlant plant(robot, q, v, PlantSettings{dt});
  auto tick = [&](int k) {
    ref.position.y() = y0 - 0.1 * std::sin(k * dt);
    ee->setReference(ref);
    id.step(plant.q(), plant.v(), k * dt);
    plant.step(id.torque());
  };
  diagnostics::startCountingAllocations();
  tick(0);
  const std::size_t first = diagnostics::stopCountingAllocations();
  diagnostics::startCountingAllocations();
  for (int k = 1; k <= ticks; ++k) tick(k);
  return {first, diagnostics::stopCountingAllocations()};
}

}  // namespace

TEST(NoAlloc, CounterSeesEigenAndNew) {
  diagnostics::startCountingAllocations();
  Eigen::VectorXd v(100);
  auto p = std::make_unique<int>(3);
  const std::size_t n = diagnostics::stopCountingAllocations();
  EXPECT_GE(n, 2u);
}

TEST(NoAlloc, InverseDynamicsStepPerBackend) {
  for (Backend b : allBackends()) {
    const Counts c = countIdTicks(backendName(b), 1000);
    const bool promised = makeBackend(b)->traits().allocationFreeSolve;
    std::printf("[ alloc ] %-10s first tick: %zu allocations, ticks 2..1001: %zu (promised allocation-free: %s)\n",
                backendName(b), c.firstTick, c.laterTicks, promised ? "yes" : "no");
    if (promised) {
      EXPECT_EQ(c.laterTicks, 0u) << backendName(b);
      EXPECT_EQ(c.firstTick, 0u) << backendName(b);
    }
  }
}

TEST(NoAlloc, NativeSolverTicksAndRandomProblems) {
  const Counts c = countIdTicks("native", 1000);
  std::printf("[ alloc ] native     first tick: %zu allocations, ticks 2..1001: %zu\n", c.firstTick, c.laterTicks);
  EXPECT_EQ(c.firstTick, 0u);
  EXPECT_EQ(c.laterTicks, 0u);
  // Random problems of one shape, after setup: nothing allocated whatever the
  // working set does, strict or damped.
  std::mt19937 rng(3);
  Hierarchy h(9);
  for (int k = 0; k < 4; ++k) h.addLevel("l" + std::to_string(k), 5, k == 0);
  NativeSettings damped;
  damped.damping = 0.05;
  NativeSolver plainSolver, dampedSolver(damped);
  HierarchySolution sol;
  plainSolver.solve(h, sol);
  dampedSolver.solve(h, sol);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::size_t allocations = 0;
  for (int p = 0; p < 600; ++p) {
    NativeSolver& solver = p % 2 ? dampedSolver : plainSolver;  // the strict and the damped mode
    for (auto& l : h.levels)
      for (int i = 0; i < l.rows(); ++i) {
        for (int j = 0; j < h.n; ++j) l.A(i, j) = U(rng);
        const double c0 = U(rng);
        l.lower[i] = l.hard ? -2.0 : c0;
        l.upper[i] = l.hard ? 2.0 : (i % 2 ? c0 : c0 + 0.5);
      }
    diagnostics::startCountingAllocations();
    solver.solve(h, sol);
    allocations += diagnostics::stopCountingAllocations();
  }
  EXPECT_EQ(allocations, 0u);
  // Over-determined levels (a box, one-sided rows, a task, a posture: 24 rows on
  // 7 variables), where the cone test decides: nothing allocated either.
  Hierarchy o(7);
  o.addLevel("box", 7, true);
  o.addLevel("inequalities", 4);
  o.addLevel("task", 6);
  o.addLevel("posture", 7);
  o.levels[0].A.setIdentity();
  o.levels[0].lower.setConstant(-1.0);
  o.levels[0].upper.setConstant(1.0);
  o.levels[3].A.setIdentity();
  o.levels[3].lower.setZero();
  o.levels[3].upper.setZero();
  NativeSolver overPlain, overDamped(damped);
  overPlain.solve(o, sol);
  overDamped.solve(o, sol);
  std::size_t overAllocations = 0;
  for (int p = 0; p < 600; ++p) {
    NativeSolver& over = p % 2 ? overDamped : overPlain;
    for (int k : {1, 2})
      for (int i = 0; i < o.levels[k].rows(); ++i) {
        for (int j = 0; j < o.n; ++j) o.levels[k].A(i, j) = U(rng);
        o.levels[k].lower[i] = 0.5 * U(rng);
        o.levels[k].upper[i] = k == 1 ? std::numeric_limits<double>::infinity() : o.levels[k].lower[i];
      }
    diagnostics::startCountingAllocations();
    over.solve(o, sol);
    overAllocations += diagnostics::stopCountingAllocations();
  }
  EXPECT_EQ(overAllocations, 0u);
}

TEST(NoAlloc, InverseKinematicsStep) {
  const RobotModel robot = RobotModel::load("panda");
  auto ee = std::make_shared<FrameTask>("ee", robot, "panda_hand_tcp", FrameTaskMode::Position);
  auto posture = std::make_shared<JointTask>("posture", robot);
  InverseKinematics ik(robot, {{ee}, {posture}});
  Eigen::VectorXd q(7), v = Eigen::VectorXd::Zero(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  RobotData d = robot.createData();
  robot.update(d, q, v);
  FrameReference ref = ee->currentAsReference(robot, d);
  ref.position.z() -= 0.1;
  ee->setReference(ref);
  diagnostics::startCountingAllocations();
  for (int k = 0; k < 1000; ++k) {
    ik.step(q, v, 0.0);
    q += 1e-3 * ik.velocity();
  }
  EXPECT_EQ(diagnostics::stopCountingAllocations(), 0u);
}

// A floating-base robot's inverse dynamics (the base rows, contact forces and
// their cones in the hard level; centre of mass, angular momentum, posture) and inverse kinematics, simulated by ABA
// (the contact forces act on nothing there: the robot falls): nothing
// allocated after the first tick.
TEST(NoAlloc, FloatingBaseTicks) {
  for (const std::string label : {"talos", "go2", "g1/wrench"}) {
    const bool wrench = label == "g1/wrench";
    const std::string name = wrench ? "g1" : label;
    const RobotModel robot = RobotModel::load(name);
    auto posture = std::make_shared<JointTask>("posture", robot);
    IdSettings withContacts;  // the feet as contacts: forces, cones, their regularisation
    const std::vector<std::string> feet =
        name == "talos" ? std::vector<std::string>{"left_sole_link", "right_sole_link"}
        : wrench        ? std::vector<std::string>{"left_ankle_roll_link", "right_ankle_roll_link"}
                        : std::vector<std::string>{"FL_foot", "RR_foot"};
    for (const std::string& foot : feet) {
      ContactSettings c;
      c.name = c.frame = foot;
      c.surface = name != "go2";
      c.wrench = wrench;
      withContacts.contacts.push_back(c);
    }
    auto com = std::make_shared<CenterOfMassTask>("com", robot);
    auto spin = std::make_shared<MomentumTask>("spin", robot);
    const std::string held = withContacts.contacts[1].frame;
    auto hold = std::make_shared<FrameTask>("hold", robot, held, FrameTaskMode::Position);
    auto swing = std::make_shared<FrameTask>("swing", robot, held, FrameTaskMode::Position);
    InverseDynamics id(robot, {{hold, com}, {spin}, {posture}}, solverFactory("native"), withContacts);
    id.releaseContact(withContacts.contacts[0].name, 0.0, 0.1);  // a γ ramp running through the ticks
    InverseKinematics ik(robot, {{posture}});
    const double dt = 5e-4;
    AbaPlant plant(robot, robot.defaultConfiguration(), Eigen::VectorXd::Zero(robot.nv()), PlantSettings{dt});
    auto tick = [&](int k) {
      id.step(plant.q(), plant.v(), k * dt);
      ik.step(plant.q(), plant.v(), k * dt);
      plant.step(id.torque());
    };
    tick(0);
    ContactChange how;  // a lift whose centre-of-mass shift runs through the ticks
    how.com = com;
    id.liftContact(withContacts.contacts[1].name, *hold, swing, 0.0, how);
    diagnostics::startCountingAllocations();
    for (int k = 1; k <= 500; ++k) tick(k);
    EXPECT_EQ(diagnostics::stopCountingAllocations(), 0u) << label;
    EXPECT_EQ(id.contactPhase(withContacts.contacts[1].name), ContactPhase::Shifting) << label;
    EXPECT_TRUE(plant.q().allFinite()) << label;
  }
}

// The plant (not the control step): without held frames a step allocates
// nothing; with them, Pinocchio's contact dynamics allocates once a step.
TEST(NoAlloc, PlantWithHeldFeet) {
  const RobotModel robot = RobotModel::load("talos");
  AbaPlant plant(robot, robot.defaultConfiguration(), Eigen::VectorXd::Zero(robot.nv()));
  plant.hold("left_sole_link", true);
  plant.hold("right_sole_link", true);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(robot.nv());
  plant.step(tau);
  diagnostics::startCountingAllocations();
  for (int k = 0; k < 200; ++k) plant.step(tau);
  const std::size_t held = diagnostics::stopCountingAllocations();
  std::printf("[ alloc ] plant with two held soles: %zu allocations in 200 steps\n", held);
  EXPECT_LE(held, 200u);
  EXPECT_TRUE(plant.q().allFinite());
  plant.release("left_sole_link");
  plant.release("right_sole_link");
  plant.step(tau);
  diagnostics::startCountingAllocations();
  for (int k = 0; k < 200; ++k) plant.step(tau);
  EXPECT_EQ(diagnostics::stopCountingAllocations(), 0u);
}

// Ticks of a transition stack with transitions running (insert, remove,
// replace, reorder, state-driven) allocate nothing; the requests themselves
// (which rebuild problem shapes) are outside the counted ticks.
TEST(NoAlloc, TransitionStackTicks) {
  const int n = 7;
  TransitionStack s(n, [] { return makeSolver("eiquadprog"); });
  std::mt19937 rng(5);
  std::normal_distribution<double> N;
  auto task = [&](const std::string& name, int m) {
    const int id = s.addTask(name, m);
    Level& L = s.taskRows(id);
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < n; ++j) L.A(i, j) = N(rng);
    for (int i = 0; i < m; ++i) L.lower[i] = L.upper[i] = N(rng);
    return id;
  };
  const int a = task("a", 3), b = task("b", 2), c = task("c", n), d = task("d", 2), lim = s.addTask("limit", 1);
  s.taskRows(lim).A(0, 0) = 1.0;
  s.taskRows(lim).lower << -0.05;
  s.taskRows(lim).upper << 0.05;
  s.setHardRows(n);
  s.hardRows().A.setIdentity();
  s.hardRows().lower.setConstant(-10);
  s.hardRows().upper.setConstant(10);
  s.setOrder({{a}, {b}, {c}});
  s.insertStateDriven(lim, 0, true);
  const double dt = 1e-3;
  std::size_t counted = 0;
  int ticks = 0;
  auto run = [&](double from, double to) {
    for (double t = from; t < to; t += dt) {
      diagnostics::startCountingAllocations();
      s.setBeta(lim, 0.5 + 0.5 * std::sin(3.0 * t));
      s.taskRows(a).lower[0] = s.taskRows(a).upper[0] = std::cos(t);
      s.tick(t);
      counted += diagnostics::stopCountingAllocations();
      ++ticks;
    }
  };
  s.insert(d, 1, true, 0.0, 0.3);
  run(0.0, 0.4);
  s.reorder({{lim}, {b}, {d}, {a}, {c}}, 0.4, 0.3);
  run(0.4, 0.8);
  s.remove(c, 0.8, 0.3);
  run(0.8, 1.2);
  EXPECT_GT(ticks, 700);
  EXPECT_EQ(counted, 0u) << "allocations over " << ticks << " ticks";
}

// The Panda inverse-dynamics tick with a swap and an insertion running.
TEST(NoAlloc, InverseDynamicsTicksDuringTransitions) {
  const RobotModel robot = RobotModel::load("panda");
  auto ee = std::make_shared<FrameTask>("ee", robot, "panda_hand_tcp");
  auto posture = std::make_shared<JointTask>("posture", robot);
  auto elbow = std::make_shared<JointTask>("elbow", robot, std::vector<std::string>{"panda_joint4"});
  InverseDynamics id(robot, {{ee}, {posture}});
  RobotData sim = robot.createData();
  Eigen::VectorXd q(7), v = Eigen::VectorXd::Zero(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  posture->setReference(q);
  robot.update(sim, q, v);
  ee->setReference(ee->currentAsReference(robot, sim));
  id.insert(elbow, 0, true, 0.0, 0.4);
  id.reorder({{elbow}, {posture}, {ee}}, 0.0, 0.5);  // elbow keeps its rank: they run together
  const double dt = 5e-4;
  AbaPlant plant(robot, q, v, PlantSettings{dt});
  diagnostics::startCountingAllocations();
  for (int k = 0; k <= 1010; ++k) {  // 0.505 s: both transitions run and end
    id.step(plant.q(), plant.v(), k * dt);
    plant.step(id.torque());
  }
  EXPECT_EQ(diagnostics::stopCountingAllocations(), 0u);
  EXPECT_FALSE(id.transitions().busy());
}
