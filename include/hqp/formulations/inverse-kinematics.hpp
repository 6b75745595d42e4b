#pragma once
// Inverse kinematics: x = q̇. A task row reads J q̇ ∈ [lower, upper]. No hard
// level; the first level holds the joint position and velocity bounds
// (JointBounds: q̇ within the velocity limits, and no joint past its position
// limits after a period), above every task.

#include "hqp/formulations/formulation.hpp"

namespace hqp {

struct IkSettings {
  JointBoundSettings jointBounds;  ///< the URDF position and velocity limits (both on by default)
  double period = 1e-3;            ///< s: the control period, over which the bounds hold
};

class InverseKinematics final : public Formulation {
 public:
  /// solver empty: the native solver (the default; solverFactory() in
  /// hqp/solvers/make-solver.hpp names the others).
  /// Throws std::invalid_argument for an empty level or a null task.
  InverseKinematics(RobotModel robot, const std::vector<StackLevel>& levels, TransitionStack::SolverFactory solver = {},
                    IkSettings settings = {});
  /// Computes q̇ at (q, v, t); v is the measured velocity (tasks may use it).
  SolveStatus step(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v, double t);
  const Eigen::VectorXd& velocity() const { return stack_.x(); }  ///< (nv) rad/s

 private:
  void fillHard(Level&) override {}
  IkSettings settings_;
};

}  // namespace hqp
