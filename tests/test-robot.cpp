// Robot model, tasks and formulations on the Panda: finite differences,
// ID consistency through ABA, clear errors.
#include <gtest/gtest.h>

#include "panda.hpp"

#include <Eigen/Geometry>
#include <map>
#include <random>

#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/formulations/inverse-kinematics.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-task.hpp"
#include "hqp/tasks/momentum-task.hpp"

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

namespace {

const std::vector<std::string> kFloating = {"talos", "talos_full", "g1", "go2", "solo12", "anymal"};

const RobotModel& floatingRobot(const std::string& name) {
  static std::map<std::string, RobotModel> cache;
  auto it = cache.find(name);
  if (it == cache.end()) it = cache.emplace(name, RobotModel::load(name)).first;
  return it->second;
}

// The default configuration moved: a random base pose and the joints drawn
// inside their limits.
Eigen::VectorXd randomFloatingState(std::mt19937& rng, const RobotModel& r) {
  std::uniform_real_distribution<double> U(-1.0, 1.0), W(0.1, 0.9);
  Eigen::VectorXd q = r.defaultConfiguration();
  for (int i = 0; i < 3; ++i) q[i] += U(rng);
  const Eigen::Quaterniond quat = Eigen::Quaterniond(U(rng), U(rng), U(rng), U(rng)).normalized();
  q.segment<4>(3) << quat.x(), quat.y(), quat.z(), quat.w();
  for (const JointInfo& j : r.joints())
    if (j.nq == 1 && std::isfinite(r.positionLower()[j.idxQ]) && std::isfinite(r.positionUpper()[j.idxQ]))
      q[j.idxQ] = r.positionLower()[j.idxQ] + W(rng) * (r.positionUpper()[j.idxQ] - r.positionLower()[j.idxQ]);
  return q;
}

}  // namespace

TEST(Robot, FloatingBaseRobotsFromExampleRobotData) {
  for (const std::string& name : kFloating) {
    const RobotModel& r = floatingRobot(name);
    EXPECT_TRUE(r.floatingBase()) << name;
    EXPECT_EQ(r.nq(), r.nv() + 1) << name;
    EXPECT_EQ(r.actuatedDofs(), r.nv() - 6) << name;
    EXPECT_GE(r.actuatedDofs(), 12) << name;
    EXPECT_EQ(r.joints().front().name, "root_joint") << name;
    EXPECT_GT(r.mass(), 1.0) << name;
    EXPECT_LT(r.mass(), 200.0) << name;
    const Eigen::VectorXd q = r.defaultConfiguration();
    ASSERT_EQ(q.size(), r.nq());
    EXPECT_NEAR(q.segment<4>(3).norm(), 1.0, 1e-12) << name;
    EXPECT_EQ(r.configuration("neutral"), r.neutral());
    // Standing: the lowest frame of the default configuration is at the floor.
    RobotData d = r.createData();
    r.update(d, q, Eigen::VectorXd::Zero(r.nv()));
    double lowest = 1e9;
    for (int f = 1; f < r.frameCount(); ++f) lowest = std::min(lowest, r.framePose(d, f).translation.z());
    EXPECT_NEAR(lowest, 0.0, 0.05) << name << ": lowest frame at " << lowest << " m";
    std::printf("%-10s nq %2d nv %2d mass %6.2f kg, lowest frame %+.3f m, configurations:", name.c_str(), r.nq(),
                r.nv(), r.mass(), lowest);
    for (const auto& c : r.configurationNames()) std::printf(" %s", c.c_str());
    std::printf("\n");
  }
  EXPECT_FALSE(panda().floatingBase());
  EXPECT_EQ(panda().actuatedDofs(), 7);
  EXPECT_THROW(floatingRobot("talos").configuration("crouching"), std::invalid_argument);
}

namespace {

// Data at (q, v) and at q ⊕ εv, q ⊖ εv (same v), for central differences along v.
struct AlongV {
  RobotData at, ahead, behind;
};
AlongV alongV(const RobotModel& r, const Eigen::VectorXd& q, const Eigen::VectorXd& v, double eps) {
  AlongV a{r.createData(), r.createData(), r.createData()};
  Eigen::VectorXd qp(r.nq()), qm(r.nq());
  r.integrate(q, eps * v, qp);
  r.integrate(q, -eps * v, qm);
  r.update(a.at, q, v);
  r.update(a.ahead, qp, v);
  r.update(a.behind, qm, v);
  return a;
}

}  // namespace

// Floating-base Jacobians and drifts against finite differences along
// q ⊕ εv (the base velocity in the base frame, as Pinocchio's free flyer).
TEST(Robot, FloatingBaseJacobiansMatchFiniteDifferences) {
  std::mt19937 rng(17);
  for (int trial = 0; trial < 12; ++trial) {
    const RobotModel& r = floatingRobot(kFloating[trial % kFloating.size()]);
    const Eigen::VectorXd q = randomFloatingState(rng, r), v = randomVelocity(rng, r.nv());
    const double eps = 1e-6;
    auto [d, dp, dm] = alongV(r, q, v, eps);
    Eigen::MatrixXd J(6, r.nv()), Jp(6, r.nv()), Jm(6, r.nv());
    std::uniform_int_distribution<int> pickFrame(1, r.frameCount() - 1);
    for (int k = 0; k < 4; ++k) {
      const int f = pickFrame(rng);
      r.frameJacobian(d, f, J);
      const FramePose Xp = r.framePose(dp, f), Xm = r.framePose(dm, f);
      Vector6d rate;
      rate.head<3>() = (Xp.translation - Xm.translation) / (2 * eps);
      rate.tail<3>() = logRotation(Xp.rotation * Xm.rotation.transpose()) / (2 * eps);
      EXPECT_LT((J * v - rate).norm(), 1e-5 * (1.0 + rate.norm())) << r.name() << " " << r.frameName(f);
      r.frameJacobian(dp, f, Jp);
      r.frameJacobian(dm, f, Jm);
      const Vector6d fd = (Jp - Jm) * v / (2 * eps);
      EXPECT_LT((r.frameDrift(d, f) - fd).norm(), 1e-4 * (1.0 + fd.norm())) << r.name() << " " << r.frameName(f);
    }
    // M and h against a = M⁻¹(τ − h) from ABA, with a free base (τ's first six zero).
    Eigen::VectorXd tau = randomVelocity(rng, r.nv()), a(r.nv());
    tau.head<6>().setZero();
    r.forwardDynamics(d, q, v, tau, a);
    r.update(d, q, v);
    EXPECT_LT((d.M * a + d.h - tau).norm(), 1e-8 * (1.0 + tau.norm() + d.h.norm())) << r.name();
  }
}

// The centroidal momentum: A_g v is the momentum, its linear rows are the
// mass times the centre of mass's Jacobian, its drift is the derivative of
// A_g v along v (central differences); and physics: with a free base and any
// joint torques, the momentum changes only by gravity, ḣ_G = A_g a + Ȧ_g v =
// (m g, 0) with a from ABA. Random robots and states.
TEST(Robot, CentroidalMomentumMatchesFiniteDifferencesAndPhysics) {
  std::mt19937 rng(29);
  for (int trial = 0; trial < 12; ++trial) {
    const RobotModel& r = floatingRobot(kFloating[trial % kFloating.size()]);
    const Eigen::VectorXd q = randomFloatingState(rng, r), v = randomVelocity(rng, r.nv());
    const double eps = 1e-6;
    auto [d, dp, dm] = alongV(r, q, v, eps);
    Eigen::MatrixXd A(6, r.nv()), Ap(6, r.nv()), Am(6, r.nv()), Jc(3, r.nv());
    const RobotModel::CentroidalMomentum h = r.centroidalMomentum(d, A);
    r.centroidalMomentum(dp, Ap);
    r.centroidalMomentum(dm, Am);
    EXPECT_LT((A * v - h.momentum).norm(), 1e-9 * (1.0 + h.momentum.norm())) << r.name();
    r.centerOfMass(d, Jc);
    EXPECT_LT((A.topRows<3>() - r.mass() * Jc).norm(), 1e-9 * r.mass() * (1.0 + Jc.norm())) << r.name();
    const Vector6d fd = (Ap - Am) * v / (2 * eps);
    EXPECT_LT((h.drift - fd).norm(), 1e-4 * (1.0 + fd.norm())) << r.name();
    Eigen::VectorXd tau = randomVelocity(rng, r.nv()), a(r.nv());
    tau.head<6>().setZero();
    r.forwardDynamics(d, q, v, tau, a);
    r.update(d, q, v);
    Vector6d rate = A * a + h.drift, gravity = Vector6d::Zero();
    gravity.head<3>() = r.mass() * Eigen::Vector3d(0.0, 0.0, -9.81);
    EXPECT_LT((rate - gravity).norm(), 1e-6 * r.mass() * (1.0 + a.norm())) << r.name() << ": " << rate.transpose();
  }
}

// The momentum task in free fall: its rows agree with the dynamics. Asked
// for the rate physics gives ((m g, 0)), the level is met; asked for any
// other rate (a random one, above the posture), the level's residual is
// the distance to (m g, 0), which no acceleration can change.
TEST(Tasks, MomentumTaskInFreeFallAgreesWithTheDynamics) {
  std::mt19937 rng(37);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int trial = 0; trial < 6; ++trial) {
    const RobotModel& r = floatingRobot(kFloating[trial % kFloating.size()]);
    const Eigen::VectorXd q = randomFloatingState(rng, r), v = 0.1 * randomVelocity(rng, r.nv());
    auto momentum = std::make_shared<MomentumTask>("momentum", r, MomentumTaskMode::Full);
    auto posture = std::make_shared<JointTask>("posture", r);
    momentum->setGain(0.0);
    InverseDynamics id(r, {{momentum}, {posture}}, solverFactory("native"));
    Vector6d gravity = Vector6d::Zero();
    gravity[2] = -9.81 * r.mass();
    for (const bool physical : {true, false}) {
      MomentumReference ref;
      ref.rate = gravity;
      Vector6d off = Vector6d::Zero();
      if (!physical)
        for (int i = 0; i < 6; ++i) off[i] = 5.0 * N(rng);
      ref.rate += off;
      momentum->setReference(ref);
      ASSERT_EQ(id.step(q, v, 0.0), SolveStatus::Optimal) << r.name();
      int level = -1;
      const HierarchySolution& sol = id.solution();
      for (std::size_t k = 0; k < sol.levels.size(); ++k)
        if (id.problem().levels[k].name == "momentum") level = static_cast<int>(k);
      ASSERT_GE(level, 0) << r.name();
      EXPECT_NEAR(sol.levels[level].residual, off.norm(), 1e-6 * r.mass()) << r.name() << " physical " << physical;
    }
  }
}

// Floating-base inverse dynamics without contacts: the base is not driven
// (τ's first six 0, M q̈ + h = Sᵀ τ holds to the solver's tolerance), ABA with
// that τ gives the commanded q̈, the actuated torques stay within their
// limits; the posture covers the actuated joints. IK takes the base
// velocity as variables. Random robots, states and frame targets.
TEST(Formulations, FloatingBaseWithoutContactsIsFreeFall) {
  std::mt19937 rng(23);
  std::normal_distribution<double> N(0.0, 0.1);
  for (int trial = 0; trial < 12; ++trial) {
    const RobotModel& r = floatingRobot(kFloating[trial % kFloating.size()]);
    std::uniform_int_distribution<int> pickFrame(1, r.frameCount() - 1);
    auto hand = std::make_shared<FrameTask>("hand", r, r.frameName(pickFrame(rng)), FrameTaskMode::Position);
    auto posture = std::make_shared<JointTask>("posture", r);
    EXPECT_EQ(posture->dim(), r.actuatedDofs()) << r.name();
    const Eigen::VectorXd q = randomFloatingState(rng, r), v = randomVelocity(rng, r.nv()) * 0.1;
    RobotData d = r.createData();
    r.update(d, q, v);
    FrameReference ref;
    ref.position = r.framePose(d, hand->frame()).translation + Eigen::Vector3d(N(rng), N(rng), N(rng));
    hand->setReference(ref);
    hand->setGains(100.0, 20.0);
    InverseDynamics id(r, {{hand}, {posture}}, solverFactory("native"));
    ASSERT_EQ(id.step(q, v, 0.0), SolveStatus::Optimal) << r.name();
    const Eigen::VectorXd& tau = id.torque();
    EXPECT_EQ(tau.head<6>(), Vector6d::Zero()) << r.name();
    const Eigen::VectorXd base = (d.M * id.acceleration() + d.h).head<6>();
    EXPECT_LT(base.norm(), 1e-7 * (1.0 + d.h.head<6>().norm())) << r.name() << ": base rows " << base.transpose();
    for (int i = 6; i < r.nv(); ++i) EXPECT_LE(std::abs(tau[i]), r.effortLimit()[i] * (1 + 1e-9)) << r.name();
    Eigen::VectorXd a(r.nv());
    r.forwardDynamics(d, q, v, tau, a);
    EXPECT_LT((a - id.acceleration()).norm(), 1e-6 * (1.0 + a.norm())) << r.name();

    InverseKinematics ik(r, {{hand}, {posture}}, solverFactory("native"));
    ASSERT_EQ(ik.step(q, v, 0.0), SolveStatus::Optimal) << r.name();
    ASSERT_EQ(ik.velocity().size(), r.nv());
    Eigen::MatrixXd J(6, r.nv());
    r.frameJacobian(d, hand->frame(), J);
    const Eigen::Vector3d e = ref.position - r.framePose(d, hand->frame()).translation;
    EXPECT_GT((J.topRows<3>() * ik.velocity()).dot(e), 0.0) << r.name() << ": the hand moves toward its target";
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
