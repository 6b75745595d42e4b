// Inverse dynamics with contacts on the floating-base robots of
// example-robot-data: the contact points' Jacobians against finite
// differences, standing still (Newton: the forces carry m g, the dynamics
// and the friction cones hold), an activation that sheds a contact's load
// continuously and exactly, friction that saturates at the cone, bad
// settings refused by name; the centre of mass against finite differences;
// a release after the load shift; the torques of a tick against
// Pinocchio's contact dynamics.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <set>

#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/formulations/inverse-kinematics.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/tasks/center-of-mass-task.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-task.hpp"
#include "legged.hpp"

using namespace hqp;
using namespace hqp::test;

// Corner and point Jacobians: J_c v against the corners' motion along q ⊕ εv.
TEST(Contacts, JacobiansMatchTheMotionOfTheContactPoints) {
  std::mt19937 rng(5);
  std::normal_distribution<double> N;
  for (const Legged& l : legged()) {
    const RobotModel& r = robotNamed(l.robot);
    Contacts c(r, contactsOf(l));
    for (int trial = 0; trial < 3; ++trial) {
      Eigen::VectorXd q = r.defaultConfiguration(), v(r.nv()), dq(r.nv());
      for (int i = 0; i < r.nv(); ++i) dq[i] = 0.2 * N(rng), v[i] = N(rng);
      r.integrate(r.defaultConfiguration(), dq, q);
      const double eps = 1e-6;
      Eigen::VectorXd qp(r.nq()), qm(r.nq());
      r.integrate(q, eps * v, qp);
      r.integrate(q, -eps * v, qm);
      RobotData d = r.createData(), dp = r.createData(), dm = r.createData();
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(r.nv());
      r.update(d, q, zero);
      r.update(dp, qp, zero);
      r.update(dm, qm, zero);
      Eigen::MatrixXd Jc(c.variables(), r.nv());
      c.jacobian(r, d, Jc);
      for (int i = 0; i < c.count(); ++i)
        for (int p = 0; p < c.pointsOf(i); ++p) {
          const auto& s = c.settings(i);
          const Eigen::Vector3d local =
              s.surface && !s.wrench
                  ? Eigen::Vector3d((p & 1) ? -s.halfLength : s.halfLength, (p & 2) ? -s.halfWidth : s.halfWidth, 0.0)
                  : Eigen::Vector3d::Zero();
          const int f = r.frameId(s.frame);
          auto at = [&](const RobotData& dd) {
            const FramePose X = r.framePose(dd, f);
            return Eigen::Vector3d(X.translation + X.rotation * local);
          };
          const Eigen::Vector3d rate = (at(dp) - at(dm)) / (2 * eps);
          EXPECT_LT((Jc.middleRows(c.offset(i) + 3 * p, 3) * v - rate).norm(), 1e-5 * (1 + rate.norm()))
              << l.label() << " " << s.name << " point " << p;
        }
    }
  }
}

// Standing still at the default configuration: q̈ = 0, the contact forces
// carry the weight (Σ f = m g, from the model's mass alone), the dynamics
// M q̈ + h = Sᵀ τ + J_cᵀ f hold with the base undriven, every force lies
// in its cone, and the torques within their limits.
TEST(Contacts, StandingStillCarriesTheWeight) {
  for (const Legged& l : legged()) {
    const RobotModel& r = robotNamed(l.robot);
    const Eigen::VectorXd q = r.defaultConfiguration(), v = Eigen::VectorXd::Zero(r.nv());
    Standing s = standing(l, q);
    InverseDynamics& id = *s.id;
    ASSERT_EQ(id.step(q, v, 0.0), SolveStatus::Optimal) << l.label();
    EXPECT_LT(id.acceleration().norm(), 1e-6) << l.label();
    Eigen::Vector3d total = Eigen::Vector3d::Zero();
    for (const auto& foot : l.feet) total += id.contactForce(foot);
    const double weight = r.mass() * 9.81;
    EXPECT_NEAR(total.z(), weight, 1e-3 * weight) << l.label();
    EXPECT_LT(total.head<2>().norm(), 1e-3 * weight) << l.label();
    RobotData d = r.createData();
    r.update(d, q, v);
    Contacts c(r, contactsOf(l));
    Eigen::MatrixXd Jc(c.variables(), r.nv());
    c.jacobian(r, d, Jc);
    const Eigen::VectorXd residual = d.M * id.acceleration() + d.h - id.torque() - Jc.transpose() * id.contactForces();
    EXPECT_LT(residual.norm(), 1e-6 * (1.0 + d.h.norm())) << l.label();
    EXPECT_EQ(id.torque().head<6>(), Vector6d::Zero()) << l.label();
    for (int i = 6; i < r.nv(); ++i) EXPECT_LE(std::abs(id.torque()[i]), r.effortLimit()[i] + 1e-6) << l.label();
    expectInCones(id, 1e-6, l.robot);
    std::printf("%-7s standing: weight %7.1f N, carried %7.1f N, |qdd| %.1e\n", l.label().c_str(), weight, total.z(),
                id.acceleration().norm());
  }
}

// Feet that cannot carry the robot (normal forces capped at a tenth of the
// weight) and accelerations bounded: the hard level cannot hold, and its
// conflict names the base's vertical force, the feet's normal forces and the
// acceleration limits, with a certificate.
TEST(Contacts, AHardLevelThatCannotCarryTheRobotNamesItsRows) {
  for (const Legged& l : legged()) {
    const RobotModel& r = robotNamed(l.robot);
    const Eigen::VectorXd q = r.defaultConfiguration(), v = Eigen::VectorXd::Zero(r.nv());
    IdSettings settings;
    settings.contacts = contactsOf(l);
    const double points = l.feet.size() * l.pointsPerContact();
    for (ContactSettings& c : settings.contacts) c.maxNormalForce = 0.1 * r.mass() * 9.81 / points;
    settings.accelerationLimit = Eigen::VectorXd::Constant(r.nv(), 0.5);
    Standing s = standing(l, q, settings);
    ASSERT_EQ(s.id->step(q, v, 0.0), SolveStatus::HardInfeasible) << l.label();
    const HardConflict c = s.id->hardConflict();
    EXPECT_TRUE(c.certified) << l.label() << ": stationarity " << c.stationarity;
    std::set<std::string> names;
    for (const ConflictRow& row : c.rows) names.insert(row.name);
    EXPECT_TRUE(names.count("base_dynamics.force_z")) << l.label();
    for (const std::string& foot : l.feet) {
      const std::string normal = "contact." + foot + (l.surface && !l.wrench ? ".corner0" : "") + ".normal_force";
      EXPECT_TRUE(names.count(normal)) << l.label() << ": " << normal;
    }
    bool acceleration = false;
    for (const std::string& n : names) acceleration |= n.rfind("acceleration_limit.", 0) == 0;
    EXPECT_TRUE(acceleration) << l.label();
    const Level& hard = s.id->problem().levels[0];
    ASSERT_EQ(static_cast<int>(hard.rowNames.size()), hard.rows());
    EXPECT_EQ(hard.rowNames[6], "torque_limit." + r.joints()[1].name) << l.label();
    std::printf("%-7s cannot stand on weak feet: %zu rows conflict, first %s\n", l.label().c_str(), c.rows.size(),
                c.rows.front().name.c_str());
  }
}

// liftContact / placeContact refuse what is not valid, naming it, and change
// nothing then; a request while a change of the same contact runs waits.
TEST(Contacts, ContactChangeRequestsRefuseBadInputByNameAndQueue) {
  const Legged& l = legged()[1];  // go2
  const RobotModel& r = robotNamed(l.robot);
  const Eigen::VectorXd q = r.defaultConfiguration(), v = Eigen::VectorXd::Zero(r.nv());
  Standing s = standing(l, q);
  InverseDynamics& id = *s.id;
  auto com = std::make_shared<CenterOfMassTask>("com", r);
  RobotData d = r.createData();
  r.update(d, q, v);
  com->setReference(com->currentAsReference(r, d));
  auto swing = std::make_shared<FrameTask>("swing", r, l.feet[0], FrameTaskMode::Position);
  ContactChange how;
  how.com = com;
  const auto refused = [&](const std::function<void()>& request, const std::string& what) {
    try {
      request();
      ADD_FAILURE() << "accepted; expected a refusal naming: " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
    EXPECT_EQ(id.contactPhase(l.feet[0]), ContactPhase::Idle);
    EXPECT_EQ(id.contactActivation(l.feet[0]), 1.0);
  };
  refused([&] { id.liftContact("tail", *s.feet[0], swing, 0.0, how); }, "no contact named 'tail'");
  refused([&] { id.liftContact(l.feet[0], *s.feet[0], swing, 0.0, how); }, "is not in the stack");  // com not in yet
  id.insert(com, 1, true, 0.0, 0.0);
  refused([&] { id.liftContact(l.feet[0], *s.feet[0], swing, 0.0, how); }, "needs a step()");
  ASSERT_EQ(id.step(q, v, 0.0), SolveStatus::Optimal);
  refused([&] { id.liftContact(l.feet[0], *swing, s.feet[0], 0.0, how); }, "task 'swing' is not in the stack");
  refused([&] { id.liftContact(l.feet[0], *s.feet[0], nullptr, 0.0, how); }, "no free task");
  refused([&] { id.liftContact(l.feet[0], *s.feet[0], s.feet[0], 0.0, how); }, "the same task");
  refused([&] { id.placeContact(l.feet[0], *s.feet[0], swing, 0.0, how); }, "the contact is on");
  for (double bad : {-1.0, std::nan("")}) {
    ContactChange wrong = how;
    wrong.taskDuration = bad;
    refused([&] { id.liftContact(l.feet[0], *s.feet[0], swing, 0.0, wrong); }, "taskDuration must be finite");
  }
  // Requests while a change runs wait in order: a lift (no longer valid at
  // its turn: dropped, with the reason), then a placement, which starts when
  // the lift has ended and puts the foot back.
  id.liftContact(l.feet[0], *s.feet[0], swing, 0.0, how);
  EXPECT_EQ(id.contactPhase(l.feet[0]), ContactPhase::Shifting);
  id.liftContact(l.feet[0], *s.feet[0], swing, 0.0, how);
  id.placeContact(l.feet[0], *swing, s.feet[0], 0.5, how);
  EXPECT_EQ(id.queuedContactChanges(l.feet[0]), 2);
  bool placing = false;
  for (int k = 1; k < 5000 && !(placing && id.contactPhase(l.feet[0]) == ContactPhase::Idle); ++k) {
    ASSERT_EQ(id.step(q, v, k * 1e-3), SolveStatus::Optimal) << k;
    placing |= id.contactPhase(l.feet[0]) == ContactPhase::Engaging;
  }
  EXPECT_TRUE(placing);
  EXPECT_EQ(id.queuedContactChanges(l.feet[0]), 0);
  ASSERT_EQ(id.droppedContactChanges().size(), 1u);
  EXPECT_NE(id.droppedContactChanges()[0].find("the contact is off"), std::string::npos)
      << id.droppedContactChanges()[0];
  EXPECT_EQ(id.contactActivation(l.feet[0]), 1.0);
  id.setContactActivation(l.feet[1], 0.0);
  try {
    id.liftContact(l.feet[1], *s.feet[1], swing, 0.0, ContactChange{});
    ADD_FAILURE() << "a lift of a contact that is off was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("is off"), std::string::npos) << e.what();
  }
}

// A contact's activation γ scales its force bounds: as γ goes 1 → 0 its
// force goes to 0 at γ = 0 (to rounding), continuously (the largest per-step
// change halves with the step) while the other contacts can hold the robot
// still; where they cannot (a biped's CoM between its feet: the load was not
// shifted first) the strict hierarchy's optimum itself jumps (every solver
// agrees), and no claim is made. With every contact off the robot falls.
TEST(Contacts, ActivationShedsTheLoadContinuouslyAndExactly) {
  for (const Legged& l : legged()) {
    const RobotModel& r = robotNamed(l.robot);
    const Eigen::VectorXd q = r.defaultConfiguration(), v = Eigen::VectorXd::Zero(r.nv());
    const double weight = r.mass() * 9.81;
    int still = 0;
    auto sweep = [&](int steps, Eigen::Vector3d& last) {
      Standing s = standing(l, q);
      double worst = 0.0;
      Eigen::Vector3d prev = Eigen::Vector3d::Zero();
      bool prevStill = false;
      still = 0;
      for (int k = 0; k <= steps; ++k) {
        s.id->contacts().setActivation(0, 1.0 - static_cast<double>(k) / steps);
        EXPECT_EQ(s.id->step(q, v, 0.0), SolveStatus::Optimal) << l.label() << " step " << k;
        const Eigen::Vector3d f = s.id->contactForce(l.feet[0]);
        const bool isStill = s.id->acceleration().norm() < 1e-6;
        if (k > 0 && isStill && prevStill) worst = std::max(worst, (f - prev).norm());
        still += isStill;
        prev = f;
        prevStill = isStill;
        expectInCones(*s.id, 1e-6, l.robot);
      }
      last = prev;
      return worst;
    };
    Eigen::Vector3d end1, end2;
    const double coarse = sweep(50, end1), fine = sweep(100, end2);
    EXPECT_LT(end1.norm(), 1e-9 * weight) << l.label() << ": the force at γ = 0";
    EXPECT_GT(still, 40) << l.label() << ": the robot stands still for most of the sweep";
    EXPECT_LE(fine, 0.6 * coarse + 1e-6) << l.label() << ": largest force step " << coarse << " N at 1/50, " << fine
                                         << " N at 1/100";
    std::printf("%-7s shedding a contact: still in %d of 101 steps, largest step %.2f N (1/50) %.2f N (1/100)\n",
                l.label().c_str(), still, coarse, fine);
    // Every contact off: no force, the base falls freely.
    Standing s = standing(l, q);
    for (int i = 0; i < s.id->contacts().count(); ++i) s.id->contacts().setActivation(i, 0.0);
    ASSERT_EQ(s.id->step(q, v, 0.0), SolveStatus::Optimal) << l.label();
    EXPECT_LT(s.id->contactForces().norm(), 1e-9 * weight) << l.label();
    RobotData d = r.createData();
    r.update(d, q, v);
    EXPECT_LT((d.M * s.id->acceleration() + d.h).head<6>().norm(), 1e-6 * (1.0 + d.h.norm())) << l.label();
  }
}

// The base rows solved for forces (IdSettings::eliminateForces, from the
// second step) or kept as equalities: the same motion, torques and forces
// on every robot and contact model, random states, any number of contacts
// on (a quadruped on one to four feet: ρ = 3, 5, 6); the base dynamics hold
// to rounding and the forces stay in their cones.
TEST(Contacts, EliminatingForcesGivesTheSameControl) {
  std::mt19937 rng(20261225);
  int compared = 0;
  double worst = 0.0;
  for (int trial = 0; trial < 10; ++trial) {
    const Legged& l = legged()[rng() % legged().size()];
    const RobotModel& r = robotNamed(l.robot);
    const Eigen::VectorXd q0 = r.defaultConfiguration();
    IdSettings on, off;
    off.eliminateForces = false;
    Standing a = standing(l, q0, on), b = standing(l, q0, off);
    const int feet = static_cast<int>(l.feet.size());
    const int keep = l.surface ? feet : 1 + static_cast<int>(rng() % feet);  // contacts left on
    for (int i = keep; i < feet; ++i) {
      a.id->contacts().setActivation(i, 0.0);
      b.id->contacts().setActivation(i, 0.0);
    }
    std::normal_distribution<double> noise(0.0, 1.0);
    for (int k = 0; k < 4; ++k) {
      Eigen::VectorXd dq(r.nv()), v(r.nv()), q(r.nq());
      for (int i = 0; i < r.nv(); ++i) {
        dq[i] = 0.02 * noise(rng);
        v[i] = 0.1 * noise(rng);
      }
      r.integrate(q0, dq, q);
      const SolveStatus sa = a.id->step(q, v, 1e-3 * k), sb = b.id->step(q, v, 1e-3 * k);
      ASSERT_EQ(sa, SolveStatus::Optimal) << l.label() << " step " << k;
      ASSERT_EQ(sb, SolveStatus::Optimal) << l.label() << " step " << k;
      const double scale = 1.0 + b.id->torque().norm() + b.id->contactForces().norm();
      const double gap =
          ((a.id->acceleration() - b.id->acceleration()).norm() + (a.id->torque() - b.id->torque()).norm() +
           (a.id->contactForces() - b.id->contactForces()).norm()) /
          scale;
      worst = std::max(worst, gap);
      EXPECT_LT(gap, 1e-6) << l.label() << " with " << keep << " contacts on, step " << k;
      RobotData d = r.createData();
      r.update(d, q, v);
      Eigen::MatrixXd Jc(a.id->contacts().variables(), r.nv());
      a.id->contacts().jacobian(r, d, Jc);
      const Eigen::VectorXd residual =
          d.M * a.id->acceleration() + d.h - a.id->torque() - Jc.transpose() * a.id->contactForces();
      EXPECT_LT(residual.norm(), 1e-8 * (1.0 + d.h.norm())) << l.label() << " step " << k;
      expectInCones(*a.id, 1e-6, l.robot);
      ++compared;
    }
  }
  std::printf("forces eliminated or not: %d steps compared, worst gap %.1e\n", compared, worst);
}

// A base pushed sideways harder than friction allows: the tangential forces
// stop at the cone, the demand is met only as far as friction lets it.
TEST(Contacts, FrictionSaturatesAtTheCone) {
  for (const Legged& l : legged()) {
    const RobotModel& r = robotNamed(l.robot);
    const Eigen::VectorXd q = r.defaultConfiguration(), v = Eigen::VectorXd::Zero(r.nv());
    RobotData d = r.createData();
    r.update(d, q, v);
    for (double mu : {0.05, 0.3}) {
      IdSettings settings;
      settings.contacts = contactsOf(l, mu);
      Standing s = standing(l, q, settings);
      // Above the feet: the base accelerating sideways at 10 m/s².
      auto push = std::make_shared<FrameTask>("push", r, r.frameName(2), FrameTaskMode::Position);
      FrameReference ref = push->currentAsReference(r, d);
      ref.acceleration.head<3>() << 10.0, 0.0, 0.0;
      push->setReference(ref);
      push->setGains(0.0, 0.0);
      s.id->insert(push, 1, true, 0.0, 0.0);
      ASSERT_EQ(s.id->step(q, v, 0.0), SolveStatus::Optimal) << l.label();
      expectInCones(*s.id, 1e-6, l.robot);
      Eigen::Vector3d total = Eigen::Vector3d::Zero();
      for (const auto& foot : l.feet) total += s.id->contactForce(foot);
      EXPECT_LE(std::abs(total.x()), mu * total.z() + 1e-6) << l.label();
      if (mu == 0.05) {
        EXPECT_GT(std::abs(total.x()), 0.5 * mu * std::cos(M_PI / 4) * total.z()) << l.label();
      }
    }
  }
}

TEST(Contacts, BadSettingsAreRefusedByName) {
  const RobotModel& r = robotNamed("go2");
  auto expectMessage = [&](ContactSettings c, const std::string& part) {
    try {
      Contacts(r, {c});
      FAIL() << "accepted; expected a message with " << part;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  ContactSettings ok;
  ok.name = "foot";
  ok.frame = "FL_foot";
  ContactSettings c = ok;
  c.frame = "FL_paw";
  expectMessage(c, "unknown frame 'FL_paw'");
  c = ok;
  c.friction = 0.0;
  expectMessage(c, "friction");
  c = ok;
  c.facets = 2;
  expectMessage(c, "3 facets");
  c = ok;
  c.normal.setZero();
  expectMessage(c, "normal");
  c = ok;
  c.minNormalForce = -1.0;
  expectMessage(c, "minNormalForce");
  c = ok;
  c.maxNormalForce = std::nan("");
  expectMessage(c, "maxNormalForce");
  EXPECT_THROW(Contacts(r, {ok, ok}), std::invalid_argument);
  Contacts fine(r, {ok});
  EXPECT_THROW(fine.setActivation(0, 1.5), std::invalid_argument);
  EXPECT_THROW(fine.setActivation(0, std::nan("")), std::invalid_argument);
}

// The centre of mass: position rate and drift against finite differences
// along q ⊕ εv, on random states of every legged robot.
TEST(CenterOfMass, JacobianAndDriftMatchFiniteDifferences) {
  std::mt19937 rng(8);
  std::normal_distribution<double> N;
  for (const Legged& l : legged()) {
    const RobotModel& r = robotNamed(l.robot);
    Eigen::VectorXd dq(r.nv()), v(r.nv()), q(r.nq()), qp(r.nq()), qm(r.nq());
    for (int i = 0; i < r.nv(); ++i) dq[i] = 0.3 * N(rng), v[i] = N(rng);
    r.integrate(r.defaultConfiguration(), dq, q);
    const double eps = 1e-6;
    r.integrate(q, eps * v, qp);
    r.integrate(q, -eps * v, qm);
    RobotData d = r.createData(), dp = r.createData(), dm = r.createData();
    r.update(d, q, v);
    r.update(dp, qp, v);
    r.update(dm, qm, v);
    Eigen::MatrixXd J(3, r.nv()), Jp(3, r.nv()), Jm(3, r.nv());
    const RobotModel::CenterOfMass c = r.centerOfMass(d, J);
    const RobotModel::CenterOfMass cp = r.centerOfMass(dp, Jp), cm = r.centerOfMass(dm, Jm);
    const Eigen::Vector3d rate = (cp.position - cm.position) / (2 * eps);
    EXPECT_LT((J * v - rate).norm(), 1e-5 * (1 + rate.norm())) << l.label();
    EXPECT_LT((c.velocity - J * v).norm(), 1e-9 * (1 + rate.norm())) << l.label();
    const Eigen::Vector3d drift = (Jp - Jm) * v / (2 * eps);
    EXPECT_LT((c.drift - drift).norm(), 1e-4 * (1 + drift.norm())) << l.label();
  }
}

namespace {
// The default configuration moved by IK (feet held, posture below) until
// the centre of mass is over the contact that stays (its xy there).
Eigen::VectorXd shiftedOver(const Legged& l, const std::vector<std::string>& staying) {
  const RobotModel& r = robotNamed(l.robot);
  Eigen::VectorXd q = r.defaultConfiguration(), next(r.nq());
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(r.nv());
  RobotData d = r.createData();
  r.update(d, q, zero);
  StackLevel feet;
  for (const auto& foot : l.feet) {
    auto t = std::make_shared<FrameTask>(foot, r, foot, l.surface ? FrameTaskMode::Full : FrameTaskMode::Position);
    t->setReference(t->currentAsReference(r, d));
    t->setGains(10.0, 0.0);
    feet.push_back(t);
  }
  auto com = std::make_shared<CenterOfMassTask>("com", r);
  CenterOfMassReference target = com->currentAsReference(r, d);
  Eigen::Vector2d over = Eigen::Vector2d::Zero();
  for (const auto& foot : staying) over += r.framePose(d, r.frameId(foot)).translation.head<2>();
  target.position.head<2>() = over / staying.size();
  com->setReference(target);
  com->setGains(10.0, 0.0);
  InverseKinematics ik(r, {feet, {com}, {std::make_shared<JointTask>("posture", r)}});
  for (int k = 0; k < 400; ++k) {
    ik.step(q, zero, 0.0);
    r.integrate(q, 0.01 * ik.velocity(), next);
    q = next;
  }
  r.update(d, q, zero);
  Eigen::MatrixXd J(3, r.nv());
  EXPECT_LT((r.centerOfMass(d, J).position - target.position).head<2>().norm(), 5e-3) << l.label();
  return q;
}
}  // namespace

// The load shifted first (the centre of mass over the contacts that stay),
// a contact's release is continuous all the way: the robot stays still for
// every γ, the released force ends at 0 and its largest per-step change
// halves with the step.
TEST(Contacts, ReleaseAfterTheLoadShiftIsContinuousAllTheWay) {
  for (const Legged& l : legged()) {
    const RobotModel& r = robotNamed(l.robot);
    // A biped over its other foot; a quadruped over the middle of the
    // diagonal that stays (inside the triangle of the three feet left).
    const std::vector<std::string> over =
        l.surface ? std::vector<std::string>{l.feet[1]} : std::vector<std::string>{l.feet[1], l.feet[2]};
    const Eigen::VectorXd q = shiftedOver(l, over);
    const Eigen::VectorXd v = Eigen::VectorXd::Zero(r.nv());
    const double weight = r.mass() * 9.81;
    IdSettings settings;  // any point may carry the whole weight: the staying support is not capped
    settings.contacts = contactsOf(l);
    for (auto& c : settings.contacts) c.maxNormalForce = weight;
    auto sweep = [&](int steps, int& still) {
      Standing s = standing(l, q, settings);
      double worst = 0.0, t = 0.0;
      const double dt = 1.0 / steps;
      EXPECT_EQ(s.id->step(q, v, -dt), SolveStatus::Optimal) << l.label();  // the load before the release
      const double before = s.id->contactForce(l.feet[0]).z();
      EXPECT_GT(before, 0.02 * weight) << l.label() << ": the released contact carried a load";
      s.id->releaseContact(l.feet[0], 0.0, 1.0, Profile::Linear);
      Eigen::Vector3d prev;
      still = 0;
      for (int k = 0; k <= steps; ++k, t += dt) {
        EXPECT_EQ(s.id->step(q, v, k * dt), SolveStatus::Optimal) << l.label();
        const Eigen::Vector3d f = s.id->contactForce(l.feet[0]);
        if (k > 0) worst = std::max(worst, (f - prev).norm());
        prev = f;
        still += s.id->acceleration().norm() < 1e-6;
      }
      EXPECT_LT(prev.norm(), 1e-9 * weight) << l.label();
      EXPECT_FALSE(s.id->contactChanging(l.feet[0])) << l.label();
      return worst;
    };
    int still1 = 0, still2 = 0;
    const double coarse = sweep(50, still1), fine = sweep(100, still2);
    EXPECT_EQ(still1, 51) << l.label();
    EXPECT_EQ(still2, 101) << l.label();
    EXPECT_LE(fine, 0.6 * coarse + 1e-6 * weight)
        << l.label() << ": " << coarse << " N at 1/50, " << fine << " N at 1/100";
    std::printf("%-7s release after the load shift: largest force step %.2f N (1/50) %.2f N (1/100)\n",
                l.label().c_str(), coarse, fine);
    EXPECT_GT(coarse, 0.0) << l.label();
  }
}

// An independent model: the torques of a tick, applied through Pinocchio's
// contact dynamics with the same contacts held rigid (a 6-D constraint per
// sole, 3-D per point foot), give back the tick's q̈ and its contact
// wrenches. Random velocities, the centre of mass pushed sideways.
TEST(Contacts, TorquesReproduceTheMotionThroughPinocchiosContactDynamics) {
  std::mt19937 rng(31);
  std::normal_distribution<double> N(0.0, 0.2);
  for (const Legged& l : legged()) {
    const RobotModel& r = robotNamed(l.robot);
    const Eigen::VectorXd q = r.defaultConfiguration();
    Eigen::VectorXd v(r.nv());
    for (int i = 0; i < r.nv(); ++i) v[i] = N(rng);
    Standing s = standing(l, q);
    RobotData d = r.createData();
    r.update(d, q, v);
    auto com = std::make_shared<CenterOfMassTask>("com", r);
    CenterOfMassReference target = com->currentAsReference(r, d);
    target.position.y() += 0.05;
    com->setReference(target);
    s.id->insert(com, 1, true, 0.0, 0.0);
    ASSERT_EQ(s.id->step(q, v, 0.0), SolveStatus::Optimal) << l.label();
    ASSERT_LT(s.id->solution().levels[2].residual, 1e-6) << l.label() << ": the contacts are held";
    const int rows = l.surface ? 6 : 3, m = rows * static_cast<int>(l.feet.size());
    Eigen::MatrixXd J(m, r.nv()), J6(6, r.nv());
    Eigen::VectorXd gamma(m), a(r.nv()), lambda(m);
    for (std::size_t c = 0; c < l.feet.size(); ++c) {
      const int f = r.frameId(l.feet[c]);
      r.frameJacobian(d, f, J6);
      J.middleRows(rows * c, rows) = J6.topRows(rows);
      gamma.segment(rows * c, rows) = r.frameDrift(d, f).head(rows);
    }
    r.constrainedDynamics(d, q, v, s.id->torque(), J, gamma, a, lambda);
    EXPECT_LT((a - s.id->acceleration()).norm(), 1e-6 * (1.0 + a.norm())) << l.label();
    const Contacts& cs = s.id->contacts();
    for (std::size_t c = 0; c < l.feet.size(); ++c) {
      const int i = cs.find(l.feet[c]);
      const Vector6d wrench = wrenchAtFrame(cs, i, s.id->contactForces(), r.framePose(d, r.frameId(l.feet[c])));
      const double weight = r.mass() * 9.81;
      EXPECT_LT((lambda.segment(rows * c, rows) - wrench.head(rows)).norm(), 1e-6 * weight)
          << l.label() << " " << l.feet[c] << ": Pinocchio " << lambda.segment(rows * c, rows).transpose() << ", ours "
          << wrench.head(rows).transpose();
    }
  }
}

// A sole's wrench cone is the set of wrenches its four corners' pyramids can
// carry. Random soles, friction and orientations; wrenches from random corner
// forces inside their pyramids satisfy every row, and random wrenches satisfy
// the rows exactly when a decomposition into such corner forces exists
// (decided by qpOASES's cascade: the corner pyramids hard, the wrench
// below; wrenches within 1e-6 of a face left out).
TEST(Contacts, AWrenchConeIsWhatTheFourCornersCarry) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const RobotModel& r = robotNamed("talos");
  auto solver = makeSolver("qpoases");
  int inside = 0, outside = 0;
  for (int trial = 0; trial < 20; ++trial) {
    ContactSettings s;
    s.name = s.frame = "left_sole_link";
    s.surface = s.wrench = true;
    s.halfLength = 0.05 + 0.1 * (1.0 + U(rng));
    s.halfWidth = 0.03 + 0.05 * (1.0 + U(rng));
    s.friction = 0.3 + 0.3 * (1.0 + U(rng));
    s.maxNormalForce = 1e3;
    Contacts c(r, {s});
    Eigen::VectorXd q = r.defaultConfiguration(), dq(r.nv());
    for (int i = 0; i < r.nv(); ++i) dq[i] = 0.5 * U(rng);
    r.integrate(r.defaultConfiguration(), dq, q);
    RobotData d = r.createData();
    r.update(d, q, Eigen::VectorXd::Zero(r.nv()));
    Eigen::MatrixXd J(6, r.nv());
    c.jacobian(r, d, J);
    const Eigen::Matrix3d R = c.frameRotation(0);
    Level cone("cone", c.coneRows(), 6);
    c.fillCones(cone, 0, 0);
    const double mu = s.friction * std::cos(M_PI / 4.0), X = s.halfLength, Y = s.halfWidth;
    // Corner k at (±X, ±Y, 0) in the frame; the wrench at the frame's origin in world axes.
    Eigen::Matrix<double, 6, 12> carry = Eigen::Matrix<double, 6, 12>::Zero();
    Hierarchy h(12);
    Level& pyramids = h.addLevel("pyramids", 20, true);
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d corner((k & 1) ? -X : X, (k & 2) ? -Y : Y, 0.0);
      Eigen::Matrix3d cross;
      cross << 0, -corner.z(), corner.y(), corner.z(), 0, -corner.x(), -corner.y(), corner.x(), 0;
      carry.block<3, 3>(0, 3 * k) = R;
      carry.block<3, 3>(3, 3 * k) = R * cross;
      const Eigen::RowVector3d rows[5] = {{0, 0, 1}, {1, 0, -mu}, {-1, 0, -mu}, {0, 1, -mu}, {0, -1, -mu}};
      for (int j = 0; j < 5; ++j) {
        pyramids.A.block<1, 3>(5 * k + j, 3 * k) = rows[j];
        pyramids.lower[5 * k + j] = j == 0 ? 0.0 : -kInf;
        pyramids.upper[5 * k + j] = j == 0 ? s.maxNormalForce : 0.0;
      }
    }
    Level& target = h.addLevel("wrench", 6);
    target.A = carry;
    for (int sample = 0; sample < 50; ++sample) {
      // Corner forces inside their pyramids: a wrench inside.
      Eigen::VectorXd fc(12);
      for (int k = 0; k < 4; ++k) {
        const double fz = 100.0 * (1.0 + U(rng));
        fc.segment<3>(3 * k) << mu * fz * U(rng), mu * fz * U(rng), fz;
      }
      Eigen::VectorXd w = carry * fc;
      Eigen::VectorXd rows = cone.A * w;
      for (int i = 0; i < cone.rows(); ++i) {
        EXPECT_GE(rows[i], cone.lower[i] - 1e-9 * (1.0 + w.norm())) << "trial " << trial << " row " << i;
        EXPECT_LE(rows[i], cone.upper[i] + 1e-9 * (1.0 + w.norm())) << "trial " << trial << " row " << i;
      }
      // A random wrench (frame axes), inside or not.
      const double fz = 200.0 * (1.0 + U(rng));
      Eigen::Matrix<double, 6, 1> local;
      local << 1.2 * mu * fz * U(rng), 1.2 * mu * fz * U(rng), fz, 1.2 * Y * fz * U(rng), 1.2 * X * fz * U(rng),
          0.8 * mu * (X + Y) * fz * U(rng);
      w.head<3>() = R * local.head<3>();
      w.tail<3>() = R * local.tail<3>();
      rows = cone.A * w;
      double margin = kInf;  // the smallest slack of a row (negative: outside)
      for (int i = 0; i < cone.rows(); ++i)
        margin = std::min({margin, rows[i] - cone.lower[i], cone.upper[i] - rows[i]});
      if (std::abs(margin) < 1e-6 * fz) continue;
      target.lower = w;
      target.upper = w;
      HierarchySolution sol;
      ASSERT_EQ(solver->solve(h, sol), SolveStatus::Optimal);
      const bool carried = sol.levels[1].residual < 1e-7 * fz;
      EXPECT_EQ(carried, margin > 0.0) << "trial " << trial << " sample " << sample << ": margin " << margin
                                       << ", the corners leave " << sol.levels[1].residual;
      (margin > 0.0 ? inside : outside)++;
    }
  }
  std::printf("wrench cone against the corners: %d wrenches inside, %d outside, every one decided alike\n", inside,
              outside);
  EXPECT_GT(inside, 50);
  EXPECT_GT(outside, 50);
}

// The two models of a sole (four corner forces, or the wrench in its cone)
// give the same tick where no cone row binds (checked): the same
// accelerations, torques and wrenches at the soles (their regularisations
// agree by construction). Small random velocities.
TEST(Contacts, CornersAndWrenchGiveTheSameTick) {
  std::mt19937 rng(43);
  std::normal_distribution<double> N(0.0, 0.02);
  for (const Legged& l : legged()) {
    if (!l.wrench) continue;
    Legged corners = l;
    corners.wrench = false;
    const RobotModel& r = robotNamed(l.robot);
    const Eigen::VectorXd q = r.defaultConfiguration();
    Eigen::VectorXd v(r.nv());
    for (int i = 0; i < r.nv(); ++i) v[i] = N(rng);
    IdSettings plain;
    plain.torqueLimits = false;  // no bound but the cones
    plain.contacts = contactsOf(corners);
    IdSettings withWrench = plain;
    withWrench.contacts = contactsOf(l);
    Standing a = standing(corners, q, plain), b = standing(l, q, withWrench);
    ASSERT_EQ(a.id->step(q, v, 0.0), SolveStatus::Optimal) << l.label();
    ASSERT_EQ(b.id->step(q, v, 0.0), SolveStatus::Optimal) << l.label();
    const Level& hard = a.id->problem().levels[0];
    const Eigen::VectorXd rows = hard.A * a.id->solution().x;
    for (int i = hard.rows() - a.id->contacts().coneRows(); i < hard.rows(); ++i)
      ASSERT_GT(std::min(rows[i] - hard.lower[i], hard.upper[i] - rows[i]), 1e-3) << l.label() << ": a cone row binds";
    const double weight = r.mass() * 9.81;
    EXPECT_LT((a.id->acceleration() - b.id->acceleration()).norm(), 1e-6 * (1.0 + a.id->acceleration().norm()))
        << l.label();
    EXPECT_LT((a.id->torque() - b.id->torque()).norm(), 1e-6 * weight) << l.label();
    const Contacts &ca = a.id->contacts(), &cb = b.id->contacts();
    RobotData d = r.createData();
    r.update(d, q, v);
    for (const std::string& foot : l.feet) {
      const int i = ca.find(foot), j = cb.find(foot);
      const FramePose X = r.framePose(d, r.frameId(foot));
      const Eigen::Matrix<double, 6, 1> wa = wrenchAtFrame(ca, i, a.id->contactForces(), X),
                                        wb = wrenchAtFrame(cb, j, b.id->contactForces(), X);
      EXPECT_LT((wa - wb).norm(), 1e-6 * weight)
          << l.label() << " " << foot << ": corners " << wa.transpose() << ", wrench " << wb.transpose();
    }
  }
}
