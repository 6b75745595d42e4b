#pragma once
// Joint-limit avoidance for one joint (paper eq. 19): a 1-row inequality on
// that joint, meant for the top of the stack and activated by the state.
//
//   lower = Kp ((q_min + α) − q) − Kv q̇   if q < q_min + α,  else −a_max
//   upper = Kp ((q_max − α) − q) − Kv q̇   if q > q_max − α,  else +a_max
//
// (ID, accelerations; in IK the same without the Kv term, with ±v_max.)
// a_max = τ_max / M_ii(q): the acceleration the joint's own torque limit can
// give its own inertia, so the default comes from the robot, not a constant.
// β = profile of how deep q is in the buffer of width α: 0 at its edge, 1 at
// the limit. A Formulation sets it every tick (stateDriven()).

#include <limits>

#include "hqp/tasks/task.hpp"
#include "hqp/transitions/activation.hpp"

namespace hqp {

struct JointLimitSettings {
  double buffer = 0.0872664626;  ///< α, rad (5°, the paper's)
  double kp = 400.0;             ///< 1/s^2
  double kv = 40.0;              ///< 1/s
  Profile profile = Profile::Cubic;
  /// β switches to 1 at the buffer's edge instead of rising through it:
  /// the same task without a continuous transition (for comparisons).
  bool abrupt = false;
};

class JointLimitTask final : public Task {
 public:
  /// Limits default to the URDF's; pass lower/upper (rad) to narrow them.
  /// Throws std::invalid_argument for an unknown joint, lower >= upper, a
  /// buffer wider than half the range, or negative gains.
  JointLimitTask(std::string name, const RobotModel& robot, const std::string& joint, JointLimitSettings settings = {},
                 double lower = kInfinity, double upper = kInfinity);

  void compute(const RobotModel& robot, const RobotData& d, double t, Derivative derivative) override;
  bool stateDriven() const override { return true; }
  double activation(const RobotModel& robot, const RobotData& d) const override;

  double lowerLimit() const { return qmin_; }
  double upperLimit() const { return qmax_; }
  int jointIndex() const { return iv_; }

  static constexpr double kInfinity = std::numeric_limits<double>::infinity();

 private:
  int iq_, iv_;
  double qmin_, qmax_, vmax_, taumax_;
  JointLimitSettings s_;
  BufferActivation act_;  // of the depth in the buffer: 0 at its edge, 1 at the limit
};

}  // namespace hqp
