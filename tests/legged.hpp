#pragma once
// Shared by the contact tests: the legged robots of example-robot-data with
// their feet, contacts on them, a standing controller (feet held at the
// top, a posture below) and the friction-cone check.
#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-task.hpp"

namespace hqp::test {

struct Legged {
  std::string robot;
  std::vector<std::string> feet;
  bool surface;         // sole rectangles, else point feet
  bool wrench = false;  // the soles' wrenches in their wrench cones, else four corner forces
  std::string label() const { return wrench ? robot + "/wrench" : robot; }
  // Contact points: four corners, one point, or a wrench's one force.
  double points() const { return static_cast<double>(feet.size() * (surface && !wrench ? 4 : 1)); }
  // A point's share of a bound: a wrench's normal force has four points' bounds.
  double pointsPerContact() const { return surface ? 4.0 : 1.0; }
};

inline const std::vector<Legged>& legged() {
  static const std::vector<Legged> all = {
      {"talos", {"left_sole_link", "right_sole_link"}, true},
      {"go2", {"FL_foot", "FR_foot", "RL_foot", "RR_foot"}, false},
      {"solo12", {"FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"}, false},
      {"anymal", {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"}, false},
      {"g1", {"left_ankle_roll_link", "right_ankle_roll_link"}, true},
      {"talos", {"left_sole_link", "right_sole_link"}, true, true},
      {"g1", {"left_ankle_roll_link", "right_ankle_roll_link"}, true, true},
  };
  return all;
}

inline const RobotModel& robotNamed(const std::string& name) {
  static std::map<std::string, RobotModel> cache;
  auto it = cache.find(name);
  if (it == cache.end()) it = cache.emplace(name, RobotModel::load(name)).first;
  return it->second;
}

// Each point may carry up to twice its share of the weight.
inline std::vector<ContactSettings> contactsOf(const Legged& l, double friction = 0.7) {
  std::vector<ContactSettings> cs;
  const double maxForce = 2.0 * robotNamed(l.robot).mass() * 9.81 / (l.feet.size() * l.pointsPerContact());
  for (const auto& foot : l.feet) {
    ContactSettings c;
    c.name = foot;
    c.frame = foot;
    c.surface = l.surface;
    c.wrench = l.wrench;
    c.halfLength = 0.08;
    c.halfWidth = 0.04;
    c.friction = friction;
    c.maxNormalForce = maxForce;
    cs.push_back(c);
  }
  return cs;
}

// Contact-keeping tasks (feet still) at the top, a posture below.
struct Standing {
  std::vector<std::shared_ptr<FrameTask>> feet;
  std::shared_ptr<JointTask> posture;
  std::unique_ptr<InverseDynamics> id;
};

inline Standing standing(const Legged& l, const Eigen::VectorXd& q, IdSettings settings = {}) {
  const RobotModel& r = robotNamed(l.robot);
  Standing s;
  RobotData d = r.createData();
  r.update(d, q, Eigen::VectorXd::Zero(r.nv()));
  StackLevel top;
  for (const auto& foot : l.feet) {
    auto t = std::make_shared<FrameTask>(foot, r, foot, l.surface ? FrameTaskMode::Full : FrameTaskMode::Position);
    t->setReference(t->currentAsReference(r, d));
    t->setGains(0.0, 0.0);  // J q̈ + J̇ q̇ = 0: the contact points do not accelerate
    s.feet.push_back(t);
    top.push_back(t);
  }
  s.posture = std::make_shared<JointTask>("posture", r);
  s.posture->setReference(q.tail(r.actuatedDofs()));  // these robots' actuated joints are 1-dof, in the order of q
  if (settings.contacts.empty()) settings.contacts = contactsOf(l);
  s.id = std::make_unique<InverseDynamics>(r, std::vector<StackLevel>{top, {s.posture}}, solverFactory("native"),
                                           settings);
  return s;
}

// Contact i's wrench at its frame's origin (world axes) from the force
// variables f: a wrench's own, or its points' forces and moments about the
// origin (X the frame's pose).
inline Eigen::Matrix<double, 6, 1> wrenchAtFrame(const Contacts& c, int i, const Eigen::VectorXd& f,
                                                 const FramePose& X) {
  const ContactSettings& s = c.settings(i);
  if (s.wrench) return f.segment<6>(c.offset(i));
  Eigen::Matrix<double, 6, 1> w = Eigen::Matrix<double, 6, 1>::Zero();
  for (int p = 0; p < c.pointsOf(i); ++p) {
    const Eigen::Vector3d fp = f.segment<3>(c.offset(i) + 3 * p);
    const Eigen::Vector3d local =
        s.surface ? Eigen::Vector3d((p & 1) ? -s.halfLength : s.halfLength, (p & 2) ? -s.halfWidth : s.halfWidth, 0.0)
                  : Eigen::Vector3d::Zero();
    w.head<3>() += fp;
    w.tail<3>() += (X.rotation * local).cross(fp);
  }
  return w;
}

// Every point force inside its cone (to tol) and its normal bounds; a
// wrench's force too, and its centre of pressure inside the sole.
inline void expectInCones(const InverseDynamics& id, double tol, const std::string& what) {
  const Contacts& c = id.contacts();
  for (int i = 0; i < c.count(); ++i) {
    const ContactSettings& s = c.settings(i);
    const Eigen::Matrix3d R = c.frameRotation(i);
    const Eigen::Vector3d n = c.normal(i);
    for (int p = 0; p < c.pointsOf(i); ++p) {
      const Eigen::Vector3d f = id.contactForces().segment<3>(c.offset(i) + 3 * p);
      const double fn = f.dot(n), ft = (f - fn * n).norm();
      EXPECT_GE(fn, -tol) << what << " " << s.name;
      EXPECT_LE(ft, s.friction * fn + tol) << what << " " << s.name;
      EXPECT_LE(fn, c.activation(i) * s.maxNormalForce * (s.wrench ? 4.0 : 1.0) + tol) << what;
      if (!s.wrench) continue;
      const Eigen::Vector3d tau = R.transpose() * id.contactForces().segment<3>(c.offset(i) + 3);
      EXPECT_LE(std::abs(tau.x()), s.halfWidth * fn + tol) << what << " " << s.name << ": centre of pressure";
      EXPECT_LE(std::abs(tau.y()), s.halfLength * fn + tol) << what << " " << s.name << ": centre of pressure";
    }
  }
}

}  // namespace hqp::test
