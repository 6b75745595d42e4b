// Obstacle avoidance (paper eq. 23-24): distances against analytic cases,
// the task's Jacobian and drift against finite differences, its activation,
// and a short version of the obstacle experiment.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/robot/collision.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-task.hpp"
#include "hqp/tasks/obstacle-task.hpp"
#include "panda.hpp"

using namespace hqp;
using hqp::test::panda;
using hqp::test::ready;

namespace {

// Distance from p to the segment [a, b].
double segmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double s = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + s * ab - p).norm();
}

int firstOfKind(const CollisionModel& c, const std::string& kind, const std::string& link) {
  for (int g = 0; g < c.size(); ++g)
    if (c.kind(g) == kind && c.link(g) == link) return g;
  return -1;
}

}  // namespace

TEST(CollisionModel, PandaPrimitivesAndErrors) {
  const CollisionModel all(panda());
  EXPECT_GT(all.size(), 20);
  const auto links = all.links();
  EXPECT_NE(std::find(links.begin(), links.end(), "panda_link3"), links.end());
  const CollisionModel three(panda(), {"panda_link3"});
  EXPECT_GE(three.size(), 2);
  for (int g = 0; g < three.size(); ++g) {
    EXPECT_EQ(three.link(g), "panda_link3");
    EXPECT_TRUE(three.kind(g) == "sphere" || three.kind(g) == "cylinder") << three.kind(g);
    EXPECT_GT(three.radius(g), 0.0);
  }
  try {
    CollisionModel bad(panda(), {"panda_link42"});
    FAIL() << "no error for an unknown link";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("panda_link42"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("panda_link3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Obstacle::sphere("s", -1.0), std::invalid_argument);
  EXPECT_THROW(Obstacle::capsule("c", 0.1, std::nan("")), std::invalid_argument);
  EXPECT_THROW(Obstacle::box("b", Eigen::Vector3d(0.1, 0.0, 0.1)), std::invalid_argument);
  Obstacle s = Obstacle::sphere("s", 0.1);
  EXPECT_THROW(s.setPose(Eigen::Vector3d::Zero(), 2.0 * Eigen::Matrix3d::Identity()), std::invalid_argument);
  EXPECT_THROW(s.setVelocity(Eigen::Vector3d::Constant(INFINITY)), std::invalid_argument);
  EXPECT_THROW(s.setMove(Eigen::Vector3d::Zero(), 0.0, 0.0), std::invalid_argument);
  // A move: velocity and acceleration are the derivatives of the position.
  s.setVelocity(Eigen::Vector3d(0.1, 0.0, 0.0));
  s.setMove(Eigen::Vector3d(0.0, 0.3, -0.1), 1.0, 2.0, Profile::Quintic);
  for (double t : {0.5, 1.3, 2.0, 2.9, 3.5}) {
    const double h = 1e-5;
    EXPECT_NEAR((s.position(t + h) - s.position(t - h)).norm() / (2 * h), s.velocity(t).norm(), 1e-6) << t;
    EXPECT_NEAR(((s.velocity(t + h) - s.velocity(t - h)) / (2 * h) - s.acceleration(t)).norm(), 0.0, 1e-5) << t;
  }
}

TEST(CollisionModel, DistancesMatchAnalyticSphereAndCapsuleCases) {
  const RobotModel& r = panda();
  const CollisionModel c(r);
  RobotData d = r.createData();
  r.update(d, ready(), Eigen::VectorXd::Zero(7));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int checked = 0;
  for (int g = 0; g < c.size(); ++g) {
    if (c.kind(g) != "sphere") continue;
    const Eigen::Vector3d center = c.placement(d, g).translation;
    const double rr = c.radius(g);
    for (int trial = 0; trial < 5; ++trial) {
      // A sphere obstacle at a random direction and gap (some penetrating).
      Eigen::Vector3d dir(U(rng), U(rng), U(rng));
      dir.normalize();
      const double ro = 0.05, gap = U(rng) > -0.6 ? 0.15 * (1.0 + U(rng)) : -0.5 * std::min(rr, ro) * std::abs(U(rng));
      Obstacle s = Obstacle::sphere("ball", ro);
      const Eigen::Vector3d p = center + (rr + ro + gap) * dir;
      s.setPose(p);
      const Proximity prox = c.distance(d, g, s, 0.0);
      EXPECT_NEAR(prox.distance, gap, 1e-6) << c.name(g);
      EXPECT_NEAR((prox.normal + dir).norm(), 0.0, 1e-6);  // from the obstacle toward the robot
      if (gap > 0) {
        EXPECT_NEAR((prox.robotPoint - (center + rr * dir)).norm(), 0.0, 1e-6);
        EXPECT_NEAR((prox.obstaclePoint - (p - ro * dir)).norm(), 0.0, 1e-6);
      }
      // A capsule obstacle, tilted and moving: distance to its axis segment.
      Obstacle cap = Obstacle::capsule("rod", 0.02, 0.4);
      const Eigen::Matrix3d R =
          Eigen::AngleAxisd(0.7, Eigen::Vector3d(U(rng), U(rng), U(rng)).normalized()).toRotationMatrix();
      const Eigen::Vector3d p0 = center + Eigen::Vector3d(U(rng), U(rng), U(rng)) * 0.4, vel(0.1, -0.2, 0.05);
      cap.setPose(p0, R);
      cap.setVelocity(vel);
      const Eigen::Vector3d move(0.05, 0.0, -0.1);
      cap.setMove(move, 0.2, 0.6, Profile::Cubic);
      const double t = 0.5;
      const Eigen::Vector3d centre = p0 + vel * t + move * shape(Profile::Cubic, 0.5);
      const Eigen::Vector3d a = centre - 0.2 * R.col(2), b = centre + 0.2 * R.col(2);
      const double expected = segmentDistance(center, a, b) - rr - 0.02;
      if (expected > 1e-3) {  // GJK answers penetration depth through EPA: compare only apart
        EXPECT_NEAR(c.distance(d, g, cap, t).distance, expected, 1e-6) << c.name(g);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 10);
}

TEST(ObstacleTask, JacobianAndDriftMatchFiniteDifferences) {
  const RobotModel& r = panda();
  auto c = std::make_shared<const CollisionModel>(r, std::vector<std::string>{"panda_link3", "panda_link4"});
  RobotData d = r.createData();
  Eigen::VectorXd q = ready(), v(7);
  v << 0.3, -0.2, 0.4, 0.25, -0.5, 0.3, 0.6;
  r.update(d, q, v);
  for (int g = 0; g < c->size(); ++g) {
    auto ball = std::make_shared<Obstacle>(Obstacle::sphere("ball", 0.05));
    ball->setPose(c->placement(d, g).translation + Eigen::Vector3d(0.1, 0.25, 0.05));
    ball->setVelocity(Eigen::Vector3d(0.0, -0.1, 0.0));
    ObstacleTask task("avoid", r, c, g, ball);
    task.compute(r, d, 0.0, Derivative::Acceleration);
    const Proximity p0 = task.proximity();
    // ḋ = J q̇ − uᵀ v_obstacle: the distance's rate along q + ε q̇, t + ε.
    const double eps = 1e-6;
    RobotData d2 = r.createData();
    r.update(d2, q + eps * v, v);
    const double d1 = c->distance(d2, g, *ball, eps).distance;
    const double rate = task.rows().J.row(0).dot(v) - p0.normal.dot(ball->velocity(0.0));
    EXPECT_NEAR((d1 - p0.distance) / eps, rate, 1e-4) << c->name(g);
    // Drift: d/dt [uᵀ ṗ] for the closest point fixed on its link, along q̈ = 0, u held.
    const int f = c->frame(g);
    const FramePose X0 = r.framePose(d, f);
    const Eigen::Vector3d rLocal = X0.rotation.transpose() * (p0.robotPoint - X0.translation);
    auto pointVelocity = [&](const RobotData& dd) {
      const Vector6d vf = r.frameVelocity(dd, f);
      const FramePose X = r.framePose(dd, f);
      return Eigen::Vector3d(vf.head<3>() + vf.tail<3>().cross(X.rotation * rLocal));
    };
    const double h = 1e-6;
    RobotData dp = r.createData(), dm = r.createData();
    r.update(dp, q + h * v, v);
    r.update(dm, q - h * v, v);
    const double fd = p0.normal.dot(pointVelocity(dp) - pointVelocity(dm)) / (2 * h);
    EXPECT_NEAR(task.rows().drift[0], fd, 1e-5 * (1.0 + std::abs(fd))) << c->name(g);
    // The bound of eq. 23 and the IK variant.
    const ObstacleSettings& s = task.settings();
    EXPECT_NEAR(task.rows().lower[0], s.kp * (s.dRef + s.buffer - p0.distance) - s.kv * rate, 1e-9);
    EXPECT_TRUE(std::isinf(task.rows().upper[0]));
    task.compute(r, d, 0.0, Derivative::Velocity);
    EXPECT_EQ(task.rows().drift[0], 0.0);
    EXPECT_NEAR(task.rows().lower[0], s.kp * (s.dRef + s.buffer - p0.distance) + p0.normal.dot(ball->velocity(0.0)),
                1e-9);
  }
}

TEST(ObstacleTask, ActivationRisesThroughTheBufferContinuously) {
  const RobotModel& r = panda();
  auto c = std::make_shared<const CollisionModel>(r, std::vector<std::string>{"panda_link0"});
  RobotData d = r.createData();
  r.update(d, ready(), Eigen::VectorXd::Zero(7));
  const int g = firstOfKind(*c, "sphere", "panda_link0");
  ASSERT_GE(g, 0);
  const Eigen::Vector3d center = c->placement(d, g).translation;
  auto ball = std::make_shared<Obstacle>(Obstacle::sphere("ball", 0.05));
  ObstacleSettings s;
  ObstacleTask smooth("smooth", r, c, g, ball, s);
  s.abrupt = true;
  ObstacleTask abrupt("abrupt", r, c, g, ball, s);
  auto betaAt = [&](ObstacleTask& t, double dist) {
    ball->setPose(center + Eigen::Vector3d::UnitX() * (c->radius(g) + 0.05 + dist));
    t.compute(r, d, 0.0, Derivative::Acceleration);
    return t.activation(r, d);
  };
  EXPECT_NEAR(betaAt(smooth, 0.25), 0.0, 1e-12);
  EXPECT_NEAR(betaAt(smooth, 0.2), 0.0, 1e-9);
  EXPECT_NEAR(betaAt(smooth, 0.15), 1.0, 1e-9);
  EXPECT_NEAR(betaAt(smooth, 0.05), 1.0, 1e-12);
  double prev = 0.0, maxStep = 0.0;
  for (double dist = 0.22; dist >= 0.13; dist -= 1e-4) {
    const double b = betaAt(smooth, dist);
    EXPECT_GE(b, prev - 1e-12);
    maxStep = std::max(maxStep, b - prev);
    prev = b;
  }
  EXPECT_LT(maxStep, 0.01);  // cubic over 5 cm: at most 1.5 * 1e-4 / 0.05
  EXPECT_EQ(betaAt(abrupt, 0.2001), 0.0);
  EXPECT_EQ(betaAt(abrupt, 0.1999), 1.0);
  EXPECT_THROW(ObstacleTask("bad", r, c, c->size(), ball), std::invalid_argument);
  ObstacleSettings neg;
  neg.buffer = 0.0;
  EXPECT_THROW(ObstacleTask("bad", r, c, g, ball, neg), std::invalid_argument);
}
