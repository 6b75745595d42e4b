// Impossible requests and their documented answers: each case
// gets either a clear error at setup or a defined degraded command with a
// status saying what was given up. The catalogue is in docs/scenarios.md
// ("Impossible requests").
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/robot/collision.hpp"
#include "hqp/sim/plant.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-limit-task.hpp"
#include "hqp/tasks/joint-task.hpp"
#include "hqp/tasks/obstacle-task.hpp"
#include "panda.hpp"

using namespace hqp;

namespace {
constexpr double kDeg = M_PI / 180.0;

std::shared_ptr<JointTask> posture(const RobotModel& r, const Eigen::VectorXd& q) {
  auto p = std::make_shared<JointTask>("posture", r);
  p->setGains(25.0, 10.0);
  p->setReference(q);
  return p;
}
}  // namespace

// Starting outside a joint limit: the limit task is fully on from the first
// tick and brings the joint back inside, torques within limits, optimal.
TEST(Impossible, StartOutsideAJointLimitComesBack) {
  const RobotModel& r = test::panda();
  Eigen::VectorXd q0 = test::ready();
  q0[0] = 15 * kDeg;  // limit [-10, 10] degrees
  auto jl = std::make_shared<JointLimitTask>("limit1", r, "panda_joint1", JointLimitSettings{}, -10 * kDeg, 10 * kDeg);
  InverseDynamics id(r, {{posture(r, q0)}});
  id.insertStateDriven(jl, 0, true);
  AbaPlant plant(r, q0, Eigen::VectorXd::Zero(7));
  for (int k = 0; k < 4000; ++k) {
    ASSERT_EQ(id.step(plant.q(), plant.v(), k * 5e-4), SolveStatus::Optimal) << k;
    EXPECT_LE(id.torque().cwiseAbs().maxCoeff(), 87.0 + 1e-6);
    ASSERT_TRUE(plant.step(id.torque()));
  }
  EXPECT_LT(plant.q()[0], 10 * kDeg);
  EXPECT_GT(plant.q()[0], -10 * kDeg);
}

// Starting inside an obstacle's buffer (even touching it): the avoidance
// task is on from the first tick and the distance grows past d_ref.
TEST(Impossible, StartInsideAnObstacleBufferMovesAway) {
  const RobotModel& r = test::panda();
  const Eigen::VectorXd q0 = test::ready();
  auto collision = std::make_shared<CollisionModel>(r, std::vector<std::string>{"panda_link4"});
  RobotData d = r.createData();
  r.update(d, q0, Eigen::VectorXd::Zero(7));
  auto ball = std::make_shared<Obstacle>(Obstacle::sphere("ball", 0.05));
  const int g = 0;
  const Eigen::Vector3d centre = collision->placement(d, g).translation;
  ball->setPose(centre + Eigen::Vector3d(-1, 0, 0) * (collision->radius(g) + 0.05 + 0.02));  // 2 cm apart
  InverseDynamics id(r, {{posture(r, q0)}});
  id.insertStateDriven(std::make_shared<ObstacleTask>("avoid", r, collision, g, ball), 0, true);
  AbaPlant plant(r, q0, Eigen::VectorXd::Zero(7));
  double first = 0.0;
  for (int k = 0; k < 4000; ++k) {
    ASSERT_EQ(id.step(plant.q(), plant.v(), k * 5e-4), SolveStatus::Optimal) << k;
    ASSERT_TRUE(plant.step(id.torque()));
    r.update(d, plant.q(), plant.v());
    if (k == 0) first = collision->distance(d, g, *ball, 0.0).distance;
  }
  EXPECT_LT(first, 0.05);
  EXPECT_GT(collision->distance(d, g, *ball, 0.0).distance, 0.15);
}

// Torque limits that cannot hold gravity: the limits still hold (q̈ is free,
// the arm falls as slowly as they allow): status optimal, |τ| within the
// limits, and the task's residual says what was given up. With joint
// acceleration bounds as well the hard level is infeasible: the status says
// so and the command is the point closest to it, finite.
TEST(Impossible, TorqueLimitsThatCannotHoldGravityAreReported) {
  const std::string src = RobotModel::exampleRobotDataDir() + "/panda_description/urdf/panda.urdf";
  std::ifstream in(src);
  std::stringstream text;
  text << in.rdbuf();
  const std::string weak = std::regex_replace(text.str(), std::regex("effort=\"87.0\""), "effort=\"1.0\"");
  const std::string path = (std::filesystem::temp_directory_path() / "hqp-weak-panda.urdf").string();
  std::ofstream(path) << weak;
  const RobotModel r = RobotModel::fromUrdf(path, {"panda_finger_joint1", "panda_finger_joint2"}, "weak-panda");
  const Eigen::VectorXd q0 = test::ready();
  InverseDynamics id(r, {{posture(r, q0)}});
  EXPECT_EQ(id.step(q0, Eigen::VectorXd::Zero(7), 0.0), SolveStatus::Optimal);
  EXPECT_LE((id.torque().cwiseAbs() - r.effortLimit()).maxCoeff(), 1e-6);  // joints 1-4: 1 N m now
  EXPECT_GT(id.solution().levels.back().residual, 1.0);                    // the posture (hold still) is given up
  IdSettings bounded;
  bounded.accelerationLimit = Eigen::VectorXd::Constant(7, 0.1);
  InverseDynamics stiff(r, {{posture(r, q0)}}, {}, bounded);
  EXPECT_EQ(stiff.step(q0, Eigen::VectorXd::Zero(7), 0.0), SolveStatus::HardInfeasible);
  EXPECT_TRUE(stiff.torque().allFinite());
  EXPECT_GT(stiff.solution().levels[0].residual, 1.0);
  // The rows that conflict, named: gravity needs more torque than the limits
  // give unless the joints accelerate faster than their limits allow.
  const HardConflict c = stiff.hardConflict();
  EXPECT_TRUE(c.certified) << c.stationarity;
  bool torque = false, acceleration = false;
  for (const ConflictRow& row : c.rows) {
    torque |= row.name.rfind("torque_limit.panda_joint", 0) == 0;
    acceleration |= row.name.rfind("acceleration_limit.panda_joint", 0) == 0;
  }
  EXPECT_TRUE(torque && acceleration);
  EXPECT_TRUE(id.hardConflict().rows.empty());  // the first controller's hard level held
}

// A task on an unknown frame: a clear error at setup, naming the frame.
TEST(Impossible, UnknownFrameIsRefusedAtSetup) {
  try {
    FrameTask t("ee", test::panda(), "panda_gripper_tip");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("panda_gripper_tip"), std::string::npos);
  }
}

// Transition requests on a task that is not in the stack: refused with a
// std::logic_error (or invalid_argument) naming the task; the stack runs on.
TEST(Impossible, RequestsOnAbsentTasksAreRefused) {
  const RobotModel& r = test::panda();
  const Eigen::VectorXd q0 = test::ready();
  auto p = posture(r, q0);
  auto ee = std::make_shared<FrameTask>("ee", r, "panda_hand_tcp");
  InverseDynamics id(r, {{p}});
  try {
    id.remove(*ee, 0.0, 1.0);
    FAIL();
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("ee"), std::string::npos) << e.what();
  }
  id.addTask(ee);
  EXPECT_THROW(id.remove(*ee, 0.0, 1.0), std::logic_error);
  EXPECT_THROW(id.replace(*ee, p, 0.0, 1.0), std::logic_error);
  EXPECT_EQ(id.step(q0, Eigen::VectorXd::Zero(7), 0.0), SolveStatus::Optimal);
}

// A zero-length transition is a switch: the new order holds at once (and
// the command may jump, as documented).
TEST(Impossible, ZeroLengthTransitionIsASwitch) {
  const RobotModel& r = test::panda();
  const Eigen::VectorXd q0 = test::ready();
  auto p = posture(r, q0);
  auto ee = std::make_shared<FrameTask>("ee", r, "panda_hand_tcp");
  RobotData d = r.createData();
  r.update(d, q0, Eigen::VectorXd::Zero(7));
  ee->setReference(ee->currentAsReference(r, d));
  InverseDynamics id(r, {{ee}, {p}});
  id.step(q0, Eigen::VectorXd::Zero(7), 0.0);
  id.reorder({{p}, {ee}}, 0.001, 0.0);
  EXPECT_EQ(id.step(q0, Eigen::VectorXd::Zero(7), 0.001), SolveStatus::Optimal);
  EXPECT_EQ(id.order().front().front(), "posture");
  EXPECT_EQ(id.transitions().phase(0), TaskPhase::Settled);
}

// NaN in the state: a clear error; the controller is usable afterwards.
TEST(Impossible, NanStateIsRefusedAndTheControllerRecovers) {
  const RobotModel& r = test::panda();
  const Eigen::VectorXd q0 = test::ready();
  InverseDynamics id(r, {{posture(r, q0)}});
  Eigen::VectorXd bad = q0;
  bad[2] = std::nan("");
  try {
    id.step(bad, Eigen::VectorXd::Zero(7), 0.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos);
  }
  EXPECT_EQ(id.step(q0, Eigen::VectorXd::Zero(7), 0.0005), SolveStatus::Optimal);
  EXPECT_TRUE(id.torque().allFinite());
}
