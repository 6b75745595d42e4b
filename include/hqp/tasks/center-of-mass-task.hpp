#pragma once
// The centre of mass: 3 rows, its Jacobian (world axes).
//
//   e = c_ref − c
//   IK: J_c q̇ = v_ref + Kp e
//   ID: J_c q̈ = a_ref + Kd (v_ref − J_c q̇) + Kp e   (rows J_c, drift J̇_c q̇)

#include "hqp/tasks/task.hpp"

namespace hqp {

struct CenterOfMassReference {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      ///< world, m
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      ///< m/s
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  ///< m/s^2
};

class CenterOfMassTask final : public Task {
 public:
  CenterOfMassTask(std::string name, const RobotModel& robot);
  /// Throws std::invalid_argument for negative or non-finite gains.
  void setGains(double kp, double kd);
  void setGains(const Eigen::Vector3d& kp, const Eigen::Vector3d& kd);
  /// Throws std::invalid_argument for a non-finite entry.
  void setReference(const CenterOfMassReference& ref);
  const CenterOfMassReference& reference() const { return ref_; }
  /// The centre of mass at the state of d, at rest (after RobotModel::update).
  CenterOfMassReference currentAsReference(const RobotModel& robot, const RobotData& d) const;

  void compute(const RobotModel& robot, const RobotData& d, double t, Derivative derivative) override;

 private:
  CenterOfMassReference ref_;
  Eigen::Vector3d kp_ = Eigen::Vector3d::Constant(100.0), kd_ = Eigen::Vector3d::Constant(20.0);
  Eigen::MatrixXd J_;  // 3 x nv
};

}  // namespace hqp
