#include "hqp/formulations/inverse-kinematics.hpp"

namespace hqp {

InverseKinematics::InverseKinematics(RobotModel robot, std::vector<StackLevel> levels,
                                     std::unique_ptr<HierarchicalSolver> solver, IkSettings settings)
    : Formulation(robot, std::move(levels), std::move(solver), Order::Velocity,
                  settings.velocityLimits ? robot.nv() : 0, "velocity_limits"),
      settings_(settings) {
  if (settings_.velocityLimits) problem_.levels[0].A.setIdentity();
}

SolveStatus InverseKinematics::step(const Eigen::Ref<const Eigen::VectorXd>& q,
                                    const Eigen::Ref<const Eigen::VectorXd>& v, double t) {
  return assembleAndSolve(q, v, t);
}

void InverseKinematics::fillHard(Level& hard) {
  if (!settings_.velocityLimits) return;
  hard.lower = -robot_.velocityLimit();
  hard.upper = robot_.velocityLimit();
}

}  // namespace hqp
