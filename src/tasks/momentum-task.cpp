#include "hqp/tasks/momentum-task.hpp"

#include <cmath>
#include <stdexcept>

namespace hqp {

MomentumTask::MomentumTask(std::string name, const RobotModel& robot, MomentumTaskMode mode)
    : Task(std::move(name), mode == MomentumTaskMode::Full ? 6 : 3, robot.nv()),
      mode_(mode),
      A_(Eigen::MatrixXd::Zero(6, robot.nv())) {}

void MomentumTask::setGain(double kd) {
  if (!(kd >= 0.0) || !std::isfinite(kd))
    throw std::invalid_argument("MomentumTask '" + name() + "': the gain must be finite and non-negative");
  kd_ = kd;
}

void MomentumTask::setReference(const MomentumReference& ref) {
  if (!ref.momentum.allFinite() || !ref.rate.allFinite())
    throw std::invalid_argument("MomentumTask '" + name() + "': the reference must be finite");
  ref_ = ref;
}

void MomentumTask::compute(const RobotModel& robot, const RobotData& d, double, Derivative derivative) {
  const RobotModel::CentroidalMomentum h = robot.centroidalMomentum(d, A_);
  const int first = mode_ == MomentumTaskMode::Full ? 0 : 3, m = 6 - first;
  const Vector6d e = ref_.momentum - h.momentum;
  rows_.J = A_.bottomRows(m);
  if (derivative == Derivative::Velocity) {
    rows_.lower = ref_.momentum.tail(m);
    rows_.drift.setZero();
  } else {
    rows_.lower = ref_.rate.tail(m) + kd_ * e.tail(m);
    rows_.drift = h.drift.tail(m);
  }
  rows_.upper = rows_.lower;
  error_ = e.tail(m);
}

}  // namespace hqp
