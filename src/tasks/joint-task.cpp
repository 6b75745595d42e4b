#include "hqp/tasks/joint-task.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hqp {

namespace {
// Every joint but a floating base's: the posture of the actuated joints.
std::vector<std::string> allJoints(const RobotModel& robot) {
  std::vector<std::string> names;
  for (const JointInfo& j : robot.joints()) {
    if (robot.floatingBase() && j.idxV == 0) continue;
    if (j.nv != 1)
      throw std::invalid_argument("JointTask over all joints needs 1-dof joints; joint '" + j.name + "' of robot '" +
                                  robot.name() + "' has " + std::to_string(j.nv));
    names.push_back(j.name);
  }
  return names;
}

double angleOf(const Eigen::VectorXd& q, int iq, bool continuous) {
  return continuous ? std::atan2(q[iq + 1], q[iq]) : q[iq];
}
}  // namespace

JointTask::JointTask(std::string name, const RobotModel& robot, const std::vector<std::string>& joints)
    : Task(std::move(name), static_cast<int>(joints.empty() ? allJoints(robot).size() : joints.size()), robot.nv()) {
  const std::vector<std::string> sel = joints.empty() ? allJoints(robot) : joints;
  const std::vector<JointInfo> info = robot.joints();
  for (const auto& j : sel) {
    const int iv = robot.jointIndexV(j);
    if (std::find(iv_.begin(), iv_.end(), iv) != iv_.end())
      throw std::invalid_argument("JointTask '" + this->name() + "': joint '" + j + "' selected twice");
    iq_.push_back(robot.jointIndexQ(j));
    iv_.push_back(iv);
    continuous_.push_back(
        std::any_of(info.begin(), info.end(), [&](const JointInfo& ji) { return ji.name == j && ji.continuous(); }));
  }
  const int m = dim();
  for (int i = 0; i < m; ++i) rows_.J(i, iv_[i]) = 1.0;
  qref_.setZero(m);
  const Eigen::VectorXd q0 = robot.defaultConfiguration();
  for (int i = 0; i < m; ++i) qref_[i] = angleOf(q0, iq_[i], continuous_[i]);
  vref_.setZero(m);
  aref_.setZero(m);
}

void JointTask::setGains(double kp, double kd) {
  if (!(kp >= 0 && kd >= 0) || !std::isfinite(kp) || !std::isfinite(kd))
    throw std::invalid_argument("JointTask '" + name() + "': gains must be finite and non-negative");
  kp_ = kp;
  kd_ = kd;
}

void JointTask::setReference(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Eigen::VectorXd& a) {
  auto check = [&](const Eigen::VectorXd& x, const char* what, bool optional) {
    if (optional && x.size() == 0) return;
    if (x.size() != dim())
      throw std::invalid_argument("JointTask '" + name() + "': reference " + what + " has size " +
                                  std::to_string(x.size()) + ", expected " + std::to_string(dim()));
    if (!x.allFinite()) throw std::invalid_argument("JointTask '" + name() + "': reference " + what + " is not finite");
  };
  check(q, "position", false);
  check(v, "velocity", true);
  check(a, "acceleration", true);
  qref_ = q;
  if (v.size())
    vref_ = v;
  else
    vref_.setZero();
  if (a.size())
    aref_ = a;
  else
    aref_.setZero();
}

void JointTask::compute(const RobotModel&, const RobotData& d, double, Derivative derivative) {
  const int m = dim();
  for (int i = 0; i < m; ++i) {
    double e = qref_[i] - angleOf(d.q, iq_[i], continuous_[i]);
    if (continuous_[i]) e = std::remainder(e, 2.0 * 3.14159265358979323846);  // the short way round
    error_[i] = e;
    rows_.lower[i] =
        derivative == Derivative::Velocity ? vref_[i] + kp_ * e : aref_[i] + kd_ * (vref_[i] - d.v[iv_[i]]) + kp_ * e;
  }
  rows_.upper = rows_.lower;
  rows_.drift.setZero();
}

}  // namespace hqp
