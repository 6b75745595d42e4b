#include "hqp/solvers/orthogonal-basis.hpp"

#include <cmath>

namespace hqp {

void OrthogonalBasis::setup(int n) {
  basis_.setZero(n, n);
  work_.setZero(n);
  rank_ = 0;
}

bool OrthogonalBasis::add(const Eigen::Ref<const Eigen::VectorXd, 0, Eigen::InnerStride<>>& row, double relTol,
                          double absTol) {
  // Plain loops: n is a few to a few tens, where Eigen's expressions on
  // dynamic vectors cost more in dispatch than in arithmetic.
  const int n = static_cast<int>(basis_.rows());
  const long stride = row.innerStride();
  const double* r = row.data();
  double* w = work_.data();
  double sq = 0.0;
  for (int i = 0; i < n; ++i) {
    w[i] = r[i * stride];
    sq += w[i] * w[i];
  }
  const double norm = std::sqrt(sq);
  if (!(norm > absTol) || rank_ >= basis_.cols()) return false;
  const double inv = 1.0 / norm;
  for (int i = 0; i < n; ++i) w[i] *= inv;
  for (int pass = 0; pass < 2; ++pass)
    for (int j = 0; j < rank_; ++j) {
      const double* b = basis_.data() + static_cast<long>(j) * n;
      double d = 0.0;
      for (int i = 0; i < n; ++i) d += b[i] * w[i];
      for (int i = 0; i < n; ++i) w[i] -= d * b[i];
    }
  sq = 0.0;
  for (int i = 0; i < n; ++i) sq += w[i] * w[i];
  const double rest = std::sqrt(sq);
  if (rest <= relTol) return false;
  double* out = basis_.data() + static_cast<long>(rank_++) * n;
  for (int i = 0; i < n; ++i) out[i] = w[i] / rest;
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
