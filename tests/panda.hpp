#pragma once
// The Panda shared by the robot tests: loaded once, and its ready pose.
#include "hqp/robot/robot-model.hpp"

namespace hqp::test {

inline const RobotModel& panda() {
  static const RobotModel robot = RobotModel::load("panda");
  return robot;
}

/// q = (0, −π/4, 0, −3π/4, 0, π/2, π/4), rounded as Franka's "ready" pose.
inline Eigen::VectorXd ready() {
  Eigen::VectorXd q(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  return q;
}

}  // namespace hqp::test
