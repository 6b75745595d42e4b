#pragma once
// The centroidal momentum h_G = A_g q̇ (RobotModel::centroidalMomentum): its
// angular part (3 rows, the default) or all of it (6 rows: linear, angular),
// world axes, about the centre of mass.
//
//   IK: A_g q̇ = h_ref
//   ID: A_g q̈ = ḣ_ref + Kd (h_ref − h)   (rows A_g, drift Ȧ_g q̇)
//
// With h_ref = 0 and ḣ_ref = 0 (the default) the ID task damps the momentum
// (the angular part: the whole-body spin that balance controllers keep small).

#include "hqp/tasks/task.hpp"

namespace hqp {

enum class MomentumTaskMode { Angular, Full };

struct MomentumReference {
  Vector6d momentum = Vector6d::Zero();  ///< h_ref (linear, angular); only the task's rows are read
  Vector6d rate = Vector6d::Zero();      ///< ḣ_ref
};

class MomentumTask final : public Task {
 public:
  MomentumTask(std::string name, const RobotModel& robot, MomentumTaskMode mode = MomentumTaskMode::Angular);
  /// Throws std::invalid_argument for a negative or non-finite gain.
  void setGain(double kd);
  /// Throws std::invalid_argument for a non-finite entry.
  void setReference(const MomentumReference& ref);
  const MomentumReference& reference() const { return ref_; }
  MomentumTaskMode mode() const { return mode_; }

  void compute(const RobotModel& robot, const RobotData& d, double t, Derivative derivative) override;

 private:
  MomentumTaskMode mode_;
  MomentumReference ref_;
  double kd_ = 10.0;
  Eigen::MatrixXd A_;  // 6 x nv
};

}  // namespace hqp
