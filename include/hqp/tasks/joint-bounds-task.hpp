#pragma once
// Joint position, velocity (and optionally acceleration) bounds as one
// inequality task over every joint, made viable over a horizon T:
//
//   IK: max(-v_max, (q_min - q)/T) <= q̇ <= min(v_max, (q_max - q)/T)
//   ID: max(-a_max, (-v_max - q̇)/T, 2 (q_min - q - q̇ T)/T^2) <= q̈ <= (the mirror)
//
// When the state is already outside its bounds the interval would be empty;
// the task then asks for the midpoint of the two ends (the acceleration or
// velocity that brings the joint back), so the rows stay consistent.

#include "hqp/tasks/task.hpp"

namespace hqp {

class JointBoundsTask final : public Task {
 public:
  /// horizon T (s) > 0; accelerationLimit (nv, rad/s^2) empty = unbounded.
  JointBoundsTask(std::string name, const RobotModel& robot, double horizon = 0.05,
                  const Eigen::VectorXd& accelerationLimit = {});
  void compute(const RobotModel& robot, const RobotData& d, double t, Derivative derivative) override;

 private:
  double horizon_;
  Eigen::VectorXd qmin_, qmax_, vmax_, amax_;
};

}  // namespace hqp
