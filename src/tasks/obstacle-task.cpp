#include "hqp/tasks/obstacle-task.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hqp {

ObstacleTask::ObstacleTask(std::string name, const RobotModel& robot, std::shared_ptr<const CollisionModel> collision,
                           int geometry, std::shared_ptr<const Obstacle> obstacle, ObstacleSettings settings)
    : Task(std::move(name), 1, robot.nv()),
      obstacle_(obstacle),
      query_(collision ? collision->query(geometry, std::move(obstacle))
                       : throw std::invalid_argument("ObstacleTask: null collision model")),
      s_(settings),
      act_(BufferActivation(settings.dRef + settings.buffer, settings.dRef, settings.profile)
               .switchedAt(settings.abrupt, settings.dRef + settings.buffer)),
      Jframe_(Eigen::MatrixXd::Zero(6, robot.nv())) {
  const std::string who = "ObstacleTask '" + this->name() + "': ";
  if (!(s_.dRef >= 0) || !(s_.buffer > 0) || !std::isfinite(s_.dRef + s_.buffer))
    throw std::invalid_argument(who + "d_ref must be >= 0 and the buffer > 0");
  if (!(s_.kp >= 0) || !(s_.kv >= 0)) throw std::invalid_argument(who + "gains must be >= 0");
  frame_ = collision->frame(geometry);
  rows_.upper.setConstant(std::numeric_limits<double>::infinity());
}

void ObstacleTask::compute(const RobotModel& robot, const RobotData& d, double t, Derivative derivative) {
  prox_ = query_.compute(d, t);
  const Eigen::Vector3d& u = prox_.normal;
  const FramePose X = robot.framePose(d, frame_);
  const Eigen::Vector3d r = prox_.robotPoint - X.translation;  // frame origin to the closest point
  robot.frameJacobian(d, frame_, Jframe_);
  // ṗ = v + ω × r, and u · (ω × r) = ω · (r × u): uᵀ J_p = uᵀ J_v + (r × u)ᵀ J_ω.
  const Eigen::Vector3d rxu = r.cross(u);
  rows_.J.row(0).noalias() = u.transpose() * Jframe_.topRows<3>() + rxu.transpose() * Jframe_.bottomRows<3>();
  const Eigen::Vector3d vObstacle = obstacle_->velocity(t);
  const double ddot = rows_.J.row(0).dot(d.v) - u.dot(vObstacle);
  const double edge = s_.dRef + s_.buffer;
  if (derivative == Derivative::Acceleration) {
    const Vector6d a = robot.frameDrift(d, frame_);
    const Vector6d v = robot.frameVelocity(d, frame_);
    const Eigen::Vector3d w = v.tail<3>();
    const Eigen::Vector3d ap = a.head<3>() + a.tail<3>().cross(r) + w.cross(w.cross(r));
    rows_.drift[0] = u.dot(ap - obstacle_->acceleration(t));
    rows_.lower[0] = s_.kp * (edge - prox_.distance) - s_.kv * ddot;
  } else {
    rows_.drift[0] = 0.0;
    rows_.lower[0] = s_.kp * (edge - prox_.distance) + u.dot(vObstacle);
  }
  error_[0] = std::max(0.0, s_.dRef - prox_.distance);
}

double ObstacleTask::activation(const RobotModel&, const RobotData&) const { return act_.at(prox_.distance); }

}  // namespace hqp
