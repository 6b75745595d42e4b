#pragma once
// hqp's own hierarchical solver ("native"): a primal active-set method over
// the whole hierarchy, on Eigen alone (Escande, Mansard, Wieber, "Hierarchical
// quadratic programming", IJRR 2014, in spirit; written from the mathematics
// of DESIGN.md §1, not from their code).
//
// Every row of every level has a status: off (satisfied, not in the
// working set), at its lower bound, at its upper bound, or an equality. The
// working set defines an equality hierarchy, solved level by level in the
// null space left by the levels above (a Householder QR with column
// pivoting of (A_k Z_{k-1})ᵀ gives the level's rank, its least-squares
// least-norm step and the next basis Z_k); rows of a level that conflict
// keep their least-squares slack. The minimum-norm objective is the last
// level. A primal step toward that solution stops at the first off row it
// would violate (the row joins the working set); at the solution, a row
// leaves when its own slack has the wrong sign (it is over-satisfied) or
// when a lower level's Lagrange multiplier on it (computed through the same
// factorizations) says releasing it helps that level without hurting its
// own. It ends when neither happens: the lexicographic optimum.
//
// Multipliers: with more working rows above level k than rank (over-
// determined tasks, conflicting rows), the multipliers are not unique and a
// wrong sign of the basic ones may be no descent at all. Then the cone test
// decides: P = null(the working rows above that are not tight inequalities);
// level k can improve iff a p in P descends without moving a tight row
// outward, i.e. (Farkas) iff the gradient projected on P is no nonnegative
// combination of the tight rows there, which a small nonnegative least-squares
// problem settles. Optimal: no release. Not: a release by the basic
// multipliers, the step deciding as before (a release on the basic sign alone
// would often be blocked again at once). Within one optimality
// check the QR of those non-tight rows grows level by level, and once they
// fix x (P = {0}) no level below is checked. Below a level of equality
// rows with full column rank, x is fixed and no level is checked.
//
// Cycling: a row released since x last made real progress that blocks the
// step (almost) at once stays until x moves (keep_). A working set that
// comes back (the same row states, kept rows and recent releases as at an
// earlier release of the same solve: rounding in a conflicting or
// degenerate level, e.g. a released row's slack of 3e-7 within the least
// squares' error on rows of norm 1e5) would repeat forever: the row released
// there is kept for the rest of the solve. (Such a solve can stop short of
// a lower level's optimum, as in the stall below: when every tight row
// above a level is kept, release() does not test their multipliers, so
// doubt_ does not record it.)
//
// Warm start: the next solve starts from the last working set and x (a tick
// changes 0-2 rows typically). Bounded: at most maxIterations working-set
// changes (status IterationLimit), and optionally a time budget (status
// TimeLimit), both returning the last iterate. Such an early exit keeps the
// priorities of the levels already solved: once a check at a full step has
// found levels 0..k−1 optimal, every later step keeps them so (each step
// moves along a segment on which those levels' objectives are convex and
// not above their optimum; releases never cost a higher level), and the
// returned levels say it: 0..k−1 Optimal, the others IterationLimit or
// TimeLimit (HierarchySolution::solvedLevels() counts them).
// Allocation-free after setup().
//
// Damping (NativeSettings::damping) runs a different algorithm with the
// damped cascade's semantics: see src/solvers/native/damped.cpp.
//
// Not done: rank-1 factorization updates between iterations (a working-set
// change refactors the levels; in the damped mode, the level's stacked least
// squares); in the strict mode, reuse of a shared prefix across the
// auxiliary problems of a transition (solveReusing solves in full there,
// capabilities() says so; the damped mode reuses); a pivoting rule that
// leaves degenerate points for sure (when only rows kept against cycling
// would leave, the solve forgets them and looks again, twice at most; after
// that the levels from there are unproven though the status says optimal);
// rows whose norms differ by many decades
// (1e9 and more in one problem) can end a level where its tolerances allow,
// not where the exact optimum is (docs/solvers.md gives how often).
//
// The dense kernels (Householder QR with column pivoting, reflections) are
// written on raw storage (src/solvers/householder.hpp): at these sizes
// Eigen's block expressions cost more in dispatch than in arithmetic.

#include <chrono>
#include <cmath>
#include <cstdint>
#include <vector>

#include "hqp/solvers/hierarchical-solver.hpp"
#include "hqp/solvers/orthogonal-basis.hpp"

namespace hqp {

struct NativeSettings {
  int maxIterations = 0;               ///< working-set changes per solve; 0: 50 + 4 (rows + n)
  double rankTolerance = 1e-10;        ///< a pivot below this x the level's largest row norm is rank-deficient
  double feasibilityTolerance = 1e-9;  ///< x (1 + |bound|): an off row this close to its bound is satisfied
  double multiplierTolerance = 1e-9;   ///< x (1 + |gradient|): smaller wrong-sign multipliers are ignored
  double hardTolerance = 1e-7;         ///< the hard level is feasible if its residual is below this
  bool warmStart = true;               ///< start from the last solve's working set and x
  /// >= 1: a level keeps the rank it had in the last solve while its pivots
  /// stay above rankTolerance / rankHysteresis (a new direction still needs
  /// rankTolerance), so a task near a singularity does not chatter between
  /// ranks. 1: no hysteresis. With a larger rankTolerance it makes a
  /// truncated (regularised) hierarchy: directions weaker than the tolerance
  /// are left to the levels below instead of being taken with a gain 1/σ.
  double rankHysteresis = 1.0;
  /// Seconds a solve may take (checked after each working-set change); 0: no
  /// budget. When it runs out: status TimeLimit, see the header comment.
  double timeBudget = 0.0;
  /// λ > 0: damped levels, with the damped cascade's semantics (every soft
  /// level minimises ½‖w‖² + ½λ²‖x‖², its equality rows then keep the
  /// values reached, its inequality rows their bounds widened to the value
  /// reached): a near-
  /// singular direction of singular value σ gets σ/(σ² + λ²) of its target,
  /// not 1/σ, and no rank decision is needed within a level. Solved level by
  /// level (src/solvers/native/damped.cpp). 0: the strict hierarchy.
  double damping = 0.0;
};

class NativeSolver final : public HierarchicalSolver {
 public:
  explicit NativeSolver(NativeSettings settings = {});
  std::string name() const override { return "native"; }
  void setup(const Hierarchy& shape) override;
  SolveStatus solve(const Hierarchy& h, HierarchySolution& out) override;
  /// SharedLevels, damped mode: the first sharedLevels levels are taken
  /// from the donor (a NativeSolver with the same settings) as its last
  /// solve left them (x, the frozen rows' basis, the constraint rows), and
  /// only the levels below are solved. The strict mode solves in full (its
  /// working set couples the levels: a row of a shared level may be active
  /// for a lower level's sake).
  /// SameRows, strict mode: the donor's rows (and norms) are copied instead
  /// of loaded, and when the first working set equals the one the donor
  /// ended with (same rank hints, same settings), its factorization is taken
  /// and only the right-hand sides are solved; bitwise the result of
  /// solve(). The damped mode solves in full.
  SolveStatus solveReusing(const Hierarchy& h, const Reuse& hint, HierarchySolution& out) override;
  SolverCapabilities capabilities() const override { return {s_.damping > 0.0, s_.damping == 0.0}; }
  /// Whether the last solve took a donor's factorization (a SameRows hint).
  bool lastReusedFactorization() const { return reusedFactors_; }
  /// The next solve starts cold (empty working set, x = 0).
  void reset();
  const NativeSettings& settings() const { return s_; }
  /// Working-set changes of the last solve.
  int lastIterations() const { return lastIterations_; }

 private:
  SolveStatus solveSharedLevels(const Hierarchy& h, const HierarchicalSolver& donor, int sharedLevels,
                                HierarchySolution& out);
  SolveStatus solveSameRows(const Hierarchy& h, const HierarchicalSolver& donor, HierarchySolution& out);
  enum Status : signed char { Off = 0, Lower = 1, Upper = 2, Equal = 3 };

  void collect(const Hierarchy& h);  // working set -> per-level active lists
  // The working set's hierarchy -> xStar_, rank_; with factored, the
  // factorization (T_, tau_, perm_, rank_, Z_, zOf_, zStart_) is there already.
  void solveEquality(bool factored = false);
  SolveStatus solveStrict(const Hierarchy& h, HierarchySolution& out, const NativeSolver* rowsFrom);
  bool determines(const Hierarchy& h, int k);  // level k alone fixes x (full-rank equalities)
  const double* basis(int k) const;            // Z_{k-1}: n x rdim_[k], column-major
  // Z_[k+1] from level k's factorization (rank rho of r columns of freedom).
  void nextBasis(int k, const double* Z, bool identity, int r, int rho);
  // Multipliers of the working rows of levels < k for the gradient g (n).
  void multipliers(int k, const Eigen::VectorXd& g);
  bool release(const Hierarchy& h);  // drops one row if the optimum needs it
  // Exact optimality test for level k when the rows above are dependent.
  bool coneTest(int k, const Eigen::VectorXd& grad);
  void coneExtend(int k);  // the cone test's basis of P up to level k
  double rowValue(int row, const Eigen::VectorXd& x) const;
  // The feasibility tolerance at a bound b; the bound v violates beyond it (Lower, Upper) or Off.
  double feasTol(double b) const { return s_.feasibilityTolerance * (1.0 + std::abs(b)); }
  // An inequality row of the working set at its bound (release(), from w_):
  // its slack within the feasibility tolerance, or within the rounding of
  // A x at this x (a few ulps of |a| |x|: rows of norm 1e3 at |x| = 1e4 round
  // to 1e-8, beyond a tolerance of 1e-9 on a bound near 0).
  double tightTol(int row) const { return feasTol(target_[row]) + roundoff_ * scale_[row]; }
  bool tightInequality(int row) const { return status_[row] != Equal && std::abs(w_[row]) <= tightTol(row); }
  Status violatedSide(double lo, double up, double v) const {
    return v < lo - feasTol(lo) ? Lower : v > up + feasTol(up) ? Upper : Off;
  }
  // Residuals, ranks, statuses of the result; the hard level's feasibility.
  SolveStatus finish(const Hierarchy& h, HierarchySolution& out, SolveStatus status, int solved, int it);

  // Damped mode (settings().damping > 0), src/solvers/native/damped.cpp.
  enum Role : signed char { RoleNone = 0, RoleOwn, RoleFrozen, RoleConstraint };
  void setupDamped();
  // Levels [first, L): the levels above are set up already (solveReusing) when first > 0.
  SolveStatus solveDamped(const Hierarchy& h, HierarchySolution& out, std::chrono::steady_clock::time_point start,
                          int first);
  bool fitsShape(const Hierarchy& h) const;
  void loadRows(const Hierarchy& h);                                 // setup() if the shape is new; the rows into Ar_
  int dampedNullSpace();                                             // QR of W in Z -> Y_; returns the freedom left
  void dampedStep(const Hierarchy& h, int k, double lambda, int q);  // -> p_
  void dampedStepFewRows(const Level& lv, int k, double lambda, int q);  // the same, fewer rows than freedom
  bool dampedUpdateOwn(const Hierarchy& h, int k);              // level k's inequality rows in/out of its least squares
  int dampedRelease(const Hierarchy& h, int k, double lambda);  // W position of a wrong-sign multiplier, or -1
  void dampedFreeze(const Hierarchy& h, int k);                 // level k done: fix or bound its rows
  double dampedTarget(const Level& lv, int row) const;

  NativeSettings s_;
  int n_ = -1, L_ = 0, M_ = 0;
  std::vector<int> rows_, off_;       // per level; off_ has L_ + 1 entries
  std::vector<int> levelOf_, local_;  // per stacked row
  std::vector<signed char> status_;
  std::vector<char> keep_;                 // rows not to release again until x makes progress
  std::vector<char> recent_;               // rows released since x last made progress
  std::vector<char> banned_;               // rows whose release led back to a working set seen before: kept to the end
  std::vector<std::uint64_t> visitedKey_;  // stateKey() at each release of this solve
  std::vector<int> visitedRow_;            // and the row released there (-1: none)
  int nVisited_ = 0;
  int releasedRow_ = -1;  // release(): the row it changed, and that row's status and recent_ before
  signed char releasedFrom_ = 0;
  char releasedRecent_ = 0;
  std::uint64_t stateKey() const;  // a hash of status_, keep_, recent_
  void noteRelease(int row);       // release() is about to change row: remember it, mark it recent
  int maxIterations() const { return s_.maxIterations > 0 ? s_.maxIterations : 50 + 4 * (M_ + n_); }
  std::vector<int> act_, nAct_;  // working rows of each level (stacked row ids), counts
  std::vector<int> perm_, rank_, lastRank_, rdim_, zOf_, zStart_;
  Eigen::MatrixXd T_;               // n x M: per level, (A_act Z)ᵀ and its QR in place
  Eigen::VectorXd tau_;             // M Householder coefficients
  std::vector<Eigen::MatrixXd> Z_;  // L_ + 1 bases (n x n, from column zStart_), Z_[0] = I
  Eigen::MatrixXd qTrail_;          // n x n: Q's trailing columns, for nextBasis()
  Eigen::MatrixXd S_;               // M x n workspace
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Ar_;  // M x n: every level's rows, contiguous
  Eigen::VectorXd ax_;                                                         // M: A x at the end
  OrthogonalBasis basisB_;                                                     // determines(): the rank of a level
  Eigen::MatrixXd coneE_, coneW_;   // the cone test: tight rows in P's coordinates (dim x tight), a QR workspace
  Eigen::MatrixXd coneBt_, coneV_;  // the cone test: B's rows as columns (and their QR), P's basis
  Eigen::VectorXd coneQ_, coneR_, coneB_, coneMu_, coneZ_, coneTau_, coneTauB_;
  std::vector<int> coneIdx_, conePerm_;
  std::vector<char> conePassive_;
  bool coneFixed_ = false;        // the last cone test found P = {0}: x fixed by the rows above
  int coneK_ = -1, coneRho_ = 0;  // B's QR (coneBt_, coneTauB_) covers levels < coneK_ (-1: none yet), rank coneRho_
  double coneBig_ = 0.0;          // the largest norm of its rows
  std::vector<signed char> fullRank_;   // per level: -1 unknown, else whether its rows have rank n
  std::vector<Eigen::MatrixXd> seenA_;  // the rows fullRank_ was decided for
  int determined_ = 0;                  // the first level that fixes x, or L_
  double roundoff_ = 0.0;               // release(): 1e-14 |x|, the rounding of A x per unit of |a|
  int verified_ = 0, doubt_ = 0;        // release(): leading levels found optimal; first level relying on keep_
  Eigen::VectorXd x_, xStar_, d_, target_, w_, mu_, g_, h_, c_, work_, scale_;
  bool warm_ = false;
  int lastIterations_ = 0;
  // solveSameRows(): the last solve's factorization is that of its final
  // working set (it ended optimal), and the rank hints it was made with.
  bool factorsFinal_ = false, reusedFactors_ = false;
  std::vector<int> rankHint_;
  // Damped mode's state.
  Eigen::MatrixXd U_;                // n x n orthogonal: columns [0, nF_) span the frozen rows, the rest Z
  int nF_ = 0, nW_ = 0;              // frozen directions; constraint rows in the working set
  std::vector<signed char> role_;    // per row: Role
  std::vector<char> wasFrozen_;      // per row: added a frozen direction in the last solve (rank hysteresis)
  std::vector<int> frozen_, wList_;  // per level: frozen directions added (its rank); W's rows
  Eigen::VectorXd cLo_, cUp_;        // per row: a constraint row's bounds
  Eigen::MatrixXd Bt_, Y_, G_;       // Zᵀ C_Wᵀ and its QR; Z Q; the level's stacked least squares and its QR
  Eigen::VectorXd tauW_, rhs_, e_, p_, tauG_, u_;
  Eigen::MatrixXd Sm_;       // 2n x n: the few-rows step's small least squares
  Eigen::MatrixXd ckX_;      // n x L: x after each level of the last damped solve
  int ckLevels_ = 0;         // levels of the last damped solve with a checkpoint
  bool ckReusable_ = false;  // the last solve left a checkpoint a later solve may start from
};

// Row `row` of the copied rows (Ar_) times x: inline, it is the inner loop.
// A 7-joint arm's n unrolled (the same sum, in the same order).
inline double NativeSolver::rowValue(int row, const Eigen::VectorXd& x) const {
  const double* a = Ar_.data() + static_cast<long>(row) * n_;
  const double* v = x.data();
  if (n_ == 7) return a[0] * v[0] + a[1] * v[1] + a[2] * v[2] + a[3] * v[3] + a[4] * v[4] + a[5] * v[5] + a[6] * v[6];
  if (n_ >= 8) return Eigen::Map<const Eigen::VectorXd>(a, n_).dot(x);
  double s = 0.0;
  for (int i = 0; i < n_; ++i) s += a[i] * v[i];
  return s;
}

}  // namespace hqp
