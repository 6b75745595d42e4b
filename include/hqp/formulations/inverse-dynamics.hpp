#pragma once
// Inverse dynamics: x = q̈, τ = M(q) q̈ + h(q, q̇). A task row reads
// J q̈ ∈ [lower - J̇q̇, upper - J̇q̇]. The hard level holds the torque limits
// τ_min - h <= M q̈ <= τ_max - h and, when given, joint acceleration bounds;
// the level below it the joint position and velocity bounds (JointBounds,
// viable under the torque limits), above every task.
//
// With a floating base (RobotModel::floatingBase()) the base is not driven:
// the hard level also holds its six rows of M q̈ + h = Sᵀ τ as equalities
// (τ's first six entries are 0), the torque limits apply to the actuated
// joints. Without contacts that is the robot in free fall; contact forces
// are not modelled yet.

#include "hqp/formulations/formulation.hpp"

namespace hqp {

struct IdSettings {
  bool torqueLimits = true;           ///< |τ| <= the URDF effort limits
  Eigen::VectorXd accelerationLimit;  ///< (nv) rad/s^2, |q̈| <= it; empty = none
  JointBoundSettings jointBounds;     ///< the URDF position and velocity limits (both on by default)
  double period = 1e-3;               ///< s: the control period, over which the bounds hold
};

class InverseDynamics final : public Formulation {
 public:
  InverseDynamics(RobotModel robot, const std::vector<StackLevel>& levels, TransitionStack::SolverFactory solver = {},
                  IdSettings settings = {});
  /// Computes q̈ and τ at (q, v, t).
  SolveStatus step(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v, double t);
  const Eigen::VectorXd& acceleration() const { return stack_.x(); }  ///< (nv) rad/s^2
  /// (nv) N m; with a floating base the first six (the base) are 0.
  const Eigen::VectorXd& torque() const { return tau_; }

 private:
  void fillHard(Level& hard) override;
  IdSettings settings_;
  Eigen::VectorXd tau_;
};

}  // namespace hqp
