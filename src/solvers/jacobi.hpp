#pragma once
// One-sided (Hestenes) Jacobi on raw column-major storage: turns the columns
// of F (rows x cols) into mutually orthogonal ones spanning the same space,
// F := F J with J orthogonal. The columns then are σ_j v_j: the singular
// values of F and its left singular vectors. Allocation-free, at most
// `maxSweeps` sweeps over the column pairs. Internal to src/solvers.

#include <algorithm>
#include <cmath>

#include "householder.hpp"

namespace hqp::jacobi {

/// Returns the number of sweeps made (maxSweeps when not converged: the
/// columns are then orthogonal to the precision those sweeps reached).
/// V (vrows x cols, leading dimension ldv), when given, gets the same
/// rotations: V := V J (from the identity: the right singular vectors).
inline int orthogonaliseColumns(double* F, int ld, int rows, int cols, double* V = nullptr, int ldv = 0, int vrows = 0,
                                int maxSweeps = 30) {
  constexpr double eps = 1e-15;
  // Columns this small against the largest are zero to rounding: rotating
  // them cannot make them orthogonal to more digits.
  double biggest = 0.0;
  for (int c = 0; c < cols; ++c) {
    const double* f = F + static_cast<long>(c) * ld;
    biggest = std::max(biggest, householder::dot(f, f, rows));
  }
  const double negligible = 1e-28 * biggest;
  for (int sweep = 0; sweep < maxSweeps; ++sweep) {
    bool rotated = false;
    for (int p = 0; p + 1 < cols; ++p) {
      double* fp = F + static_cast<long>(p) * ld;
      for (int q = p + 1; q < cols; ++q) {
        double* fq = F + static_cast<long>(q) * ld;
        const double a = householder::dot(fp, fp, rows), b = householder::dot(fq, fq, rows);
        const double g = householder::dot(fp, fq, rows);
        if (a <= negligible || b <= negligible || !(std::abs(g) > eps * std::sqrt(a * b))) continue;
        rotated = true;
        const double zeta = (b - a) / (2.0 * g);
        const double t = (zeta >= 0.0 ? 1.0 : -1.0) / (std::abs(zeta) + std::sqrt(1.0 + zeta * zeta));
        const double c = 1.0 / std::sqrt(1.0 + t * t), s = c * t;
        for (int i = 0; i < rows; ++i) {
          const double u = fp[i], v = fq[i];
          fp[i] = c * u - s * v;
          fq[i] = s * u + c * v;
        }
        if (V == nullptr) continue;
        double* vp = V + static_cast<long>(p) * ldv;
        double* vq = V + static_cast<long>(q) * ldv;
        for (int i = 0; i < vrows; ++i) {
          const double u = vp[i], v = vq[i];
          vp[i] = c * u - s * v;
          vq[i] = s * u + c * v;
        }
      }
    }
    if (!rotated) return sweep + 1;
  }
  return maxSweeps;
}

}  // namespace hqp::jacobi
