#include "hqp/formulations/inverse-kinematics.hpp"

namespace hqp {

InverseKinematics::InverseKinematics(RobotModel robot, const std::vector<StackLevel>& levels,
                                     TransitionStack::SolverFactory solver, IkSettings settings)
    : Formulation(robot, levels, std::move(solver), Order::Velocity,
                  settings.velocityLimits ? robot.nv() : 0, "velocity_limits"),
      settings_(settings) {
  if (settings_.velocityLimits) stack_.hardRows().A.setIdentity();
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
