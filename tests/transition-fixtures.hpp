#pragma once
// What the transition-stack tests share: an eiquadprog solver factory, the
// plain solution of a structure (an independent solve of the same rows) and
// random stacks of random tasks.
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "hqp/solvers/make-solver.hpp"
#include "hqp/transitions/transition-stack.hpp"
#include "stack-helpers.hpp"

namespace hqp::test::transitions {
inline TransitionStack::SolverFactory factory() {
  return [] { return makeSolver("eiquadprog"); };
}

inline void randomTask(std::mt19937& rng, Level& rows, int kind) { hqp::test::randomTaskRows(rng, rows, kind); }

// The plain solution of a structure (an independent solve of the same rows).
inline Eigen::VectorXd plainSolution(TransitionStack& s, const std::vector<std::vector<int>>& structure) {
  HierarchySolution sol;
  makeSolver("eiquadprog")->solve(hqp::test::plainProblem(s, structure), sol);
  return sol.x;
}

struct RandomStack {
  std::unique_ptr<TransitionStack> stack;
  std::vector<int> ids;
};

inline RandomStack makeStack(std::mt19937& rng, int n, int tasks, bool hard) {
  RandomStack r;
  r.stack = std::make_unique<TransitionStack>(n, factory());
  std::uniform_int_distribution<int> rows(1, std::max(1, n / 2)), kind(0, 2);
  for (int i = 0; i < tasks; ++i) {
    const int id = r.stack->addTask("t" + std::to_string(i), rows(rng));
    randomTask(rng, r.stack->taskRows(id), kind(rng));
    r.ids.push_back(id);
  }
  if (hard) hqp::test::setHardBox(*r.stack, n, 1.5);
  return r;
}

inline double tol(const Eigen::VectorXd& x) { return 1e-5 * (1.0 + x.norm()); }

}  // namespace hqp::test::transitions
