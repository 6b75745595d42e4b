#include "hqp/formulations/inverse-dynamics.hpp"

#include <stdexcept>

namespace hqp {

namespace {
int hardRowsOf(const RobotModel& robot, const IdSettings& s) {
  if (s.accelerationLimit.size() != 0 && s.accelerationLimit.size() != robot.nv())
    throw std::invalid_argument("IdSettings.accelerationLimit has size " + std::to_string(s.accelerationLimit.size()) +
                                ", expected nv = " + std::to_string(robot.nv()));
  return (s.torqueLimits ? robot.nv() : 0) + static_cast<int>(s.accelerationLimit.size());
}
}  // namespace

InverseDynamics::InverseDynamics(RobotModel robot, const std::vector<StackLevel>& levels,
                                 TransitionStack::SolverFactory solver, IdSettings settings)
    : Formulation(robot, levels, std::move(solver), Derivative::Acceleration, hardRowsOf(robot, settings),
                  "torque_limits", settings.jointBounds, settings.period),
      settings_(std::move(settings)),
      tau_(Eigen::VectorXd::Zero(robot_.nv())) {
  const int nv = robot_.nv();
  if (settings_.accelerationLimit.size()) {
    const int r0 = settings_.torqueLimits ? nv : 0;
    Level& hard = stack_.hardRows();
    hard.A.middleRows(r0, nv).setIdentity();
    hard.lower.segment(r0, nv) = -settings_.accelerationLimit;
    hard.upper.segment(r0, nv) = settings_.accelerationLimit;
  }
}

SolveStatus InverseDynamics::step(const Eigen::Ref<const Eigen::VectorXd>& q,
                                  const Eigen::Ref<const Eigen::VectorXd>& v, double t) {
  const SolveStatus s = assembleAndSolve(q, v, t);
  tau_.noalias() = data_.M * stack_.x();
  tau_ += data_.h;
  return s;
}

void InverseDynamics::fillHard(Level& hard) {
  if (!settings_.torqueLimits) return;
  const int nv = robot_.nv();
  hard.A.topRows(nv) = data_.M;
  hard.lower.head(nv) = -robot_.effortLimit() - data_.h;
  hard.upper.head(nv) = robot_.effortLimit() - data_.h;
}

}  // namespace hqp
