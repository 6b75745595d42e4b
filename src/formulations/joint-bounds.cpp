#include "hqp/formulations/joint-bounds.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hqp {

namespace {

// The braking counted on when the torque limits allow any deceleration
// (none given): the bound then is the one-step one.
constexpr double kMaxBraking = 1e4;

// The largest q̈ after which a joint `room` (>= 0) short of its limit,
// moving toward it at v, can still stop before it braking at a (> 0).
// Past stopping (no q̈ can), the q̈ that comes closest, −v/dt − a/2: the
// same value the bound reaches as stopping becomes impossible, so the
// bound is continuous in the state.
double viableUpper(double room, double v, double a, double dt) {
  const double disc = a * (a * dt * dt - 4.0 * v * dt + 8.0 * room);
  return -v / dt - 0.5 * a + (disc > 0.0 ? std::sqrt(disc) / (2.0 * dt) : 0.0);
}

// The deceleration of joint j alone (the others held) that the torque
// limits allow at this state, toward +q̈ (up) and −q̈ (down).
void brakingOf(const RobotModel& robot, const RobotData& d, int j, double& up, double& down) {
  up = down = kInf;
  const Eigen::VectorXd& tau = robot.effortLimit();
  const double scale = std::abs(d.M(j, j));
  for (int i = 0; i < d.M.rows(); ++i) {
    const double m = d.M(i, j);
    if (!(std::abs(m) > 1e-9 * scale) || !std::isfinite(tau[i]) || tau[i] <= 0.0) continue;
    const double s = m > 0 ? 1.0 : -1.0;
    up = std::min(up, (tau[i] - s * d.h[i]) / std::abs(m));
    down = std::min(down, (tau[i] + s * d.h[i]) / std::abs(m));
  }
}

}  // namespace

JointBounds::JointBounds(const RobotModel& robot, const JointBoundSettings& s, Derivative derivative)
    : settings_(s), derivative_(derivative) {
  const auto need = [](bool ok, const char* name, double value, const char* range) {
    if (!ok)
      throw std::invalid_argument(std::string("JointBoundSettings.") + name + " must be " + range + ", got " +
                                  std::to_string(value));
  };
  need(s.brakingShare > 0.0 && s.brakingShare <= 1.0, "brakingShare", s.brakingShare, "in (0, 1]");
  need(s.minBraking > 0.0 && std::isfinite(s.minBraking), "minBraking", s.minBraking, "finite and > 0");
  for (const auto& [name, value] :
       {std::pair{"velocityHorizon", s.velocityHorizon}, std::pair{"positionHorizon", s.positionHorizon},
        std::pair{"positionMargin", s.positionMargin}, std::pair{"returnSpeed", s.returnSpeed}})
    need(value >= 0.0 && std::isfinite(value), name, value, "finite and >= 0");
  for (const JointInfo& j : robot.joints()) {
    if (j.nv != 1) continue;
    Row r;
    r.q = j.idxQ;
    r.v = j.idxV;
    const double lo = robot.positionLower()[j.idxQ], up = robot.positionUpper()[j.idxQ];
    r.position = s.position && j.nq == 1 && std::isfinite(lo) && std::isfinite(up) && lo < up;
    const double margin = std::min(s.positionMargin, 0.25 * (up - lo));  // aimed at, inside the URDF's
    r.lower = lo + margin;
    r.upper = up - margin;
    const double vmax = robot.velocityLimit()[j.idxV];
    r.vmax = s.velocity && std::isfinite(vmax) && vmax > 0.0 ? vmax : 0.0;
    if (!r.position) noPosition_.push_back(j.name);
    if (r.vmax <= 0.0) noVelocity_.push_back(j.name);
    if (r.position || r.vmax > 0.0) rows_.push_back(r);
  }
  reset();
}

void JointBounds::reset() {
  for (Row& r : rows_) {
    r.relaxedLower = -kInf;
    r.relaxedUpper = kInf;
  }
}

void JointBounds::setRows(Level& level, int offset) const {
  level.A.middleRows(offset, rows()).setZero();
  for (int k = 0; k < rows(); ++k) level.A(offset + k, rows_[k].v) = 1.0;
}

void JointBounds::fill(const RobotModel& robot, const RobotData& d, double dt, Level& level, int offset) {
  const double ret = settings_.returnSpeed * dt;
  for (int k = 0; k < rows(); ++k) {
    Row& r = rows_[k];
    const double q = d.q[r.q], v = d.v[r.v];
    double lo = -kInf, up = kInf;
    if (r.vmax > 0.0) {
      const double T = std::max(dt, settings_.velocityHorizon);
      lo = derivative_ == Derivative::Velocity ? -r.vmax : (-r.vmax - v) / T;
      up = derivative_ == Derivative::Velocity ? r.vmax : (r.vmax - v) / T;
    }
    if (r.position) {
      // Beyond a limit: relaxed to the joint's position, closing in again.
      r.relaxedUpper = std::max(r.upper, std::min(r.relaxedUpper - ret, q));
      r.relaxedLower = std::min(r.lower, std::max(r.relaxedLower + ret, q));
      const double roomUp = std::max(0.0, r.relaxedUpper - q), roomDown = std::max(0.0, q - r.relaxedLower);
      if (derivative_ == Derivative::Velocity) {
        up = std::min(up, roomUp / dt);
        lo = std::max(lo, -roomDown / dt);
      } else {
        double brakeUp = kInf, brakeDown = kInf;  // toward +q̈ (stops a fall to q_min), toward −q̈
        brakingOf(robot, d, r.v, brakeUp, brakeDown);
        const auto counted = [&](double a) {
          return std::clamp(settings_.brakingShare * a, settings_.minBraking,
                            std::max(kMaxBraking, settings_.minBraking));
        };
        const double T = std::max(dt, settings_.positionHorizon);
        up = std::min(up, viableUpper(roomUp, v, counted(brakeDown), T));
        lo = std::max(lo, -viableUpper(roomDown, -v, counted(brakeUp), T));
      }
    }
    if (lo > up) lo = up = 0.5 * (lo + up);
    level.lower[offset + k] = lo;
    level.upper[offset + k] = up;
  }
}

}  // namespace hqp
