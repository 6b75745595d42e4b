#pragma once
// Independent references for the hierarchical solvers, written differently
// from the cascade: the recursive null-space projection (paper eq. 3) and an
// exhaustive enumeration of row states for tiny inequality hierarchies.

#include <Eigen/Dense>
#include <random>
#include <vector>

#include "hqp/problem/hierarchy.hpp"

namespace hqp::test {

/// Orthonormal basis of null(M) by SVD with a relative threshold.
inline Eigen::MatrixXd nullBasis(const Eigen::MatrixXd& M, double tol = 1e-9) {
  const int n = static_cast<int>(M.cols());
  if (M.rows() == 0) return Eigen::MatrixXd::Identity(n, n);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeFullV);
  const auto& s = svd.singularValues();
  int r = 0;
  const double thr = tol * std::max(1.0, s.size() ? s[0] : 0.0);
  for (int i = 0; i < s.size(); ++i) r += s[i] > thr;
  return svd.matrixV().rightCols(n - r);
}

inline Eigen::VectorXd pinvSolve(const Eigen::MatrixXd& M, const Eigen::VectorXd& b, double tol = 1e-9) {
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(M);
  cod.setThreshold(tol);
  return cod.solve(b);
}

/// One step of the recursion: x += N (A N)^+ (b - A x), N <- N null(A N).
inline void nullspaceStep(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, Eigen::VectorXd& x, Eigen::MatrixXd& N) {
  if (A.rows() == 0 || N.cols() == 0) return;
  const Eigen::MatrixXd AN = A * N;
  x += N * pinvSolve(AN, b - A * x);
  N = N * nullBasis(AN);
}

/// Least-norm solution of an equality hierarchy (targets b_k) by recursion.
/// With lambda > 0 every level is damped: x += N (MᵀM + λ²I)⁻¹ Mᵀ (b − A x),
/// M = A N, then N <- N null(M) (the minimiser of ‖M y − c‖² + λ²‖y‖²).
inline Eigen::VectorXd nullspaceHierarchy(const std::vector<Eigen::MatrixXd>& A, const std::vector<Eigen::VectorXd>& b,
                                          int n, double lambda = 0.0) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd N = Eigen::MatrixXd::Identity(n, n);
  for (std::size_t k = 0; k < A.size(); ++k) {
    if (lambda == 0.0) {
      nullspaceStep(A[k], b[k], x, N);
      continue;
    }
    if (A[k].rows() == 0 || N.cols() == 0) continue;
    const Eigen::MatrixXd M = A[k] * N;
    const Eigen::MatrixXd H = M.transpose() * M + lambda * lambda * Eigen::MatrixXd::Identity(N.cols(), N.cols());
    x += N * H.ldlt().solve(M.transpose() * (b[k] - A[k] * x));
    N = N * nullBasis(M);
  }
  return x;
}

struct BruteForceResult {
  Eigen::VectorXd x;
  std::vector<double> residuals;
  bool found = false;
};

/// Exhaustive reference for tiny hierarchies (a feasible hard level allowed).
/// Each row takes one of: inactive, held at lower, held at upper (exact), or
/// (soft rows) violated below/above (least-squares target). For each
/// assignment the point is built by the null-space recursion; among points
/// that satisfy the hard level, the lexicographically smallest residual
/// vector wins, then the smallest norm.
inline BruteForceResult bruteForce(const Hierarchy& h, double tol = 1e-8) {
  struct RowRef {
    int level, row;
  };
  std::vector<RowRef> rows;
  for (int k = 0; k < static_cast<int>(h.levels.size()); ++k)
    for (int i = 0; i < h.levels[k].rows(); ++i) rows.push_back({k, i});
  const int R = static_cast<int>(rows.size());
  // states: 0 inactive, 1 hold lower, 2 hold upper, 3 target lower, 4 target upper
  std::vector<int> st(R, 0);
  BruteForceResult best;
  const int L = static_cast<int>(h.levels.size());
  auto better = [&](const std::vector<double>& r, double norm) {
    if (!best.found) return true;
    for (int k = 0; k < L; ++k) {
      const double d = r[k] - best.residuals[k];
      if (d < -tol * (1 + best.residuals[k])) return true;
      if (d > tol * (1 + best.residuals[k])) return false;
    }
    return norm < best.x.norm() - tol;
  };
  auto valid = [&](int idx, int s) {
    const Level& lv = h.levels[rows[idx].level];
    const double lo = lv.lower[rows[idx].row], up = lv.upper[rows[idx].row];
    if (lo == up) return s == 1 || (s == 3 && !lv.hard);
    if (s == 1 || s == 3) return std::isfinite(lo) && !(s == 3 && lv.hard);
    if (s == 2 || s == 4) return std::isfinite(up) && !(s == 4 && lv.hard);
    return true;
  };
  while (true) {
    bool ok = true;
    for (int i = 0; i < R && ok; ++i) ok = valid(i, st[i]);
    if (ok) {
      Eigen::VectorXd x = Eigen::VectorXd::Zero(h.n);
      Eigen::MatrixXd N = Eigen::MatrixXd::Identity(h.n, h.n);
      int base = 0;
      bool consistent = true;
      for (int k = 0; k < L && consistent; ++k) {
        const Level& lv = h.levels[k];
        for (int phase = 0; phase < 2; ++phase) {  // held rows first, then targets
          std::vector<int> sel;
          for (int i = 0; i < lv.rows(); ++i) {
            const int s = st[base + i];
            if ((phase == 0 && (s == 1 || s == 2)) || (phase == 1 && (s == 3 || s == 4))) sel.push_back(i);
          }
          Eigen::MatrixXd A(sel.size(), h.n);
          Eigen::VectorXd b(sel.size());
          for (std::size_t j = 0; j < sel.size(); ++j) {
            const int s = st[base + sel[j]];
            A.row(j) = lv.A.row(sel[j]);
            b[j] = (s == 1 || s == 3) ? lv.lower[sel[j]] : lv.upper[sel[j]];
          }
          nullspaceStep(A, b, x, N);
          if (phase == 0 && (A * x - b).norm() > 1e-7 * (1 + b.norm())) consistent = false;
        }
        base += lv.rows();
      }
      if (consistent && !(h.hasHardLevel() && residual(h.levels[0], x) > 1e-9)) {
        std::vector<double> r(L);
        for (int k = 0; k < L; ++k) r[k] = residual(h.levels[k], x);
        if (better(r, x.norm())) {
          best.x = x;
          best.residuals = r;
          best.found = true;
        }
      }
    }
    int i = 0;
    while (i < R && ++st[i] == 5) st[i++] = 0;
    if (i == R) break;
  }
  return best;
}

/// Random matrix of a given rank.
inline Eigen::MatrixXd randomMatrix(std::mt19937& rng, int m, int n, int rank = -1) {
  std::normal_distribution<double> N01;
  auto gen = [&](int r, int c) {
    Eigen::MatrixXd M(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) M(i, j) = N01(rng);
    return M;
  };
  if (rank < 0 || rank >= std::min(m, n)) return gen(m, n);
  return gen(m, rank) * gen(rank, n);
}

inline Eigen::VectorXd randomVector(std::mt19937& rng, int m, double scale = 1.0) {
  std::normal_distribution<double> N01;
  Eigen::VectorXd v(m);
  for (int i = 0; i < m; ++i) v[i] = scale * N01(rng);
  return v;
}

}  // namespace hqp::test
