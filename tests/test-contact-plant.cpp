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
// Go2, Talos and G1 (its soles' wrenches); under the sanitizers
// (HQP_FAST_TESTS) the Go2 only: a Talos run there takes a quarter of an hour.
std::vector<Legged> plantRobots() {
  std::vector<Legged> robots{legged()[1]};  // go2
  if (!std::getenv("HQP_FAST_TESTS")) {
    robots.push_back(legged()[0]);  // talos
    robots.push_back(legged()[6]);  // g1, its soles' wrenches
  }
  return robots;
}

// Standing on the plant with every foot held (a sole as a 6-D hold), any
// point allowed the whole weight (the caps do not bind), a centre-of-mass
// task (level 1) at the centre of mass.
struct OnPlant {
  AbaPlant plant;
  Standing s;
  RobotData d;
  std::shared_ptr<CenterOfMassTask> com;
  OnPlant(const Legged& l, double dt)
      : plant(robotNamed(l.robot), robotNamed(l.robot).defaultConfiguration(),
              Eigen::VectorXd::Zero(robotNamed(l.robot).nv()), PlantSettings{dt}),
        d(robotNamed(l.robot).createData()) {
    const RobotModel& r = robotNamed(l.robot);
    for (const auto& foot : l.feet) plant.hold(foot, l.surface);
    IdSettings settings;
    settings.period = dt;
    settings.contacts = contactsOf(l);
    for (auto& c : settings.contacts) c.maxNormalForce = r.mass() * 9.81;
    s = standing(l, plant.q(), settings);
    r.update(d, plant.q(), plant.v());
    com = std::make_shared<CenterOfMassTask>("com", r);
    com->setReference(com->currentAsReference(r, d));
    com->setGains(100.0, 20.0);
    s.id->insert(com, 1, true, 0.0, 0.0);
  }
};

// Every contact force's cone margin (about the contact's normal: a
// wrench's is its frame's z), and its gap to the plant's held force (of the
// weight), worst so far.
void trackForces(const InverseDynamics& id, const Plant& plant, double weight, double& worstCone, double& worstGap) {
  const Contacts& cs = id.contacts();
  for (int i = 0; i < cs.count(); ++i) {
    const Eigen::Vector3d f = id.contactForce(cs.settings(i).name);
    const Eigen::Vector3d n = cs.normal(i);
    worstCone = std::max(worstCone, (f - f.dot(n) * n).norm() - cs.settings(i).friction * f.dot(n));
    if (plant.held(cs.settings(i).name))
      worstGap = std::max(worstGap, (plant.heldForce(cs.settings(i).name).head<3>() - f).norm() / weight);
  }
}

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
  OnPlant run(l, dt);
  Plant& plant = run.plant;
  Standing& s = run.s;
  RobotData& d = run.d;
  const std::shared_ptr<CenterOfMassTask>& com = run.com;
  const CenterOfMassReference start = com->reference();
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
    trackForces(*s.id, plant, weight, worstCone, worstGap);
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
  for (const Legged& l : plantRobots()) {
    const PlantRun with = shiftLiftAndPutDown(l, true), without = shiftLiftAndPutDown(l, false);
    std::printf(
        "%-6s on the contact plant, %d ticks: worst CoM error %.2f mm, hand error %.2f mm, cone margin %.1e N, "
        "plant/controller force gap %.1e of the weight; largest per-tick change while a contact changes: "
        "torque %.3f N m (%.3f at once), force %.3f N (%.3f at once); over the whole run: torque %.3f N m "
        "(%.3f at once), force %.3f N (%.3f at once)\n",
        l.label().c_str(), with.ticks, 1e3 * with.worstCom, 1e3 * with.worstHand, with.worstCone, with.worstGap,
        with.changeTorqueStep, without.changeTorqueStep, with.changeForceStep, without.changeForceStep, with.torqueStep,
        without.torqueStep, with.forceStep, without.forceStep);
    EXPECT_LT(with.worstCom, 0.01) << l.label();
    EXPECT_LT(with.worstHand, 0.01) << l.label();
    EXPECT_LT(with.worstCone, 1e-6) << l.label();
    EXPECT_LT(with.worstGap, 5e-3) << l.label();
    EXPECT_GE(without.changeTorqueStep, 10.0 * with.changeTorqueStep) << l.label();
    EXPECT_GE(without.changeForceStep, 10.0 * with.changeForceStep) << l.label();
  }
}

namespace {
struct RequestRun {
  double worstCone = 0.0, worstGap = 0.0, changeTorqueStep = 0.0, changeForceStep = 0.0, comOverSupport = 0.0;
  double liftedAt = -1.0, placedAt = -1.0, idleAt = -1.0;
  bool ok = true;
};

// liftContact / placeContact on the plant: the centre of mass shifts over
// the feet that stay, the foot sheds its load, its hold task gives way to a
// swing task that raises it 4 cm and lowers it again, then placeContact puts
// it back and the centre of mass returns. transition false: γ and the task
// swap at once (the shift as before).
RequestRun liftAndPlaceByRequest(const Legged& l, bool transition, double dt) {
  RequestRun out;
  const RobotModel& r = robotNamed(l.robot);
  const double weight = r.mass() * 9.81;
  OnPlant run(l, dt);
  Plant& plant = run.plant;
  Standing& s = run.s;
  RobotData& d = run.d;
  const std::shared_ptr<CenterOfMassTask>& com = run.com;
  const std::string foot = l.feet[0];
  auto swing = std::make_shared<FrameTask>("swing", r, foot, l.surface ? FrameTaskMode::Full : FrameTaskMode::Position);
  swing->setGains(400.0, 40.0);
  const FrameReference foot0 = s.feet[0]->reference();
  swing->setReference(foot0);
  ContactChange how;
  how.com = com;
  if (!transition) how.duration = how.taskDuration = 0.0;
  Eigen::VectorXd lastTau, lastF;
  Eigen::MatrixXd J(3, r.nv());
  bool placed = false;
  // A task transition overlapping the release and the task swap: the base's
  // orientation held, inserted below the centre of mass.
  auto base = std::make_shared<FrameTask>("base", r, "root_joint", FrameTaskMode::Orientation);
  base->setReference(base->currentAsReference(r, d));
  base->setGains(100.0, 20.0);
  for (double t = 0.0; t < 7.0; t += dt) {
    if (std::abs(t - 0.5) < dt / 2) s.id->liftContact(foot, *s.feet[0], swing, t, how);
    if (std::abs(t - 1.7) < dt / 2) s.id->insert(base, 2, true, t, transition ? 0.6 : 0.0);
    const ContactPhase phase = s.id->contactPhase(foot);
    if (phase == ContactPhase::Releasing && out.comOverSupport == 0.0) {  // the shift has ended: over the support?
      Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
      for (std::size_t k = 1; k < l.feet.size(); ++k)
        centroid += r.framePose(d, r.frameId(l.feet[k])).translation.head<2>() / double(l.feet.size() - 1);
      out.comOverSupport = (r.centerOfMass(d, J).position.head<2>() - centroid).norm() + 1e-12;
    }
    if (plant.held(foot) && s.id->contactActivation(foot) == 0.0 && !placed) {
      plant.release(foot);
      out.liftedAt = t;
    }
    if (out.liftedAt >= 0.0 && !placed) {  // up 4 cm over 1 s, 0.5 s there, down over 1 s
      const double u = t - out.liftedAt - 0.3;
      const double s1 = std::clamp(u, 0.0, 1.0), s2 = std::clamp(u - 1.5, 0.0, 1.0);
      const bool rising = u > 0.0 && u<1.0, falling = u> 1.5 && u < 2.5;
      FrameReference up = foot0;
      up.position.z() += 0.04 * (shape(Profile::Quintic, s1) - shape(Profile::Quintic, s2));
      up.velocity[2] = 0.04 * (rising * shapeSlope(Profile::Quintic, s1) - falling * shapeSlope(Profile::Quintic, s2));
      up.acceleration[2] =
          0.04 * (rising * shapeCurvature(Profile::Quintic, s1) - falling * shapeCurvature(Profile::Quintic, s2));
      swing->setReference(up);
      if (u >= 2.6) {  // down: the world holds it again, the controller takes it back
        plant.hold(foot, l.surface);
        s.id->placeContact(foot, *swing, s.feet[0], t, how);
        placed = true;
        out.placedAt = t;
      }
    }
    if (placed && out.idleAt < 0.0 && s.id->contactPhase(foot) == ContactPhase::Idle) out.idleAt = t;
    if (s.id->step(plant.q(), plant.v(), t) != SolveStatus::Optimal) {
      ADD_FAILURE() << l.label() << ": not optimal at t = " << t;
      out.ok = false;
      return out;
    }
    if (!plant.step(s.id->torque())) {
      ADD_FAILURE() << l.label() << ": the plant diverged at t = " << t;
      out.ok = false;
      return out;
    }
    const ContactPhase now = s.id->contactPhase(foot);
    if (lastTau.size() && (now == ContactPhase::Releasing || now == ContactPhase::Freeing ||
                           now == ContactPhase::Engaging || phase != now)) {
      out.changeTorqueStep = std::max(out.changeTorqueStep, (s.id->torque() - lastTau).cwiseAbs().maxCoeff());
      out.changeForceStep = std::max(out.changeForceStep, (s.id->contactForces() - lastF).cwiseAbs().maxCoeff());
    }
    lastTau = s.id->torque();
    lastF = s.id->contactForces();
    r.update(d, plant.q(), plant.v());
    trackForces(*s.id, plant, weight, out.worstCone, out.worstGap);
  }
  // Back where it started: the foot on, held by its task, the swing task gone.
  EXPECT_EQ(s.id->contactActivation(foot), 1.0) << l.label();
  bool holdIn = false, swingIn = false;
  for (const auto& level : s.id->order())
    for (const auto& name : level) {
      holdIn |= name == s.feet[0]->name();
      swingIn |= name == "swing";
    }
  EXPECT_TRUE(holdIn && !swingIn) << l.label();
  return out;
}
}  // namespace

// The same sequence as one request each way (InverseDynamics::liftContact,
// placeContact) on a quadruped and a humanoid, with a base-orientation task
// inserted while the load comes off and the tasks swap: every tick optimal, the
// centre of mass over the feet that stay before the load comes off, forces
// in their cones and equal to the plant's, the contact back on and held at
// the end; while the contact changes the largest per-tick torque and force
// changes are at least 10 times smaller than with γ and the task swap made
// at once, and halve when the tick halves.
TEST(Contacts, LiftAndPlaceAFootAsOneRequestOnTheContactPlant) {
  for (const Legged& l : plantRobots()) {
    const RequestRun with = liftAndPlaceByRequest(l, true, 1e-3), without = liftAndPlaceByRequest(l, false, 1e-3);
    // The 2 kHz run not under the sanitizers (HQP_FAST_TESTS): it doubles the test's time there.
    const bool halving = !std::getenv("HQP_FAST_TESTS");
    const RequestRun fine = halving ? liftAndPlaceByRequest(l, true, 5e-4) : with;
    ASSERT_TRUE(with.ok && without.ok && fine.ok) << l.label();
    std::printf(
        "%-6s lift and place by request: CoM %.2f mm from the support's centroid when the load comes off; "
        "lifted at %.3f s, placed at %.3f s, done at %.3f s; cone margin %.1e N, plant gap %.1e of the weight; "
        "largest per-tick change while the contact changes: torque %.3f N m (%.3f at 2 kHz, %.3f at once), force "
        "%.3f N (%.3f at 2 kHz, %.3f at once)\n",
        l.label().c_str(), 1e3 * with.comOverSupport, with.liftedAt, with.placedAt, with.idleAt, with.worstCone,
        with.worstGap, with.changeTorqueStep, fine.changeTorqueStep, without.changeTorqueStep, with.changeForceStep,
        fine.changeForceStep, without.changeForceStep);
    EXPECT_LT(with.comOverSupport, 0.005) << l.label();
    EXPECT_GT(with.liftedAt, 0.5) << l.label();
    EXPECT_GT(with.idleAt, with.placedAt) << l.label();
    EXPECT_LT(with.worstCone, 1e-6) << l.label();
    EXPECT_LT(with.worstGap, 5e-3) << l.label();
    EXPECT_GE(without.changeTorqueStep, 10.0 * with.changeTorqueStep) << l.label();
    EXPECT_GE(without.changeForceStep, 10.0 * with.changeForceStep) << l.label();
    if (halving) {
      EXPECT_LT(fine.changeTorqueStep, 0.7 * with.changeTorqueStep) << l.label();
    }
  }
}
