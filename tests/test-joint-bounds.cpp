// The joint bounds of the formulations (JointBounds): random robots (Panda,
// UR5, Kinova with its continuous joints), random starts inside, near and
// beyond the URDF limits, demands far beyond what the torques allow (joint
// targets past the limits at high gains, end-effector targets out of reach),
// the robot simulated (ABA, torques saturated). No joint that starts inside
// its limits leaves them by more than 0.5°, no joint exceeds its velocity
// limit by more than 5 %, a joint that starts beyond a limit never goes
// further and comes back; the same with the bounds off overruns (so the
// demands are real).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>

#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/formulations/inverse-kinematics.hpp"
#include "hqp/sim/plant.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-task.hpp"

using namespace hqp;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

int count(int full) { return std::getenv("HQP_FAST_TESTS") ? std::max(1, full / 5) : full; }

const RobotModel& robot(int k) {
  static const RobotModel panda = RobotModel::load("panda"), ur5 = RobotModel::load("ur5"),
                          kinova = RobotModel::load("kinova");
  return k == 0 ? panda : k == 1 ? ur5 : kinova;
}

const char* tip(int k) { return k == 0 ? "panda_hand_tcp" : k == 1 ? "tool0" : "j2s6s200_end_effector"; }

struct Outcome {
  double excess = 0.0;    // deg: the largest excess over a URDF limit of a joint that started inside
  double speed = 0.0;     // the largest |q̇_j| / v_max,j
  double outward = 0.0;   // deg: how far a joint that started beyond a limit went further out
  double comeBack = 0.0;  // deg: how far such a joint came back (the largest over joints)
  bool startsBeyond = false;
  bool finite = true;
};

// Joint angle of each bounded 1-dof joint (nq = 1) and its URDF limits.
struct Bounded {
  int q, v;
  double lower, upper;
};
std::vector<Bounded> bounded(const RobotModel& r) {
  std::vector<Bounded> out;
  for (const JointInfo& j : r.joints())
    if (j.nq == 1 && std::isfinite(r.positionLower()[j.idxQ]) && std::isfinite(r.positionUpper()[j.idxQ]))
      out.push_back({j.idxQ, j.idxV, r.positionLower()[j.idxQ], r.positionUpper()[j.idxQ]});
  return out;
}

// The joints a JointTask can hold (nq = 1: revolute and prismatic).
std::vector<std::string> plainJoints(const RobotModel& r) {
  std::vector<std::string> out;
  for (const JointInfo& j : r.joints())
    if (j.nq == 1) out.push_back(j.name);
  return out;
}

double excessOf(const Bounded& b, double q) { return std::max(b.lower - q, q - b.upper) / kDeg; }

// A random start: every bounded joint inside its limits, a third of them
// within 3° of one, and (beyond) one of them 0.5°-4° past a limit.
Eigen::VectorXd randomStart(std::mt19937& rng, const RobotModel& r, bool beyond) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::VectorXd dq(r.nv());
  for (int i = 0; i < r.nv(); ++i) dq[i] = (2.0 * u(rng) - 1.0) * 3.0;  // continuous joints: anywhere
  Eigen::VectorXd q(r.nq());
  r.integrate(r.neutral(), dq, q);
  const auto joints = bounded(r);
  for (const Bounded& b : joints) {
    const double m = 3.0 * kDeg;
    q[b.q] = u(rng) < 0.33 ? (u(rng) < 0.5 ? b.lower + m * u(rng) : b.upper - m * u(rng))
                           : b.lower + m + (b.upper - b.lower - 2 * m) * u(rng);
  }
  if (beyond && !joints.empty()) {
    const Bounded& b = joints[static_cast<std::size_t>(u(rng) * joints.size()) % joints.size()];
    const double past = (0.5 + 3.5 * u(rng)) * kDeg;
    q[b.q] = u(rng) < 0.5 ? b.lower - past : b.upper + past;
  }
  return q;
}

Outcome simulate(int robotIndex, unsigned seed, bool beyond, bool boundsOn, double dt = 1e-3, double seconds = 1.5) {
  const RobotModel& r = robot(robotIndex);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::VectorXd q0 = randomStart(rng, r, beyond);
  IdSettings settings;
  settings.period = dt;
  settings.jointBounds.position = settings.jointBounds.velocity = boundsOn;
  // A demand beyond the torques: joint targets up to 120° away at high
  // gains, or an end-effector target 2 m away, with a posture below.
  auto posture = std::make_shared<JointTask>("posture", r, plainJoints(r));
  const double kp = 200.0 + 1800.0 * u(rng);
  posture->setGains(kp, 2.0 * std::sqrt(kp));
  Eigen::VectorXd target(posture->dim());
  Eigen::VectorXd angles(r.nv());
  r.anglesOf(q0, angles);
  for (int i = 0; i < target.size(); ++i)
    target[i] = angles[posture->indicesV()[i]] + (2.0 * u(rng) - 1.0) * 120.0 * kDeg;
  posture->setReference(target);
  std::vector<StackLevel> levels;
  std::shared_ptr<FrameTask> ee;
  if (u(rng) < 0.5) {
    ee = std::make_shared<FrameTask>("ee", r, tip(robotIndex), FrameTaskMode::Position);
    ee->setGains(400.0, 40.0);
    levels.push_back({ee});
  }
  levels.push_back({posture});
  InverseDynamics id(r, levels, {}, settings);
  if (ee) {
    RobotData d = r.createData();
    r.update(d, q0, Eigen::VectorXd::Zero(r.nv()));
    FrameReference ref = ee->currentAsReference(r, d);
    Eigen::Vector3d dir(2.0 * u(rng) - 1.0, 2.0 * u(rng) - 1.0, 2.0 * u(rng) - 1.0);
    ref.position += 2.0 * dir.normalized();
    ee->setReference(ref);
  }
  PlantSettings ps;
  ps.dt = dt;
  AbaPlant plant(r, q0, Eigen::VectorXd::Zero(r.nv()), ps);
  const auto joints = bounded(r);
  std::vector<double> startExcess, worstBeyond, bestBeyond;
  for (const Bounded& b : joints) {
    startExcess.push_back(excessOf(b, q0[b.q]));
    worstBeyond.push_back(startExcess.back());
    bestBeyond.push_back(startExcess.back());
  }
  Outcome out;
  const long ticks = std::lround(seconds / dt);
  for (long k = 0; k < ticks; ++k) {
    try {
      id.step(plant.q(), plant.v(), k * dt);
    } catch (const std::invalid_argument&) {  // the state diverged (it can, without the bounds)
      out.finite = false;
      return out;
    }
    if (!plant.step(id.torque())) {
      out.finite = false;
      return out;
    }
    for (std::size_t i = 0; i < joints.size(); ++i) {
      const double e = excessOf(joints[i], plant.q()[joints[i].q]);
      if (startExcess[i] > 0.0) {
        worstBeyond[i] = std::max(worstBeyond[i], e);
        bestBeyond[i] = std::min(bestBeyond[i], e);
      } else {
        out.excess = std::max(out.excess, e);
      }
    }
    for (int i = 0; i < r.nv(); ++i) out.speed = std::max(out.speed, std::abs(plant.v()[i]) / r.velocityLimit()[i]);
  }
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (startExcess[i] > 0.0) {
      out.startsBeyond = true;
      out.outward = std::max(out.outward, worstBeyond[i] - startExcess[i]);
      out.comeBack = std::max(out.comeBack, startExcess[i] - bestBeyond[i]);
    }
  return out;
}

}  // namespace

TEST(JointBounds, HoldUnderDemandsBeyondTheTorques) {
  std::mt19937 pick(7);
  double worstExcess = 0.0, worstSpeed = 0.0, worstOutward = 0.0, offExcess = 0.0, offSpeed = 0.0;
  int trials = count(60), beyondTrials = 0, cameBack = 0, offDiverged = 0;
  for (int i = 0; i < trials; ++i) {
    const int k = i % 3;
    const bool beyond = i % 2 == 1;
    const unsigned seed = 100u + static_cast<unsigned>(i);
    const Outcome on = simulate(k, seed, beyond, true);
    ASSERT_TRUE(on.finite) << robot(k).name() << " trial " << i;
    EXPECT_LE(on.excess, 0.5) << robot(k).name() << " trial " << i;
    EXPECT_LE(on.speed, 1.05) << robot(k).name() << " trial " << i;
    worstExcess = std::max(worstExcess, on.excess);
    worstSpeed = std::max(worstSpeed, on.speed);
    if (on.startsBeyond) {
      ++beyondTrials;
      EXPECT_LE(on.outward, 0.5) << robot(k).name() << " trial " << i << ": went further out";
      worstOutward = std::max(worstOutward, on.outward);
      cameBack += on.comeBack > 0.1;
    }
    const Outcome off = simulate(k, seed, beyond, false);
    offExcess = std::max(offExcess, off.finite ? off.excess : 1e9);  // diverged: worse than any overrun
    offSpeed = std::max(offSpeed, off.finite ? off.speed : 1e9);
    offDiverged += !off.finite;
  }
  // The bounds are what holds: without them the same demands overrun.
  EXPECT_GT(offExcess, 5.0);
  EXPECT_GT(offSpeed, 1.5);
  // Most starts beyond a limit come back by more than 0.1° within 1.5 s.
  EXPECT_GE(cameBack, beyondTrials / 2);
  std::printf(
      "[ bounds ] %d trials: worst excess %.3f deg (off: %.1f), worst speed %.3f x v_max (off: %.2f), "
      "%d of %d starts beyond a limit came back, worst outward %.3f deg; without the bounds %d runs diverged\n",
      trials, worstExcess, offExcess, worstSpeed, offSpeed, cameBack, beyondTrials, worstOutward, offDiverged);
}

TEST(JointBounds, InverseKinematicsHoldsThemExactly) {
  // IK: q̇ within the velocity limits and no joint past its limits after a
  // period, whatever the task asks; integrated as a user would.
  for (int k = 0; k < 3; ++k) {
    const RobotModel& r = robot(k);
    std::mt19937 rng(50 + k);
    auto posture = std::make_shared<JointTask>("posture", r, plainJoints(r));
    posture->setGains(50.0, 0.0);
    Eigen::VectorXd target(posture->dim());
    for (int i = 0; i < target.size(); ++i) target[i] = (i % 2 ? 1.0 : -1.0) * 4.0;  // far past most limits
    posture->setReference(target);
    IkSettings s;
    s.period = 1e-3;
    InverseKinematics ik(r, {{posture}}, {}, s);
    Eigen::VectorXd q = randomStart(rng, r, false), next(r.nq());
    const auto joints = bounded(r);
    double worst = 0.0, speed = 0.0;
    for (int t = 0; t < 2000; ++t) {
      ASSERT_EQ(ik.step(q, Eigen::VectorXd::Zero(r.nv()), t * s.period), SolveStatus::Optimal);
      for (int i = 0; i < r.nv(); ++i) speed = std::max(speed, std::abs(ik.velocity()[i]) / r.velocityLimit()[i]);
      r.integrate(q, ik.velocity() * s.period, next);
      q = next;
      for (const Bounded& b : joints) worst = std::max(worst, excessOf(b, q[b.q]));
    }
    EXPECT_LE(worst, 1e-6) << r.name();
    EXPECT_LE(speed, 1.0 + 1e-9) << r.name();
  }
}

TEST(JointBounds, SettingsAreCheckedAndReported) {
  const RobotModel& kinova = robot(2);
  JointBounds b(kinova, {}, Derivative::Acceleration);
  EXPECT_EQ(b.rows(), 6);  // every joint has a velocity limit
  EXPECT_EQ(b.withoutPositionBound(),
            (std::vector<std::string>{"j2s6s200_joint_1", "j2s6s200_joint_4", "j2s6s200_joint_6"}));  // continuous
  JointBoundSettings bad;
  bad.brakingShare = 0.0;
  EXPECT_THROW(JointBounds(kinova, bad, Derivative::Acceleration), std::invalid_argument);
  bad = {};
  bad.velocityHorizon = -1.0;
  EXPECT_THROW(JointBounds(kinova, bad, Derivative::Acceleration), std::invalid_argument);
  IdSettings s;
  s.period = 0.0;
  EXPECT_THROW(InverseDynamics(kinova, {}, {}, s), std::invalid_argument);
}
