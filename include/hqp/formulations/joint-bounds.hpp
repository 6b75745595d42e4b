#pragma once
// The URDF's joint position and velocity limits as bounds on a
// formulation's variable, written so that they can always be met: the rows
// of a level right below the hard level and above every task
// (TransitionStack::setTopRows), one per joint that has a limit.
//
// Inverse dynamics (x = q̈), per joint, over the control period dt:
//   velocity  (−v_max − q̇)/T <= q̈ <= (v_max − q̇)/T, T = max(dt,
//             velocityHorizon): the velocity approaches its limit over T
//             and never passes it (a one-tick bound, T = dt, makes the
//             command chatter where the bound meets the torque limits)
//   position  after a step of T = max(dt, positionHorizon) (q' = q + q̇ T +
//             q̈ T²/2, q̇' = q̇ + q̈ T) the joint can still stop before
//             q_max − positionMargin braking at a_b: q̇'² <= 2 a_b (q_max −
//             positionMargin − q'), mirrored at q_min (viability). T > dt
//             makes the bound close in smoothly (a one-tick one chatters at
//             the limit); the margin takes the overshoot that costs.
//             a_b is brakingShare of the deceleration of that joint alone
//             (the others held) that the torque limits allow at this state,
//             min_i (τ_max,i ∓ h_i) / |M_ij|, at least minBraking. Where
//             no q̈ can stop it in time, the bound is the q̈ that comes
//             closest (continuous with the bound where one still can).
// Inverse kinematics (x = q̇):
//   max(−v_max, (q_min − q)/dt) <= q̇ <= min(v_max, (q_max − q)/dt).
//
// A state beyond a limit (a start there, or an overrun the torque limits
// could not prevent): the limit is relaxed to where the joint is and closes
// in again at returnSpeed (never past the URDF limit) as the bounds bring it
// back. Where a joint's velocity and position bounds cannot both hold, its
// row asks for the midpoint of the two. A continuous joint, or one whose
// position limits are not finite, gets the velocity bound only; one without
// a velocity limit (0 or not finite), the position bound only.

#include <string>
#include <vector>

#include "hqp/problem/hierarchy.hpp"
#include "hqp/robot/robot-model.hpp"
#include "hqp/tasks/task.hpp"

namespace hqp {

struct JointBoundSettings {
  bool position = true;           ///< bound the joint positions (viable, see above)
  bool velocity = true;           ///< bound the joint velocities
  double brakingShare = 0.5;      ///< (0, 1]: share of the torque-limited deceleration counted on (ID)
  double minBraking = 1.0;        ///< rad/s² (m/s²) > 0: the deceleration counted on at least (ID)
  double velocityHorizon = 0.05;  ///< s >= 0: how long the velocity takes to approach its limit (ID)
  double positionHorizon = 0.02;  ///< s >= 0: the step the position bound looks ahead over (ID)
  double positionMargin = 0.005;  ///< rad (m) >= 0: the position bound aims this far inside the limit (ID)
  double returnSpeed = 0.2;       ///< rad/s (m/s) >= 0: how fast a relaxed limit closes in again
};

class JointBounds {
 public:
  /// Throws std::invalid_argument for a setting out of range.
  JointBounds(const RobotModel& robot, const JointBoundSettings& settings, Derivative derivative);
  int rows() const { return static_cast<int>(rows_.size()); }
  const JointBoundSettings& settings() const { return settings_; }
  /// The joints that have no position bound here (continuous, or limits
  /// that are not finite), and those without a velocity bound.
  const std::vector<std::string>& withoutPositionBound() const { return noPosition_; }
  const std::vector<std::string>& withoutVelocityBound() const { return noVelocity_; }
  /// Writes the rows' A (unit rows on the joints' velocity indices) into
  /// rows [offset, offset + rows()) of `level`.
  void setRows(Level& level, int offset) const;
  /// Writes this tick's bounds (robot data updated at the state). Allocation-free.
  void fill(const RobotModel& robot, const RobotData& d, double dt, Level& level, int offset);
  /// Forgets the relaxed limits (for a run that starts again elsewhere).
  void reset();

 private:
  struct Row {
    int q = 0, v = 0;
    bool position = false;
    double lower = 0.0, upper = 0.0, vmax = 0.0;  // vmax 0: none
    double relaxedLower = 0.0, relaxedUpper = 0.0;
  };
  JointBoundSettings settings_;
  Derivative derivative_;
  std::vector<Row> rows_;
  std::vector<std::string> noPosition_, noVelocity_;
};

}  // namespace hqp
