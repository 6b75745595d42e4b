#pragma once
// The simulated robot: Pinocchio's forward dynamics (ABA) integrated at the
// control rate with a semi-implicit Euler step (v += a dt, then q ⊕= v dt),
// with optional torque saturation at the URDF limits and Gaussian torque
// noise. Allocation-free after construction.

#include <random>

#include "hqp/robot/robot-model.hpp"

namespace hqp {

struct PlantSettings {
  double dt = 5e-4;            ///< s (2 kHz)
  bool saturateTorque = true;  ///< clip τ to ± the effort limits before applying it
  double torqueNoise = 0.0;    ///< standard deviation added to τ, N m
  unsigned seed = 1;           ///< of the noise
};

class Plant {
 public:
  /// Throws std::invalid_argument for wrong sizes, non-finite state, dt <= 0.
  Plant(RobotModel robot, const Eigen::VectorXd& q0, const Eigen::VectorXd& v0, PlantSettings settings = {});
  /// Applies τ (nv) for one step. Returns false (and does not move) if τ or
  /// the resulting state is not finite.
  bool step(const Eigen::Ref<const Eigen::VectorXd>& tau);
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& v() const { return v_; }
  const Eigen::VectorXd& a() const { return a_; }
  /// The torque actually applied in the last step (after saturation and noise).
  const Eigen::VectorXd& appliedTorque() const { return tau_; }
  double time() const { return t_; }
  const RobotModel& robot() const { return robot_; }

 private:
  RobotModel robot_;
  RobotData data_;
  PlantSettings s_;
  Eigen::VectorXd q_, v_, a_, tau_, qNext_, dq_;
  std::mt19937 rng_;
  std::normal_distribution<double> noise_;
  double t_ = 0.0;
};

}  // namespace hqp
