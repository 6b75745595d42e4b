// Robot model, tasks and formulations on the Panda: finite differences,
// ID consistency through ABA, clear errors.
#include <gtest/gtest.h>

#include "panda.hpp"

#include <Eigen/Geometry>
#include <random>

#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/formulations/inverse-kinematics.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-task.hpp"

using namespace hqp;
using hqp::test::panda;
using hqp::test::ready;

namespace {

Eigen::VectorXd randomConfiguration(std::mt19937& rng, const RobotModel& r) {
  std::uniform_real_distribution<double> U(0.1, 0.9);
  Eigen::VectorXd q(r.nq());
  for (int i = 0; i < r.nq(); ++i) q[i] = r.positionLower()[i] + U(rng) * (r.positionUpper()[i] - r.positionLower()[i]);
  return q;
}

Eigen::VectorXd randomVelocity(std::mt19937& rng, int n) {
  std::normal_distribution<double> N;
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = N(rng);
  return v;
}

Eigen::Vector3d logRotation(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Task "value" at q: frame [p; rotation] where the derivative is [J_lin v; J_ang v].
Vector6d frameRate(const RobotModel& r, int frame, const Eigen::VectorXd& q, const Eigen::VectorXd& v, double eps) {
  RobotData d = r.createData();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(r.nv());
  r.update(d, q + eps * v, zero);
  const FramePose Xp = r.framePose(d, frame);
  r.update(d, q - eps * v, zero);
  const FramePose Xm = r.framePose(d, frame);
  Vector6d rate;
  rate.head<3>() = (Xp.translation - Xm.translation) / (2 * eps);
  rate.tail<3>() = logRotation(Xp.rotation * Xm.rotation.transpose()) / (2 * eps);
  return rate;
}

}  // namespace

TEST(Robot, PandaFromExampleRobotData) {
  const RobotModel& r = panda();
  EXPECT_EQ(r.name(), "panda");
  EXPECT_EQ(r.nq(), 7);
  EXPECT_EQ(r.nv(), 7);
  EXPECT_DOUBLE_EQ(r.effortLimit()[0], 87.0);
  EXPECT_DOUBLE_EQ(r.effortLimit()[6], 12.0);
  EXPECT_DOUBLE_EQ(r.velocityLimit()[4], 2.61);
  EXPECT_DOUBLE_EQ(r.positionUpper()[3], -0.0698);
  EXPECT_TRUE(r.hasFrame("panda_hand_tcp"));
  EXPECT_EQ(r.jointIndexV("panda_joint4"), 3);
  EXPECT_EQ(r.jointNames().size(), 7u);
}

TEST(Robot, ClearErrors) {
  auto expectMessage = [](auto&& f, const std::string& part) {
    try {
      f();
      FAIL() << "no exception, expected one mentioning " << part;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  expectMessage([] { panda().frameId("panda_gripper"); }, "'panda_gripper'");
  expectMessage([] { panda().jointIndexV("elbow"); }, "'elbow'");
  expectMessage([] { RobotModel::load("atlas"); }, "unknown robot 'atlas'");
  expectMessage([] { RobotModel::load("/no/such/robot.urdf"); }, "/no/such/robot.urdf");
  expectMessage([] { FrameTask("t", panda(), "nope"); }, "'nope'");
  expectMessage([] { JointTask("t", panda(), {"panda_joint1", "panda_joint1"}); }, "twice");
  expectMessage([] { JointTask("t", panda(), {"panda_joint1"}).setReference(Eigen::VectorXd::Zero(2)); }, "size 2");
}

TEST(Robot, FrameJacobianAndDriftMatchFiniteDifferences) {
  const RobotModel& r = panda();
  std::mt19937 rng(3);
  RobotData d = r.createData();
  Eigen::MatrixXd J(6, r.nv()), Jp(6, r.nv()), Jm(6, r.nv());
  for (const std::string frame : {"panda_hand_tcp", "panda_link4", "panda_link7"}) {
    const int f = r.frameId(frame);
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::VectorXd q = randomConfiguration(rng, r), v = randomVelocity(rng, r.nv());
      const double eps = 1e-6;
      r.update(d, q, v);
      r.frameJacobian(d, f, J);
      EXPECT_LT((J * v - frameRate(r, f, q, v, eps)).norm(), 1e-6) << frame;
      EXPECT_LT((r.frameVelocity(d, f) - J * v).norm(), 1e-10);
      // Drift: d/dt (J(q) v) along q̇ = v with q̈ = 0.
      const Vector6d drift = r.frameDrift(d, f);
      RobotData dp = r.createData(), dm = r.createData();
      r.update(dp, q + eps * v, v);
      r.frameJacobian(dp, f, Jp);
      r.update(dm, q - eps * v, v);
      r.frameJacobian(dm, f, Jm);
      EXPECT_LT((drift - (Jp - Jm) * v / (2 * eps)).norm(), 1e-5) << frame;
    }
  }
}

// Every task type: its Jacobian against the finite difference of the quantity
// it controls, and its drift against the derivative of J v.
TEST(Tasks, JacobiansAndDriftsMatchFiniteDifferences) {
  const RobotModel& r = panda();
  std::mt19937 rng(5);
  const int tcp = r.frameId("panda_hand_tcp");
  std::vector<std::shared_ptr<Task>> tasks = {
      std::make_shared<FrameTask>("full", r, "panda_hand_tcp", FrameTaskMode::Full),
      std::make_shared<FrameTask>("pos", r, "panda_hand_tcp", FrameTaskMode::Position),
      std::make_shared<FrameTask>("rot", r, "panda_hand_tcp", FrameTaskMode::Orientation),
      std::make_shared<JointTask>("posture", r),
      std::make_shared<JointTask>("subset", r, std::vector<std::string>{"panda_joint1", "panda_joint4"})};
  RobotData d = r.createData(), dp = r.createData(), dm = r.createData();
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::VectorXd q = randomConfiguration(rng, r), v = randomVelocity(rng, r.nv());
    const double eps = 1e-6;
    r.update(d, q, v);
    const Vector6d fr = frameRate(r, tcp, q, v, eps);
    for (auto& task : tasks) {
      task->compute(r, d, 0.0, Derivative::Acceleration);
      const Eigen::MatrixXd J = task->rows().J;
      const Eigen::VectorXd drift = task->rows().drift;
      Eigen::VectorXd rate;  // finite-difference rate of the controlled quantity
      if (task->name() == "full")
        rate = fr;
      else if (task->name() == "pos")
        rate = fr.head<3>();
      else if (task->name() == "rot")
        rate = fr.tail<3>();
      else {
        auto* jt = dynamic_cast<JointTask*>(task.get());
        rate.resize(task->dim());
        for (int i = 0; i < task->dim(); ++i) rate[i] = v[jt ? jt->indicesV()[i] : i];
      }
      EXPECT_LT((J * v - rate).norm(), 1e-6) << task->name();
      r.update(dp, q + eps * v, v);
      task->compute(r, dp, 0.0, Derivative::Acceleration);
      const Eigen::MatrixXd Jp = task->rows().J;
      r.update(dm, q - eps * v, v);
      task->compute(r, dm, 0.0, Derivative::Acceleration);
      const Eigen::MatrixXd Jm = task->rows().J;
      EXPECT_LT((drift - (Jp - Jm) * v / (2 * eps)).norm(), 1e-5) << task->name();
    }
  }
}

TEST(Tasks, FrameTaskLawAndReference) {
  const RobotModel& r = panda();
  RobotData d = r.createData();
  Eigen::VectorXd q(7), v = Eigen::VectorXd::Zero(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  r.update(d, q, v);
  FrameTask t("ee", r, "panda_hand_tcp", FrameTaskMode::Position);
  t.setGains(10.0, 2.0);
  FrameReference ref = t.currentAsReference(r, d);
  ref.position.x() += 0.1;
  ref.velocity[0] = 0.5;
  t.setReference(ref);
  t.compute(r, d, 0.0, Derivative::Velocity);
  EXPECT_NEAR(t.error()[0], 0.1, 1e-12);
  EXPECT_NEAR(t.rows().lower[0], 0.5 + 10 * 0.1, 1e-12);  // v_ref + Kp e
  t.compute(r, d, 0.0, Derivative::Acceleration);
  EXPECT_NEAR(t.rows().lower[0], 2.0 * 0.5 + 10 * 0.1, 1e-12);  // a_ref + Kd (v_ref - v) + Kp e
}

TEST(Formulations, InverseDynamicsTorqueReproducesAccelerationThroughAba) {
  const RobotModel& r = panda();
  std::mt19937 rng(11);
  for (const std::string solver : {"proxqp", "eiquadprog", "qpoases"}) {
    auto ee = std::make_shared<FrameTask>("ee", r, "panda_hand_tcp");
    auto posture = std::make_shared<JointTask>("posture", r);
    IdSettings plain;  // no joint bounds: the top task can always hold
    plain.jointBounds.position = plain.jointBounds.velocity = false;
    InverseDynamics id(r, {{ee}, {posture}}, solverFactory(solver), plain);
    RobotData sim = r.createData();
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::VectorXd q = randomConfiguration(rng, r), v = 0.3 * randomVelocity(rng, r.nv());
      r.update(sim, q, v);
      FrameReference ref = ee->currentAsReference(r, sim);
      ref.position.z() += 0.01;
      ee->setReference(ref);
      ASSERT_EQ(id.step(q, v, 0.0), SolveStatus::Optimal) << solver;
      Eigen::VectorXd a(7);
      r.forwardDynamics(sim, q, v, id.torque(), a);
      EXPECT_LT((a - id.acceleration()).norm(), 1e-7 * (1 + a.norm())) << solver;
      EXPECT_LE(id.torque().cwiseAbs().maxCoeff(), 87.0 + 1e-6);
      // The top task holds exactly: J q̈ + J̇q̇ = desired acceleration.
      const TaskRows& tr = ee->rows();
      EXPECT_LT((tr.J * id.acceleration() + tr.drift - tr.lower).norm(), 1e-5 * (1 + tr.lower.norm())) << solver;
    }
  }
}

TEST(Formulations, InverseDynamicsRespectsTorqueLimits) {
  const RobotModel& r = panda();
  auto ee = std::make_shared<FrameTask>("ee", r, "panda_hand_tcp");
  ee->setGains(1e6, 0.0);  // an impossible demand
  InverseDynamics id(r, {{ee}});
  RobotData d = r.createData();
  Eigen::VectorXd q(7), v = Eigen::VectorXd::Zero(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  r.update(d, q, v);
  FrameReference ref = ee->currentAsReference(r, d);
  ref.position.x() += 0.3;
  ee->setReference(ref);
  ASSERT_EQ(id.step(q, v, 0.0), SolveStatus::Optimal);
  EXPECT_LE((id.torque().array().abs() - r.effortLimit().array()).maxCoeff(), 1e-6);
  EXPECT_EQ(id.problem().levels[1].name, "joint_bounds");
  EXPECT_GT(id.solution().levels[2].residual, 1.0);  // the task gives way, the limits hold
}

TEST(Formulations, InverseKinematicsTracksAndHoldsVelocityLimits) {
  const RobotModel& r = panda();
  auto ee = std::make_shared<FrameTask>("ee", r, "panda_hand_tcp", FrameTaskMode::Position);
  ee->setGains(1.0, 0.0);
  auto posture = std::make_shared<JointTask>("posture", r);
  InverseKinematics ik(r, {{ee}, {posture}});
  RobotData d = r.createData();
  Eigen::VectorXd q(7), v = Eigen::VectorXd::Zero(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  r.update(d, q, v);
  FrameReference ref = ee->currentAsReference(r, d);
  ref.position.y() -= 0.1;
  ee->setReference(ref);
  ASSERT_EQ(ik.step(q, v, 0.0), SolveStatus::Optimal);
  const TaskRows& tr = ee->rows();
  EXPECT_LT((tr.J * ik.velocity() - tr.lower).norm(), 1e-6);
  EXPECT_NEAR(tr.lower[1], -0.1, 1e-9);
  // Integrate: the frame converges to the target.
  for (int k = 0; k < 2000; ++k) {
    ik.step(q, v, 0.0);
    q += 0.005 * ik.velocity();
  }
  EXPECT_LT(ee->error().norm(), 1e-3);
  EXPECT_LE((ik.velocity().array().abs() - r.velocityLimit().array()).maxCoeff(), 1e-6);
}

TEST(Formulations, BadStacksAreRejected) {
  const RobotModel& r = panda();
  EXPECT_THROW(InverseDynamics(r, {StackLevel{}}), std::invalid_argument);
  EXPECT_THROW(InverseDynamics(r, {{nullptr}}), std::invalid_argument);
  IdSettings s;
  s.accelerationLimit = Eigen::VectorXd::Ones(3);
  EXPECT_THROW(InverseDynamics(r, {{std::make_shared<JointTask>("p", r)}}, {}, s), std::invalid_argument);
  InverseDynamics id(r, {{std::make_shared<JointTask>("p", r)}});
  EXPECT_THROW(id.step(Eigen::VectorXd::Zero(6), Eigen::VectorXd::Zero(7), 0.0), std::invalid_argument);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q[2] = std::nan("");
  EXPECT_THROW(id.step(q, Eigen::VectorXd::Zero(7), 0.0), std::invalid_argument);
}

// An unreachable target under hard velocity limits: the limits saturate and
// the level QPs become degenerate. eiquadprog and qpOASES stay optimal;
// ProxQP (an augmented-Lagrangian method) runs into its iteration limit on
// these ticks at 1e-9 tolerance, which the cascade reports honestly (higher
// levels kept): a known limitation, not asserted here.
TEST(Formulations, UnreachableTargetUnderVelocityLimits) {
  const RobotModel& r = panda();
  for (const std::string solver : {"eiquadprog", "qpoases"}) {
    auto ee = std::make_shared<FrameTask>("ee", r, "panda_hand_tcp", FrameTaskMode::Position);
    auto posture = std::make_shared<JointTask>("posture", r);
    InverseKinematics ik(r, {{ee}, {posture}}, solverFactory(solver));
    Eigen::VectorXd q(7), v = Eigen::VectorXd::Zero(7);
    q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
    FrameReference ref;
    ref.position << 0.0, 0.0, 0.0;  // the robot's own base: out of reach
    ee->setReference(ref);
    int optimal = 0;
    for (int k = 0; k < 600; ++k) {
      optimal += ik.step(q, v, 0.0) == SolveStatus::Optimal;
      EXPECT_LE((ik.velocity().array().abs() - r.velocityLimit().array()).maxCoeff(), 1e-6);
      q += 1e-3 * ik.velocity();
    }
    EXPECT_EQ(optimal, 600) << solver;
  }
}
