#include "hqp/sim/plant.hpp"

#include <stdexcept>

namespace hqp {

Plant::Plant(RobotModel robot, const Eigen::VectorXd& q0, const Eigen::VectorXd& v0, PlantSettings settings)
    : robot_(std::move(robot)), data_(robot_.createData()), s_(settings), rng_(settings.seed) {
  if (q0.size() != robot_.nq() || v0.size() != robot_.nv())
    throw std::invalid_argument("Plant: q0 has size " + std::to_string(q0.size()) + " (expected " +
                                std::to_string(robot_.nq()) + "), v0 " + std::to_string(v0.size()) + " (expected " +
                                std::to_string(robot_.nv()) + ")");
  if (!q0.allFinite() || !v0.allFinite()) throw std::invalid_argument("Plant: initial state is not finite");
  if (!(s_.dt > 0)) throw std::invalid_argument("Plant: dt must be > 0");
  if (!(s_.torqueNoise >= 0)) throw std::invalid_argument("Plant: torqueNoise must be >= 0");
  q_ = q0;
  v_ = v0;
  a_.setZero(robot_.nv());
  tau_.setZero(robot_.nv());
  qNext_.setZero(robot_.nq());
  dq_.setZero(robot_.nv());
}

bool Plant::step(const Eigen::Ref<const Eigen::VectorXd>& tau) {
  if (tau.size() != robot_.nv() || !tau.allFinite()) return false;
  tau_ = tau;
  if (s_.torqueNoise > 0)
    for (Eigen::Index i = 0; i < tau_.size(); ++i) tau_[i] += s_.torqueNoise * noise_(rng_);
  if (s_.saturateTorque) tau_ = tau_.cwiseMax(-robot_.effortLimit()).cwiseMin(robot_.effortLimit());
  robot_.forwardDynamics(data_, q_, v_, tau_, a_);
  if (!a_.allFinite()) return false;
  v_ += s_.dt * a_;
  dq_ = s_.dt * v_;
  robot_.integrate(q_, dq_, qNext_);
  q_ = qNext_;
  t_ += s_.dt;
  return true;
}

}  // namespace hqp
