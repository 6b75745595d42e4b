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
  int qpSolves = 0;                 ///< QPs solved for this call (native: 1, its active set spans the levels)
  int levelSolves = 0;              ///< soft levels optimised (not taken from a donor, not only free rows)
  int iterations = 0;               ///< backend iterations summed over those QPs

  void resize(int n, int levelCount);
  /// How many leading levels were solved fully (status Optimal or Empty):
  /// all of them after an Optimal solve, fewer after an early exit.
  int solvedLevels() const;
};

/// What a solver can take over from another instance's last solve.
struct SolverCapabilities {
  bool sharedLevels = false;  ///< leading levels identical to the donor's (rows and bounds)
  bool sameRows = false;      ///< every level's rows equal to the donor's, only bounds differ
  /// Levels whose equality rows reach rank n fix x: no level below them
  /// changes it (not so where weak directions are held softly).
  bool fullRankFixes = true;
};

/// A hint for a solve: what the problem shares with the one `donor` solved
/// last. The result is that of a plain solve whatever the hint.
struct Reuse {
  enum class Kind { SharedLevels, SameRows } kind = Kind::SharedLevels;
  const class HierarchicalSolver* donor = nullptr;
  int sharedLevels = 0;  ///< SharedLevels: how many leading levels

  static Reuse levels(const HierarchicalSolver& donor, int sharedLevels) {
    return {Kind::SharedLevels, &donor, sharedLevels};
  }
  static Reuse rows(const HierarchicalSolver& donor) { return {Kind::SameRows, &donor, 0}; }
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
  /// Which hints solveReusing() can use (a caller may skip looking for
  /// what a problem shares with another when nothing would be used).
  virtual SolverCapabilities capabilities() const { return {}; }
  /// Solves h using what it shares with the problem hint.donor solved last:
  /// SharedLevels, its first hint.sharedLevels levels identical (their work
  /// is taken over, not repeated); SameRows, every level's rows equal and
  /// only bounds different (the rows, and the factorization where the
  /// working set comes out the same, are taken over). A solver that cannot
  /// use the hint (another type, the donor's state does not fit) solves h in
  /// full; the result is solve(h, out)'s either way.
  virtual SolveStatus solveReusing(const Hierarchy& h, const Reuse& hint, HierarchySolution& out) {
    (void)hint;
    return solve(h, out);
  }
};

}  // namespace hqp
