// The only translation unit that includes Pinocchio's algorithms.
#include "hqp/robot/robot-model.hpp"

#include "pinocchio-impl.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/contact-dynamics.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/parsers/srdf.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

namespace hqp {

RobotData::RobotData(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RobotData::RobotData(RobotData&&) noexcept = default;
RobotData& RobotData::operator=(RobotData&&) noexcept = default;
RobotData::~RobotData() = default;

RobotModel::RobotModel(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

RobotModel RobotModel::fromUrdf(const std::string& path, const std::vector<std::string>& lockedJoints,
                                const std::string& name) {
  return fromUrdf(path, UrdfOptions{lockedJoints, name});
}

RobotModel RobotModel::fromUrdf(const std::string& path, const std::vector<std::string>& lockedJoints,
                                const std::string& name, const std::string& collisionUrdf) {
  return fromUrdf(path, UrdfOptions{lockedJoints, name, collisionUrdf});
}

namespace {
// Neutral, with a floating base raised so that the lowest frame is at z = 0.
Eigen::VectorXd standingNeutral(const pin::Model& m, bool floating) {
  Eigen::VectorXd q = pin::neutral(m);
  if (!floating) return q;
  pin::Data d(m);
  pin::framesForwardKinematics(m, d, q);
  double lowest = 0.0;
  for (std::size_t f = 1; f < m.frames.size(); ++f) lowest = std::min(lowest, d.oMf[f].translation().z());
  q[2] = -lowest;
  return q;
}
}  // namespace

RobotModel RobotModel::fromUrdf(const std::string& path, const UrdfOptions& o) {
  if (!std::filesystem::is_regular_file(path)) throw std::invalid_argument("URDF file not found: '" + path + "'");
  pin::Model full;
  try {
    if (o.floatingBase)
      pin::urdf::buildModel(path, pin::JointModelFreeFlyer(), "root_joint", full);
    else
      pin::urdf::buildModel(path, full);
  } catch (const std::exception& e) {
    throw std::invalid_argument("cannot parse URDF '" + path + "': " + e.what());
  }
  auto impl = std::make_shared<Impl>();
  if (o.lockedJoints.empty()) {
    impl->model = full;
  } else {
    std::vector<pin::JointIndex> ids;
    Eigen::VectorXd qref = pin::neutral(full);
    for (const auto& j : o.lockedJoints) {
      if (!full.existJointName(j) || (o.floatingBase && j == "root_joint"))
        throw std::invalid_argument("cannot lock unknown joint '" + j + "' in '" + path + "'");
      const auto id = full.getJointId(j);
      ids.push_back(id);
      const int iq = full.idx_qs[id];
      for (int k = 0; k < full.nqs[id]; ++k)
        qref[iq + k] = std::clamp(0.0, full.lowerPositionLimit[iq + k], full.upperPositionLimit[iq + k]);
    }
    impl->model = pin::buildReducedModel(full, ids, qref);
  }
  pin::Model& m = impl->model;
  m.referenceConfigurations.clear();
  if (!o.srdf.empty()) {
    if (!std::filesystem::is_regular_file(o.srdf)) throw std::invalid_argument("SRDF file not found: '" + o.srdf + "'");
    try {
      pin::srdf::loadReferenceConfigurations(m, o.srdf, false);
    } catch (const std::exception& e) {
      throw std::invalid_argument("cannot read the configurations of SRDF '" + o.srdf + "': " + e.what());
    }
  }
  impl->floatingBase = o.floatingBase;
  impl->neutral = pin::neutral(m);
  m.referenceConfigurations["neutral"] = impl->neutral;
  if (o.defaultConfiguration.empty()) {
    impl->defaultQ = standingNeutral(m, o.floatingBase);
  } else if (auto it = m.referenceConfigurations.find(o.defaultConfiguration); it != m.referenceConfigurations.end()) {
    impl->defaultQ = it->second;
  } else {
    throw std::invalid_argument("configuration '" + o.defaultConfiguration + "' is not in '" +
                                (o.srdf.empty() ? std::string("(no SRDF)") : o.srdf) + "'");
  }
  impl->name = o.name.empty() ? m.name : o.name;
  impl->urdf = path;
  impl->collisionUrdf = o.collisionUrdf.empty() ? path : o.collisionUrdf;
  return RobotModel(std::move(impl));
}

namespace {
// example-robot-data's robots by name: where the files are and how to load them.
struct KnownRobot {
  const char* name;
  const char* urdf;  // below the robots folder
  const char* collisionUrdf;
  std::vector<std::string> locked;
  bool floating;
  const char* srdf;
  const char* configuration;
};

const std::vector<KnownRobot>& knownRobotTable() {
  // clang-format off
  static const std::vector<KnownRobot> table = {
      {"panda", "panda_description/urdf/panda.urdf", "panda_description/urdf/panda_collision.urdf",
       {"panda_finger_joint1", "panda_finger_joint2"}, false, "", ""},
      {"ur5", "ur_description/urdf/ur5_robot.urdf", "", {}, false, "", ""},
      // Kinova Jaco j2s6s200: 6 DoF, joints 1, 4 and 6 continuous
      {"kinova", "kinova_description/robots/kinova.urdf", "", {}, false, "", ""},
      {"talos", "talos_data/robots/talos_reduced.urdf", "", {}, true, "talos_data/srdf/talos.srdf", "half_sitting"},
      {"talos_full", "talos_data/robots/talos_full_v2.urdf", "", {}, true, "talos_data/srdf/talos.srdf",
       "half_sitting"},
      {"g1", "g1_description/urdf/g1_29dof_rev_1_0.urdf", "", {}, true, "", ""},
      {"go2", "go2_description/urdf/go2.urdf", "", {}, true, "go2_description/srdf/go2.srdf", "standing"},
      {"solo12", "solo_description/robots/solo12.urdf", "", {}, true, "solo_description/srdf/solo.srdf",
       "straight_standing"},
      {"anymal", "anymal_b_simple_description/robots/anymal.urdf", "", {}, true,
       "anymal_b_simple_description/srdf/anymal.srdf", "standing"},
  };
  // clang-format on
  return table;
}
}  // namespace

std::vector<std::string> RobotModel::knownRobots() {
  std::vector<std::string> names;
  for (const KnownRobot& r : knownRobotTable()) names.push_back(r.name);
  return names;
}

RobotModel RobotModel::load(const std::string& nameOrPath) {
  const std::string dir = exampleRobotDataDir() + "/";
  for (const KnownRobot& r : knownRobotTable()) {
    if (nameOrPath != r.name) continue;
    UrdfOptions o;
    o.lockedJoints = r.locked;
    o.name = r.name;
    if (*r.collisionUrdf) o.collisionUrdf = dir + r.collisionUrdf;
    o.floatingBase = r.floating;
    if (*r.srdf) o.srdf = dir + r.srdf;
    o.defaultConfiguration = r.configuration;
    return fromUrdf(dir + r.urdf, o);
  }
  if (nameOrPath.find('/') == std::string::npos && nameOrPath.find(".urdf") == std::string::npos) {
    std::string known;
    for (const KnownRobot& r : knownRobotTable()) known += std::string(known.empty() ? "" : ", ") + r.name;
    throw std::invalid_argument("unknown robot '" + nameOrPath + "' (known: " + known +
                                "; or give a path to a URDF file)");
  }
  return fromUrdf(nameOrPath);
}

const std::string& RobotModel::name() const { return impl_->name; }
const std::string& RobotModel::urdfPath() const { return impl_->urdf; }
const std::string& RobotModel::collisionUrdfPath() const { return impl_->collisionUrdf; }
int RobotModel::nq() const { return impl_->model.nq; }
int RobotModel::nv() const { return impl_->model.nv; }
const Eigen::VectorXd& RobotModel::positionLower() const { return impl_->model.lowerPositionLimit; }
const Eigen::VectorXd& RobotModel::positionUpper() const { return impl_->model.upperPositionLimit; }
const Eigen::VectorXd& RobotModel::velocityLimit() const { return impl_->model.velocityLimit; }
const Eigen::VectorXd& RobotModel::effortLimit() const { return impl_->model.effortLimit; }
Eigen::VectorXd RobotModel::neutral() const { return impl_->neutral; }
bool RobotModel::floatingBase() const { return impl_->floatingBase; }
int RobotModel::actuatedDofs() const { return nv() - (impl_->floatingBase ? 6 : 0); }
double RobotModel::mass() const { return pin::computeTotalMass(impl_->model); }

std::vector<std::string> RobotModel::configurationNames() const {
  std::vector<std::string> names;
  for (const auto& [name, q] : impl_->model.referenceConfigurations) names.push_back(name);
  return names;
}

Eigen::VectorXd RobotModel::configuration(const std::string& name) const {
  const auto& configs = impl_->model.referenceConfigurations;
  if (auto it = configs.find(name); it != configs.end()) return it->second;
  std::string known;
  for (const auto& [n, q] : configs) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("robot '" + impl_->name + "' has no configuration '" + name + "' (known: " + known + ")");
}

Eigen::VectorXd RobotModel::defaultConfiguration() const { return impl_->defaultQ; }

void RobotModel::anglesOf(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> out) const {
  pin::difference(impl_->model, impl_->neutral, q, out);
}

void RobotModel::fromAngles(const Eigen::Ref<const Eigen::VectorXd>& angles, Eigen::Ref<Eigen::VectorXd> q) const {
  pin::integrate(impl_->model, impl_->neutral, angles, q);
}

bool RobotModel::hasFrame(const std::string& frame) const { return impl_->model.existFrame(frame); }

int RobotModel::frameId(const std::string& frame) const {
  const auto& m = impl_->model;
  if (!m.existFrame(frame)) {
    std::string some;
    for (std::size_t i = 0, shown = 0; i < m.frames.size() && shown < 12; ++i)
      if (m.frames[i].type == pin::BODY || m.frames[i].type == pin::OP_FRAME) {
        some += (shown++ ? ", " : "") + m.frames[i].name;
      }
    throw std::invalid_argument("unknown frame '" + frame + "' in robot '" + impl_->name +
                                "' (frames include: " + some + ")");
  }
  return static_cast<int>(m.getFrameId(frame));
}

const std::string& RobotModel::frameName(int id) const { return impl_->model.frames.at(id).name; }
int RobotModel::frameCount() const { return static_cast<int>(impl_->model.frames.size()); }

std::vector<std::string> RobotModel::jointNames() const {
  std::vector<std::string> names;
  const auto& m = impl_->model;
  for (pin::JointIndex j = 1; j < static_cast<pin::JointIndex>(m.njoints); ++j)
    if (m.nvs[j] > 0) names.push_back(m.names[j]);
  return names;
}

std::vector<JointInfo> RobotModel::joints() const {
  std::vector<JointInfo> out;
  const auto& m = impl_->model;
  for (pin::JointIndex j = 1; j < static_cast<pin::JointIndex>(m.njoints); ++j)
    if (m.nvs[j] > 0) out.push_back({m.names[j], m.idx_qs[j], m.nqs[j], m.idx_vs[j], m.nvs[j]});
  return out;
}

namespace {
pin::JointIndex oneDofJoint(const pin::Model& m, const std::string& robot, const std::string& joint) {
  if (!m.existJointName(joint)) {
    std::string all;
    for (pin::JointIndex j = 1; j < static_cast<pin::JointIndex>(m.njoints); ++j)
      all += (j > 1 ? ", " : "") + m.names[j];
    throw std::invalid_argument("unknown joint '" + joint + "' in robot '" + robot + "' (joints: " + all + ")");
  }
  const auto id = m.getJointId(joint);
  if (m.nvs[id] != 1)
    throw std::invalid_argument("joint '" + joint + "' has " + std::to_string(m.nvs[id]) +
                                " degrees of freedom; only 1-dof joints can be selected");
  return id;
}
}  // namespace

int RobotModel::jointIndexQ(const std::string& joint) const {
  return impl_->model.idx_qs[oneDofJoint(impl_->model, impl_->name, joint)];
}
int RobotModel::jointIndexV(const std::string& joint) const {
  return impl_->model.idx_vs[oneDofJoint(impl_->model, impl_->name, joint)];
}

RobotData RobotModel::createData() const {
  RobotData d(std::make_unique<RobotData::Impl>(impl_->model));
  d.M.setZero(nv(), nv());
  d.h.setZero(nv());
  d.q = neutral();
  d.v.setZero(nv());
  return d;
}

void RobotModel::update(RobotData& d, const Eigen::Ref<const Eigen::VectorXd>& q,
                        const Eigen::Ref<const Eigen::VectorXd>& v) const {
  const auto& m = impl_->model;
  auto& data = d.impl_->data;
  d.q = q;
  d.v = v;
  // The world-convention CRBA also leaves the joint placements (oMi) and the
  // joint Jacobians (data.J); the nonlinear effects, the joint velocities
  // (data.v) and their accelerations at q̈ = 0 with gravity (a_gf). No
  // forward kinematics on top (it was 11 % of a Panda tick): the drift at
  // q̈ = 0 without gravity is a_gf minus gravity's part, which propagates
  // linearly from a_gf[0] = −g, so it is oMi⁻¹ (−g) at joint i.
  pin::crba(m, data, d.q, pin::Convention::WORLD);
  d.M = data.M;
  d.M.triangularView<Eigen::StrictlyLower>() = d.M.transpose().triangularView<Eigen::StrictlyLower>();
  d.h = pin::nonLinearEffects(m, data, d.q, d.v);
  const pin::Motion minusG = -m.gravity;
  data.a[0].setZero();
  for (pin::JointIndex i = 1; i < static_cast<pin::JointIndex>(m.njoints); ++i)
    data.a[i] = data.a_gf[i] - data.oMi[i].actInv(minusG);
  pin::updateFramePlacements(m, data);
}

void RobotModel::frameJacobian(const RobotData& d, int frame, Eigen::Ref<Eigen::MatrixXd> J) const {
  J.setZero();
  pin::getFrameJacobian(impl_->model, d.impl_->data, static_cast<pin::FrameIndex>(frame), pin::LOCAL_WORLD_ALIGNED, J);
}

Vector6d RobotModel::frameDrift(const RobotData& d, int frame) const {
  return pin::getFrameClassicalAcceleration(impl_->model, d.impl_->data, static_cast<pin::FrameIndex>(frame),
                                            pin::LOCAL_WORLD_ALIGNED)
      .toVector();
}

Vector6d RobotModel::frameVelocity(const RobotData& d, int frame) const {
  return pin::getFrameVelocity(impl_->model, d.impl_->data, static_cast<pin::FrameIndex>(frame),
                               pin::LOCAL_WORLD_ALIGNED)
      .toVector();
}

FramePose RobotModel::framePose(const RobotData& d, int frame) const {
  const auto& X = d.impl_->data.oMf[static_cast<pin::FrameIndex>(frame)];
  return {X.translation(), X.rotation()};
}

RobotModel::CenterOfMass RobotModel::centerOfMass(const RobotData& d, Eigen::Ref<Eigen::MatrixXd> J) const {
  const auto& m = impl_->model;
  auto& data = d.impl_->data;  // update()'s kinematics; only its centre-of-mass caches change
  // data.v and data.a hold the joint velocities and the accelerations at
  // q̈ = 0 without gravity (update()): the acceleration level gives the drift.
  pin::centerOfMass(m, data, pin::KinematicLevel::ACCELERATION, false);
  pin::jacobianCenterOfMass(m, data, false);
  J = data.Jcom;
  return {data.com[0], data.vcom[0], data.acom[0]};
}

RobotModel::CentroidalMomentum RobotModel::centroidalMomentum(const RobotData& d, Eigen::Ref<Eigen::MatrixXd> A) const {
  auto& c = d.impl_->centroidal;
  pin::dccrba(impl_->model, c, d.q, d.v);
  A = c.Ag;
  CentroidalMomentum r;
  r.momentum = c.hg.toVector();
  r.drift.noalias() = c.dAg * d.v;
  return r;
}

void RobotModel::forwardDynamics(RobotData& d, const Eigen::Ref<const Eigen::VectorXd>& q,
                                 const Eigen::Ref<const Eigen::VectorXd>& v,
                                 const Eigen::Ref<const Eigen::VectorXd>& tau, Eigen::Ref<Eigen::VectorXd> a) const {
  a = pin::aba(impl_->model, d.impl_->data, q, v, tau, pin::Convention::LOCAL);
}

void RobotModel::constrainedDynamics(RobotData& d, const Eigen::Ref<const Eigen::VectorXd>& q,
                                     const Eigen::Ref<const Eigen::VectorXd>& v,
                                     const Eigen::Ref<const Eigen::VectorXd>& tau,
                                     const Eigen::Ref<const Eigen::MatrixXd>& J,
                                     const Eigen::Ref<const Eigen::VectorXd>& gamma, Eigen::Ref<Eigen::VectorXd> a,
                                     Eigen::Ref<Eigen::VectorXd> lambda, double damping) const {
  a = pin::forwardDynamics(impl_->model, d.impl_->data, q, v, tau, J, gamma, damping);
  lambda = d.impl_->data.lambda_c;
}

void RobotModel::integrate(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& dq,
                           Eigen::Ref<Eigen::VectorXd> out) const {
  pin::integrate(impl_->model, q, dq, out);
}

void RobotModel::difference(const Eigen::Ref<const Eigen::VectorXd>& q0, const Eigen::Ref<const Eigen::VectorXd>& q1,
                            Eigen::Ref<Eigen::VectorXd> out) const {
  pin::difference(impl_->model, q0, q1, out);
}

}  // namespace hqp
