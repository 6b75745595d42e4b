#include "hqp/solvers/orthogonal-basis.hpp"

#include <cmath>

#include "householder.hpp"

namespace hqp {

void OrthogonalBasis::setup(int n) {
  basis_.setZero(n, n);
  work_.setZero(n);
  rank_ = 0;
}

bool OrthogonalBasis::add(const Eigen::Ref<const Eigen::VectorXd, 0, Eigen::InnerStride<>>& row, double relTol,
                          double absTol) {
  // Raw loops and householder::dot: n is a few to a few tens, where Eigen's
  // expressions on dynamic vectors cost more in dispatch than in arithmetic.
  const int n = static_cast<int>(basis_.rows());
  double* w = work_.data();
  for (int i = 0; i < n; ++i) w[i] = row[i];
  const double norm = std::sqrt(householder::dot(w, w, n));
  if (!(norm > absTol) || rank_ >= basis_.cols()) return false;
  const double inv = 1.0 / norm;
  for (int i = 0; i < n; ++i) w[i] *= inv;
  // A second pass only where the first cancelled much of w ("twice is
  // enough": a pass that keeps more than 1/√2 of the norm leaves w
  // orthogonal to rounding); a rank decision near relTol always has both.
  double rest = 1.0;
  for (int pass = 0; pass < 2; ++pass) {
    for (int j = 0; j < rank_; ++j) {
      const double* b = basis_.data() + static_cast<long>(j) * n;
      const double d = householder::dot(b, w, n);
      for (int i = 0; i < n; ++i) w[i] -= d * b[i];
    }
    const double before = rest;
    rest = std::sqrt(householder::dot(w, w, n));
    if (rank_ == 0 || rest > 0.7071 * before) break;
  }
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
