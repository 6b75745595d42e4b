#pragma once
// The native solver's state and parts, shared by the files of
// src/solvers/native/: set-up and the strict active-set loop
// (native-solver.cpp), the equality solves (equality.cpp), the optimality
// checks (optimality.cpp) and the damped mode (damped.cpp). Not installed.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <vector>

#include "hqp/solvers/native-solver.hpp"
#include "hqp/solvers/orthogonal-basis.hpp"

#include "../../multiversion.hpp"

namespace hqp {

class NativeSolver::Impl {
 public:
  explicit Impl(NativeSettings settings);
  void reset();
  void setup(const Hierarchy& shape);
  SolveStatus solve(const Hierarchy& h, HierarchySolution& out) { return solveStrict(h, out, nullptr); }
  SolveStatus solveReusing(const Hierarchy& h, const Reuse& hint, HierarchySolution& out);
  // The donor's state when it is a NativeSolver, else null.
  static const Impl* of(const HierarchicalSolver& solver);

  SolveStatus solveSharedLevels(const Hierarchy& h, const HierarchicalSolver& donor, int sharedLevels,
                                HierarchySolution& out);
  SolveStatus solveSameRows(const Hierarchy& h, const HierarchicalSolver& donor, HierarchySolution& out);
  enum Status : signed char { Off = 0, Lower = 1, Upper = 2, Equal = 3 };

  void collect(const Hierarchy& h);  // working set -> per-level active lists
  // The working set's hierarchy -> xStar_, rank_. The factorizations
  // (T_, tau_, perm_, rank_, zOf_, and with explicitZ_ Z_, zStart_, else
  // Up_) of levels [0, factored) are this working set's already (their rows
  // and every level above unchanged).
  void solveEquality(int factored = 0);
  // Z_k, the basis of what the levels above k leave (rdim_[k] columns), is
  // the product of their reflections (level j's in T_ on entries
  // [n − rdim_[j], n)). With explicitZ_ it is formed (Z_, basis(k),
  // nextBasis); else projectDown makes columns (n entries, leading
  // dimension lda) their coordinates Zᵀ a, in entries [n − rdim_[k], n), and
  // liftUp makes v (n; coordinates in [n − rdim_[k], n), zero before) Z v.
  //
  // Without explicitZ_, steps are kept in coordinates: s = Qᵀ x, Q the
  // product of every level's reflections (after the permutation Π of the
  // lead pivots, below), where level j's part is its block
  // of entries [n − rdim_[j], n − rdim_[j] + rank_[j]) and a working row of
  // level k is (its column of Up_ on the blocks above, its column of R on
  // its own block, nothing below): the hierarchy is block triangular there,
  // and a step, a residual or a multiplier needs no pass through the
  // reflections. x = Q s once, at the end (liftUp).
  // s += level k's step toward target (indexed by stacked row) from s: its
  // working rows' least squares, least norm, in the freedom the levels above
  // leave (their factorization, solveEquality's). s is x with explicitZ_,
  // else x's coordinates (above; only the blocks above k may be nonzero).
  void levelStep(int k, const double* target, Eigen::VectorXd& s);
  // A row of level j joins the working set dependent on the level's pivots
  // (what is left of it after them below a hundredth of the rank tolerance,
  // and no larger than the level's largest row; without explicitZ_): the
  // level's basis, and so every level below, stays. Its columns (T_,
  // perm_, Up_) are updated for the next collect() and its least squares
  // redone; false: nothing changed, refactor from level j.
  bool addDependentRow(int row);
  // Level k with more working rows than rank: the QR of its Rᵀ (a x rank),
  // for levelStep's least squares, into S_ (rows from off_[k]) and sTau_.
  void factorLeastSquares(int k);
  // Without explicitZ_: the working row at pivot position p of level k
  // times the step s in coordinates (blocks up to k's).
  double rowOnStep(int k, int p, const double* s) const;
  // y (rdim_[k] entries) = Zᵀ v, and x += Z y, Z the basis of what the levels
  // above k leave, whichever way it is kept (v may be lift_).
  void toNullSpace(int k, const double* v, double* y);
  void addFromNullSpace(int k, const double* y, Eigen::VectorXd& x);
  void projectDown(int k, double* A, int lda, int cols) const;
  // householder::qrcp and householder::applyLeft on the wide kernels, four
  // doubles wide where the CPU has x86-64-v3 (work: 2 cols entries, the
  // norms downdated; null: recomputed).
  static int wideQr(double* A, int lda, int rows, int cols, double tol, int* perm, double* tau, int keep = 0,
                    double tolKeep = 0.0, double* work = nullptr);
  static void wideReflect(double* A, int lda, int rows, int cols, const double* ess, double tau);
  void liftUp(int k, double* v) const;
  const double* basis(int k) const;  // Z_{k-1}: n x rdim_[k], column-major
  // Z_[k+1] from level k's factorization (rank rho of r columns of freedom).
  void nextBasis(int k, const double* Z, bool identity, int r, int rho);
  SolveStatus solveStrict(const Hierarchy& h, HierarchySolution& out, const Impl* rowsFrom);
  bool determines(const Hierarchy& h, int k);  // level k alone fixes x (full-rank equalities; identity_[k])
  // Multipliers of the working rows of levels < k for the gradient g (n);
  // without explicitZ_ g's coordinates on the blocks above k stay in gHat_
  // (coordinates: they are there already).
  void multipliers(int k, const Eigen::VectorXd& g, bool coordinates = false);
  bool release(const Hierarchy& h);  // drops one row if the optimum needs it
  // A tight row of levels < k whose variables are each kept alone by a
  // working row of levels < k (an equality, or a row held at a slack; a
  // posture, a force regularisation): no direction that keeps those rows
  // moves it, so its release helps no level from k on, and its multiplier
  // moves to the keeping rows (which take either sign). Tight rows only,
  // after findHeldRows().
  bool heldByKeptRows(int row, int k) const { return heldFrom_[row] <= k; }
  // Exact optimality test for level k when the rows above are dependent.
  bool coneTest(int k, const Eigen::VectorXd& grad);
  // Whether q (coneQ_, dim) is a nonnegative combination of E's mt columns
  // (dim x mt, leading dimension ldE) within tol: a nonnegative least
  // squares (Lawson and Hanson); leaves q − E μ in coneR_. gnorm: the scale of its rank decisions.
  // guess (mt, or null): a μ whose positive entries start the passive set.
  bool inCone(int dim, int mt, const double* E, int ldE, double tol, double gnorm, const double* guess = nullptr);
  void coneExtend(int k);  // the cone test's basis of P up to level k
  // The cone test decided from the working rows' dependencies, the freedom
  // of the multipliers (the basic ones in mu_, from multipliers(k, grad)):
  // 1 optimal, 0 not (the basic multipliers' worst row is released), -1
  // unclear (a dependency the rank decisions leave in doubt).
  int coneByMultipliers(int k, const Eigen::VectorXd& grad);
  void addDependencies(int j);  // coneByMultipliers: level j's tight rows and dependent rows
  // The cone test decided from the tight rows' dependence on the other
  // working rows above level k, where that is clear: 1 optimal, 0 not (with
  // worst a row to release whose release frees a descent), -1 unclear.
  int coneByDependence(int k, const Eigen::VectorXd& grad, int& worst);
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
  void loadRows(const Hierarchy& h);       // setup() if the shape is new; the rows into Ar_
  int dampedNullSpace(bool formY = true);  // QR of W in Z (and Y_ = Z Q with formY); returns the freedom left
  void dampedFormY();                      // Y_ = Z Q for the current W
  // c (n − nF_) = Qᵀ Zᵀ v: v's coordinates in Y (its freedom: entries from
  // nW_ on); and v = Z Q c (c is overwritten), without Y_.
  void toFreedom(const double* v, double* c) const;
  void fromFreedom(double* c, double* v) const;
  void dampedStep(const Hierarchy& h, int k, double lambda, int q);      // -> p_
  void dampedStepIdentity(const Level& lv, double lambda, int q);        // the same, level rows I x = t
  void dampedStepFewRows(const Level& lv, int k, double lambda, int q);  // the same, fewer rows than freedom
  bool dampedUpdateOwn(const Hierarchy& h, int k);              // level k's inequality rows in/out of its least squares
  int dampedRelease(const Hierarchy& h, int k, double lambda);  // W position of a wrong-sign multiplier, or -1
  void dampedFreeze(const Hierarchy& h, int k);                 // level k done: fix or bound its rows
  void dampedHoldSoftly(int k, int equalities);                 // its equality rows (eqRows_) by direction
  int dampedStrongDirections(int equalities);  // the last level: how many directions those rows hold exactly
  // The weight ω of a singular direction σ held softly; HUGE_VAL: held exactly.
  double dampedWeight(double sigma) const;
  void zCoordinates(const double* a);  // h_ = Zᵀ a (nz entries)
  void freezeCoordinates(int k);       // the direction Z h_ joins the frozen span (level k)
  void fromZ(const double* coords, double scale, double* out) const;  // out = scale Z coords
  double dampedTarget(const Level& lv, int row) const;
  bool impliedInFreedom(int row, int q);  // the row's part in the freedom W leaves is below the rank tolerance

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
  std::vector<int> perm_, rank_, lastRank_, rdim_, zOf_, zStart_;  // zOf_[k]: 0 when no level above k took freedom
  // span_[k]: the leading entries of level k's block (of rdim_[k]) its
  // working rows' coordinates reach; beyond them the rows, and so its
  // reflections, are exactly zero (rows on a subset of the variables, e.g. a
  // controller's joint tasks beside its contact forces), so the reflections
  // apply over span_[k] entries only.
  std::vector<int> span_;
  // Without explicitZ_, the first level that takes freedom (leadLevel_; Z = I
  // there) takes its working rows on a single variable each (a box's, a
  // bound's; one per variable) as its first lead_ pivots by a permutation
  // of the variables instead of reflections: Q = Π H, Π moving variable
  // xPerm_[i] to entry i (the first lead_ entries are those rows'
  // variables), their columns of R c e_p, their reflections the identity
  // (tau 0). projectDown applies Πᵀ first, liftUp Π last; lead_ = 0: none.
  int lead_ = 0, leadLevel_ = -1;
  std::vector<int> xPerm_;
  std::vector<int> leadOf_;     // per variable: the lead pivot on it, or -1 (leadPivots' workspace, -1 between calls)
  std::vector<int> leadOrder_;  // leadPivots(): the level's working rows (act_ positions) in column order
  std::vector<char> leadCol_;   // leadPivots(): per working row of the level, whether it is a lead
  mutable Eigen::VectorXd permWork_;  // n
  // Level k (Z = I) with its lead pivots, if any: its columns into T_ in
  // that order (the leads first, every column permuted by Π); returns lead_.
  int leadPivots(int k, double tol, double tolKeep);
  mutable std::vector<int> colLo_, colIdx_;  // projectDown's workspace (a level's rows at most)
  Eigen::MatrixXd T_;                        // n x M: per level, (A_act Z)ᵀ and its QR in place
  Eigen::VectorXd tau_;                      // M Householder coefficients
  Eigen::VectorXd lift_;                     // n: projectDown / liftUp of one vector
  // Without explicitZ_: n x M, per working row of level k (column off_[k] +
  // its index in act_), its coordinates on the blocks above, entries
  // [0, n − rdim_[k]) (the rows projected down, before their own QR).
  Eigen::MatrixXd Up_;
  Eigen::VectorXd gHat_;            // multipliers(): the gradient's coordinates
  Eigen::VectorXd xCoordinates_;    // without explicitZ_: x*'s coordinates (solveEquality)
  bool explicitZ_ = false;          // this solve's way to the null spaces (NullSpace::Basis)
  std::vector<Eigen::MatrixXd> Z_;  // explicitZ_: L_ + 1 bases (n x n, from column zStart_), Z_[0] = I
  Eigen::MatrixXd qTrail_;          // n x n: Q's trailing columns, for nextBasis()
  Eigen::MatrixXd S_;               // M x n: per level, factorLeastSquares()'s QR (rows from off_[k])
  Eigen::VectorXd sTau_;            // M: its Householder coefficients
  Eigen::VectorXd qrWork_;          // 2 M: a level's QR's column norms
  std::vector<double> levelNorm_;   // per level: the largest row norm its QR's tolerance was taken from
  std::vector<char> lsStale_;       // per level: factorLeastSquares() to redo (rows changed, basis not)
  std::vector<char> updated_;       // per level: its columns updated since its QR (not what a QR would give bitwise)
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Ar_;  // M x n: every level's rows, contiguous
  // release(): per tight row, the first level from which kept rows hold it
  // (heldByKeptRows; L_ + 1: none); per variable of those rows, the first
  // level with a kept working row on it alone, or L_ (L_ + 1: no such row's);
  // those variables.
  static constexpr int kHeldSupport = 8;  // tight rows on more variables are not looked at
  std::vector<int> heldFrom_, keptOn_, heldVars_;
  std::vector<int> heldSupport_;  // per row, kHeldSupport entries: a tight row's variables
  // The variable of Ar_'s row's only nonzero, or -1; found once for the
  // rows loadRows() copied (single_: per row, kUnknownSingle until then).
  int singleRow(int row) const { return single_[row] != kUnknownSingle ? single_[row] : scanSingle(row); }
  int scanSingle(int row) const;
  static constexpr int kUnknownSingle = -2;
  mutable std::vector<int> single_;
  void findHeldRows();              // heldFrom_ of the tight rows
  Eigen::VectorXd ax_;              // M: A x at the start (Off rows: the first ratio test) and at the end
  OrthogonalBasis basisB_;          // determines(): the rank of a level
  Eigen::MatrixXd coneE_, coneW_;   // the cone test: tight rows in P's coordinates (dim x tight), a QR workspace
  Eigen::MatrixXd coneBt_, coneV_;  // the cone test: B's rows as columns (and their QR), P's basis
  Eigen::VectorXd coneQ_, coneR_, coneB_, coneMu_, coneZ_, coneTau_, coneTauB_;
  std::vector<int> coneIdx_, conePerm_;
  std::vector<char> conePassive_;
  // coneByDependence: the tight rows (at most a few), unit targets, the
  // step that moves one of them alone, the working rows' residuals of those steps.
  static constexpr int kDependenceRows = 8;  // more tight rows go to the cone test
  // Over one release() pass they grow level by level: levels [0, depK_)
  // are in, with depRowsAbove_ working rows (the largest norm depBig_) and
  // depM_ tight rows (kDependenceRows + 1: too many).
  std::vector<int> depRows_, depPerm_;
  int depK_ = 0, depM_ = 0, depRowsAbove_ = 0;
  double depBig_ = 0.0;
  Eigen::VectorXd depTarget_, depStep_, depGain_, depTau_;
  Eigen::MatrixXd depSteps_, depRes_, depQr_;  // steps (n x tight); R (rows above x tight) and its QR
  Eigen::MatrixXd depNull_, depE_;             // N (tight x d), E (d x tight)
  // coneByMultipliers, grown level by level over one release() pass: levels
  // [0, mulK_) are in, with their mulM_ tight rows (mulTight_; mulPos_[row]
  // its place there) and mulD_ dependencies, one per working row without a
  // pivot at its level: ν = e_row − μ, μ the basic multipliers of that row's
  // own vector on the rows above it and its level's pivots, so Wᵀν = 0.
  // mulN_ (tight x dependencies): ν's tight entries times the rows' norms;
  // mulNorm_: each ν's norm, its entries times the rows' norms. mulFailed_:
  // more than n dependencies, or a dependent row out of coordinates.
  int mulK_ = 0, mulM_ = 0, mulD_ = 0;
  bool mulFailed_ = false;
  std::vector<int> mulTight_, mulPos_, mulPerm_;
  Eigen::MatrixXd mulN_, mulQr_, mulBasis_;  // M x n each: N, its QR, the null space of its transpose
  Eigen::MatrixXd mulRows_;                  // n x M: the dependent rows of a level that x is fixed above
  Eigen::VectorXd mulNorm_, mulU_, mulY_, mulTau_;
  Eigen::VectorXd mulGuess_;      // M: the NNLS's first guess
  std::vector<char> mulPassive_;  // (L + 1) x M: per level, the rows passive at the end of its last NNLS
  bool coneFixed_ = false;        // the last cone test found P = {0}: x fixed by the rows above
  int coneK_ = -1, coneRho_ = 0;  // B's QR (coneBt_, coneTauB_) covers levels < coneK_ (-1: none yet), rank coneRho_
  double coneBig_ = 0.0;          // the largest norm of its rows
  std::vector<signed char> fullRank_;   // per level: -1 unknown, else whether its rows have rank n
  std::vector<char> identity_;          // per level, with fullRank_: whether its rows are I (n x n)
  std::vector<Eigen::MatrixXd> seenA_;  // the rows fullRank_ was decided for
  std::vector<Eigen::MatrixXd> lastA_;  // per level: the rows loadRows() last copied into Ar_
  std::vector<char> loaded_;            // per level: whether Ar_ holds lastA_ (not after a donor's rows)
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
  int wDone_ = 0, yDone_ = 0;        // dampedNullSpace(): W's rows factored, and Y_'s reflections, so far
  bool yFormed_ = false;             // Y_ holds Z H_0 ⋯ H_{yDone_−1} (else it is formed again from Z)
  std::vector<signed char> role_;    // per row: Role
  std::vector<char> wasFrozen_;      // per row: added a frozen direction in the last solve (rank hysteresis)
  std::vector<int> frozen_, wList_;  // per level: frozen directions added (its rank); W's rows
  Eigen::VectorXd cLo_, cUp_;        // per row: a constraint row's bounds
  Eigen::MatrixXd Bt_, Y_, G_;       // Zᵀ C_Wᵀ and its QR; Z Q; the level's stacked least squares and its QR
  Eigen::VectorXd tauW_, rhs_, e_, p_, tauG_, u_;
  bool dampedIdentity_ = false;  // the level being solved is I x = t
  Eigen::MatrixXd Sm_;           // 2n x n: the few-rows step's small least squares
  Eigen::MatrixXd ckX_;          // n x L: x after each level of the last damped solve
  // Softly held directions (NativeSettings::softHold): unit d (columns of
  // softD_), the value held c, the square root of the weight; softEnd_[k]:
  // how many the levels up to k hold. eqRows_/softF_: a level's equality
  // rows and their parts in Z (n x rows) while it freezes.
  Eigen::MatrixXd softD_, softF_;
  Eigen::VectorXd softC_, softW_;
  int nSoft_ = 0;
  std::vector<int> softEnd_, eqRows_;
  int ckLevels_ = 0;         // levels of the last damped solve with a checkpoint
  bool ckReusable_ = false;  // the last solve left a checkpoint a later solve may start from
};

// Row `row` of the copied rows (Ar_) times x: inline, it is the inner loop.
// A 7-joint arm's n unrolled (the same sum, in the same order).
inline double NativeSolver::Impl::rowValue(int row, const Eigen::VectorXd& x) const {
  const double* a = Ar_.data() + static_cast<long>(row) * n_;
  const double* v = x.data();
  if (n_ == 7) return a[0] * v[0] + a[1] * v[1] + a[2] * v[2] + a[3] * v[3] + a[4] * v[4] + a[5] * v[5] + a[6] * v[6];
  if (n_ >= 8) return Eigen::Map<const Eigen::VectorXd>(a, n_).dot(x);
  double s = 0.0;
  for (int i = 0; i < n_; ++i) s += a[i] * v[i];
  return s;
}

}  // namespace hqp
