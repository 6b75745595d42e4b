#include "hqp/formulations/inverse-dynamics.hpp"

#include <stdexcept>

namespace hqp {

namespace {
// Hard rows: the unactuated base's six (floating base), the actuated
// joints' torque limits, the acceleration limits.
int baseRowsOf(const RobotModel& robot) { return robot.floatingBase() ? 6 : 0; }
int torqueRowsOf(const RobotModel& robot, const IdSettings& s) { return s.torqueLimits ? robot.actuatedDofs() : 0; }

int hardRowsOf(const RobotModel& robot, const IdSettings& s) {
  if (s.accelerationLimit.size() != 0 && s.accelerationLimit.size() != robot.nv())
    throw std::invalid_argument("IdSettings.accelerationLimit has size " + std::to_string(s.accelerationLimit.size()) +
                                ", expected nv = " + std::to_string(robot.nv()));
  return baseRowsOf(robot) + torqueRowsOf(robot, s) + static_cast<int>(s.accelerationLimit.size());
}

const char* hardNameOf(const RobotModel& robot, const IdSettings& s) {
  return !s.torqueLimits && robot.floatingBase() ? "base_dynamics" : "torque_limits";
}
}  // namespace

InverseDynamics::InverseDynamics(RobotModel robot, const std::vector<StackLevel>& levels,
                                 TransitionStack::SolverFactory solver, IdSettings settings)
    : Formulation(robot, levels, std::move(solver), Derivative::Acceleration, hardRowsOf(robot, settings),
                  hardNameOf(robot, settings), settings.jointBounds, settings.period),
      settings_(std::move(settings)),
      tau_(Eigen::VectorXd::Zero(robot_.nv())) {
  const int nv = robot_.nv();
  if (settings_.accelerationLimit.size()) {
    const int r0 = baseRowsOf(robot_) + torqueRowsOf(robot_, settings_);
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
  tau_.head(baseRowsOf(robot_)).setZero();  // held by the hard rows; the base has no actuator
  return s;
}

void InverseDynamics::fillHard(Level& hard) {
  const int base = baseRowsOf(robot_), joints = torqueRowsOf(robot_, settings_);
  if (base > 0) {
    hard.A.topRows(base) = data_.M.topRows(base);
    hard.lower.head(base) = -data_.h.head(base);
    hard.upper.head(base) = -data_.h.head(base);
  }
  if (joints > 0) {
    hard.A.middleRows(base, joints) = data_.M.bottomRows(joints);
    hard.lower.segment(base, joints) = -robot_.effortLimit().tail(joints) - data_.h.tail(joints);
    hard.upper.segment(base, joints) = robot_.effortLimit().tail(joints) - data_.h.tail(joints);
  }
}

}  // namespace hqp
