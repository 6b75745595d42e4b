#include "hqp/tasks/center-of-mass-task.hpp"

#include <stdexcept>

namespace hqp {

CenterOfMassTask::CenterOfMassTask(std::string name, const RobotModel& robot)
    : Task(std::move(name), 3, robot.nv()), J_(Eigen::MatrixXd::Zero(3, robot.nv())) {}

void CenterOfMassTask::setGains(double kp, double kd) {
  setGains(Eigen::Vector3d::Constant(kp), Eigen::Vector3d::Constant(kd));
}

void CenterOfMassTask::setGains(const Eigen::Vector3d& kp, const Eigen::Vector3d& kd) {
  if ((kp.array() < 0).any() || (kd.array() < 0).any() || !kp.allFinite() || !kd.allFinite())
    throw std::invalid_argument("CenterOfMassTask '" + name() + "': gains must be finite and non-negative");
  kp_ = kp;
  kd_ = kd;
}

void CenterOfMassTask::setReference(const CenterOfMassReference& ref) {
  if (!ref.position.allFinite() || !ref.velocity.allFinite() || !ref.acceleration.allFinite())
    throw std::invalid_argument("CenterOfMassTask '" + name() + "': the reference must be finite");
  ref_ = ref;
}

CenterOfMassReference CenterOfMassTask::currentAsReference(const RobotModel& robot, const RobotData& d) const {
  Eigen::MatrixXd J(3, robot.nv());
  CenterOfMassReference r;
  r.position = robot.centerOfMass(d, J).position;
  return r;
}

void CenterOfMassTask::compute(const RobotModel& robot, const RobotData& d, double, Derivative derivative) {
  const RobotModel::CenterOfMass c = robot.centerOfMass(d, J_);
  const Eigen::Vector3d e = ref_.position - c.position;
  Eigen::Vector3d desired;
  if (derivative == Derivative::Velocity) {
    desired = ref_.velocity + kp_.cwiseProduct(e);
    rows_.drift.setZero();
  } else {
    desired = ref_.acceleration + kd_.cwiseProduct(ref_.velocity - c.velocity) + kp_.cwiseProduct(e);
    rows_.drift = c.drift;
  }
  rows_.J = J_;
  rows_.lower = desired;
  rows_.upper = desired;
  error_ = e;
}

}  // namespace hqp
