#pragma once
// Singularity avoidance by splitting a task (paper eq. 20-22): the rows of
// a task T are rotated into the basis of its task space given by the
// eigenvectors of J Jᵀ (its left singular vectors), ordered by singular
// value. The weakest direction is the singular part, the rest the
// non-singular part; both stay in T's level, and the singular part is
// removed continuously (β from 1 to 0) as the manipulability
// w = √det(J Jᵀ) falls through a buffer [wOff, wOn] (paper: 0.005-0.02).
// The basis is kept continuous between ticks while the singular part is
// (partly) off: each direction follows the closest eigenvector of the
// previous tick, with the same sign, even when singular values cross (an
// SVD split; the paper's QR split with column pivoting can reorder). While
// it is fully on (w >= wOn) the split changes nothing, and the basis is
// re-sorted by singular value.

#include <memory>

#include "hqp/tasks/task.hpp"
#include "hqp/transitions/activation.hpp"

namespace hqp {

struct SingularitySettings {
  double wOff = 0.005;  ///< manipulability at and below which the singular part is off (β = 0)
  double wOn = 0.02;    ///< at and above which it is fully on (β = 1)
  Profile profile = Profile::Cubic;
  bool abrupt = false;  ///< β switches at wOn instead (for comparisons)
};

/// The shared split: computes the base task once per state and rotates it.
class SingularitySplit {
 public:
  /// base: the task to split (dim m <= 6). Throws for m > 6 or m < 2.
  SingularitySplit(std::shared_ptr<Task> base, SingularitySettings settings = {});
  /// Computes the base task and the basis at the state of `d` (once per
  /// state: repeated calls with the same q, v and t reuse it).
  void update(const RobotModel& robot, const RobotData& d, double t, Derivative derivative);
  /// Sizes the state it remembers for `robot` (nq may differ from nv), so
  /// that update() allocates nothing; the parts call it.
  void prepare(const RobotModel& robot);
  double manipulability() const { return w_; }
  double activation() const;
  const Task& base() const { return *base_; }
  /// (m x m) orthonormal, columns ordered by decreasing singular value.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>& basis() const { return U_; }
  int dim() const { return base_->dim(); }

 private:
  std::shared_ptr<Task> base_;
  SingularitySettings s_;
  BufferActivation act_;  // of the manipulability: 0 at wOff, 1 at wOn
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6> U_, Uprev_, JJt_;
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1> sigma2_;
  bool havePrev_ = false;
  double w_ = 0.0;
  Eigen::VectorXd lastQ_, lastV_;
  double lastT_ = -1e300;
};

/// One part of a split task: the non-singular rows (m − 1) or the singular
/// row (1, state-driven: its β follows the manipulability).
class SingularityPartTask final : public Task {
 public:
  SingularityPartTask(std::string name, const RobotModel& robot, std::shared_ptr<SingularitySplit> split,
                      bool singular);
  void compute(const RobotModel& robot, const RobotData& d, double t, Derivative derivative) override;
  bool stateDriven() const override { return singular_; }
  double activation(const RobotModel& robot, const RobotData& d) const override;

 private:
  std::shared_ptr<SingularitySplit> split_;
  bool singular_;
};

}  // namespace hqp
