#include "hqp/formulations/inverse-dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hqp {

namespace {
// Hard rows: the unactuated base's six (floating base), the actuated
// joints' torque limits, the acceleration limits.
int baseRowsOf(const RobotModel& robot) { return robot.floatingBase() ? 6 : 0; }
int torqueRowsOf(const RobotModel& robot, const IdSettings& s) { return s.torqueLimits ? robot.actuatedDofs() : 0; }

int hardRowsOf(const RobotModel& robot, const IdSettings& s, const Contacts& c) {
  if (s.accelerationLimit.size() != 0 && s.accelerationLimit.size() != robot.nv())
    throw std::invalid_argument("IdSettings.accelerationLimit has size " + std::to_string(s.accelerationLimit.size()) +
                                ", expected nv = " + std::to_string(robot.nv()));
  return baseRowsOf(robot) + torqueRowsOf(robot, s) + static_cast<int>(s.accelerationLimit.size()) + c.coneRows();
}

// One name per hard row, in fillHard's order.
std::vector<std::string> hardRowNamesOf(const RobotModel& robot, const IdSettings& s, const Contacts& c) {
  std::vector<std::string> dof(robot.nv());
  for (const JointInfo& j : robot.joints())
    for (int k = 0; k < j.nv; ++k) dof[j.idxV + k] = j.nv == 1 ? j.name : j.name + "[" + std::to_string(k) + "]";
  for (std::size_t k = 0; k < dof.size(); ++k)
    if (dof[k].empty()) dof[k] = "v[" + std::to_string(k) + "]";
  std::vector<std::string> names;
  if (baseRowsOf(robot) > 0)
    for (const char* axis : {"force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z"})
      names.push_back(std::string("base_dynamics.") + axis);
  for (int k = baseRowsOf(robot); k < baseRowsOf(robot) + torqueRowsOf(robot, s); ++k)
    names.push_back("torque_limit." + dof[k]);
  for (int k = 0; k < s.accelerationLimit.size(); ++k) names.push_back("acceleration_limit." + dof[k]);
  c.coneRowNames(names);
  return names;
}

const char* hardNameOf(const RobotModel& robot, const IdSettings& s) {
  return !s.torqueLimits && robot.floatingBase() ? "base_dynamics" : "torque_limits";
}
}  // namespace

InverseDynamics::InverseDynamics(RobotModel robot, const std::vector<StackLevel>& levels,
                                 TransitionStack::SolverFactory solver, IdSettings settings)
    : InverseDynamics(robot, levels, std::move(solver), settings, Contacts(robot, settings.contacts)) {}

InverseDynamics::InverseDynamics(const RobotModel& robot, const std::vector<StackLevel>& levels,
                                 TransitionStack::SolverFactory solver, IdSettings settings, Contacts contacts)
    : Formulation(robot, levels, std::move(solver), Derivative::Acceleration, hardRowsOf(robot, settings, contacts),
                  hardNameOf(robot, settings), settings.jointBounds, settings.period, contacts.variables(),
                  hardRowNamesOf(robot, settings, contacts)),
      settings_(std::move(settings)),
      contacts_(std::move(contacts)),
      Jc_(Eigen::MatrixXd::Zero(contacts_.variables(), robot_.nv())),
      tau_(Eigen::VectorXd::Zero(robot_.nv())),
      qdd_(Eigen::VectorXd::Zero(robot_.nv())),
      forces_(Eigen::VectorXd::Zero(contacts_.variables())),
      ramps_(contacts_.count()),
      changes_(contacts_.count()),
      pending_(contacts_.count()) {
  const int nv = robot_.nv();
  if (settings_.accelerationLimit.size()) {
    const int r0 = baseRowsOf(robot_) + torqueRowsOf(robot_, settings_);
    Level& hard = stack_.hardRows();
    hard.A.block(r0, 0, nv, nv).setIdentity();
    hard.lower.segment(r0, nv) = -settings_.accelerationLimit;
    hard.upper.segment(r0, nv) = settings_.accelerationLimit;
  }
  const int nf = contacts_.variables();
  if (nf > 0 && settings_.forceRegularization) {
    stack_.setBottomRows(nf, "contact_forces");
    Level& bottom = stack_.bottomRows();
    contacts_.fillRegularization(bottom, robot_.nv());
    bottom.lower.setZero();
    bottom.upper.setZero();
  }
}

int InverseDynamics::contactIndex(const std::string& name) const {
  const int i = contacts_.find(name);
  if (i < 0) throw std::invalid_argument("no contact named '" + name + "'");
  return i;
}

Eigen::Vector3d InverseDynamics::contactForce(const std::string& contact) const {
  return contacts_.force(contactIndex(contact), forces_);
}

void InverseDynamics::setContactActivation(const std::string& contact, double gamma) {
  const int i = contactIndex(contact);
  contacts_.setActivation(i, gamma);
  contacts_.uncap(i);
  ramps_[i].reset();
}

void InverseDynamics::rampContact(const std::string& contact, double t, double duration, Profile p, double to) {
  const int i = contactIndex(contact);
  if (!std::isfinite(t) || !std::isfinite(duration) || duration < 0.0)
    throw std::invalid_argument("contact '" + contact + "': t must be finite and duration finite and >= 0");
  ramps_[i] = TimedActivation{t, duration, contacts_.activation(i), to, p};
}

void InverseDynamics::engageContact(const std::string& contact, double t, double duration, Profile p) {
  rampContact(contact, t, duration, p, 1.0);
  contacts_.uncap(contactIndex(contact));
}

void InverseDynamics::releaseContact(const std::string& contact, double t, double duration, Profile p) {
  rampContact(contact, t, duration, p, 0.0);
  contacts_.capAtForces(contactIndex(contact), forces_);
}

bool InverseDynamics::contactChanging(const std::string& contact) const {
  return ramps_[contactIndex(contact)].has_value();
}

double InverseDynamics::contactActivation(const std::string& contact) const {
  return contacts_.activation(contactIndex(contact));
}

SolveStatus InverseDynamics::step(const Eigen::Ref<const Eigen::VectorXd>& q,
                                  const Eigen::Ref<const Eigen::VectorXd>& v, double t) {
  if (!std::isfinite(t)) throw std::invalid_argument("step: t is not finite");
  advanceChanges(t);
  for (int i = 0; i < contacts_.count(); ++i)
    if (ramps_[i]) {
      contacts_.setActivation(i, std::clamp(ramps_[i]->at(t), 0.0, 1.0));
      if (ramps_[i]->finished(t)) ramps_[i].reset();
    }
  const SolveStatus s = assembleAndSolve(q, v, t);
  stepped_ = true;
  const int nv = robot_.nv();
  qdd_ = stack_.x().head(nv);
  forces_ = stack_.x().tail(contacts_.variables());
  tau_.noalias() = data_.M * qdd_;
  tau_ += data_.h;
  tau_.noalias() -= Jc_.transpose() * forces_;
  tau_.head(baseRowsOf(robot_)).setZero();  // held by the hard rows; the base has no actuator
  return s;
}

void InverseDynamics::fillHard(Level& hard) {
  const int base = baseRowsOf(robot_), joints = torqueRowsOf(robot_, settings_);
  const int nv = robot_.nv(), nf = contacts_.variables();
  if (nf > 0) {
    contacts_.jacobian(robot_, data_, Jc_);
    // M q̈ − J_cᵀ f: the rows of the dynamics with the contact forces.
    hard.A.block(0, nv, base, nf) = -Jc_.leftCols(base).transpose();
    hard.A.block(base, nv, joints, nf) = -Jc_.rightCols(joints).transpose();
    contacts_.fillCones(hard, hard.rows() - contacts_.coneRows(), nv);
    if (settings_.forceRegularization && contacts_.hasWrench()) contacts_.fillRegularization(stack_.bottomRows(), nv);
  }
  if (base > 0) {
    hard.A.block(0, 0, base, nv) = data_.M.topRows(base);
    hard.lower.head(base) = -data_.h.head(base);
    hard.upper.head(base) = -data_.h.head(base);
  }
  if (joints > 0) {
    hard.A.block(base, 0, joints, nv) = data_.M.bottomRows(joints);
    hard.lower.segment(base, joints) = -robot_.effortLimit().tail(joints) - data_.h.tail(joints);
    hard.upper.segment(base, joints) = robot_.effortLimit().tail(joints) - data_.h.tail(joints);
  }
}

}  // namespace hqp
