// Legged robots on the plant with their feet held (Pinocchio's contact
// dynamics): shift, lift a foot with a continuous release, put it down with
// a continuous engagement, against the same run with every change at once.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "hqp/sim/plant.hpp"
#include "hqp/tasks/center-of-mass-task.hpp"
#include "legged.hpp"

using namespace hqp;
using namespace hqp::test;

namespace {
struct PlantRun {
  double worstCom = 0.0, worstCone = 0.0, worstGap = 0.0, torqueStep = 0.0, forceStep = 0.0, worstHand = 0.0;
  double changeTorqueStep = 0.0, changeForceStep = 0.0;  // while a contact changes
  int ticks = 0;
};

// transition false: every change at once (release, engagement and the
// foot's task swaps with duration 0).
PlantRun shiftLiftAndPutDown(const Legged& l, bool transition) {
  PlantRun out;
  const double T = transition ? 1.0 : 0.0;
  const RobotModel& r = robotNamed(l.robot);
  const double dt = 1e-3, weight = r.mass() * 9.81;
  Plant plant(r, r.defaultConfiguration(), Eigen::VectorXd::Zero(r.nv()), PlantSettings{dt});
  for (const auto& foot : l.feet) plant.hold(foot, l.surface);  // a sole as a 6-D hold
  IdSettings settings;  // any point may carry the whole weight: the caps do not bind
  settings.contacts = contactsOf(l);
  for (auto& c : settings.contacts) c.maxNormalForce = weight;
  Standing s = standing(l, plant.q(), settings);
  RobotData d = r.createData();
  r.update(d, plant.q(), plant.v());
  auto com = std::make_shared<CenterOfMassTask>("com", r);
  const CenterOfMassReference start = com->currentAsReference(r, d);
  com->setReference(start);
  com->setGains(100.0, 20.0);
  s.id->insert(com, 1, true, 0.0, 0.0);
  const std::string lifted = l.feet[0];
  auto lift = std::make_shared<FrameTask>("lift", r, lifted, l.surface ? FrameTaskMode::Full : FrameTaskMode::Position);
  lift->setGains(400.0, 40.0);
  // Over the foot that stays (a biped) or between the diagonal feet that stay.
  Eigen::Vector3d over = r.framePose(d, r.frameId(l.feet[1])).translation;
  if (!l.surface) over = (over + r.framePose(d, r.frameId(l.feet[2])).translation) / 2;
  // A biped reaches 10 cm forward with its left hand while on one foot.
  std::shared_ptr<FrameTask> hand;
  FrameReference hand0;
  if (l.surface && l.robot == "talos") {
    hand = std::make_shared<FrameTask>("hand", r, "gripper_left_base_link", FrameTaskMode::Position);
    hand0 = hand->currentAsReference(r, d);
    hand->setReference(hand0);
    hand->setGains(100.0, 20.0);
    s.id->insert(hand, 2, true, 0.0, 0.0);
  }
  const FrameReference foot0 = s.feet[0]->reference();
  double& worstCom = out.worstCom;
  double& worstCone = out.worstCone;
  double& worstGap = out.worstGap;
  int& ticks = out.ticks;
  Eigen::MatrixXd J(3, r.nv());
  Eigen::VectorXd lastTau, lastF;
  for (double t = 0.0; t < 8.5; t += dt, ++ticks) {
    CenterOfMassReference target = start;  // 1-2 s: 5 cm sideways and back; from 2 s: over the tripod
    if (t > 1.0 && t < 2.0) {  // out over 1-1.5 s, back over 1.5-2 s (quintic: no jump in any derivative used)
      const bool out = t < 1.5;
      const double u = out ? 2.0 * (t - 1.0) : 2.0 * (t - 1.5), sign = out ? 1.0 : -1.0;
      target.position.y() += 0.05 * (out ? shape(Profile::Quintic, u) : 1.0 - shape(Profile::Quintic, u));
      target.velocity.y() = sign * 0.05 * 2.0 * shapeSlope(Profile::Quintic, u);
      target.acceleration.y() = sign * 0.05 * 4.0 * shapeCurvature(Profile::Quintic, u);
    }
    if (t >= 2.0) {  // there over 2-3 s, back over 7-8 s, with its velocity and acceleration
      const double s1 = std::min(1.0, t - 2.0), s2 = std::max(0.0, std::min(1.0, t - 7.0));
      const bool going = t<3.0, back = t> 7.0 && t < 8.0;
      const Eigen::Vector2d way = over.head<2>() - start.position.head<2>();
      target.position.head<2>() += (shape(Profile::Quintic, s1) - shape(Profile::Quintic, s2)) * way;
      target.velocity.head<2>() =
          (going * shapeSlope(Profile::Quintic, s1) - back * shapeSlope(Profile::Quintic, s2)) * way;
      target.acceleration.head<2>() =
          (going * shapeCurvature(Profile::Quintic, s1) - back * shapeCurvature(Profile::Quintic, s2)) * way;
    }
    com->setReference(target);
    if (std::abs(t - 3.0) < dt / 2) s.id->releaseContact(lifted, t, 0.5 * T);
    if (std::abs(t - 3.5) < dt / 2) {  // released: the plant lets go, the foot follows its own task
      plant.release(lifted);
      s.id->replace(*s.feet[0], lift, t, 0.2 * T);
    }
    if (t >= 3.5 && t < 6.5) {  // 4 cm up over 3.5-4.5 s, down again over 5.5-6.5 s
      FrameReference up = foot0;
      const double s1 = std::min(1.0, t - 3.5), s2 = std::max(0.0, t - 5.5);
      const bool rising = t<4.5, falling = t> 5.5;
      up.position.z() += 0.04 * (shape(Profile::Quintic, s1) - shape(Profile::Quintic, s2));
      up.velocity[2] = 0.04 * (rising * shapeSlope(Profile::Quintic, s1) - falling * shapeSlope(Profile::Quintic, s2));
      up.acceleration[2] =
          0.04 * (rising * shapeCurvature(Profile::Quintic, s1) - falling * shapeCurvature(Profile::Quintic, s2));
      lift->setReference(up);
    }
    if (hand && t >= 4.5 && t < 5.5) {  // on one foot: 10 cm forward over 4.5-5 s, back over 5-5.5 s
      FrameReference reach = hand0;
      const bool outward = t < 5.0;
      const double u = outward ? 2.0 * (t - 4.5) : 2.0 * (t - 5.0), sign = outward ? 1.0 : -1.0;
      reach.position.x() += 0.1 * (outward ? shape(Profile::Quintic, u) : 1.0 - shape(Profile::Quintic, u));
      reach.velocity[0] = sign * 0.1 * 2.0 * shapeSlope(Profile::Quintic, u);
      reach.acceleration[0] = sign * 0.1 * 4.0 * shapeCurvature(Profile::Quintic, u);
      hand->setReference(reach);
      out.worstHand = std::max(out.worstHand, hand->error().norm());
    }
    if (std::abs(t - 6.5) < dt / 2) {  // down: held again, the bounds open
      plant.hold(lifted, l.surface);
      s.id->replace(*lift, s.feet[0], t, 0.2 * T);
      s.id->engageContact(lifted, t, 0.5 * T);
    }
    EXPECT_EQ(s.id->step(plant.q(), plant.v(), t), SolveStatus::Optimal) << "t = " << t;
    if (!plant.step(s.id->torque())) {
      ADD_FAILURE() << "the plant diverged at t = " << t;
      return out;
    }
    if (ticks > 0) {
      const double dTau = (s.id->torque() - lastTau).cwiseAbs().maxCoeff();
      const double dF = (s.id->contactForces() - lastF).cwiseAbs().maxCoeff();
      out.torqueStep = std::max(out.torqueStep, dTau);
      out.forceStep = std::max(out.forceStep, dF);
      if ((t >= 3.0 && t < 3.8) || (t >= 6.5 && t < 7.2)) {  // the contact changes: release, engagement
        out.changeTorqueStep = std::max(out.changeTorqueStep, dTau);
        out.changeForceStep = std::max(out.changeForceStep, dF);
      }
    }
    lastTau = s.id->torque();
    lastF = s.id->contactForces();
    r.update(d, plant.q(), plant.v());
    const double comErr = (r.centerOfMass(d, J).position - target.position).norm();
    worstCom = std::max(worstCom, comErr);
    const Contacts& cs = s.id->contacts();
    for (int i = 0; i < cs.count(); ++i) {
      const Eigen::Vector3d f = s.id->contactForce(cs.settings(i).name);
      worstCone = std::max(worstCone, f.head<2>().norm() - cs.settings(i).friction * f.z());
      if (plant.held(cs.settings(i).name))
        worstGap = std::max(worstGap, (plant.heldForce(cs.settings(i).name).head<3>() - f).norm() / weight);
    }
  }
  return out;
}
}  // namespace

// A quadruped (Go2) and a humanoid (Talos) on the plant with their feet
// held (Pinocchio's contact dynamics): stand, shift the centre of mass 5 cm
// sideways and back, then over the support that stays, lift a foot with a
// continuous release, hold it 4 cm up (Talos reaches 10 cm forward with a
// hand meanwhile), put it down with a continuous engagement, shift back
// (the references move along quintics, so that only the contact changes
// step).
// Every tick: optimal, forces in their cones, the plant's contact forces
// equal to the controller's, the centre of mass on its target; while a
// contact changes, the largest per-tick torque and force changes are at
// least 10 times smaller than with every change made at once. (Talos's
// command also steps once during the centre of mass's sideways motion,
// where the posture level changes rank and the force regularisation's
// choice with it: the strict hierarchy's, eiquadprog agrees.)
TEST(Contacts, ShiftLiftAndPutDownAFootOnTheContactPlant) {
  // Under the sanitizers (HQP_FAST_TESTS) the Go2 only: a Talos run there takes a quarter of an hour.
  std::vector<Legged> robots{legged()[1]};                            // go2
  if (!std::getenv("HQP_FAST_TESTS")) robots.push_back(legged()[0]);  // talos
  for (const Legged& l : robots) {
    const PlantRun with = shiftLiftAndPutDown(l, true), without = shiftLiftAndPutDown(l, false);
    std::printf(
        "%-6s on the contact plant, %d ticks: worst CoM error %.2f mm, hand error %.2f mm, cone margin %.1e N, "
        "plant/controller force gap %.1e of the weight; largest per-tick change while a contact changes: "
        "torque %.3f N m (%.3f at once), force %.3f N (%.3f at once); over the whole run: torque %.3f N m "
        "(%.3f at once), force %.3f N (%.3f at once)\n",
        l.robot.c_str(), with.ticks, 1e3 * with.worstCom, 1e3 * with.worstHand, with.worstCone, with.worstGap,
        with.changeTorqueStep, without.changeTorqueStep, with.changeForceStep, without.changeForceStep, with.torqueStep,
        without.torqueStep, with.forceStep, without.forceStep);
    EXPECT_LT(with.worstCom, 0.01) << l.robot;
    EXPECT_LT(with.worstHand, 0.01) << l.robot;
    EXPECT_LT(with.worstCone, 1e-6) << l.robot;
    EXPECT_LT(with.worstGap, 5e-3) << l.robot;
    EXPECT_GE(without.changeTorqueStep, 10.0 * with.changeTorqueStep) << l.robot;
    EXPECT_GE(without.changeForceStep, 10.0 * with.changeForceStep) << l.robot;
  }
}
