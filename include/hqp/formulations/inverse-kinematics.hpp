#pragma once
// Inverse kinematics: x = q̇. A task row reads J q̇ ∈ [lower, upper]; the hard
// level holds the joint velocity limits (when enabled).

#include "hqp/formulations/formulation.hpp"

namespace hqp {

struct IkSettings {
  bool velocityLimits = true;  ///< |q̇| <= the URDF velocity limits, as the hard level
};

class InverseKinematics final : public Formulation {
 public:
  /// solver empty: the default solver (solverFactory(defaultSolverName())).
  /// Throws std::invalid_argument for an empty level or a null task.
  InverseKinematics(RobotModel robot, const std::vector<StackLevel>& levels,
                    TransitionStack::SolverFactory solver = {}, IkSettings settings = {});
  /// Computes q̇ at (q, v, t); v is the measured velocity (tasks may use it).
  SolveStatus step(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v, double t);
  const Eigen::VectorXd& velocity() const { return stack_.x(); }  ///< (nv) rad/s

 private:
  void fillHard(Level& hard) override;
  IkSettings settings_;
};

}  // namespace hqp
