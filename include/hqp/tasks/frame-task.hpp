#pragma once
// A frame placement task (6-D), or its position (3-D) or orientation (3-D)
// part, with PD gains and a reference trajectory with feed-forward.
//
//   e   = [p_ref - p ; log(R_ref R^T)]        (W axes; m, rad)
//   IK: J q̇ = v_ref + Kp e
//   ID: J q̈ + J̇q̇ = a_ref + Kd (v_ref - J q̇) + Kp e

#include "hqp/tasks/task.hpp"

namespace hqp {

enum class FrameTaskMode { Full, Position, Orientation };

struct FrameReference {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      ///< in W (m)
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< R_WF
  Vector6d velocity = Vector6d::Zero();                    ///< linear (m/s), angular (rad/s), W axes
  Vector6d acceleration = Vector6d::Zero();                ///< m/s^2, rad/s^2, W axes
};

class FrameTask final : public Task {
 public:
  /// Throws std::invalid_argument for an unknown frame.
  FrameTask(std::string name, const RobotModel& robot, const std::string& frame,
            FrameTaskMode mode = FrameTaskMode::Full);

  void setGains(double kp, double kd);
  void setGains(const Vector6d& kp, const Vector6d& kd);
  void setReference(const FrameReference& ref) { ref_ = ref; }
  const FrameReference& reference() const { return ref_; }
  FrameTaskMode mode() const { return mode_; }
  int frame() const { return frame_; }

  /// The current placement as a reference (to hold the frame where it is).
  FrameReference currentAsReference(const RobotModel& robot, const RobotData& d) const;

  void compute(const RobotModel& robot, const RobotData& d, double t, Derivative derivative) override;

 private:
  int frame_;
  FrameTaskMode mode_;
  int first_;  // first of the 6 rows used
  FrameReference ref_;
  Vector6d kp_ = Vector6d::Constant(100.0), kd_ = Vector6d::Constant(20.0);
  Eigen::MatrixXd J6_;
};

}  // namespace hqp
