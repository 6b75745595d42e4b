#pragma once
// A joint-space task on selected 1-dof joints (all of them: a posture task).
// References are joint angles (rad) or positions (m); a continuous joint's
// error is the angle difference wrapped to (−π, π].
//
//   e = q_ref - q_sel
//   IK: S q̇ = v_ref + Kp e
//   ID: S q̈ = a_ref + Kd (v_ref - S q̇) + Kp e

#include <vector>

#include "hqp/tasks/task.hpp"

namespace hqp {

class JointTask final : public Task {
 public:
  /// `joints` empty: every joint but a floating base (every one must have 1
  /// dof). The reference starts at the robot's default configuration.
  /// Throws std::invalid_argument for unknown or multi-dof joints, or
  /// duplicates.
  JointTask(std::string name, const RobotModel& robot, const std::vector<std::string>& joints = {});

  void setGains(double kp, double kd);
  /// Sizes are dim(); throws std::invalid_argument otherwise.
  void setReference(const Eigen::VectorXd& q, const Eigen::VectorXd& v = {}, const Eigen::VectorXd& a = {});
  const std::vector<int>& indicesQ() const { return iq_; }
  const std::vector<int>& indicesV() const { return iv_; }

  void compute(const RobotModel& robot, const RobotData& d, double t, Derivative derivative) override;

 private:
  std::vector<int> iq_, iv_;
  std::vector<char> continuous_;  // per selected joint: q holds (cos θ, sin θ)
  Eigen::VectorXd qref_, vref_, aref_;
  double kp_ = 100.0, kd_ = 20.0;
};

}  // namespace hqp
