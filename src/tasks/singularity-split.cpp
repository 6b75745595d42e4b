#include "hqp/tasks/singularity-split.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <stdexcept>
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-task.hpp"

namespace hqp {

SingularitySplit::SingularitySplit(std::shared_ptr<Task> base, SingularitySettings settings)
    : base_(std::move(base)),
      s_(settings),
      act_(BufferActivation(settings.wOff, settings.wOn, settings.profile).switchedAt(settings.abrupt, settings.wOn)) {
  if (!base_) throw std::invalid_argument("SingularitySplit: null task");
  if (!dynamic_cast<FrameTask*>(base_.get()) && !dynamic_cast<JointTask*>(base_.get()))
    throw std::invalid_argument("SingularitySplit: task '" + base_->name() +
                                "' must be an equality task (FrameTask or JointTask): its rows are rotated");
  const int m = base_->dim();
  if (m < 2 || m > 6)
    throw std::invalid_argument("SingularitySplit: task '" + base_->name() + "' has " + std::to_string(m) +
                                " rows; 2 to 6 can be split");
  if (!(s_.wOff >= 0) || !(s_.wOn > s_.wOff)) throw std::invalid_argument("SingularitySplit: need 0 <= wOff < wOn");
  U_.setIdentity(m, m);
  Uprev_.setIdentity(m, m);
  JJt_.setZero(m, m);
  sigma2_.setZero(m);
  lastQ_.setZero(base_->rows().J.cols());
  lastV_.setZero(base_->rows().J.cols());
}

void SingularitySplit::prepare(const RobotModel& robot) {
  if (lastQ_.size() != robot.nq()) lastQ_.setZero(robot.nq());
  if (lastV_.size() != robot.nv()) lastV_.setZero(robot.nv());
}

void SingularitySplit::update(const RobotModel& robot, const RobotData& d, double t, Derivative derivative) {
  if (havePrev_ && t == lastT_ && d.q == lastQ_ && d.v == lastV_) return;  // the other part asked already
  base_->compute(robot, d, t, derivative);
  const auto& J = base_->rows().J;
  const int m = dim();
  JJt_.noalias() = J * J.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>> es(JJt_);
  w_ = std::sqrt(std::max(0.0, JJt_.determinant()));
  const bool fullyOn = activation() >= 1.0;
  if (!havePrev_ || fullyOn) {
    // Far from the singularity every part is plain, so any orthonormal basis
    // gives the same command: order by singular value, strongest first.
    for (int i = 0; i < m; ++i) U_.col(i) = es.eigenvectors().col(m - 1 - i);
  } else {
    // Near it, follow the previous basis: each previous direction takes the
    // unused eigenvector closest to it (singular values may cross).
    unsigned used = 0;
    for (int i = 0; i < m; ++i) {
      int best = -1;
      double bestDot = -1.0;
      for (int j = 0; j < m; ++j) {
        if (used & (1u << j)) continue;
        const double c = std::abs(es.eigenvectors().col(j).dot(Uprev_.col(i)));
        if (c > bestDot) {
          bestDot = c;
          best = j;
        }
      }
      used |= 1u << best;
      U_.col(i) = es.eigenvectors().col(best);
    }
  }
  if (havePrev_)
    for (int i = 0; i < m; ++i)
      if (U_.col(i).dot(Uprev_.col(i)) < 0) U_.col(i) = -U_.col(i);
  for (int i = 0; i < m; ++i) sigma2_[i] = (JJt_ * U_.col(i)).dot(U_.col(i));
  Uprev_ = U_;
  havePrev_ = true;
  lastQ_ = d.q;
  lastV_ = d.v;
  lastT_ = t;
}

double SingularitySplit::activation() const { return act_.at(w_); }

SingularityPartTask::SingularityPartTask(std::string name, const RobotModel& robot,
                                         std::shared_ptr<SingularitySplit> split, bool singular)
    : Task(std::move(name), singular ? 1 : (split ? split->dim() - 1 : 0), robot.nv()),
      split_(std::move(split)),
      singular_(singular) {
  if (!split_) throw std::invalid_argument("SingularityPartTask: null split");
  split_->prepare(robot);
}

void SingularityPartTask::compute(const RobotModel& robot, const RobotData& d, double t, Derivative derivative) {
  split_->update(robot, d, t, derivative);
  const TaskRows& b = split_->base().rows();
  const int m = split_->dim();
  const auto Q = singular_ ? split_->basis().rightCols(1) : split_->basis().leftCols(m - 1);
  rows_.J.noalias() = Q.transpose() * b.J;
  rows_.drift.noalias() = Q.transpose() * b.drift;
  rows_.lower.noalias() = Q.transpose() * b.lower;  // the base task is an equality task: lower == upper
  rows_.upper = rows_.lower;
  error_.noalias() = Q.transpose() * split_->base().error();
}

double SingularityPartTask::activation(const RobotModel&, const RobotData&) const { return split_->activation(); }

}  // namespace hqp
