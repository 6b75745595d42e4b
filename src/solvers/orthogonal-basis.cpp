#include "hqp/solvers/orthogonal-basis.hpp"

namespace hqp {

void OrthogonalBasis::setup(int n) {
  basis_.setZero(n, n);
  work_.setZero(n);
  rank_ = 0;
}

bool OrthogonalBasis::add(const Eigen::Ref<const Eigen::VectorXd, 0, Eigen::InnerStride<>>& row, double relTol,
                          double absTol) {
  const double norm = row.norm();
  if (norm <= absTol || rank_ >= basis_.cols()) return false;
  work_ = row / norm;
  for (int pass = 0; pass < 2; ++pass)
    for (int j = 0; j < rank_; ++j) work_ -= basis_.col(j).dot(work_) * basis_.col(j);
  const double rest = work_.norm();
  if (rest <= relTol) return false;
  basis_.col(rank_++) = work_ / rest;
  return true;
}

double OrthogonalBasis::removeProjection(Eigen::VectorXd& v) const {
  for (int pass = 0; pass < 2; ++pass)
    for (int j = 0; j < rank_; ++j) v -= basis_.col(j).dot(v) * basis_.col(j);
  return v.norm();
}

void OrthogonalBasis::copyPrefix(const OrthogonalBasis& other, int rank) {
  basis_.leftCols(rank) = other.basis_.leftCols(rank);
  rank_ = rank;
}

}  // namespace hqp
