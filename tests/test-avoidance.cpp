// Joint-limit avoidance (paper eq. 19) and the plant: the task's rows and
// activation, and a short version of the paper's joint-limit experiment.
#include <gtest/gtest.h>

#include "panda.hpp"

#include <cmath>

#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/sim/plant.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-limit-task.hpp"
#include "hqp/tasks/joint-task.hpp"

using namespace hqp;
using hqp::test::panda;
using hqp::test::ready;

namespace {
constexpr double kDeg = M_PI / 180.0;
}  // namespace

TEST(JointLimitTask, RowsFollowEquation19) {
  const RobotModel& r = panda();
  JointLimitSettings s;
  s.kp = 100.0;
  s.kv = 20.0;
  JointLimitTask t("limit1", r, "panda_joint1", s, -10 * kDeg, 10 * kDeg);
  RobotData d = r.createData();
  Eigen::VectorXd q = ready(), v = Eigen::VectorXd::Zero(7);
  v[0] = 0.3;
  // Outside the buffer: the default acceleration bounds ±τ_max / M_11.
  r.update(d, q, v);
  t.compute(r, d, 0.0, Derivative::Acceleration);
  const double amax = 87.0 / d.M(0, 0);
  EXPECT_NEAR(t.rows().lower[0], -amax, 1e-9);
  EXPECT_NEAR(t.rows().upper[0], amax, 1e-9);
  EXPECT_EQ(t.rows().J.row(0), (Eigen::RowVectorXd::Unit(7, 0)));
  EXPECT_EQ(t.activation(r, d), 0.0);
  // Inside the upper buffer (edge at 5°): Kp((q_max − α) − q) − Kv q̇.
  q[0] = 8 * kDeg;
  r.update(d, q, v);
  t.compute(r, d, 0.0, Derivative::Acceleration);
  EXPECT_NEAR(t.rows().upper[0], 100.0 * (5 * kDeg - 8 * kDeg) - 20.0 * 0.3, 1e-9);
  EXPECT_NEAR(t.rows().lower[0], -amax, 1e-6 * amax);
  EXPECT_NEAR(t.activation(r, d), shape(Profile::Cubic, 3.0 / 5.0), 1e-9);
  q[0] = 10 * kDeg;
  r.update(d, q, v);
  EXPECT_NEAR(t.activation(r, d), 1.0, 1e-12);
  // The activation is continuous and monotone through the buffer.
  double prev = 0.0;
  for (int i = 0; i <= 500; ++i) {
    q[0] = (4.0 + 6.0 * i / 500.0) * kDeg;
    r.update(d, q, v);
    const double b = t.activation(r, d);
    EXPECT_GE(b, prev - 1e-15);
    EXPECT_LE(b - prev, 0.02);
    prev = b;
  }
}

TEST(JointLimitTask, ClearErrors) {
  const RobotModel& r = panda();
  EXPECT_THROW(JointLimitTask("l", r, "elbow"), std::invalid_argument);
  EXPECT_THROW(JointLimitTask("l", r, "panda_joint1", {}, 0.1, -0.1), std::invalid_argument);
  JointLimitSettings wide;
  wide.buffer = 0.2;
  EXPECT_THROW(JointLimitTask("l", r, "panda_joint1", wide, -0.1, 0.1), std::invalid_argument);
}

TEST(Plant, SemiImplicitStepAndSaturation) {
  const RobotModel& r = panda();
  PlantSettings s;
  s.dt = 1e-3;
  AbaPlant p(r, ready(), Eigen::VectorXd::Zero(7), s);
  RobotData d = r.createData();
  r.update(d, ready(), Eigen::VectorXd::Zero(7));
  ASSERT_TRUE(p.step(d.h));  // gravity compensation: it stays
  EXPECT_LT(p.v().norm(), 1e-9);
  Eigen::VectorXd big = Eigen::VectorXd::Constant(7, 1e4);
  ASSERT_TRUE(p.step(big));
  EXPECT_LE((p.appliedTorque().array().abs() - r.effortLimit().array()).maxCoeff(), 0.0);
  EXPECT_FALSE(p.step(Eigen::VectorXd::Constant(7, std::nan(""))));
  EXPECT_THROW(AbaPlant(r, Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(7)), std::invalid_argument);
}

namespace {
struct LimitRun {
  double peakQ1 = 0.0, maxTorqueStep = 0.0, maxAbsTorque = 0.0;
};
// The paper's joint-limit experiment, shortened: the EE moves −20 cm in y
// over 2 s; joint 1 is limited to [−10°, 10°] with a 5° buffer; every joint
// has its limit task at the top of the stack, state-driven.
LimitRun jointLimitRun(bool abrupt, double seconds) {
  const RobotModel& r = panda();
  const double dt = 5e-4;
  auto ee = std::make_shared<FrameTask>("ee", r, "panda_hand_tcp");
  ee->setGains(400.0, 40.0);
  auto posture = std::make_shared<JointTask>("posture", r);
  posture->setGains(25.0, 10.0);
  posture->setReference(ready());
  InverseDynamics id(r, {{ee}, {posture}}, solverFactory("eiquadprog"));
  JointLimitSettings s;
  s.abrupt = abrupt;
  const auto names = r.jointNames();
  for (std::size_t j = 0; j < names.size(); ++j) {
    auto lim = j == 0 ? std::make_shared<JointLimitTask>("limit" + std::to_string(j + 1), r, names[j], s, -10 * kDeg,
                                                         10 * kDeg)
                      : std::make_shared<JointLimitTask>("limit" + std::to_string(j + 1), r, names[j], s);
    id.insertStateDriven(lim, 0, j == 0);
  }
  AbaPlant plant(r, ready(), Eigen::VectorXd::Zero(7), PlantSettings{dt});
  RobotData d = r.createData();
  r.update(d, ready(), Eigen::VectorXd::Zero(7));
  const FrameReference start = ee->currentAsReference(r, d);
  LimitRun out;
  Eigen::VectorXd prev;
  for (double t = 0.0; t < seconds; t += dt) {
    const double s01 = std::min(1.0, t / 2.0);
    FrameReference ref = start;
    ref.position.y() -= 0.2 * shape(Profile::Quintic, s01);
    ref.velocity[1] = -0.2 * shapeSlope(Profile::Quintic, s01) / 2.0 * (t < 2.0);
    ee->setReference(ref);
    EXPECT_EQ(id.step(plant.q(), plant.v(), t), SolveStatus::Optimal) << "t = " << t;
    if (prev.size()) out.maxTorqueStep = std::max(out.maxTorqueStep, (id.torque() - prev).cwiseAbs().maxCoeff());
    prev = id.torque();
    out.maxAbsTorque = std::max(out.maxAbsTorque, id.torque().cwiseAbs().maxCoeff());
    EXPECT_TRUE(plant.step(id.torque()));
    out.peakQ1 = std::max(out.peakQ1, std::abs(plant.q()[0]) / kDeg);
  }
  return out;
}
}  // namespace

TEST(JointLimitExperiment, ShortRunHoldsTheLimitContinuously) {
  const LimitRun smooth = jointLimitRun(false, 2.5), abrupt = jointLimitRun(true, 2.5);
  std::printf("[ joint_limit ] peak q1 %.2f deg with transition, %.2f without; max torque step %.3f vs %.3f N m\n",
              smooth.peakQ1, abrupt.peakQ1, smooth.maxTorqueStep, abrupt.maxTorqueStep);
  EXPECT_LT(smooth.peakQ1, 10.0);
  EXPECT_GT(smooth.peakQ1, 5.0);  // the EE motion does drive joint 1 into its buffer
  EXPECT_LT(10.0 * smooth.maxTorqueStep, abrupt.maxTorqueStep);
  EXPECT_LE(smooth.maxAbsTorque, 87.0 + 1e-6);
}

// ------------------------------------------------------------ singularity split
#include "hqp/tasks/singularity-split.hpp"

TEST(SingularitySplit, PartsRebuildTheTaskAndTheBasisIsContinuous) {
  const RobotModel& r = panda();
  auto ee = std::make_shared<FrameTask>("ee", r, "panda_hand_tcp");  // 6-D: singular with the elbow stretched
  auto split = std::make_shared<SingularitySplit>(ee);
  SingularityPartTask ns("ee_ns", r, split, false), sg("ee_s", r, split, true);
  EXPECT_EQ(ns.dim(), 5);
  EXPECT_EQ(sg.dim(), 1);
  RobotData d = r.createData();
  Eigen::VectorXd q = ready(), v = Eigen::VectorXd::Zero(7);
  Eigen::MatrixXd prevU;
  double worstBasisStep = 0.0;
  bool near = false;
  for (int k = 0; k <= 400; ++k) {  // sweep joint 4 towards the stretched (singular) arm
    q[3] = -2.356 + k * (2.356 - 0.07) / 400.0;
    q[1] = -0.785 + k * 0.785 / 400.0;
    r.update(d, q, v);
    ns.compute(r, d, 0.0, Derivative::Acceleration);
    sg.compute(r, d, 0.0, Derivative::Acceleration);
    Eigen::MatrixXd J(6, 7);
    J << ns.rows().J, sg.rows().J;
    EXPECT_LT((split->basis() * J - ee->rows().J).norm(), 1e-10);
    Eigen::VectorXd b(6);
    b << ns.rows().lower, sg.rows().lower;
    EXPECT_LT((split->basis() * b - ee->rows().lower).norm(), 1e-10);
    // While the singular part is (partly) off, the basis moves continuously.
    if (prevU.size() && near)
      worstBasisStep = std::max(worstBasisStep, (Eigen::MatrixXd(split->basis()) - prevU).norm());
    near = sg.activation(r, d) < 1.0;
    prevU = split->basis();
  }
  EXPECT_LT(worstBasisStep, 0.1);             // no sign flip or reordering
  EXPECT_LT(split->manipulability(), 0.005);  // the sweep ends near the singularity
  EXPECT_LT(sg.activation(r, d), 0.5);
  EXPECT_THROW(SingularitySplit(std::make_shared<JointLimitTask>("b", r, "panda_joint1")), std::invalid_argument);
}

TEST(SingularitySplit, FullyOnItChangesNothing) {
  const RobotModel& r = panda();
  auto ee = std::make_shared<FrameTask>("ee", r, "panda_hand_tcp");
  auto posture = std::make_shared<JointTask>("posture", r);
  auto split = std::make_shared<SingularitySplit>(ee);
  auto ns = std::make_shared<SingularityPartTask>("ee_ns", r, split, false);
  auto sg = std::make_shared<SingularityPartTask>("ee_s", r, split, true);
  InverseDynamics plain(r, {{ee}, {posture}});
  InverseDynamics splitId(r, {{ns}, {posture}});
  splitId.insertStateDriven(sg, 0, false);
  RobotData d = r.createData();
  r.update(d, ready(), Eigen::VectorXd::Zero(7));
  FrameReference ref = ee->currentAsReference(r, d);
  ref.position.x() += 0.05;
  ee->setReference(ref);
  Eigen::VectorXd v = Eigen::VectorXd::Constant(7, 0.1);
  ASSERT_EQ(plain.step(ready(), v, 0.0), SolveStatus::Optimal);
  const Eigen::VectorXd tau = plain.torque();
  ASSERT_EQ(splitId.step(ready(), v, 0.0), SolveStatus::Optimal);  // β of the singular part becomes 1 here
  ASSERT_EQ(splitId.step(ready(), v, 0.0), SolveStatus::Optimal);
  EXPECT_NEAR(split->activation(), 1.0, 1e-12);
  EXPECT_LT((splitId.torque() - tau).norm(), 1e-6 * (1 + tau.norm()));
}
