#pragma once
// Obstacle avoidance for one robot geometry and one obstacle (paper eq.
// 23-24): a 1-row inequality on the distance d between them, meant for the
// top of the stack and activated by the state.
//
//   J = uᵀ J_p,   drift = uᵀ (J̇_p q̇ − a_obstacle),   lower = Kp ((d_ref + α) − d) − Kv ḋ,   upper = +∞
//
// u: unit vector from the obstacle's closest point to the robot's; J_p: the
// translation Jacobian of the robot's closest point (fixed on its link this
// tick); ḋ = uᵀ (J_p q̇ − v_obstacle); the change of u is neglected, as in
// the paper. In IK the row bounds ḋ instead:
// uᵀ J_p q̇ ≥ Kp ((d_ref + α) − d) + uᵀ v_obstacle. β rises from 0 at
// d = d_ref + α to 1 at d = d_ref (paper: d_ref = 15 cm, α = 5 cm).

#include <memory>

#include "hqp/robot/collision.hpp"
#include "hqp/tasks/task.hpp"
#include "hqp/transitions/activation.hpp"

namespace hqp {

struct ObstacleSettings {
  double dRef = 0.15;    ///< m: the distance kept
  double buffer = 0.05;  ///< α_c, m: β rises over [d_ref, d_ref + α_c]
  double kp = 400.0;     ///< 1/s^2 (ID), 1/s (IK)
  double kv = 40.0;      ///< 1/s (ID only)
  Profile profile = Profile::Cubic;
  /// β switches to 1 at d_ref + α_c instead of rising through the buffer
  /// (the same task without a continuous transition, for comparisons).
  bool abrupt = false;
};

class ObstacleTask final : public Task {
 public:
  /// `geometry` indexes `collision`. Throws std::invalid_argument for an index
  /// out of range, d_ref < 0, buffer <= 0 or negative gains.
  ObstacleTask(std::string name, const RobotModel& robot, std::shared_ptr<const CollisionModel> collision, int geometry,
               std::shared_ptr<const Obstacle> obstacle, ObstacleSettings settings = {});

  void compute(const RobotModel& robot, const RobotData& d, double t, Derivative derivative) override;
  bool stateDriven() const override { return true; }
  /// From the distance of the last compute() (a Formulation calls compute first).
  double activation(const RobotModel& robot, const RobotData& d) const override;

  /// The closest points of the last compute().
  const Proximity& proximity() const { return prox_; }
  const ObstacleSettings& settings() const { return s_; }

 private:
  std::shared_ptr<const Obstacle> obstacle_;
  DistanceQuery query_;
  int frame_;
  ObstacleSettings s_;
  BufferActivation act_;  // of the distance: 0 at d_ref + α_c, 1 at d_ref
  Proximity prox_;
  Eigen::MatrixXd Jframe_;  // 6 x nv
};

}  // namespace hqp
