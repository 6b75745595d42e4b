#include "hqp/sim/plant.hpp"

#include <Eigen/Geometry>
#include <stdexcept>

namespace hqp {

Plant::Plant(const char* who, RobotModel robot, const Eigen::VectorXd& q0, const Eigen::VectorXd& v0,
             PlantSettings settings)
    : robot_(std::move(robot)), s_(settings), rng_(settings.seed) {
  const std::string w = who;
  if (q0.size() != robot_.nq() || v0.size() != robot_.nv())
    throw std::invalid_argument(w + ": q0 has size " + std::to_string(q0.size()) + " (expected " +
                                std::to_string(robot_.nq()) + "), v0 " + std::to_string(v0.size()) + " (expected " +
                                std::to_string(robot_.nv()) + ")");
  if (!q0.allFinite() || !v0.allFinite()) throw std::invalid_argument(w + ": initial state is not finite");
  if (!(s_.dt > 0)) throw std::invalid_argument(w + ": dt must be > 0");
  if (!(s_.torqueNoise >= 0)) throw std::invalid_argument(w + ": torqueNoise must be >= 0");
  q_ = q0;
  v_ = v0;
  a_.setZero(robot_.nv());
  tau_.setZero(robot_.nv());
}

bool Plant::takeTorque(const Eigen::Ref<const Eigen::VectorXd>& tau) {
  if (tau.size() != robot_.nv() || !tau.allFinite()) return false;
  tau_ = tau;
  if (s_.torqueNoise > 0)
    for (Eigen::Index i = 0; i < tau_.size(); ++i) tau_[i] += s_.torqueNoise * noise_(rng_);
  if (s_.saturateTorque) tau_ = tau_.cwiseMax(-robot_.effortLimit()).cwiseMin(robot_.effortLimit());
  return true;
}

AbaPlant::AbaPlant(RobotModel robot, const Eigen::VectorXd& q0, const Eigen::VectorXd& v0, PlantSettings settings)
    : Plant("Plant", std::move(robot), q0, v0, settings), data_(robot_.createData()) {
  qNext_.setZero(robot_.nq());
  dq_.setZero(robot_.nv());
}

bool AbaPlant::step(const Eigen::Ref<const Eigen::VectorXd>& tau) {
  if (!takeTorque(tau)) return false;
  if (holds_.empty()) {
    robot_.forwardDynamics(data_, q_, v_, tau_, a_);
  } else {
    robot_.update(data_, q_, v_);
    for (const Hold& h : holds_) {
      robot_.frameJacobian(data_, h.id, J6_);
      const FramePose X = robot_.framePose(data_, h.id);
      Vector6d e;
      e.head<3>() = X.translation - h.position;
      const Eigen::AngleAxisd aa(X.rotation * h.rotation.transpose());
      e.tail<3>() = aa.angle() * aa.axis();
      const Vector6d drift = robot_.frameDrift(data_, h.id);
      const Vector6d vel = robot_.frameVelocity(data_, h.id);
      J_.middleRows(h.offset, h.rows) = J6_.topRows(h.rows);
      gamma_.segment(h.offset, h.rows) = (drift + s_.holdKd * vel + s_.holdKp * e).head(h.rows);
    }
    robot_.constrainedDynamics(data_, q_, v_, tau_, J_, gamma_, a_, lambda_, 1e-12);
  }
  if (!a_.allFinite()) return false;
  v_ += s_.dt * a_;
  dq_ = s_.dt * v_;
  robot_.integrate(q_, dq_, qNext_);
  q_ = qNext_;
  t_ += s_.dt;
  return true;
}

int AbaPlant::holdIndex(const std::string& frame) const {
  for (std::size_t i = 0; i < holds_.size(); ++i)
    if (holds_[i].frame == frame) return static_cast<int>(i);
  return -1;
}

void AbaPlant::sizeHolds() {
  int m = 0;
  for (Hold& h : holds_) {
    h.offset = m;
    m += h.rows;
  }
  J_.setZero(m, robot_.nv());
  J6_.setZero(6, robot_.nv());
  gamma_.setZero(m);
  lambda_.setZero(m);
}

void AbaPlant::hold(const std::string& frame, bool sixD) {
  if (holdIndex(frame) >= 0) throw std::invalid_argument("Plant: frame '" + frame + "' is held already");
  const int id = robot_.frameId(frame);
  robot_.update(data_, q_, v_);
  const FramePose X = robot_.framePose(data_, id);
  holds_.push_back({frame, id, sixD ? 6 : 3, 0, X.translation, X.rotation});
  sizeHolds();
}

void AbaPlant::release(const std::string& frame) {
  const int i = holdIndex(frame);
  if (i < 0) throw std::invalid_argument("Plant: frame '" + frame + "' is not held");
  holds_.erase(holds_.begin() + i);
  sizeHolds();
}

bool AbaPlant::held(const std::string& frame) const { return holdIndex(frame) >= 0; }

Eigen::VectorXd AbaPlant::heldForce(const std::string& frame) const {
  const int i = holdIndex(frame);
  if (i < 0) throw std::invalid_argument("Plant: frame '" + frame + "' is not held");
  return lambda_.segment(holds_[i].offset, holds_[i].rows);
}

}  // namespace hqp
