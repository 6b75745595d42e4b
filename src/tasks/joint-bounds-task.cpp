#include "hqp/tasks/joint-bounds-task.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hqp {

JointBoundsTask::JointBoundsTask(std::string name, const RobotModel& robot, double horizon,
                                 const Eigen::VectorXd& accelerationLimit)
    : Task(std::move(name), robot.nv(), robot.nv()), horizon_(horizon) {
  if (robot.nq() != robot.nv())
    throw std::invalid_argument("JointBoundsTask needs nq == nv; robot '" + robot.name() +
                                "' has nq = " + std::to_string(robot.nq()) + ", nv = " + std::to_string(robot.nv()));
  if (!(horizon > 0) || !std::isfinite(horizon))
    throw std::invalid_argument("JointBoundsTask '" + this->name() + "': horizon must be > 0, got " +
                                std::to_string(horizon));
  const int n = robot.nv();
  if (accelerationLimit.size() != 0 && accelerationLimit.size() != n)
    throw std::invalid_argument("JointBoundsTask '" + this->name() + "': accelerationLimit has size " +
                                std::to_string(accelerationLimit.size()) + ", expected " + std::to_string(n));
  if (accelerationLimit.size() && (accelerationLimit.array() <= 0).any())
    throw std::invalid_argument("JointBoundsTask '" + this->name() + "': accelerationLimit must be > 0");
  qmin_ = robot.positionLower();
  qmax_ = robot.positionUpper();
  vmax_ = robot.velocityLimit();
  amax_ = accelerationLimit.size() ? accelerationLimit
                                   : Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  rows_.J.setIdentity();
}

void JointBoundsTask::compute(const RobotModel&, const RobotData& d, double, Derivative derivative) {
  const double T = horizon_;
  for (int i = 0; i < dim(); ++i) {
    const double q = d.q[i], v = d.v[i];
    double lo, up;
    if (derivative == Derivative::Velocity) {
      lo = std::max(-vmax_[i], (qmin_[i] - q) / T);
      up = std::min(vmax_[i], (qmax_[i] - q) / T);
    } else {
      lo = std::max({-amax_[i], (-vmax_[i] - v) / T, 2.0 * (qmin_[i] - q - v * T) / (T * T)});
      up = std::min({amax_[i], (vmax_[i] - v) / T, 2.0 * (qmax_[i] - q - v * T) / (T * T)});
    }
    if (lo > up) lo = up = 0.5 * (lo + up);
    rows_.lower[i] = lo;
    rows_.upper[i] = up;
    error_[i] = std::max({0.0, qmin_[i] - q, q - qmax_[i]});
  }
  rows_.drift.setZero();
}

}  // namespace hqp
