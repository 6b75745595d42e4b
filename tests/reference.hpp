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
/// With lambda > 0 every level is damped: it minimises ‖A_k x − b_k‖² +
/// λ²‖x‖² (plus the soft holds below) over x = x₀ + N y, N an orthonormal
/// basis of the freedom left, by its normal equations; then the singular
/// directions v of M = A_k N (Eigen's SVD) with σ >= κλ leave N, and the
/// weaker ones (κ > 0) stay in it and are held softly: every later level adds
/// ω (dᵀx − dᵀx_k)², d = N v, ω = (σ/λ)² / (1 − (σ/κλ)²)
/// (NativeSettings::softHold). κ = 0: every direction leaves N.
inline Eigen::VectorXd nullspaceHierarchy(const std::vector<Eigen::MatrixXd>& A, const std::vector<Eigen::VectorXd>& b,
                                          int n, double lambda = 0.0, double kappa = 0.0) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd N = Eigen::MatrixXd::Identity(n, n);
  struct Held {
    Eigen::VectorXd d;
    double c, w;
  };
  std::vector<Held> held;
  for (std::size_t k = 0; k < A.size(); ++k) {
    if (lambda == 0.0) {
      nullspaceStep(A[k], b[k], x, N);
      continue;
    }
    if (A[k].rows() == 0 || N.cols() == 0) continue;
    const Eigen::MatrixXd M = A[k] * N;
    const int q = static_cast<int>(N.cols());
    Eigen::MatrixXd H = M.transpose() * M + lambda * lambda * Eigen::MatrixXd::Identity(q, q);
    Eigen::VectorXd g = M.transpose() * (b[k] - A[k] * x) - lambda * lambda * N.transpose() * x;
    for (const Held& s : held) {
      const Eigen::VectorXd nd = N.transpose() * s.d;
      H += s.w * nd * nd.transpose();
      g -= s.w * nd * (s.d.dot(x) - s.c);
    }
    x += N * H.ldlt().solve(g);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeFullV);
    const Eigen::VectorXd& sv = svd.singularValues();
    const double big = A[k].rowwise().norm().maxCoeff();
    std::vector<int> keep;
    for (int i = 0; i < q; ++i) {
      const double sigma = i < sv.size() ? sv[i] : 0.0;
      const bool direction = sigma > 1e-9 * std::max(1.0, big);
      if (direction && (kappa == 0.0 || sigma >= kappa * lambda)) continue;  // held exactly: leaves N
      keep.push_back(i);
      if (!direction) continue;
      const double r = sigma / (kappa * lambda);
      const Eigen::VectorXd d = N * svd.matrixV().col(i);
      held.push_back({d, d.dot(x), (sigma / lambda) * (sigma / lambda) / (1.0 - r * r)});
    }
    Eigen::MatrixXd next(n, keep.size());
    for (std::size_t j = 0; j < keep.size(); ++j) next.col(j) = N * svd.matrixV().col(keep[j]);
    N = next;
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
