#include "hqp/formulations/inverse-kinematics.hpp"

namespace hqp {

InverseKinematics::InverseKinematics(RobotModel robot, const std::vector<StackLevel>& levels,
                                     TransitionStack::SolverFactory solver, IkSettings settings)
    : Formulation(robot, levels, std::move(solver), Derivative::Velocity, 0, "hard", settings.jointBounds,
                  settings.period),
      settings_(settings) {}

SolveStatus InverseKinematics::step(const Eigen::Ref<const Eigen::VectorXd>& q,
                                    const Eigen::Ref<const Eigen::VectorXd>& v, double t) {
  return assembleAndSolve(q, v, t);
}

}  // namespace hqp
