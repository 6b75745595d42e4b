// The native active-set solver against two cascade backends on random
// problems of every kind (fixed seeds), warm against cold, and its bounds.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>

#include "../src/solvers/householder.hpp"
#include "hqp/io/problem-file.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/solvers/native-solver.hpp"
#include "lex-compare.hpp"
#include "random-problems.hpp"
#include "reference.hpp"

using namespace hqp;

namespace {
using test::lexCompare;
using test::residualGap;
using test::scaleOf;

// Fewer problems under sanitizers (HQP_FAST_TESTS set by make test-sanitize).
int count(int full) { return std::getenv("HQP_FAST_TESTS") ? std::max(1, full / 10) : full; }

// Random problems of every kind, every other one larger (up to n variables,
// `levels` levels, `rows` rows a level).
test::RandomProblemSettings everyKind(int p, int n, int levels, int rows) {
  test::RandomProblemSettings s;
  s.infeasibleHard = 0.05;
  if (p % 2) {
    s.maxN = n;
    s.maxLevels = levels;
    s.maxRows = rows;
  }
  return s;
}

// A box [−1, 1]ⁿ (hard), `tasks` levels of 1..maxRows random rows (their
// rows also in A0, to drift from) and a posture I x (bounds left to the caller).
Hierarchy boxTasksPosture(std::mt19937& rng, int n, int tasks, int maxRows, std::vector<Eigen::MatrixXd>& A0) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Hierarchy h(n);
  Level& box = h.addLevel("box", n, true);
  box.A.setIdentity();
  box.lower.setConstant(-1.0);
  box.upper.setConstant(1.0);
  for (int k = 0; k < tasks; ++k) {
    Level& l = h.addLevel("task" + std::to_string(k), 1 + static_cast<int>(rng() % maxRows));
    l.A = Eigen::MatrixXd::NullaryExpr(l.rows(), n, [&] { return U(rng); });
    A0.push_back(l.A);
  }
  h.addLevel("posture", n).A.setIdentity();
  return h;
}

// Where eiquadprog's and qpOASES's cascades agree on problem p (the same
// status, optimal or hard-infeasible, residuals within 1e-6): the native
// status s is theirs and no level of x is worse than eiquadprog's beyond
// 1e-4 (beyond 1e-7 it counts as borderline). Returns whether they agreed.
bool checkAgainstCascades(const Hierarchy& h, const HierarchySolution& x, SolveStatus s, HierarchicalSolver& eiq,
                          HierarchicalSolver& qpo, int p, int& borderline) {
  HierarchySolution e, q;
  const SolveStatus se = eiq.solve(h, e), sq = qpo.solve(h, q);
  if (se != sq || residualGap(h, e, q) > 1e-6 || (se != SolveStatus::Optimal && se != SolveStatus::HardInfeasible))
    return false;
  EXPECT_EQ(s, se) << "problem " << p;
  if (lexCompare(h, x, e, 1e-7) > 0) {
    ++borderline;
    EXPECT_LE(lexCompare(h, x, e, 1e-4), 0) << "problem " << p << ": a level's residual is worse than the cascade's";
  }
  return true;
}

// Levels 1 .. A0.size() (boxTasksPosture's tasks) at time t: their rows
// A0[k] (1 + 0.05 sin(3t + k)), targets 0.4 sin(2t + k) (the first one
// one-sided, a lower bound, where asked).
void driftTasks(Hierarchy& h, const std::vector<Eigen::MatrixXd>& A0, double t, bool firstOneSided = false) {
  for (std::size_t k = 0; k < A0.size(); ++k) {
    Level& l = h.levels[1 + k];
    const double phase = static_cast<double>(k);
    l.A = A0[k] * (1.0 + 0.05 * std::sin(3.0 * t + phase));
    l.lower.setConstant(0.4 * std::sin(2.0 * t + phase));
    l.upper = k == 0 && firstOneSided ? Eigen::VectorXd::Constant(l.rows(), kInf) : l.lower;
  }
}

}  // namespace

// The kernels the solver runs on, against their plain forms: a reflection
// on four columns at a time in vectors of 2 and 4 doubles (any rows,
// columns, leading dimension) is the plain reflection to rounding; the
// pivoted QR with downdated column norms has the same rank as the one that
// recomputes them, and Q R is the matrix with its columns permuted.
TEST(Householder, WideKernelsAndDowndatedNormsAreThePlainOnes) {
  namespace hh = householder;
  std::mt19937 rng(20261229);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  double worstReflection = 0.0, worstQr = 0.0;
  for (int trial = 0; trial < count(2000); ++trial) {
    const int rows = 1 + static_cast<int>(rng() % 40), cols = static_cast<int>(rng() % 10);
    const int lda = rows + static_cast<int>(rng() % 3);
    std::vector<double> A(static_cast<std::size_t>(lda) * std::max(cols, 1)), ess(std::max(rows - 1, 1));
    for (double& v : A) v = U(rng);
    for (double& v : ess) v = U(rng);
    const double tau = 1.0 + U(rng);
    std::vector<double> plain = A, two = A, four = A;
    hh::applyLeft(plain.data(), lda, rows, cols, ess.data(), tau);
    hh::applyLeftWide<2>(two.data(), lda, rows, cols, ess.data(), tau);
    hh::applyLeftWide<4>(four.data(), lda, rows, cols, ess.data(), tau);
    for (std::size_t i = 0; i < A.size(); ++i) {
      worstReflection = std::max({worstReflection, std::abs(two[i] - plain[i]), std::abs(four[i] - plain[i])});
      ASSERT_NEAR(two[i], plain[i], 1e-12 * (1.0 + std::abs(plain[i]))) << "trial " << trial;
      ASSERT_NEAR(four[i], plain[i], 1e-12 * (1.0 + std::abs(plain[i]))) << "trial " << trial;
    }
  }
  for (int trial = 0; trial < count(1000); ++trial) {
    // A random m x c matrix of rank at most k, its columns scaled over decades.
    const int m = 1 + static_cast<int>(rng() % 30), c = 1 + static_cast<int>(rng() % 30);
    const int k = 1 + static_cast<int>(rng() % std::min(m, c));
    Eigen::MatrixXd B = Eigen::MatrixXd::NullaryExpr(m, k, [&] { return U(rng); }) *
                        Eigen::MatrixXd::NullaryExpr(k, c, [&] { return U(rng); });
    for (int j = 0; j < c; ++j) B.col(j) *= std::pow(10.0, 3.0 * U(rng));
    const double tol = 1e-10 * B.colwise().norm().maxCoeff();
    Eigen::MatrixXd Q1 = B, Q2 = B;
    std::vector<int> p1(c), p2(c);
    std::vector<double> t1(c), t2(c), work(2 * c);
    const int r1 = hh::qrcp(Q1.data(), m, m, c, tol, p1.data(), t1.data());
    const int r2 = hh::qrcp<4>(Q2.data(), m, m, c, tol, p2.data(), t2.data(), 0, 0.0, work.data());
    ASSERT_EQ(r1, r2) << "trial " << trial << " " << m << " x " << c << " rank " << k;
    ASSERT_LE(r2, k);
    // Q R from the downdated QR, the reflections applied back to R (its first r2 rows).
    Eigen::MatrixXd R = Eigen::MatrixXd::Zero(m, c);
    for (int j = 0; j < c; ++j)
      for (int i = 0; i <= std::min(j, r2 - 1); ++i) R(i, j) = Q2(i, j);
    for (int j = r2 - 1; j >= 0; --j) hh::applyLeft(R.data() + j, m, m - j, c, Q2.data() + j * m + j + 1, t2[j]);
    for (int j = 0; j < c; ++j) {
      const double gap = (R.col(j) - B.col(p2[j])).norm() / B.colwise().norm().maxCoeff();
      worstQr = std::max(worstQr, gap);
      EXPECT_LT(gap, 1e-9) << "trial " << trial << " column " << j;
    }
  }
  std::printf("kernels: worst reflection gap %.1e; downdated QR: worst |QR - AP| %.1e of the largest column\n",
              worstReflection, worstQr);
}

// Native and the two cascade backends on thousands of random problems. When
// the references agree with each other (tolerance 1e-6 relative), native
// must be at least as good lexicographically (lexCompare: residuals within
// 1e-7 of each level's scale, or better); where every level agrees, x
// within 1e-4 (relative).
TEST(NativeSolver, AgreesWithTheCascadeOnRandomProblems) {
  std::mt19937 rng(20261212);
  NativeSolver native;
  auto eiq = makeSolver("eiquadprog"), prox = makeSolver("qpoases");
  const int problems = count(3000);
  int compared = 0, refsDisagree = 0, hardInfeasible = 0, better = 0, borderline = 0;
  double nativeSeconds = 0.0;
  double worstResidual = 0.0, worstX = 0.0;
  for (int p = 0; p < problems; ++p) {
    test::RandomProblemSettings s;
    s.infeasibleHard = 0.05;
    test::RandomProblemInfo info;
    const Hierarchy h = test::randomProblem(rng, s, &info);
    ASSERT_NO_THROW(h.validate());
    HierarchySolution a, b, c;
    native.reset();
    const auto t0 = std::chrono::steady_clock::now();
    const SolveStatus sn = native.solve(h, a);
    nativeSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(a.x.allFinite()) << "problem " << p;
    EXPECT_NE(sn, SolveStatus::IterationLimit) << "problem " << p << " took " << native.lastIterations();
    if (const char* dir = std::getenv("HQP_DUMP_DIR"); dir && sn == SolveStatus::IterationLimit)
      io::writeProblemFile(h, std::string(dir) + "/native-limit-" + std::to_string(p) + ".json");
    const SolveStatus se = eiq->solve(h, b), sp = prox->solve(h, c);
    if (se != sp || residualGap(h, b, c) > 1e-6 || (se != SolveStatus::Optimal && se != SolveStatus::HardInfeasible)) {
      ++refsDisagree;
      continue;
    }
    if (se == SolveStatus::HardInfeasible) ++hardInfeasible;
    EXPECT_EQ(sn, se) << "problem " << p;
    const int lex = lexCompare(h, a, b, 1e-7);
    if (lex < 0) ++better;
    if (const char* dir = std::getenv("HQP_DUMP_DIR"); dir && lex > 0)
      io::writeProblemFile(h, std::string(dir) + "/native-" + std::to_string(p) + ".json");
    // Worse by a hair: the references' violations below 1e-9 still buy ill-conditioned
    // lower levels up to ~1e-6 (relative); counted, and bounded below. Beyond 1e-4: a failure.
    if (lex > 0) {
      ++borderline;
      EXPECT_LE(lexCompare(h, a, b, 1e-4), 0) << "problem " << p << " n=" << h.n << " levels " << h.levels.size()
                                              << ": a level's residual is worse than the cascade's";
    }
    if (lex == 0) worstResidual = std::max(worstResidual, residualGap(h, a, b));
    if (lex == 0 && se == SolveStatus::Optimal && (b.x - c.x).norm() < 1e-5 * (1.0 + b.x.norm())) {
      const double gx = (a.x - b.x).norm() / (1.0 + b.x.norm());
      worstX = std::max(worstX, gx);
      if (const char* dir = std::getenv("HQP_DUMP_DIR"); dir && gx > 1e-4)
        io::writeProblemFile(h, std::string(dir) + "/native-x-" + std::to_string(p) + ".json");
      EXPECT_LT(gx, 1e-4) << "problem " << p;
    }
    ++compared;
  }
  std::printf(
      "native vs cascade: %d problems, %d compared, %d where the references disagree, %d hard-infeasible, "
      "%d where native is lexicographically better (beyond 1e-7), %d where worse by 1e-7..1e-4; where equal: worst "
      "residual gap %.2e, "
      "worst x gap %.2e\n",
      problems, compared, refsDisagree, hardInfeasible, better, borderline, worstResidual, worstX);
  std::printf("native: %.1f us per problem on average (cold, Debug or Release as built)\n",
              1e6 * nativeSeconds / problems);
  EXPECT_GT(compared, problems * 8 / 10);
  EXPECT_LE(borderline, compared / 200 + 1);
}

// Cold solves where many rows sit at their bound at x = 0 (one-sided bounds
// moved to 0, as a contact force's cone at zero force: they join on
// zero-length steps, a degenerate start). Against both cascades on
// random problems of every kind, as AgreesWithTheCascadeOnRandomProblems:
// the same status, at least as good lexicographically (1e-7; a counted few
// by at most 1e-4), and never the iteration limit.
TEST(NativeSolver, ColdStartsAtZeroBoundsAgreeWithTheCascade) {
  std::mt19937 rng(20261228);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  NativeSolver native;
  auto eiq = makeSolver("eiquadprog"), qpo = makeSolver("qpoases");
  int compared = 0, borderline = 0;
  for (int p = 0; p < count(1500); ++p) {
    test::RandomProblemSettings s;
    s.infeasibleHard = 0.05;
    Hierarchy h = test::randomProblem(rng, s);
    const double share = 0.3 + 0.6 * U(rng);
    for (Level& l : h.levels)
      for (int i = 0; i < l.rows(); ++i) {
        if (U(rng) > share) continue;
        if (std::isfinite(l.lower[i]) && !std::isfinite(l.upper[i])) l.lower[i] = 0.0;
        if (!std::isfinite(l.lower[i]) && std::isfinite(l.upper[i])) l.upper[i] = 0.0;
      }
    ASSERT_NO_THROW(h.validate());
    HierarchySolution a;
    native.reset();
    const SolveStatus sn = native.solve(h, a);
    ASSERT_TRUE(a.x.allFinite()) << "problem " << p;
    EXPECT_NE(sn, SolveStatus::IterationLimit) << "problem " << p;
    if (!checkAgainstCascades(h, a, sn, *eiq, *qpo, p, borderline)) continue;
    ++compared;
  }
  std::printf("cold starts at zero bounds: %d compared, %d worse by 1e-7..1e-4\n", compared, borderline);
  EXPECT_GT(compared, count(1500) * 7 / 10);
  EXPECT_LE(borderline, compared / 200 + 1);
}

// The two ways to a level's null space (an explicit basis, or the levels'
// reflections applied to each row, the steps and multipliers in their
// coordinates) are the same hierarchy: on random problems of every size,
// the same status, x and residuals to rounding; the default is the
// reflections, bitwise.
TEST(NativeSolver, BothWaysToTheNullSpaceGiveTheSameHierarchy) {
  std::mt19937 rng(20261224);
  int compared = 0;
  double worstX = 0.0;
  NativeSettings basis, reflections;
  basis.nullSpace = NullSpace::Basis;
  reflections.nullSpace = NullSpace::Reflections;
  for (int p = 0; p < count(600); ++p) {
    const test::RandomProblemSettings s = everyKind(p, 40, 8, 12);
    const Hierarchy h = test::randomProblem(rng, s);
    NativeSolver a(basis), b(reflections), byDefault;
    HierarchySolution sa, sb, sc;
    const SolveStatus ta = a.solve(h, sa), tb = b.solve(h, sb), tc = byDefault.solve(h, sc);
    ASSERT_EQ(ta, tb) << "problem " << p;
    ASSERT_EQ(ta, tc) << "problem " << p;
    const double gx = (sa.x - sb.x).norm() / (1.0 + sa.x.norm());
    worstX = std::max(worstX, gx);
    EXPECT_LT(gx, 1e-8) << "problem " << p << " n=" << h.n << " levels " << h.levels.size();
    EXPECT_LT(residualGap(h, sa, sb), 1e-8) << "problem " << p;
    EXPECT_TRUE(sc.x == sb.x) << "problem " << p;
    ++compared;
  }
  std::printf("null space: %d problems, worst x gap %.2e between the two ways\n", compared, worstX);
}

// Rows on part of the variables (a controller's joint tasks beside its
// contact forces, unit rows, zero columns): the reflections skip the
// entries and the rows they cannot reach. The same hierarchy as the
// explicit basis to rounding, and as good as the cascade.
TEST(NativeSolver, RowsOnPartOfTheVariablesGiveTheSameHierarchy) {
  std::mt19937 rng(20261225);
  NativeSettings basis;
  basis.nullSpace = NullSpace::Basis;
  auto eiq = makeSolver("eiquadprog"), qpo = makeSolver("qpoases");
  int compared = 0, cascade = 0, borderline = 0, differing = 0;
  double worstX = 0.0;
  for (int p = 0; p < count(600); ++p) {
    const test::RandomProblemSettings s = everyKind(p, 40, 8, 12);
    Hierarchy h = test::randomProblem(rng, s);
    const int split = std::uniform_int_distribution<int>(1, std::max(1, h.n - 1))(rng);
    const int zeroColumn = h.n > 2 && rng() % 2 ? static_cast<int>(rng() % h.n) : -1;
    for (Level& l : h.levels)
      for (int i = 0; i < l.rows(); ++i) {
        const unsigned kind = rng() % 5;
        if (kind == 0) l.A.row(i).tail(h.n - split).setZero();  // the first variables only
        if (kind == 1) l.A.row(i).head(split).setZero();        // the last ones
        if (kind == 2) {                                        // a unit row
          const int c = static_cast<int>(rng() % h.n);
          l.A.row(i).setZero();
          l.A(i, c) = 1.0;
        }
        if (zeroColumn >= 0) l.A(i, zeroColumn) = 0.0;
        if (l.A.row(i).isZero()) l.A(i, (zeroColumn + 1) % h.n) = 1.0;
      }
    NativeSolver a(basis), b;
    HierarchySolution sa, sb;
    const SolveStatus ta = a.solve(h, sa), tb = b.solve(h, sb);
    ASSERT_EQ(ta, tb) << "problem " << p;
    ASSERT_TRUE(sb.x.allFinite()) << "problem " << p;
    const double gx = (sa.x - sb.x).norm() / (1.0 + sa.x.norm());
    // Rank decisions on these degenerate rows may part the two ways on a rare
    // problem (the basis then the worse one); the default is held to the cascade.
    const bool differ = gx > 1e-8 || residualGap(h, sa, sb) > 1e-8;
    if (differ)
      ++differing;
    else
      worstX = std::max(worstX, gx);
    if (zeroColumn >= 0)
      EXPECT_LT(std::abs(sb.x[zeroColumn]), 1e-9 * (1.0 + sb.x.norm()))
          << "problem " << p << ": least norm, a free variable";
    ++compared;
    if (!checkAgainstCascades(h, sb, tb, *eiq, *qpo, p, borderline)) continue;
    ++cascade;
  }
  std::printf(
      "rows on part of the variables: %d problems, worst x gap %.2e to the basis (%d apart beyond 1e-8); %d "
      "against the cascade, %d worse by 1e-7..1e-4\n",
      compared, worstX, differing, cascade, borderline);
  EXPECT_LE(differing, compared / 200 + 1);
  EXPECT_GT(cascade, compared * 6 / 10);
  EXPECT_LE(borderline, cascade / 200 + 1);
}

// Two `make stress` problems with rows of very different norms in one
// level, where the native solver's tolerances once ended a level at a point
// that cost the lower levels (see docs/solvers.md): native must be as good as
// both cascades, lexicographically (1e-7 of each level's scale).
//  - a row of norm 1e-6 in an infeasible level, which must leave a bound it
//    is over-satisfied at by 2e-13 (above its rounding, below 1e-12), or the
//    slack of its neighbour is fixed for the levels below (level 3: 1.52
//    instead of 1.37);
//  - rounding of 2e-10 on a row with a bound of 1e6, which must give no
//    gradient (it asked for releases that blocked at once and, kept against
//    cycling, stopped a release level 3 needed: 3993 instead of 0.78);
//  - a conflicting level with a row of norm 1e5 (residual 6e4), where a
//    row's slack of 3e-7 (within the least squares' rounding) releases it
//    and the next step blocks on it again at 1.8e-6: without the revisit rule
//    (a working set seen before keeps the row released there) it cycled to
//    the iteration limit.
TEST(NativeSolver, RowsOfVeryDifferentNormsAgreeWithTheCascades) {
  for (const char* file : {"native-small-row-at-bound.json", "native-rounding-gradient.json", "native-cycle.json"}) {
    const Hierarchy h = io::readProblemFile(std::string(HQP_TEST_DATA "/") + file);
    NativeSolver native;
    HierarchySolution a;
    ASSERT_EQ(native.solve(h, a), SolveStatus::Optimal) << file;
    for (const char* ref : {"eiquadprog", "qpoases"}) {
      HierarchySolution b;
      ASSERT_EQ(makeSolver(ref)->solve(h, b), SolveStatus::Optimal) << file << " " << ref;
      EXPECT_LE(lexCompare(h, a, b, 1e-7), 0) << file << ": native is worse than " << ref;
    }
  }
}

// A soft level of rows (1, 1, 1) scaled from 52 to 5e9 (found by
// fuzz-solvers): the largest row sits at its bound with a multiplier of
// 1e-11, a gradient of 0.1 through that row's norm. The multipliers' test
// weighs a row by its part of the gradient (μ ‖a‖); weighed by μ alone the
// row stayed and level 1 ended at 29.72 where the levels 0..1 alone reach
// 3.146. Every level as good as on its prefix alone, and level 1 as
// eiquadprog's cascade.
TEST(NativeSolver, AHugeRowWithATinyMultiplierIsReleased) {
  const Hierarchy h = io::readProblemFile(std::string(HQP_TEST_DATA "/native-huge-row-multiplier.json"));
  NativeSolver native;
  HierarchySolution a, ref;
  ASSERT_EQ(native.solve(h, a), SolveStatus::Optimal);
  for (std::size_t k = 0; k + 1 < h.levels.size(); ++k) {
    Hierarchy prefix(h.n);
    prefix.levels.assign(h.levels.begin(), h.levels.begin() + static_cast<long>(k) + 1);
    NativeSolver alone;
    HierarchySolution b;
    ASSERT_EQ(alone.solve(prefix, b), SolveStatus::Optimal) << "levels 0.." << k;
    EXPECT_LE(a.levels[k].residual, b.levels[k].residual + 1e-6 * (1.0 + b.levels[k].residual)) << "level " << k;
  }
  ASSERT_EQ(makeSolver("eiquadprog")->solve(h, ref), SolveStatus::Optimal);
  EXPECT_NEAR(a.levels[1].residual, ref.levels[1].residual, 1e-6 * ref.levels[1].residual);
}

// A warm start from a neighbouring problem gives the cold answer (strict and
// damped; the strict mode's warm start also saves working-set changes).
TEST(NativeSolver, WarmStartMatchesColdOnDriftingProblems) {
  for (double damping : {0.0, 0.1}) {
    std::mt19937 rng(99);
    const int series = count(200);
    int maxWarmIterations = 0;
    long warmTotal = 0, coldTotal = 0;
    NativeSettings settings;
    settings.damping = damping;
    for (int sIdx = 0; sIdx < series; ++sIdx) {
      test::RandomProblemSettings s;
      s.maxLogScale = 0.0;
      Hierarchy h = test::randomProblem(rng, s);
      NativeSolver warm(settings), cold(settings);
      std::uniform_real_distribution<double> U(-1.0, 1.0);
      for (int tick = 0; tick < 20; ++tick) {
        for (auto& l : h.levels)
          for (int i = 0; i < l.rows(); ++i) {
            const double delta = 0.02 * U(rng);
            if (l.hard) continue;
            if (std::isfinite(l.lower[i])) l.lower[i] += delta;
            if (std::isfinite(l.upper[i])) l.upper[i] += delta;
            l.A.row(i) *= 1.0 + 0.01 * U(rng);
          }
        HierarchySolution a, b;
        warm.solve(h, a);
        cold.reset();
        cold.solve(h, b);
        EXPECT_EQ(a.status, b.status);
        EXPECT_LT(residualGap(h, a, b), 1e-7) << "series " << sIdx << " tick " << tick;
        EXPECT_LT((a.x - b.x).norm(), 1e-5 * (1.0 + b.x.norm())) << "series " << sIdx << " tick " << tick;
        if (tick > 0) {
          maxWarmIterations = std::max(maxWarmIterations, warm.lastIterations());
          warmTotal += warm.lastIterations();
          coldTotal += cold.lastIterations();
        }
      }
    }
    std::printf("damping %.1f: working-set changes per solve: warm %.2f (max %d), cold %.2f\n", damping,
                static_cast<double>(warmTotal) / (series * 19), maxWarmIterations,
                static_cast<double>(coldTotal) / (series * 19));
    if (damping == 0.0) {
      EXPECT_LT(warmTotal, coldTotal);
    }
  }
}

// The rows of a level equal to the last solve's are not copied again; after
// a solve on a donor's rows (solveReusing) they are. a, then b on the rows a
// donor solved b with, then a again (whose rows the solver copied before the
// donor's), then a with one entry changed: each as a fresh solver's answer
// (a warm start: statuses equal, residuals and x to the warm-start tests'
// tolerances).
TEST(NativeSolver, RowsKeptFromTheLastSolveAreTheProblemsRows) {
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int p = 0; p < count(300); ++p) {
    test::RandomProblemSettings s;
    s.maxLogScale = 0.0;
    const Hierarchy a = test::randomProblem(rng, s);
    Hierarchy b = a, c = a;
    for (auto& l : b.levels) l.A *= 1.0 + 0.2 * U(rng);
    Level& last = c.levels.back();
    if (last.rows() > 0) last.A(0, 0) += 0.25;
    NativeSolver donor, solver;
    HierarchySolution sd;
    donor.solve(b, sd);
    for (int step = 0; step < 4; ++step) {
      const Hierarchy& h = step == 1 ? b : step == 3 ? c : a;
      HierarchySolution got, want;
      if (step == 1)
        solver.solveReusing(b, Reuse::rows(donor), got);
      else
        solver.solve(h, got);
      NativeSolver fresh;
      fresh.solve(h, want);
      EXPECT_EQ(got.status, want.status) << "problem " << p << " step " << step;
      EXPECT_LT(residualGap(h, got, want), 1e-7) << "problem " << p << " step " << step;
      EXPECT_LT((got.x - want.x).norm(), 1e-5 * (1.0 + want.x.norm())) << "problem " << p << " step " << step;
    }
  }
}

// A transition's main problem and its old-order auxiliary have the same rows
// and different bounds: solveReusing(Reuse::rows) takes the donor's rows and, when the
// working sets match, its factorization. Bitwise the result of solve().
TEST(NativeSolver, SameRowsReuseIsBitwiseTheFullSolve) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int solves = 0, reused = 0;
  for (int sIdx = 0; sIdx < count(200); ++sIdx) {
    test::RandomProblemSettings s;
    s.maxLogScale = 0.0;
    Hierarchy old = test::randomProblem(rng, s);
    NativeSolver donor, reuser, plain;
    // Small offsets keep the working set mostly (reuse), large ones change it.
    const double offset = sIdx % 3 == 0 ? 0.5 : 1e-3;
    for (int tick = 0; tick < 20; ++tick) {
      for (auto& l : old.levels)
        for (int i = 0; i < l.rows(); ++i) {
          if (l.hard) continue;
          const double delta = 0.02 * U(rng);
          if (std::isfinite(l.lower[i])) l.lower[i] += delta;
          if (std::isfinite(l.upper[i])) l.upper[i] += delta;
          l.A.row(i) *= 1.0 + 0.01 * U(rng);
        }
      Hierarchy main = old;  // blended bounds: the same rows, bounds moved on the soft levels
      for (auto& l : main.levels)
        for (int i = 0; i < l.rows(); ++i) {
          if (l.hard) continue;
          const double delta = offset * U(rng);
          if (std::isfinite(l.lower[i])) l.lower[i] += delta;
          if (std::isfinite(l.upper[i])) l.upper[i] += delta;
        }
      HierarchySolution so, sr, sp;
      donor.solve(old, so);
      const SolveStatus st = reuser.solveReusing(main, Reuse::rows(donor), sr);
      EXPECT_EQ(st, plain.solve(main, sp)) << "series " << sIdx << " tick " << tick;
      ASSERT_EQ(sr.x.size(), sp.x.size());
      for (int j = 0; j < sp.x.size(); ++j)
        ASSERT_EQ(sr.x[j], sp.x[j]) << "series " << sIdx << " tick " << tick << " x[" << j << "]";
      for (std::size_t k = 0; k < main.levels.size(); ++k) {
        EXPECT_EQ(sr.levels[k].residual, sp.levels[k].residual) << "series " << sIdx << " level " << k;
        EXPECT_EQ(sr.levels[k].status, sp.levels[k].status) << "series " << sIdx << " level " << k;
      }
      EXPECT_EQ(reuser.lastIterations(), plain.lastIterations());
      ++solves;
      reused += reuser.lastReusedFactorization();
    }
  }
  std::printf("same rows: %d solves, the donor's factorization taken in %d\n", solves, reused);
  EXPECT_GT(reused, solves / 3);
  EXPECT_LT(reused, solves);  // the large offsets change the working set: no reuse there
}

// An early exit (iteration limit, time budget) keeps the priorities of the
// levels it calls solved: each level with status Optimal has the residual of
// the full solve (damped: at most the residual its own solve left, that of
// the problem cut after it, and the violation slack of it, since the levels
// below may lessen a violated inequality row of a level above and add at
// most that fraction to it); the others carry the limit's status.
void expectHonestEarlyExits(const NativeSettings& settings, SolveStatus expected) {
  std::mt19937 rng(5);
  NativeSettings unlimited;
  unlimited.damping = settings.damping;
  NativeSolver limited(settings), full(unlimited);
  int early = 0, partial = 0;
  for (int p = 0; p < 200; ++p) {
    test::RandomProblemSettings rs;
    rs.maxLogScale = 0.0;
    const Hierarchy h = test::randomProblem(rng, rs);
    HierarchySolution sol, ref;
    limited.reset();
    full.reset();
    const SolveStatus st = limited.solve(h, sol);
    ASSERT_EQ(full.solve(h, ref), SolveStatus::Optimal) << "problem " << p;
    EXPECT_TRUE(sol.x.allFinite());
    if (st == SolveStatus::Optimal) continue;
    ASSERT_EQ(st, expected) << "problem " << p;
    ++early;
    const int solved = sol.solvedLevels();
    if (solved > 0) ++partial;
    for (int k = 0; k < static_cast<int>(h.levels.size()); ++k) {
      const LevelStatus ls = sol.levels[k].status;
      if (k < solved && settings.damping > 0.0) {
        Hierarchy cut = h;
        cut.levels.resize(k + 1);
        HierarchySolution own;
        NativeSolver(unlimited).solve(cut, own);
        EXPECT_LE(sol.levels[k].residual,
                  (1.0 + settings.violationSlack) * own.levels[k].residual + 1e-7 * scaleOf(h, k))
            << "problem " << p << " level " << k << " is called solved";
      } else if (k < solved) {
        EXPECT_NEAR(sol.levels[k].residual, ref.levels[k].residual, 1e-7 * scaleOf(h, k))
            << "problem " << p << " level " << k << " is called solved";
      } else {
        EXPECT_TRUE(ls == (expected == SolveStatus::TimeLimit ? LevelStatus::TimeLimit : LevelStatus::IterationLimit) ||
                    ls == LevelStatus::Empty)
            << "problem " << p << " level " << k << ": " << toString(ls);
      }
    }
  }
  std::printf("%s: %d early exits, %d with some levels solved\n", toString(expected), early, partial);
  EXPECT_GT(early, 20);
  EXPECT_GT(partial, 0);
}

TEST(NativeSolver, IterationLimitIsHonest) {
  for (int limit : {1, 3, 6}) {
    NativeSettings s;
    s.maxIterations = limit;
    expectHonestEarlyExits(s, SolveStatus::IterationLimit);
    s.damping = 0.1;  // the damped mode: levels finished are final too
    if (limit < 6) expectHonestEarlyExits(s, SolveStatus::IterationLimit);
  }
}

TEST(NativeSolver, TimeBudgetIsHonest) {
  NativeSettings s;
  s.timeBudget = 1e-9;  // runs out at the first check, after one working-set change
  expectHonestEarlyExits(s, SolveStatus::TimeLimit);
  s.damping = 0.1;
  expectHonestEarlyExits(s, SolveStatus::TimeLimit);
  // A budget that is never reached changes nothing.
  std::mt19937 rng(3);
  NativeSettings roomy;
  roomy.timeBudget = 10.0;
  NativeSolver a(roomy), b;
  for (int p = 0; p < 50; ++p) {
    const Hierarchy h = test::randomProblem(rng);
    HierarchySolution sa, sb;
    EXPECT_EQ(a.solve(h, sa), b.solve(h, sb));
    EXPECT_EQ(sa.x, sb.x);
  }
}

TEST(NativeSolver, IsTheNativeEntryOfMakeSolver) {
  auto s = makeSolver("native");
  EXPECT_EQ(s->name(), "native");
  Hierarchy h(2);
  Level& l = h.addLevel("a", 1);
  l.A << 1, 1;
  l.lower << 2;
  l.upper << 2;
  HierarchySolution sol;
  EXPECT_EQ(s->solve(h, sol), SolveStatus::Optimal);
  EXPECT_NEAR(sol.x[0], 1.0, 1e-12);
  EXPECT_NEAR(sol.x[1], 1.0, 1e-12);
}

// Over-determined levels make the basic multipliers ambiguous (a box,
// 4 one-sided rows, a 6-row task, 3-row tasks and a posture, as the
// benchmark's random hierarchies: n = 7 with 3 levels has 17 working rows on
// 7 variables). Their wrong signs must not send the solver releasing rows that
// block again at once (it did: 4 working-set changes every tick at n = 7,
// 10 at n = 20 with 8 levels, where the free directions are many); the cone
// test decides. Checked against a cold solve and eiquadprog's cascade on
// every tick.
void expectNoSpuriousReleases(int n, int levels, int ticks) {
  std::mt19937 rng(7 + n + levels);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Hierarchy h(n);
  h.addLevel("box", n, true);
  for (int k = 0; k < levels; ++k) {
    const bool last = k == levels - 1;
    h.addLevel("level" + std::to_string(k), last ? n : k == 0 ? 4 : k == 1 ? 6 : 3);
  }
  h.levels[0].A.setIdentity();
  h.levels[0].lower.setConstant(-1.0);
  h.levels[0].upper.setConstant(1.0);
  std::vector<Eigen::MatrixXd> A0;
  std::vector<Eigen::VectorXd> c0;
  for (int k = 1; k <= levels; ++k) {
    Level& l = h.levels[k];
    if (k == levels)
      l.A.setIdentity();
    else
      l.A = Eigen::MatrixXd::NullaryExpr(l.rows(), n, [&] { return U(rng); });
    A0.push_back(l.A);
    c0.push_back(Eigen::VectorXd::NullaryExpr(l.rows(), [&] { return k == levels ? 0.0 : 0.5 * U(rng); }));
  }
  NativeSolver warm, cold;
  auto eiq = makeSolver("eiquadprog");
  long changes = 0;
  for (int tick = 0; tick < ticks; ++tick) {
    const double t = 1e-3 * tick;
    for (int k = 1; k <= levels; ++k) {
      Level& l = h.levels[k];
      if (k < levels) l.A = A0[k - 1] * (1.0 + 0.05 * std::sin(2.0 * t + k));
      l.lower = (c0[k - 1].array() + 0.3 * std::sin(1.3 * t + k)).matrix();
      l.upper = k == 1 ? Eigen::VectorXd::Constant(l.rows(), std::numeric_limits<double>::infinity()) : l.lower;
    }
    HierarchySolution a, b, c;
    ASSERT_EQ(warm.solve(h, a), SolveStatus::Optimal) << "tick " << tick;
    cold.reset();
    ASSERT_EQ(cold.solve(h, b), SolveStatus::Optimal);
    ASSERT_EQ(eiq->solve(h, c), SolveStatus::Optimal);
    EXPECT_LT(residualGap(h, a, b), 1e-9) << "tick " << tick;
    EXPECT_LE(lexCompare(h, a, c, 1e-7), 0) << "tick " << tick;
    EXPECT_LT((a.x - b.x).norm(), 1e-8 * (1.0 + b.x.norm())) << "tick " << tick;
    if (tick > 0) changes += warm.lastIterations();
  }
  std::printf("ambiguous multipliers, n = %d, %d levels: %.3f working-set changes per warm tick\n", n, levels,
              static_cast<double>(changes) / (ticks - 1));
  EXPECT_LT(changes, ticks / 10);
}

TEST(NativeSolver, AmbiguousMultipliersCostNoIterations) {
  expectNoSpuriousReleases(7, 3, count(400));   // one free direction at most
  expectNoSpuriousReleases(20, 8, count(400));  // many
}

// The cone test settled without P wherever it can be, from the working
// rows' dependencies (ConeTest::ByMultipliers) or from the tight rows'
// dependence (ConeTest::ByDependence), and in full give the same hierarchy.
// Problems where it matters: a box at the hard level that rows below push
// against, rows below parallel to those bounds (a posture on every variable:
// each bound row it presses is dependent on a posture row), tasks in between
// and a last level below the posture; drifting, warm-started, n and the
// levels drawn at random; and the random problems of every kind, cold. Same
// statuses, x and residuals to rounding, as good as eiquadprog's cascade, and
// within a tenth of the full test's working-set changes.
void expectTheFullConeTestsHierarchy(ConeTest shortcut, const char* name) {
  std::mt19937 rng(20261225);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  NativeSettings full, fast;
  full.coneTest = ConeTest::Full;
  fast.coneTest = shortcut;
  auto eiq = makeSolver("eiquadprog");
  double worstX = 0.0;
  long iterationsFast = 0, iterationsFull = 0, coldFast = 0, coldFull = 0;
  int solves = 0;
  for (int trial = 0; trial < count(40); ++trial) {
    const int n = 4 + static_cast<int>(rng() % 27), tasks = 1 + static_cast<int>(rng() % 3);
    std::vector<Eigen::MatrixXd> A0;
    Hierarchy h = boxTasksPosture(rng, n, tasks, std::max(1, n / 3), A0);
    const Eigen::VectorXd target = Eigen::VectorXd::NullaryExpr(n, [&] { return 1.6 * U(rng); });
    Level& last = h.addLevel("last", 1 + static_cast<int>(rng() % 3));
    last.A = Eigen::MatrixXd::NullaryExpr(last.rows(), n, [&] { return U(rng); });
    Level& posture = h.levels[h.levels.size() - 2];
    NativeSolver fastTest(fast), fullTest(full);
    for (int tick = 0; tick < 50; ++tick) {
      const double t = 0.02 * tick;
      driftTasks(h, A0, t, trial % 2 == 1);
      posture.lower = (target.array() + 0.5 * std::sin(t)).matrix();
      posture.upper = posture.lower;
      h.levels.back().lower.setConstant(std::cos(t));
      h.levels.back().upper = h.levels.back().lower;
      HierarchySolution a, b, c;
      const SolveStatus sa = fastTest.solve(h, a), sb = fullTest.solve(h, b);
      ASSERT_EQ(sa, sb) << name << " trial " << trial << " tick " << tick;
      ASSERT_EQ(sa, SolveStatus::Optimal);
      const double gx = (a.x - b.x).norm() / (1.0 + b.x.norm());
      worstX = std::max(worstX, gx);
      EXPECT_LT(gx, 1e-8) << name << " trial " << trial << " tick " << tick << " n=" << n;
      EXPECT_LT(residualGap(h, a, b), 1e-8) << name << " trial " << trial << " tick " << tick;
      if (eiq->solve(h, c) == SolveStatus::Optimal)
        EXPECT_LE(lexCompare(h, a, c, 1e-7), 0) << name << " trial " << trial << " tick " << tick;
      iterationsFast += fastTest.lastIterations();
      iterationsFull += fullTest.lastIterations();
      ++solves;
    }
  }
  for (int p = 0; p < count(1000); ++p) {
    const test::RandomProblemSettings s = everyKind(p, 30, 7, 10);
    const Hierarchy h = test::randomProblem(rng, s);
    NativeSolver fastTest(fast), fullTest(full);
    HierarchySolution a, b;
    ASSERT_EQ(fastTest.solve(h, a), fullTest.solve(h, b)) << name << " problem " << p;
    coldFast += fastTest.lastIterations();
    coldFull += fullTest.lastIterations();
    const double gx = (a.x - b.x).norm() / (1.0 + b.x.norm());
    worstX = std::max(worstX, gx);
    EXPECT_LT(gx, 1e-8) << name << " problem " << p << " n=" << h.n;
    EXPECT_LT(residualGap(h, a, b), 1e-8) << name << " problem " << p;
  }
  std::printf("cone test %s: %d drifting solves, iterations %ld (in full %ld); cold %ld (%ld); worst x gap %.2e\n",
              name, solves, iterationsFast, iterationsFull, coldFast, coldFull, worstX);
  // A test that says "not optimal" where the full test says optimal costs
  // releases that block again (the hierarchy is the same after them).
  EXPECT_LE(iterationsFast, iterationsFull + iterationsFull / 10 + 10) << name;
  EXPECT_LE(coldFast, coldFull + coldFull / 10 + 10) << name;
}

TEST(NativeSolver, ConeTestByDependenceGivesTheFullTestsHierarchy) {
  expectTheFullConeTestsHierarchy(ConeTest::ByDependence, "by dependence");
}

TEST(NativeSolver, ConeTestByMultipliersGivesTheFullTestsHierarchy) {
  expectTheFullConeTestsHierarchy(ConeTest::ByMultipliers, "by multipliers");
}

// Bounds on single variables (rows α e_j, α of either sign, 0.3 ≤ |α| ≤ 3)
// and rows on two or three, that lower rows on their variables press
// against: a posture on part of
// the variables (β e_j, some in the bounds' own level, some below), a soft
// one-sided level on single variables that the bounds make infeasible (its
// rows held at a slack), dense tasks between and below. A tight bound whose
// variables kept rows hold each is released for no level below those rows
// (no direction keeping them moves it); the levels down to theirs still
// release it where that helps. Warm along a drift that takes the
// posture targets in and out of the bounds: as good as eiquadprog's cascade
// and the same hierarchy as a cold solve, n and the structure drawn at random.
TEST(NativeSolver, BoundsHeldByRowsOnTheirVariableGiveTheCascadesHierarchy) {
  std::mt19937 rng(20261228);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  auto eiq = makeSolver("eiquadprog");
  auto scaleRow = [&] { return (rng() % 2 ? 1.0 : -1.0) * std::pow(10.0, 0.5 * U(rng)); };
  int solves = 0, compared = 0, tightBounds = 0;
  for (int trial = 0; trial < count(40); ++trial) {
    const int n = 4 + static_cast<int>(rng() % 25);
    std::vector<int> bounded, postured, pushed;
    for (int j = 0; j < n; ++j) {
      if (rng() % 3) bounded.push_back(j);
      if (rng() % 2) postured.push_back(j);
      if (rng() % 5 == 0) pushed.push_back(j);
    }
    if (bounded.empty()) bounded.push_back(0);
    if (postured.empty()) postured.push_back(bounded[0]);
    Hierarchy h(n);
    const bool hardBounds = trial % 2 == 0;
    const int b = static_cast<int>(bounded.size());
    // The bounds' level, with the first posture rows in it (soft bounds
    // only), then rows on two or three variables.
    const int inBounds = hardBounds ? 0 : static_cast<int>(rng() % (postured.size() + 1));
    const int combined = static_cast<int>(rng() % (n / 4 + 1));
    Level& box = h.addLevel("bounds", b + inBounds + combined, hardBounds);
    for (int i = b + inBounds; i < b + inBounds + combined; ++i) {
      double reach = 0.0;
      for (int v = 0; v < 2 + static_cast<int>(rng() % 2); ++v) {
        const double a = scaleRow();
        box.A(i, static_cast<int>(rng() % n)) += a;
        reach += std::abs(a);
      }
      box.lower[i] = rng() % 2 ? -kInf : -0.8 * reach;
      box.upper[i] = 0.8 * reach;
    }
    Eigen::VectorXd alpha(b + inBounds), beta(postured.size());
    for (int i = 0; i < b; ++i) {
      alpha[i] = scaleRow();
      box.A(i, bounded[i]) = alpha[i];
      const double lo = -1.0 + 0.2 * U(rng), up = 1.0 + 0.2 * U(rng);
      box.lower[i] = alpha[i] > 0 ? alpha[i] * lo : alpha[i] * up;
      box.upper[i] = alpha[i] > 0 ? alpha[i] * up : alpha[i] * lo;
    }
    for (int i = 0; i < inBounds; ++i) box.A(b + i, postured[i]) = alpha[b + i] = scaleRow();
    std::vector<Eigen::MatrixXd> A0;
    const int tasks = static_cast<int>(rng() % 3);
    for (int k = 0; k < tasks; ++k) {
      Level& l = h.addLevel("task" + std::to_string(k), 1 + static_cast<int>(rng() % std::max(1, n / 3)));
      l.A = Eigen::MatrixXd::NullaryExpr(l.rows(), n, [&] { return U(rng); });
      A0.push_back(l.A);
    }
    if (!pushed.empty()) {
      Level& soft = h.addLevel("pushed", static_cast<int>(pushed.size()));
      for (std::size_t i = 0; i < pushed.size(); ++i) soft.A(i, pushed[i]) = 1.0;
      soft.lower.setConstant(1.5);  // beyond every upper bound: held at a slack where bounded
      soft.upper.setConstant(kInf);
    }
    const int below = static_cast<int>(postured.size()) - inBounds;
    if (below > 0) {
      Level& posture = h.addLevel("posture", below);
      for (int i = 0; i < below; ++i) posture.A(i, postured[inBounds + i]) = beta[inBounds + i] = scaleRow();
    }
    for (int i = 0; i < inBounds; ++i) beta[i] = alpha[b + i];
    Level& last = h.addLevel("last", 1 + static_cast<int>(rng() % 3));
    last.A = Eigen::MatrixXd::NullaryExpr(last.rows(), n, [&] { return U(rng); });
    const Eigen::VectorXd target = Eigen::VectorXd::NullaryExpr(postured.size(), [&] { return 1.5 * U(rng); });
    NativeSolver warm, cold;
    for (int tick = 0; tick < 50; ++tick) {
      const double t = 0.03 * tick;
      driftTasks(h, A0, t);
      for (std::size_t i = 0; i < postured.size(); ++i) {
        const double v = beta[i] * (target[i] + 0.8 * std::sin(t + static_cast<double>(i)));
        Level& l = static_cast<int>(i) < inBounds ? h.levels[0] : h.levels[h.levels.size() - 2];
        const int row = static_cast<int>(i) < inBounds ? b + static_cast<int>(i) : static_cast<int>(i) - inBounds;
        l.lower[row] = l.upper[row] = v;
      }
      h.levels.back().lower.setConstant(std::cos(t));
      h.levels.back().upper = h.levels.back().lower;
      HierarchySolution a, c, e;
      ASSERT_EQ(warm.solve(h, a), SolveStatus::Optimal) << "trial " << trial << " tick " << tick;
      cold.reset();
      ASSERT_EQ(cold.solve(h, c), SolveStatus::Optimal) << "trial " << trial << " tick " << tick;
      EXPECT_LT(residualGap(h, a, c), 1e-8) << "trial " << trial << " tick " << tick << " n=" << n;
      EXPECT_LT((a.x - c.x).norm(), 1e-7 * (1.0 + c.x.norm())) << "trial " << trial << " tick " << tick;
      if (eiq->solve(h, e) == SolveStatus::Optimal) {
        EXPECT_LE(lexCompare(h, a, e, 1e-7), 0) << "trial " << trial << " tick " << tick << " n=" << n;
        ++compared;
      }
      const Eigen::VectorXd ax = h.levels[0].A.topRows(b) * a.x;
      for (int i = 0; i < b; ++i)
        tightBounds +=
            std::min(ax[i] - h.levels[0].lower[i], h.levels[0].upper[i] - ax[i]) < 1e-9 * (1.0 + std::abs(alpha[i]));
      ++solves;
    }
  }
  std::printf("bounds held by rows on their variable: %d solves (%d against eiquadprog), %d tight bounds\n", solves,
              compared, tightBounds);
  EXPECT_GT(tightBounds, solves);  // the bounds are pressed: more than one tight a solve
}

// Bounds, many of them tight (a hard level of rows on one variable each,
// scaled, some fixing their variable, some twice on one variable, some of
// a norm below the rank tolerance, beside general rows; at times after a
// level with no working row), tasks below that are partly on one variable
// too, a posture: the first level that takes freedom takes those rows by a
// permutation of the variables. Warm along a drift, the same hierarchy as
// the explicit basis (which has no permutation) and a cold solve, and as
// good as eiquadprog's cascade.
TEST(NativeSolver, BoundsTakenByPermutationGiveTheBasissHierarchy) {
  std::mt19937 rng(20261229);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  auto eiq = makeSolver("eiquadprog");
  NativeSettings basis;
  basis.nullSpace = NullSpace::Basis;
  auto scaleRow = [&] { return (rng() % 2 ? 1.0 : -1.0) * std::pow(10.0, U(rng)); };
  int solves = 0, compared = 0, tightSingles = 0;
  double worstX = 0.0;
  for (int trial = 0; trial < count(60); ++trial) {
    const int n = 2 + static_cast<int>(rng() % 40);
    Hierarchy h(n);
    if (rng() % 4 == 0) {  // a first level that no solve has a working row of
      Level& free = h.addLevel("far", 1 + static_cast<int>(rng() % 3), true);
      free.A = Eigen::MatrixXd::NullaryExpr(free.rows(), n, [&] { return U(rng); });
      free.upper.setConstant(1e3);
    }
    const int singles = 1 + static_cast<int>(rng() % (2 * n)), general = static_cast<int>(rng() % 4);
    Level& bounds = h.addLevel("bounds", singles + general, true);
    const double width = 0.1 + 0.9 * (U(rng) + 1.0) / 2.0;
    for (int i = 0; i < singles; ++i) {
      const int v = static_cast<int>(rng() % n);
      const unsigned kind = rng() % 10;
      const double a = kind == 0 ? 1e-12 : scaleRow();
      bounds.A(i, v) = a;
      const double lo = kind == 1 ? 0.3 * U(rng) : -width * (1.0 + 0.2 * U(rng));
      const double up = kind == 1 ? lo : width * (1.0 + 0.2 * U(rng));
      bounds.lower[i] = a > 0 ? a * lo : a * up;
      bounds.upper[i] = a > 0 ? a * up : a * lo;
      if (kind == 0) {  // a row of no norm: it never blocks
        bounds.lower[i] = -1.0;
        bounds.upper[i] = 1.0;
      }
    }
    for (int i = singles; i < singles + general; ++i) {
      bounds.A.row(i) = Eigen::RowVectorXd::NullaryExpr(n, [&] { return U(rng); });
      bounds.lower[i] = -kInf;
      bounds.upper[i] = 0.5 * width * bounds.A.row(i).lpNorm<1>();
    }
    std::vector<Eigen::MatrixXd> A0;
    const int tasks = 1 + static_cast<int>(rng() % 3);
    for (int k = 0; k < tasks; ++k) {
      Level& l = h.addLevel("task" + std::to_string(k), 1 + static_cast<int>(rng() % std::max(1, n / 2)));
      l.A = Eigen::MatrixXd::NullaryExpr(l.rows(), n, [&] { return U(rng); });
      for (int i = 0; i < l.rows(); ++i)
        if (rng() % 3 == 0) {
          l.A.row(i).setZero();
          l.A(i, static_cast<int>(rng() % n)) = scaleRow();
        }
      A0.push_back(l.A);
    }
    h.addLevel("posture", n).A.setIdentity();
    const int first = static_cast<int>(h.levels.size()) - tasks - 2;  // the bounds' level
    const Eigen::VectorXd target = Eigen::VectorXd::NullaryExpr(n, [&] { return 2.0 * U(rng); });
    NativeSolver warm, cold, explicitBasis(basis);
    for (int tick = 0; tick < 30; ++tick) {
      const double t = 0.05 * tick;
      for (int k = 0; k < tasks; ++k) {
        Level& l = h.levels[first + 1 + k];
        l.A = A0[k] * (1.0 + 0.05 * std::sin(3.0 * t + k));
        l.lower.setConstant(2.0 * std::sin(2.0 * t + k));
        l.upper = k == 0 && tasks > 1 ? Eigen::VectorXd::Constant(l.rows(), kInf) : l.lower;
      }
      h.levels.back().lower = (target.array() + 0.5 * std::sin(1.3 * t)).matrix();
      h.levels.back().upper = h.levels.back().lower;
      HierarchySolution a, c, b, e;
      const SolveStatus sa = warm.solve(h, a);
      cold.reset();
      ASSERT_EQ(sa, cold.solve(h, c)) << "trial " << trial << " tick " << tick;
      ASSERT_EQ(sa, explicitBasis.solve(h, b)) << "trial " << trial << " tick " << tick;
      ASSERT_TRUE(a.x.allFinite());
      const double gx = (a.x - b.x).norm() / (1.0 + b.x.norm());
      worstX = std::max(worstX, gx);
      EXPECT_LT(gx, 1e-7) << "trial " << trial << " tick " << tick << " n=" << n;
      EXPECT_LT(residualGap(h, a, b), 1e-8) << "trial " << trial << " tick " << tick;
      EXPECT_LT((a.x - c.x).norm(), 1e-7 * (1.0 + c.x.norm())) << "trial " << trial << " tick " << tick;
      if (sa == SolveStatus::Optimal && eiq->solve(h, e) == SolveStatus::Optimal) {
        EXPECT_LE(lexCompare(h, a, e, 1e-7), 0) << "trial " << trial << " tick " << tick << " n=" << n;
        ++compared;
      }
      const Level& box = h.levels[first];
      const Eigen::VectorXd ax = box.A.topRows(singles) * a.x;
      for (int i = 0; i < singles; ++i)
        tightSingles += std::min(ax[i] - box.lower[i], box.upper[i] - ax[i]) < 1e-9 * (1.0 + box.A.row(i).lpNorm<1>());
      ++solves;
    }
  }
  std::printf("bounds by permutation: %d solves (%d against eiquadprog), %.1f tight bounds a solve, worst x gap %.2e\n",
              solves, compared, static_cast<double>(tightSingles) / solves, worstX);
  EXPECT_GT(tightSingles, 3 * solves);
  EXPECT_GT(compared, solves / 2);
}

// Friction pyramids that a force regularisation drives to their apex (five
// rows through one point, three of them independent): the rows that join
// or leave there are dependent on the level's others, which the solver
// takes into the level's factorization without refactoring the levels
// below. The same hierarchy as the explicit basis (which refactors) and as
// good as eiquadprog's cascade, warm along a drift; the points, the
// friction and the tasks drawn at random.
TEST(NativeSolver, RowsJoiningAtAPyramidsApexGiveTheSameHierarchy) {
  std::mt19937 rng(20261227);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  NativeSettings basis;
  basis.nullSpace = NullSpace::Basis;
  auto eiq = makeSolver("eiquadprog");
  double worstX = 0.0;
  int solves = 0;
  for (int trial = 0; trial < count(30); ++trial) {
    const int points = 2 + static_cast<int>(rng() % 5), n = 3 * points + 2;
    const double mu = 0.3 + 0.5 * (0.5 + 0.5 * U(rng));
    Hierarchy h(n);
    {
      Level& hard = h.addLevel("pyramids", 5 * points + 3, true);
      hard.A.setZero();
      for (int p = 0; p < points; ++p) {
        const int f = 3 * p, r = 5 * p;
        hard.A(r, f + 2) = 1.0;  // f_z >= 0 and four facets mu f_z ± f_x, mu f_z ± f_y >= 0
        for (int s = 0; s < 4; ++s) {
          hard.A(r + 1 + s, f + 2) = mu;
          hard.A(r + 1 + s, f + s / 2) = s % 2 ? -1.0 : 1.0;
        }
        for (int c = 0; c < 3; ++c) hard.A(5 * points + c, f + c) = 1.0;  // the forces' sum
      }
      hard.A.block(5 * points, 3 * points, 3, 2) = Eigen::MatrixXd::NullaryExpr(3, 2, [&] { return 0.3 * U(rng); });
      hard.lower.setZero();
      hard.upper.setConstant(kInf);
    }
    const int taskRows = 1 + static_cast<int>(rng() % 3);
    h.addLevel("task", taskRows);
    const Eigen::MatrixXd A0 = Eigen::MatrixXd::NullaryExpr(taskRows, n, [&] { return U(rng); });
    Level& reg = h.addLevel("regularisation", n);
    reg.A.setIdentity();
    reg.lower.setZero();
    reg.upper.setZero();
    NativeSolver reflections, explicitBasis(basis);
    for (int tick = 0; tick < 60; ++tick) {
      Level &hard = h.levels[0], &task = h.levels[1];  // (addLevel may move the levels)
      const double t = 0.05 * tick;
      const int r = 5 * points;
      hard.lower.segment(r, 3) << 0.3 * std::sin(t), 0.3 * std::cos(1.3 * t), 1.0 + 0.2 * std::sin(0.7 * t);
      hard.upper.segment(r, 3) = hard.lower.segment(r, 3);
      task.A = A0 * (1.0 + 0.1 * std::sin(t));
      task.lower.setConstant(0.5 * std::sin(2.0 * t));
      task.upper = task.lower;
      HierarchySolution a, b, c;
      const SolveStatus sa = reflections.solve(h, a);
      ASSERT_EQ(sa, explicitBasis.solve(h, b)) << "trial " << trial << " tick " << tick;
      const double gx = (a.x - b.x).norm() / (1.0 + b.x.norm());
      worstX = std::max(worstX, gx);
      EXPECT_LT(gx, 1e-8) << "trial " << trial << " tick " << tick << " points " << points;
      EXPECT_LT(residualGap(h, a, b), 1e-8) << "trial " << trial << " tick " << tick;
      if (sa == SolveStatus::Optimal && eiq->solve(h, c) == SolveStatus::Optimal) {
        EXPECT_LE(lexCompare(h, a, c, 1e-7), 0) << "trial " << trial << " tick " << tick;
      }
      ++solves;
    }
  }
  std::printf("pyramids at their apex: %d solves, worst x gap %.2e to the explicit basis\n", solves, worstX);
}

// A last level of rows I x = t (a posture over every variable) is solved in
// closed form (x += Z Zᵀ (t − x)); the same level written 2 I x = 2 t goes
// the general way. Both give the same hierarchy, warm along a drift (a box,
// a one-sided level, tasks, the posture), both ways to the null space, n and
// the levels drawn at random.
TEST(NativeSolver, AnIdentityLevelInClosedFormIsTheGeneralSolve) {
  std::mt19937 rng(20261226);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  double worstX = 0.0;
  int solves = 0;
  for (int trial = 0; trial < count(24); ++trial) {
    const int n = 3 + static_cast<int>(rng() % 40), tasks = 1 + static_cast<int>(rng() % 4);
    std::vector<Eigen::MatrixXd> A0;
    Hierarchy h = boxTasksPosture(rng, n, tasks, 5, A0);
    const Eigen::VectorXd target = Eigen::VectorXd::NullaryExpr(n, [&] { return 1.5 * U(rng); });
    Hierarchy scaled = h;
    scaled.levels.back().A *= 2.0;
    for (const NullSpace way : {NullSpace::Basis, NullSpace::Reflections}) {
      NativeSettings settings;
      settings.nullSpace = way;
      NativeSolver closed(settings), general(settings);
      for (int tick = 0; tick < 40; ++tick) {
        const double t = 0.03 * tick;
        for (Hierarchy* p : {&h, &scaled}) {
          for (int k = 0; k < tasks; ++k) {
            Level& l = p->levels[1 + k];
            l.A = A0[k] * (1.0 + 0.05 * std::sin(2.0 * t + k));
            l.lower.setConstant(0.5 * std::sin(t + k));
            l.upper = k == 0 ? Eigen::VectorXd::Constant(l.rows(), kInf) : l.lower;
          }
          const double f = p == &h ? 1.0 : 2.0;
          p->levels.back().lower = f * (target.array() + 0.4 * std::sin(1.7 * t)).matrix();
          p->levels.back().upper = p->levels.back().lower;
        }
        HierarchySolution a, b;
        ASSERT_EQ(closed.solve(h, a), general.solve(scaled, b)) << "trial " << trial << " tick " << tick;
        const double gx = (a.x - b.x).norm() / (1.0 + b.x.norm());
        worstX = std::max(worstX, gx);
        EXPECT_LT(gx, 1e-9) << "trial " << trial << " tick " << tick << " n=" << n;
        for (std::size_t k = 0; k + 1 < h.levels.size(); ++k)
          EXPECT_NEAR(a.levels[k].residual, b.levels[k].residual, 1e-9 * (1.0 + b.levels[k].residual));
        EXPECT_NEAR(a.levels.back().residual, 0.5 * b.levels.back().residual, 1e-9 * (1.0 + b.levels.back().residual));
        ++solves;
      }
    }
  }
  std::printf("identity level: %d solves, worst x gap %.2e to the general way\n", solves, worstX);
}

// A pivot hovering about the rank tolerance: without hysteresis the rank
// chatters between 1 and 2; with it, the rank once reached stays.
TEST(NativeSolver, RankHysteresisStopsChatter) {
  auto changes = [](double hysteresis) {
    NativeSettings s;
    s.rankTolerance = 1e-3;
    s.rankHysteresis = hysteresis;
    NativeSolver solver(s);
    Hierarchy h(2);
    h.addLevel("task", 2);
    Level& task = h.levels[0];
    task.lower << 0.5, 0.5;
    task.upper = task.lower;
    HierarchySolution sol;
    int flips = 0, last = -1;
    for (int k = 0; k < 400; ++k) {
      const double delta = 1e-3 * (1.0 + 0.6 * std::sin(0.1 * k));  // pivot ~ delta / sqrt(2), about the tolerance
      task.A << 1.0, 0.0, 1.0, delta;
      solver.solve(h, sol);
      if (last >= 0 && sol.levels[0].rank != last) ++flips;
      last = sol.levels[0].rank;
    }
    return flips;
  };
  const int without = changes(1.0), with = changes(10.0);
  std::printf("rank changes over 400 ticks: without hysteresis %d, with (10) %d\n", without, with);
  EXPECT_GE(without, 6);
  EXPECT_LE(with, 1);
}

// Damping: the native solver's damped mode against the damped cascades (two
// backends) on random problems of every kind (hard-infeasible ones too):
// where the references agree, the same status and x (1e-7 relative).
TEST(NativeDamping, AgreesWithTheDampedCascade) {
  for (double lambda : {0.05, 0.3}) {
    std::mt19937 rng(777);
    SolverSettings ss;
    ss.setDamping(lambda);
    // A damped level leaves violations of O(λ²/σ²) on strong rows: far below the
    // cascade's default fixing tolerance (1e-6), which would count them satisfied.
    ss.cascade.fixTolerance = 1e-9;
    auto native = makeSolver("native", ss), eiq = makeSolver("eiquadprog", ss), qpo = makeSolver("qpoases", ss);
    const int problems = count(2000);
    int compared = 0, refsDisagree = 0, limits = 0, far = 0;
    double worstX = 0.0, worstR = 0.0;
    for (int p = 0; p < problems; ++p) {
      test::RandomProblemSettings s;
      s.infeasibleHard = 0.05;
      const Hierarchy h = test::randomProblem(rng, s);
      HierarchySolution a, b, c;
      const SolveStatus sn = native->solve(h, a);
      ASSERT_TRUE(a.x.allFinite()) << "problem " << p;
      if (sn == SolveStatus::IterationLimit) ++limits;
      const SolveStatus se = eiq->solve(h, b), sq = qpo->solve(h, c);
      if (se != sq || (se != SolveStatus::Optimal && se != SolveStatus::HardInfeasible) ||
          (b.x - c.x).norm() > 1e-6 * (1.0 + b.x.norm())) {
        ++refsDisagree;
        continue;
      }
      ++compared;
      EXPECT_EQ(sn, se) << "problem " << p;
      const double gx = (a.x - b.x).norm() / (1.0 + b.x.norm());
      worstX = std::max(worstX, gx);
      worstR = std::max(worstR, residualGap(h, a, b));
      if (gx > 1e-7) {
        ++far;
        if (const char* dir = std::getenv("HQP_DUMP_DIR"))
          io::writeProblemFile(h, std::string(dir) + "/damped-" + std::to_string(p) + ".json");
      }
    }
    std::printf(
        "damped native vs damped cascade, lambda %.2f: %d problems, %d compared, %d where the references "
        "disagree, %d iteration limits, %d beyond 1e-7; worst x gap %.2e, worst residual gap %.2e\n",
        lambda, problems, compared, refsDisagree, limits, far, worstX, worstR);
    EXPECT_EQ(limits, 0);
    EXPECT_EQ(far, 0);
    EXPECT_GT(compared, problems * 8 / 10);
  }
}

// A level I x = t (a posture over every variable) takes its steps in closed
// form, the soft holds of the levels above through their own small least
// squares: random problems with such a level put at a random place, some
// with weak directions above it (held softly), against the damped cascade.
TEST(NativeDamping, AnIdentityLevelAgreesWithTheDampedCascade) {
  std::mt19937 rng(31337);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int compared = 0;
  for (double lambda : {0.05, 0.3}) {
    SolverSettings ss;
    ss.setDamping(lambda);
    ss.cascade.fixTolerance = 1e-9;
    auto native = makeSolver("native", ss), eiq = makeSolver("eiquadprog", ss), qpo = makeSolver("qpoases", ss);
    for (int p = 0; p < count(600); ++p) {
      test::RandomProblemSettings s;
      s.maxLogScale = 1.0;
      const Hierarchy h0 = test::randomProblem(rng, s);
      const int L = static_cast<int>(h0.levels.size()), first = h0.hasHardLevel() ? 1 : 0;
      const int at = first + static_cast<int>(rng() % static_cast<unsigned>(L - first + 1));
      const bool weak = p % 2 == 0;
      Hierarchy h(h0.n);
      for (int k = 0; k <= L; ++k) {
        if (k == at) {
          Level& id = h.addLevel("posture", h0.n);
          id.A.setIdentity();
          for (int i = 0; i < h0.n; ++i) id.lower[i] = id.upper[i] = 0.5 * U(rng);
        }
        if (k == L) break;
        const Level& from = h0.levels[k];
        Level& to = h.addLevel(from.name, from.rows(), from.hard);
        to.A = from.A;
        to.lower = from.lower;
        to.upper = from.upper;
        if (weak && !from.hard && k < at && to.A.cols() > 0) to.A.col(0) *= 1e-2;  // directions held softly
      }
      HierarchySolution a, b, c;
      const SolveStatus sn = native->solve(h, a), se = eiq->solve(h, b), sq = qpo->solve(h, c);
      if (se != sq || (se != SolveStatus::Optimal && se != SolveStatus::HardInfeasible) ||
          (b.x - c.x).norm() > 1e-6 * (1.0 + b.x.norm()))
        continue;
      ++compared;
      EXPECT_EQ(sn, se) << "problem " << p;
      EXPECT_LT((a.x - b.x).norm(), 1e-7 * (1.0 + b.x.norm())) << "problem " << p << " lambda " << lambda;
    }
  }
  std::printf("damped identity level: %d problems compared with the damped cascade\n", compared);
  EXPECT_GT(compared, count(600));
}

// A constraint row whose part in the freedom a damped level has left is
// below the rank tolerance (implied by the rows fixed above, but for
// rounding) neither joins the working set nor blocks a step:
//  - a UR5 tick from the damped scenario stress (the posture level has one
//    direction left, three constraint rows at their bounds, one of them
//    implied but for 1e-11): it cycled to the iteration limit (block at step
//    0, dropped from W as implied, block again); now optimal, and the same x
//    as both damped cascades;
//  - random frames: levels fix all but one direction q of x at 0, a hard row
//    a = q_1 + ε q (ε from 2e-12 to 9e-11 of its norm) sits at its bound 0,
//    the last level pulls along q. The solve ends optimal within its
//    iteration bound, the hard row within its tolerance.
TEST(NativeDamping, ARowImpliedInTheFreedomLeftDoesNotBlock) {
  SolverSettings ss;
  ss.setDamping(0.05);
  {
    const Hierarchy h = io::readProblemFile(std::string(HQP_TEST_DATA "/native-damped-implied-row.json"));
    HierarchySolution a;
    EXPECT_EQ(makeSolver("native", ss)->solve(h, a), SolveStatus::Optimal);
    for (const char* ref : {"eiquadprog", "qpoases"}) {
      HierarchySolution b;
      ASSERT_EQ(makeSolver(ref, ss)->solve(h, b), SolveStatus::Optimal) << ref;
      EXPECT_LE((a.x - b.x).norm(), 1e-7 * (1.0 + b.x.norm())) << ref;
    }
  }
  std::mt19937 rng(31);
  std::uniform_int_distribution<int> dim(3, 7);
  std::uniform_real_distribution<double> eps(2e-12, 9e-11), sign(-1.0, 1.0);
  auto native = makeSolver("native", ss);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = dim(rng);
    const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(test::randomMatrix(rng, n, n, n)).householderQ();
    Hierarchy h(n);
    Level& hard = h.addLevel("hard", 1, true);
    hard.A = (Q.col(0) + (sign(rng) < 0.0 ? -1.0 : 1.0) * eps(rng) * Q.col(n - 1)).transpose();
    hard.lower.setConstant(-kInf);
    hard.upper.setConstant(0.0);
    Level& fix = h.addLevel("fix", n - 1);
    fix.A = Q.leftCols(n - 1).transpose();
    fix.lower.setZero();
    fix.upper.setZero();
    Level& pull = h.addLevel("pull", 1);
    pull.A = Q.col(n - 1).transpose();
    pull.lower.setConstant(5.0 * sign(rng));
    pull.upper = pull.lower;
    HierarchySolution sol;
    EXPECT_EQ(native->solve(h, sol), SolveStatus::Optimal) << "trial " << trial;
    EXPECT_LE(sol.levels[0].residual, 1e-7) << "trial " << trial;
  }
}

// The damped mode's reuse of a shared prefix (a transition's problems): a
// problem whose first levels equal those of the problem another solver just
// solved gives, from that solver's state, what a full solve gives.
// The last level's directions are only counted (no level below holds them):
// its rank and x are those of the same problem with a level of free rows
// below, where it holds its directions as every other level does.
TEST(NativeDamping, TheLastLevelsRankIsTheDirectionsItWouldHold) {
  std::mt19937 rng(9191);
  int compared = 0, soft = 0, identity = 0;
  // (λ = 0.7: a direction of singular value 1 is held softly.)
  for (double lambda : {0.05, 0.3, 0.7}) {
    NativeSettings damped;
    damped.damping = lambda;
    NativeSolver plain(damped), below(damped);
    for (int p = 0; p < count(600); ++p) {
      test::RandomProblemSettings s;
      s.infeasibleHard = 0.05;
      Hierarchy h = test::randomProblem(rng, s);
      if (p % 3 == 0) {  // a last level with weak directions: some held softly above it, some exactly
        Level& l = h.levels.back();
        for (int i = 0; i < l.rows(); ++i) l.A.row(i) *= std::pow(10.0, -2.0 * (i % 3));
      }
      if (p % 3 == 1) {  // a posture I x = t last
        Level& posture = h.addLevel("posture", h.n);
        posture.A.setIdentity();
        for (int i = 0; i < h.n; ++i) posture.lower[i] = posture.upper[i] = std::sin(1.0 + p + i);
        ++identity;
      }
      Hierarchy h2 = h;
      Level& free = h2.addLevel("free", 2);
      free.A.setOnes();
      free.lower.setConstant(-std::numeric_limits<double>::infinity());
      free.upper.setConstant(std::numeric_limits<double>::infinity());
      HierarchySolution a, b;
      const SolveStatus sa = plain.solve(h, a), sb = below.solve(h2, b);
      ASSERT_EQ(sa, sb) << "problem " << p;
      if (sa != SolveStatus::Optimal) continue;
      const int last = static_cast<int>(h.levels.size()) - 1;
      EXPECT_EQ(a.levels[last].rank, b.levels[last].rank) << "problem " << p << " lambda " << lambda;
      EXPECT_LT((a.x - b.x).norm(), 1e-9 * (1.0 + b.x.norm())) << "problem " << p;
      soft += a.levels[last].rank < std::min(h.levels[last].rows(), h.n);
      ++compared;
    }
  }
  std::printf(
      "damped last level: %d problems compared (%d with a posture I x = t last), %d with directions left unheld\n",
      compared, identity, soft);
  EXPECT_GT(compared, count(600));
  EXPECT_GT(soft, compared / 20);
}

TEST(NativeDamping, ReusingASharedPrefixGivesTheFullSolve) {
  std::mt19937 rng(4242);
  NativeSettings damped;
  damped.damping = 0.1;
  NativeSolver donor(damped), reuser(damped), full(damped);
  int reused = 0;
  double worst = 0.0;
  for (int p = 0; p < count(500); ++p) {
    test::RandomProblemSettings s;
    s.infeasibleHard = 0.05;
    const Hierarchy a = test::randomProblem(rng, s);
    if (a.levels.size() < 2) continue;
    // b: a's first levels, then a's lower levels with other targets and rows.
    Hierarchy b = a;
    const int shared = 1 + static_cast<int>(rng() % (a.levels.size() - 1));
    std::uniform_real_distribution<double> U(-1.0, 1.0);
    for (std::size_t k = shared; k < b.levels.size(); ++k)
      for (int i = 0; i < b.levels[k].rows(); ++i) {
        for (int j = 0; j < b.n; ++j) b.levels[k].A(i, j) = U(rng);
        b.levels[k].lower[i] = 0.5 * U(rng);
        b.levels[k].upper[i] = b.levels[k].lower[i] + (i % 2 ? 0.0 : 0.5);
      }
    ASSERT_NO_THROW(b.validate());
    HierarchySolution sa, sb, sf;
    const SolveStatus st = donor.solve(a, sa);
    if (st != SolveStatus::Optimal && st != SolveStatus::HardInfeasible) continue;
    const SolveStatus sr = reuser.solveReusing(b, Reuse::levels(donor, shared), sb);
    full.reset();
    EXPECT_EQ(sr, full.solve(b, sf)) << "problem " << p;
    const double gap = (sb.x - sf.x).norm() / (1.0 + sf.x.norm());
    worst = std::max(worst, gap);
    EXPECT_LT(gap, 1e-8) << "problem " << p << " shared " << shared;
    EXPECT_LE(sb.levelSolves, static_cast<int>(b.levels.size()) - shared);
    ++reused;
  }
  std::printf("damped reuse: %d problems, worst x gap to the full solve %.2e\n", reused, worst);
  EXPECT_GT(reused, count(500) / 2);
}
