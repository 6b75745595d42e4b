#include "hqp/tasks/joint-limit-task.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hqp {

JointLimitTask::JointLimitTask(std::string name, const RobotModel& robot, const std::string& joint,
                               JointLimitSettings settings, double lower, double upper)
    : Task(std::move(name), 1, robot.nv()),
      iq_(robot.jointIndexQ(joint)),
      iv_(robot.jointIndexV(joint)),
      qmin_(std::isinf(lower) ? robot.positionLower()[iq_] : lower),
      qmax_(std::isinf(upper) ? robot.positionUpper()[iq_] : upper),
      vmax_(robot.velocityLimit()[iv_]),
      taumax_(robot.effortLimit()[iv_]),
      s_(settings),
      act_(BufferActivation(0.0, 1.0, settings.profile).switchedAt(settings.abrupt, 0.0)) {
  const std::string who = "JointLimitTask '" + this->name() + "' (" + joint + "): ";
  for (const JointInfo& j : robot.joints())
    if (j.name == joint && j.continuous())
      throw std::invalid_argument(who + "a continuous joint has no position limits");
  if (!(qmin_ < qmax_)) throw std::invalid_argument(who + "lower limit must be below the upper one");
  if (!(s_.buffer > 0) || 2 * s_.buffer > qmax_ - qmin_)
    throw std::invalid_argument(who + "buffer must be > 0 and at most half the joint's range");
  if (!(s_.kp >= 0) || !(s_.kv >= 0)) throw std::invalid_argument(who + "gains must be >= 0");
  rows_.J(0, iv_) = 1.0;
}

void JointLimitTask::compute(const RobotModel&, const RobotData& d, double, Derivative derivative) {
  const double q = d.q[iq_], v = d.v[iv_];
  const double lowEdge = qmin_ + s_.buffer, highEdge = qmax_ - s_.buffer;
  double lo, up;
  if (derivative == Derivative::Acceleration) {
    const double amax = taumax_ / d.M(iv_, iv_);
    lo = q < lowEdge ? s_.kp * (lowEdge - q) - s_.kv * v : -amax;
    up = q > highEdge ? s_.kp * (highEdge - q) - s_.kv * v : amax;
  } else {
    lo = q < lowEdge ? s_.kp * (lowEdge - q) : -vmax_;
    up = q > highEdge ? s_.kp * (highEdge - q) : vmax_;
  }
  if (lo > up) lo = up = 0.5 * (lo + up);  // both sides pushing: a range narrower than two buffers
  rows_.lower[0] = lo;
  rows_.upper[0] = up;
  rows_.drift.setZero();
  error_[0] = std::max({0.0, qmin_ - q, q - qmax_});
}

double JointLimitTask::activation(const RobotModel&, const RobotData& d) const {
  const double q = d.q[iq_];
  const double below = (qmin_ + s_.buffer - q) / s_.buffer, above = (q - (qmax_ - s_.buffer)) / s_.buffer;
  return act_.at(std::max(below, above));
}

}  // namespace hqp
