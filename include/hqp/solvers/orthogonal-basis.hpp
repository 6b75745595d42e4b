#pragma once
// An orthonormal basis grown one row at a time (modified Gram-Schmidt, a
// second pass where the first cancelled more than 1 − 1/√2 of the norm).
// Used to count the rank a level adds to the levels above it, and to
// pick a linearly independent subset of equality rows. Allocation-free after
// setup().

#include <Eigen/Core>

namespace hqp {

class OrthogonalBasis {
 public:
  void setup(int n);
  void clear() { rank_ = 0; }
  /// Adds `row` (size n) if it is independent of the basis: its component
  /// orthogonal to the basis has norm > relTol * ||row|| (and ||row|| > absTol).
  /// Returns whether it was added.
  bool add(const Eigen::Ref<const Eigen::VectorXd, 0, Eigen::InnerStride<>>& row, double relTol = 1e-9,
           double absTol = 1e-12);
  int rank() const { return rank_; }
  /// Becomes the first `rank` directions of `other` (same dimension).
  void copyPrefix(const OrthogonalBasis& other, int rank);
  /// Keeps its own first `rank` (<= rank()) directions.
  void truncate(int rank) { rank_ = rank < rank_ ? rank : rank_; }
  int dim() const { return static_cast<int>(basis_.rows()); }
  /// v minus its projection on the basis (applied twice); returns the norm left.
  double removeProjection(Eigen::VectorXd& v) const;
  /// Columns 0..rank()-1: the orthonormal directions.
  const Eigen::MatrixXd& directions() const { return basis_; }

 private:
  Eigen::MatrixXd basis_;  // (n x n), columns 0..rank-1 are orthonormal
  Eigen::VectorXd work_;   // (n)
  int rank_ = 0;
};

}  // namespace hqp
