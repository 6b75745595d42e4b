// Transitions on the Panda, inverse dynamics at 2 kHz simulated by ABA: the
// torque stays continuous through a swap, an insertion and a replacement,
// and jumps when the same change is made abruptly.
#include <gtest/gtest.h>

#include "panda.hpp"

#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/formulations/inverse-kinematics.hpp"
#include "hqp/io/problem-file.hpp"
#include "hqp/sim/plant.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-task.hpp"

using namespace hqp;
using hqp::test::panda;
using hqp::test::ready;

namespace {

enum class Change { Swap, Insert, Replace };

// Largest per-tick torque step (N m) over [0.4, 1.5] s with the change at 0.5 s.
double maxTorqueStep(Change change, double duration, double dt = 5e-4) {
  const RobotModel& r = panda();
  auto ee = std::make_shared<FrameTask>("ee", r, "panda_hand_tcp", FrameTaskMode::Position);
  ee->setGains(200.0, 30.0);
  auto posture = std::make_shared<JointTask>("posture", r);
  posture->setGains(50.0, 14.0);
  auto elbow = std::make_shared<JointTask>("elbow", r, std::vector<std::string>{"panda_joint4"});
  elbow->setGains(100.0, 20.0);
  Eigen::VectorXd q = ready(), v = Eigen::VectorXd::Zero(7), a(7);
  Eigen::VectorXd qref = q;
  qref[0] += 0.3;  // the posture pulls joint 1 away from where the EE wants it
  posture->setReference(qref);
  Eigen::VectorXd e(1);
  e << q[3] + 0.2;
  elbow->setReference(e);
  InverseDynamics id(r, {{ee}, {posture}}, solverFactory("eiquadprog"));
  RobotData sim = r.createData();
  r.update(sim, q, v);
  FrameReference ref = ee->currentAsReference(r, sim);
  ref.position.y() -= 0.05;
  ee->setReference(ref);
  Eigen::VectorXd prev;
  double worst = 0.0;
  AbaPlant plant(r, q, v, PlantSettings{dt});
  for (double t = 0.0; t < 1.5; t += dt) {
    if (std::abs(t - 0.5) < dt / 2) {
      switch (change) {
        case Change::Swap: id.reorder({{posture}, {ee}}, t, duration); break;
        case Change::Insert: id.insert(elbow, 0, true, t, duration); break;
        case Change::Replace: id.replace(*posture, elbow, t, duration); break;
      }
    }
    EXPECT_EQ(id.step(plant.q(), plant.v(), t), SolveStatus::Optimal) << "t = " << t;
    // Measured from 0.4 s: before, the initial reach has its own transient.
    if (prev.size() && t > 0.4) worst = std::max(worst, (id.torque() - prev).cwiseAbs().maxCoeff());
    prev = id.torque();
    plant.step(id.torque());
  }
  return worst;
}

}  // namespace

TEST(PandaTransitions, TorqueIsContinuousThroughEveryKindOfChange) {
  for (Change c : {Change::Swap, Change::Insert, Change::Replace}) {
    const double smooth = maxTorqueStep(c, 0.5), abrupt = maxTorqueStep(c, 0.0);
    std::printf("[ panda ] change %d: max torque step %.4f N m with a 0.5 s transition, %.4f abrupt\n",
                static_cast<int>(c), smooth, abrupt);
    EXPECT_GT(abrupt, 10.0 * smooth) << "change " << static_cast<int>(c);
  }
}

TEST(PandaTransitions, TorqueStepScalesWithTheTick) {
  const double coarse = maxTorqueStep(Change::Swap, 0.5, 1e-3), fine = maxTorqueStep(Change::Swap, 0.5, 5e-4);
  EXPECT_LT(fine, 0.7 * coarse);
}

TEST(PandaTransitions, RequestsNameTheirTasks) {
  const RobotModel& r = panda();
  auto ee = std::make_shared<FrameTask>("ee", r, "panda_hand_tcp");
  auto posture = std::make_shared<JointTask>("posture", r);
  auto other = std::make_shared<JointTask>("posture", r);  // same name, another task
  InverseKinematics ik(r, {{ee}, {posture}});
  EXPECT_THROW(ik.insert(other, 0, true, 0.0, 1.0), std::invalid_argument);
  auto stranger = std::make_shared<JointTask>("stranger", r);
  EXPECT_THROW(ik.remove(*stranger, 0.0, 1.0), std::invalid_argument);
  ik.reorder({{posture}, {ee}}, 0.0, 1.0);
  EXPECT_EQ(ik.transitions().phase(1), TaskPhase::Rising);
  EXPECT_EQ(ik.transitions().phase(0), TaskPhase::Settled);  // loses: keeps its bounds
  // The transition problem takes the new order at once.
  EXPECT_EQ(ik.order(), (std::vector<std::vector<std::string>>{{"posture"}, {"ee"}}));
  ik.step(ready(), Eigen::VectorXd::Zero(7), 1.0);
  EXPECT_EQ(ik.order(), (std::vector<std::vector<std::string>>{{"posture"}, {"ee"}}));
}

TEST(PandaTransitions, ProblemsOfATickCanBeDumpedAndReplayed) {
  const RobotModel& r = panda();
  auto ee = std::make_shared<FrameTask>("ee", r, "panda_hand_tcp");
  auto posture = std::make_shared<JointTask>("posture", r);
  auto elbow = std::make_shared<JointTask>("elbow", r, std::vector<std::string>{"panda_joint4"});
  InverseDynamics id(r, {{ee}, {posture}});
  id.insert(elbow, 1, true, 0.0, 1.0);
  id.step(ready(), Eigen::VectorXd::Zero(7), 0.5);
  const std::string dir = ::testing::TempDir() + "/hqp-dump";
  const auto paths = id.dumpProblems(dir);
  ASSERT_EQ(paths.size(), 2u);
  EXPECT_EQ(paths[1], dir + "/without-elbow.json");
  const Hierarchy main = io::readProblemFile(paths[0]);
  HierarchySolution sol;
  makeSolver("qpoases")->solve(main, sol);
  EXPECT_LT((sol.x - id.acceleration()).norm(), 1e-5 * (1 + sol.x.norm()));
}
