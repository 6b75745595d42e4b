#pragma once
// The reference hierarchical solver: a cascade of QPs, one per level, as in
// the paper (eq. 5/8). Level k solves
//
//   min ||w||^2 + eps ||x||^2   s.t.  l_k <= A_k x + w <= u_k,  rows of levels < k fixed,
//
// over (x, w). A higher level's row is then fixed: an equality row, or an
// inequality row violated at the optimum, to A_i x = A_i x_k (the violation
// of every optimal point is the same); a satisfied inequality row keeps its
// bounds (widened to contain A_i x_k, by at most the solver tolerance); a
// fixed equality implied by those fixed before it is dropped. A
// final QP returns the least-norm point of S_p. The hard level is imposed as
// constraints; if they cannot hold, it is first solved in slack form and the
// status is HardInfeasible.
//
// With CascadeSettings::damping = λ, the soft levels' QPs use λ² for eps
// (damped least squares, the levels below keeping the null space of the
// equality values reached). A damped level's inequality rows keep their
// bounds widened to the value reached, violated or not: a lower level may
// lessen a violation above it, and add to it at most violationSlack of it,
// so the command does not jump as a row crosses its bound, nor as a
// violated row's weight in the freedom left passes through zero.
//
// Tolerance: residuals agree with the exact definition to ~1e-7 (relative to
// the data's scale) for well-conditioned problems; the eps regularisation
// (default 1e-10) perturbs intermediate levels by O(eps). The answer is
// checked: a hard level violated beyond hardTolerance at the returned x (a
// backend trading it for a large lower-level residual) gives
// NumericalFailure, not Optimal. Checked in
// tests/test-cascade.cpp against closed-form and brute-force references.

#include <functional>
#include <memory>
#include <vector>

#include "hqp/solvers/hierarchical-solver.hpp"
#include "hqp/solvers/orthogonal-basis.hpp"
#include "hqp/solvers/qp-backend.hpp"

namespace hqp {

struct CascadeSettings {
  QpSettings qp;                  ///< passed to every backend instance
  double regularization = 1e-10;  ///< eps on ||x||^2 in the level QPs
  /// λ > 0: every soft level's QP minimises ||w||^2 + λ^2 ||x||^2 instead
  /// (damped least squares: a near-singular task direction of singular value
  /// σ gets σ/(σ² + λ²) of its target, not 1/σ); its equality rows are then
  /// fixed at the values it reached in its directions of singular value
  /// σ >= softHold λ and held softly in the weaker ones, its inequality rows keep their bounds
  /// widened to the value reached. 0: the strict hierarchy.
  /// (NativeSettings::damping has the same semantics.)
  double damping = 0.0;
  /// Damped mode only: the levels below a violated inequality row may add
  /// up to this fraction of its violation (NativeSettings::violationSlack).
  double violationSlack = 0.01;
  /// Damped mode only: a soft level's equality directions of singular value
  /// σ < κλ hold the levels below softly (NativeSettings::softHold).
  double softHold = 2.0;
  double fixTolerance = 1e-6;     ///< a row violated by more than this (x (1 + |bound|)) is fixed as equality
  double hardTolerance = 1e-7;    ///< hard level counts as feasible if its residual is below this (x scale)
  double rankTolerance = 1e-8;    ///< relative tolerance of the rank count
  double activeTolerance = 1e-7;  ///< a row within this of a bound counts as active for the rank
};

using BackendFactory = std::function<std::unique_ptr<QpBackend>()>;

class CascadeSolver final : public HierarchicalSolver {
 public:
  explicit CascadeSolver(BackendFactory factory, CascadeSettings settings = {});
  std::string name() const override;
  void setup(const Hierarchy& shape) override;
  SolveStatus solve(const Hierarchy& h, HierarchySolution& out) override;
  /// SharedLevels: the shared levels' QPs are not solved again (the
  /// donor's slacks and active sets are taken over); SameRows: a full solve.
  SolveStatus solveReusing(const Hierarchy& h, const Reuse& hint, HierarchySolution& out) override;
  SolverCapabilities capabilities() const override {
    return {true, false, !(settings_.damping > 0.0 && settings_.softHold > 0.0)};
  }

  const CascadeSettings& settings() const { return settings_; }
  /// The backend's traits (from one instance).
  BackendTraits backendTraits() const;

 private:
  SolveStatus solveSharedLevels(const Hierarchy& h, const HierarchicalSolver& donor, int sharedLevels,
                                HierarchySolution& out);
  struct Stage {
    DenseQp qp;
    std::unique_ptr<QpBackend> backend;
    Eigen::VectorXd z;  // solution (x; w)
  };
  bool shapeMatches(const Hierarchy& h) const;
  SolveStatus run(const Hierarchy& h, HierarchySolution& out, int start);
  void checkpoint(int k, const HierarchySolution& out);
  // Solves level `k` in slack form with rows of levels in [0, k) fixed/imposed.
  QpStatus solveLevel(const Hierarchy& h, int k, Stage& st, HierarchySolution& out);
  QpStatus solveLeastNorm(const Hierarchy& h, int levelsFixed, HierarchySolution& out);
  void fixLevel(const Hierarchy& h, int k, const Eigen::VectorXd& x);
  void fixEquality(const Level& lv, int i, int r, const Eigen::VectorXd& x);
  // A damped level's m equality rows (stacked ids in eqRows_), by direction.
  void holdSoftly(const Hierarchy& h, int k, const Eigen::VectorXd& x, int m);
  bool holdsSoftly(int k) const { return settings_.damping > 0.0 && settings_.softHold > 0.0 && !(hard_ && k == 0); }
  void imposeHard(const Hierarchy& h);
  void computeRanks(const Hierarchy& h, HierarchySolution& out);

  BackendFactory factory_;
  CascadeSettings settings_;
  std::string backendName_;
  bool imposeHardFirst_ = true;  // the backend may get hard rows that cannot hold as constraints
  // Shape.
  int n_ = -1;
  std::vector<int> rows_;
  bool hard_ = false;
  std::vector<int> offset_;  // first row of each level in the stacked rows
  // Stacked fixed bounds of all rows (levels in order), and the rows they
  // bound (a level's rows; for a softly holding level's equality rows, its
  // strong directions and free rows).
  Eigen::VectorXd fixedLower_, fixedUpper_;
  Eigen::MatrixXd fixedA_;
  // Softly held directions (CascadeSettings::softHold): unit d (columns),
  // the value held c, the weight ω; softEnd_[k]: how many levels up to k
  // hold. softF_: a level's equality rows' parts in the freedom left.
  Eigen::MatrixXd softD_, softF_;
  Eigen::VectorXd softC_, softW_, softWork_;
  int nSoft_ = 0;
  std::vector<int> softEnd_, eqRows_;
  std::vector<Stage> stages_;  // one per level (slack form)
  Stage final_;                // least-norm stage
  Eigen::VectorXd xPrev_;
  int lastOptimising_ = -1;  // this solve's last level with a bound to meet (run())
  OrthogonalBasis basis_;    // rank count
  OrthogonalBasis fixedEq_;  // span of the rows fixed as equalities so far
  // State after each level of the last solve, for solveReusing().
  Eigen::MatrixXd ckX_;
  std::vector<int> ckEqRank_;
  std::vector<SolveStatus> ckStatus_;
  std::vector<LevelStatus> ckLevelStatus_;
  std::vector<char> ckValid_;
};

}  // namespace hqp
