#pragma once
// Comparing two solutions of one hierarchy level by level, each level
// relative to its own scale: the solver tests and `make stress` (--reference).
#include <algorithm>
#include <cmath>

#include "hqp/problem/hierarchy.hpp"
#include "hqp/solvers/hierarchical-solver.hpp"

namespace hqp::test {

// The size of level k: its largest row norm or finite bound, at least 1.
inline double scaleOf(const Hierarchy& h, int k) {
  const Level& l = h.levels[k];
  double s = 1.0;
  for (int i = 0; i < l.rows(); ++i) {
    s = std::max(s, l.A.row(i).norm());
    for (double b : {l.lower[i], l.upper[i]})
      if (std::isfinite(b)) s = std::max(s, std::abs(b));
  }
  return s;
}

// Residuals of a against b, level by level, relative to each level's scale.
inline double residualGap(const Hierarchy& h, const HierarchySolution& a, const HierarchySolution& b) {
  double gap = 0.0;
  for (std::size_t k = 0; k < h.levels.size(); ++k)
    gap = std::max(gap, std::abs(a.levels[k].residual - b.levels[k].residual) / scaleOf(h, static_cast<int>(k)));
  return gap;
}

// Lexicographic comparison of a with the reference b, level by level: +1
// (a is worse) at the first level where a's residual is larger by more than
// tol (relative to the level's scale); -1 (a is better) where it is smaller
// by more than tol, or where, residuals agreeing, b violates some row by more
// than a does (1e-9 of the scale: the cascade's regularisation and fixing
// tolerance leave such violations, invisible in a residual norm, that buy
// lower levels a little; b is then no point of that level's optimal set and
// its lower levels prove nothing); 0 if every level agrees.
inline int lexCompare(const Hierarchy& h, const HierarchySolution& a, const HierarchySolution& b, double tol) {
  for (std::size_t k = 0; k < h.levels.size(); ++k) {
    const Level& l = h.levels[k];
    const double s = scaleOf(h, static_cast<int>(k)), ra = a.levels[k].residual, rb = b.levels[k].residual;
    Eigen::VectorXd va(l.rows()), vb(l.rows());
    violation(l, a.x, va);
    violation(l, b.x, vb);
    if (ra > rb + tol * s) return 1;
    if (ra < rb - tol * s) return -1;
    if (l.rows() > 0 && (vb - va).maxCoeff() > 1e-9 * s) return -1;
  }
  return 0;
}

}  // namespace hqp::test
