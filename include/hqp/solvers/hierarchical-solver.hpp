#pragma once
// The interface every hierarchical solver implements, and its result.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "hqp/problem/hierarchy.hpp"
#include "hqp/solvers/status.hpp"

namespace hqp {

struct LevelResult {
  double residual = 0.0;  ///< r_k(x) = ||v_k(x)||_2 at the returned x
  int rank = 0;           ///< rank the level's active rows add to the levels above it
  LevelStatus status = LevelStatus::NotSolved;
};

struct HierarchySolution {
  SolveStatus status = SolveStatus::Optimal;
  Eigen::VectorXd x;                ///< (n) the least-norm point of S_p (DESIGN §1)
  std::vector<LevelResult> levels;  ///< one per level, in the hierarchy's order
  int qpSolves = 0;                 ///< QPs solved for this call
  int levelSolves = 0;              ///< of which for levels (the rest: the least-norm step)
  int iterations = 0;               ///< backend iterations summed over those QPs

  void resize(int n, int levelCount);
  /// How many leading levels were solved fully (status Optimal or Empty):
  /// all of them after an Optimal solve, fewer after an early exit.
  int solvedLevels() const;
};

class HierarchicalSolver {
 public:
  virtual ~HierarchicalSolver() = default;
  virtual std::string name() const = 0;
  /// Allocates every workspace for hierarchies of this shape (n, the row count
  /// of each level, which level is hard). Values are not read.
  virtual void setup(const Hierarchy& shape) = 0;
  /// Solves h. Allocation-free when h has the shape given to setup(); a new
  /// shape triggers setup() first. Does not validate h (call h.validate()).
  virtual SolveStatus solve(const Hierarchy& h, HierarchySolution& out) = 0;
  /// Solves h, whose first `sharedLevels` levels are identical (rows and
  /// bounds) to those of the problem `donor` solved last: their work is
  /// reused, not repeated. A solver that cannot reuse (another type, or the
  /// donor's state does not fit) solves h in full, with the same result.
  virtual SolveStatus solveReusing(const Hierarchy& h, const HierarchicalSolver& donor, int sharedLevels,
                                   HierarchySolution& out) {
    (void)donor;
    (void)sharedLevels;
    return solve(h, out);
  }
  /// Whether solveReusing() can reuse anything at all (its caller may then
  /// skip looking for a shared prefix).
  virtual bool reusesLevels() const { return false; }
  /// Solves h, whose rows (every level's A, the same shape) equal those of
  /// the problem `donor` solved last; only bounds differ (a transition's main
  /// problem and its old-order auxiliary). A solver may take the donor's copy
  /// of the rows and, where its working set comes out the same, the donor's
  /// factorization. The result is the same as solve(h, out)'s.
  virtual SolveStatus solveSameRows(const Hierarchy& h, const HierarchicalSolver& donor, HierarchySolution& out) {
    (void)donor;
    return solve(h, out);
  }
  /// Whether solveSameRows() can reuse anything.
  virtual bool reusesRows() const { return false; }
};

}  // namespace hqp
