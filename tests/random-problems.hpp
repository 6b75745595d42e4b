#pragma once
// Random hierarchies of every kind the solvers must handle, from a seed:
// equality, inequality (boxes, one-sided) and free rows; zero rows,
// duplicate rows, rank-deficient levels, levels conflicting with higher
// ones, scales over several decades, an optional hard box level (feasible,
// or rarely infeasible). Shared by the solver tests and `make stress`.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "hqp/problem/hierarchy.hpp"

namespace hqp::test {

struct RandomProblemSettings {
  int maxN = 12;
  int maxLevels = 5;
  int maxRows = 6;
  double maxLogScale = 3.0;     ///< rows scaled by 10^u, u uniform in [-maxLogScale, maxLogScale]
  double infeasibleHard = 0.0;  ///< probability of a hard level that cannot hold
};

/// What kind of degeneracy a problem got (for reports).
struct RandomProblemInfo {
  bool hard = false, hardInfeasible = false, zeroRow = false, duplicate = false, rankDeficient = false,
       conflict = false, scaled = false;
};

inline Hierarchy randomProblem(std::mt19937& rng, const RandomProblemSettings& s = {},
                               RandomProblemInfo* info = nullptr) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 99);
  RandomProblemInfo inf;
  const int n = 1 + static_cast<int>(rng() % static_cast<unsigned>(s.maxN));
  Hierarchy h(n);
  Eigen::VectorXd x0(n);  // a point the hard level admits
  for (int i = 0; i < n; ++i) x0[i] = U(rng);
  inf.hard = pick(rng) < 50;
  if (inf.hard) {
    Level& box = h.addLevel("hard", n, true);
    box.A.setIdentity();
    for (int i = 0; i < n; ++i) {
      box.lower[i] = std::min(-1.5, x0[i] - 0.5);
      box.upper[i] = std::max(1.5, x0[i] + 0.5);
      if (pick(rng) < 10) box.upper[i] = kInf;
    }
    if (U(rng) < 2.0 * s.infeasibleHard - 1.0) {  // an extra row contradicting the box
      inf.hardInfeasible = true;
      Level& hard = h.levels[0];
      Level grown("hard", n + 1, n, true);
      grown.A.topRows(n) = hard.A;
      grown.lower.head(n) = hard.lower;
      grown.upper.head(n) = hard.upper;
      grown.A.row(n).setZero();
      grown.A(n, 0) = 1.0;
      grown.lower[n] = 10.0;
      grown.upper[n] = kInf;
      hard = grown;
    }
  }
  const int levels = 1 + static_cast<int>(rng() % static_cast<unsigned>(s.maxLevels));
  for (int k = 0; k < levels; ++k) {
    const int m = static_cast<int>(rng() % static_cast<unsigned>(s.maxRows + 1));
    Level& l = h.addLevel("l" + std::to_string(k), m);
    const bool lowRank = m > 1 && pick(rng) < 20;
    if (lowRank) {
      inf.rankDeficient = true;
      const int r = 1 + static_cast<int>(rng() % static_cast<unsigned>(std::min(m, n)));
      Eigen::MatrixXd B(m, r), C(r, n);
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < r; ++j) B(i, j) = U(rng);
      for (int i = 0; i < r; ++i)
        for (int j = 0; j < n; ++j) C(i, j) = U(rng);
      l.A = B * C;
    } else {
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < n; ++j) l.A(i, j) = U(rng);
    }
    for (int i = 0; i < m; ++i) {
      const int what = pick(rng);
      if (what < 4) {  // a zero row
        l.A.row(i).setZero();
        inf.zeroRow = true;
      } else if (what < 10 && h.levels.size() > 1) {  // a copy of a row above, or a conflict with it
        const Level& above = h.levels[h.levels.size() - 2];
        if (above.rows() > 0) {
          const int src = static_cast<int>(rng() % static_cast<unsigned>(above.rows()));
          l.A.row(i) = above.A.row(src);
          inf.duplicate = true;
        }
      } else if (what < 14 && i > 0) {
        l.A.row(i) = l.A.row(i - 1);
        inf.duplicate = true;
      }
      if (s.maxLogScale > 0 && pick(rng) < 15) {
        l.A.row(i) *= std::pow(10.0, s.maxLogScale * U(rng));
        inf.scaled = true;
      }
      const double c = l.A.row(i).dot(x0) + (pick(rng) < 30 ? 0.7 * U(rng) * (1.0 + l.A.row(i).norm()) : 0.0);
      switch (pick(rng) % 5) {
        case 0:
        case 1: l.lower[i] = l.upper[i] = c; break;
        case 2:
          l.lower[i] = c - 0.2 * std::abs(U(rng));
          l.upper[i] = c + 0.2 * std::abs(U(rng));
          break;
        case 3: l.lower[i] = c; break;
        default: l.upper[i] = c; break;
      }
      if (pick(rng) < 3) {  // free row
        l.lower[i] = -kInf;
        l.upper[i] = kInf;
      }
      if (c != l.A.row(i).dot(x0)) inf.conflict = true;
    }
  }
  if (info) *info = inf;
  return h;
}

}  // namespace hqp::test
