#include "hqp/tasks/frame-task.hpp"

#include <stdexcept>

namespace hqp {

namespace {
int rowsOf(FrameTaskMode m) { return m == FrameTaskMode::Full ? 6 : 3; }
int firstOf(FrameTaskMode m) { return m == FrameTaskMode::Orientation ? 3 : 0; }

// log of a rotation matrix as a rotation vector (rad), allocation-free.
Eigen::Vector3d logRotation(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}
}  // namespace

FrameTask::FrameTask(std::string name, const RobotModel& robot, const std::string& frame, FrameTaskMode mode)
    : Task(std::move(name), rowsOf(mode), robot.nv()),
      frame_(robot.frameId(frame)),
      mode_(mode),
      first_(firstOf(mode)),
      J6_(Eigen::MatrixXd::Zero(6, robot.nv())) {}

void FrameTask::setGains(double kp, double kd) { setGains(Vector6d::Constant(kp), Vector6d::Constant(kd)); }

void FrameTask::setGains(const Vector6d& kp, const Vector6d& kd) {
  if ((kp.array() < 0).any() || (kd.array() < 0).any() || !kp.allFinite() || !kd.allFinite())
    throw std::invalid_argument("FrameTask '" + name() + "': gains must be finite and non-negative");
  kp_ = kp;
  kd_ = kd;
}

FrameReference FrameTask::currentAsReference(const RobotModel& robot, const RobotData& d) const {
  const FramePose X = robot.framePose(d, frame_);
  FrameReference r;
  r.position = X.translation;
  r.rotation = X.rotation;
  return r;
}

void FrameTask::compute(const RobotModel& robot, const RobotData& d, double, Derivative derivative) {
  robot.frameJacobian(d, frame_, J6_);
  const FramePose X = robot.framePose(d, frame_);
  Vector6d e;
  e.head<3>() = ref_.position - X.translation;
  e.tail<3>() = logRotation(ref_.rotation * X.rotation.transpose());
  Vector6d desired;
  if (derivative == Derivative::Velocity) {
    desired = ref_.velocity + kp_.cwiseProduct(e);
    rows_.drift.setZero();
  } else {
    const Vector6d v = robot.frameVelocity(d, frame_);
    desired = ref_.acceleration + kd_.cwiseProduct(ref_.velocity - v) + kp_.cwiseProduct(e);
    rows_.drift = robot.frameDrift(d, frame_).segment(first_, dim());
  }
  const int m = dim();
  rows_.J = J6_.middleRows(first_, m);
  rows_.lower = desired.segment(first_, m);
  rows_.upper = rows_.lower;
  error_ = e.segment(first_, m);
}

}  // namespace hqp
