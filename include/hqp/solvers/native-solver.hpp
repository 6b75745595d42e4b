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
// keep their least-squares slack. The reflections are kept, never
// multiplied out: in the coordinates they define the working rows are block
// lower triangular, so a step, a residual or a multiplier needs no pass
// through them (each level's rows go down once, x comes back once).
// The minimum-norm objective is the last
// level. A primal step toward that solution stops at the first off row it
// would violate (the row joins the working set; of rows it would violate
// at once, the one it leaves fastest); at the solution, a row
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
// would often be blocked again at once). Mostly it is settled without P
// (NativeSettings::coneTest): every multiplier that balances the gradient is
// the basic one plus a combination of the working rows' dependencies (a row
// without a pivot at its level, less the rows above and its level's pivots
// that make it: the factorizations give it, like a multiplier), so level k is
// optimal iff some such combination gives every tight row the right sign, a
// small nonnegative least squares over the tight rows' share of those
// dependencies. Where that is not clear, with a few tight rows, it is
// settled without P where that is cheaper: the
// working rows' hierarchy, through the factorizations it has, is solved for
// "tight row t +1, every other row as it is"; its residuals say which
// combinations of tight rows can move (those they cancel in), and a small
// nonnegative least squares over those decides; a row it moves inward is
// released. Within one optimality
// check the QR of those non-tight rows grows level by level, and once they
// fix x (P = {0}) no level below is checked. Below a level of equality
// rows with full column rank, x is fixed and no level is checked; when those
// rows are the identity (a posture over every variable), that level is
// solved in closed form, x += Z Zᵀ (t − x), without a factorization.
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
// Between iterations a working-set change refactors its level and those
// below, except a row that joins dependent on its level's rows (at a
// friction pyramid's apex, say): the level's basis stays, the row joins its
// columns, the levels below are kept.
//
// Not done: rank-1 factorization updates for the other changes (a row that
// changes a level's rank or basis; in the damped mode, every change
// refactors the level's stacked least squares); in the strict mode, reuse of a shared prefix across the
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

#include <memory>

#include "hqp/solvers/hierarchical-solver.hpp"

namespace hqp {

/// How the strict native solver reaches the null space the levels above a
/// level leave (NativeSettings::nullSpace).
enum class NullSpace {
  Reflections,  ///< never formed: the rows through the Householder reflections of the levels above
  Basis,        ///< formed: an explicit basis Z per level, the rows times Z (slower; a second way, for checks)
};

/// How the strict native solver settles the cone test, where the
/// multipliers above a level are not unique (NativeSettings::coneTest).
enum class ConeTest {
  /// by the working rows' dependencies where that is clear, else by the
  /// tight rows' dependence where a rough count of flops finds it cheaper,
  /// else in full
  Auto,
  ByMultipliers,  ///< by the working rows' dependencies wherever that is clear, else in full
  ByDependence,   ///< by the tight rows' dependence wherever that is clear (a few tight rows), else in full
  Full,           ///< always in full: a basis of P and a nonnegative least squares in it
};

struct NativeSettings {
  int maxIterations = 0;               ///< working-set changes per solve; 0: 50 + 4 (rows + n)
  double rankTolerance = 1e-10;        ///< a pivot below this x the level's largest row norm is rank-deficient
  double feasibilityTolerance = 1e-9;  ///< x (1 + |bound|): an off row this close to its bound is satisfied
  double multiplierTolerance = 1e-9;   ///< x (1 + |gradient|): wrong-sign μ ‖row‖ below it are ignored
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
  /// values reached in the directions it weighs (softHold), its inequality
  /// rows their bounds widened to the value reached): a near-
  /// singular direction of singular value σ gets σ/(σ² + λ²) of its target,
  /// not 1/σ, and no rank decision is needed within a level. Solved level by
  /// level (src/solvers/native/damped.cpp). 0: the strict hierarchy.
  double damping = 0.0;
  /// ρ >= 0, damped mode only: the levels below an inequality row violated
  /// by v may add up to ρ v to its violation (its bound widened to the
  /// value reached and ρ v beyond). A violated row then bounds a lower
  /// level only in the directions it weighs: where the row's component in
  /// the freedom left is c, the bound lies ρ v / c away, so as c passes
  /// through zero the bound recedes instead of flipping sides (with ρ = 0
  /// the lower levels' optimum jumps there). 0: they may only lessen it.
  double violationSlack = 0.01;
  /// κ >= 0, damped mode only: how a soft level's equality rows hold for
  /// the levels below. In the freedom the levels above left, those rows have
  /// singular directions d of singular value σ: a direction with σ >= κλ
  /// keeps the value reached exactly, a weaker one is held with weight
  /// ω = (σ/λ)² / (1 − (σ/κλ)²) on the square of its change in every level
  /// below (0 at σ = 0, growing without bound as σ nears κλ). Directions the
  /// level barely weighs then leave the levels below their freedom instead
  /// of fencing them into a sliver whose shape turns as 1/σ (their optimum
  /// jumps there), and nothing jumps as σ crosses κλ. 0: every direction
  /// exactly.
  double softHold = 2.0;
  /// Strict mode: the way to each level's null space; the same hierarchy
  /// either way (to rounding). Reflections is the faster on every case of
  /// `hqp bench` (docs/benchmarks.md).
  NullSpace nullSpace = NullSpace::Reflections;
  /// Strict mode: how the cone test is settled; the same decisions either
  /// way (to rounding, in degenerate problems).
  ConeTest coneTest = ConeTest::Auto;
};

class NativeSolver final : public HierarchicalSolver {
 public:
  explicit NativeSolver(NativeSettings settings = {});
  ~NativeSolver() override;
  NativeSolver(NativeSolver&&) noexcept;
  NativeSolver& operator=(NativeSolver&&) noexcept;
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
  SolverCapabilities capabilities() const override;
  /// Whether the last solve took a donor's factorization (a SameRows hint).
  bool lastReusedFactorization() const;
  /// The next solve starts cold (empty working set, x = 0).
  void reset();
  const NativeSettings& settings() const;
  /// Working-set changes of the last solve.
  int lastIterations() const;

 private:
  class Impl;  // src/solvers/native/native-impl.hpp
  std::unique_ptr<Impl> impl_;
};

}  // namespace hqp
