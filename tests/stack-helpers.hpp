#pragma once
// Shared by the transition tests: random task rows and the plain hierarchy
// of a structure over a TransitionStack's current rows.

#include <random>
#include <vector>

#include "hqp/transitions/transition-stack.hpp"
#include "reference.hpp"

namespace hqp::test {

/// Random rows for a task: kind % 3 = 0 equality, 1 box (±0.2), 2 one-sided.
inline void randomTaskRows(std::mt19937& rng, Level& rows, int kind) {
  const int m = rows.rows(), n = static_cast<int>(rows.A.cols());
  rows.A = randomMatrix(rng, m, n);
  const Eigen::VectorXd c = randomVector(rng, m);
  switch (kind % 3) {
    case 0: rows.lower = rows.upper = c; break;
    case 1:
      rows.lower = c.array() - 0.2;
      rows.upper = c.array() + 0.2;
      break;
    default:
      rows.lower = c;
      rows.upper.setConstant(kInf);
      break;
  }
}

/// Hard rows on the stack: the box |x_i| <= bound.
inline void setHardBox(TransitionStack& s, int n, double bound) {
  s.setHardRows(n);
  Level& H = s.hardRows();
  H.A.setIdentity();
  H.lower.setConstant(-bound);
  H.upper.setConstant(bound);
}

/// The plain hierarchy of `structure` (levels of task ids) over the stack's
/// current rows, its hard rows first.
inline Hierarchy plainProblem(TransitionStack& s, const std::vector<std::vector<int>>& structure) {
  Hierarchy h(static_cast<int>(s.hardRows().A.cols()));
  if (s.hardRows().rows() > 0) h.levels.push_back(s.hardRows());
  for (const auto& lv : structure) {
    int m = 0;
    for (int id : lv) m += s.taskRows(id).rows();
    Level& L = h.addLevel("l", m);
    int r = 0;
    for (int id : lv) {
      const Level& T = s.taskRows(id);
      L.A.middleRows(r, T.rows()) = T.A;
      L.lower.segment(r, T.rows()) = T.lower;
      L.upper.segment(r, T.rows()) = T.upper;
      r += T.rows();
    }
  }
  return h;
}

}  // namespace hqp::test
