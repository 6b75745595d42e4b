// Every hierarchical solver (the reference cascade with each QP backend, and
// the native active-set solver) against independent references, on random
// problems with fixed seeds.
#include <functional>
#include <optional>

#include <gtest/gtest.h>

#include "hqp/io/problem-file.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "lex-compare.hpp"
#include "random-problems.hpp"
#include "reference.hpp"

using namespace hqp;
using hqp::test::randomMatrix;
using hqp::test::randomVector;

namespace {

class CascadeTest : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<HierarchicalSolver> solver() { return makeSolver(GetParam()); }
};

std::string paramName(const ::testing::TestParamInfo<std::string>& info) { return info.param; }

// Equality hierarchy with given row counts and ranks.
Hierarchy equalityHierarchy(std::mt19937& rng, int n, const std::vector<int>& rows, const std::vector<int>& ranks) {
  Hierarchy h(n);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    Level& l = h.addLevel("eq" + std::to_string(k), rows[k]);
    l.A = randomMatrix(rng, rows[k], n, ranks[k]);
    l.lower = randomVector(rng, rows[k]);
    l.upper = l.lower;
  }
  return h;
}

// The rows and targets of an equality hierarchy, for the references.
struct RowsAndTargets {
  std::vector<Eigen::MatrixXd> A;
  std::vector<Eigen::VectorXd> b;
};
RowsAndTargets rowsAndTargets(const Hierarchy& h) {
  RowsAndTargets r;
  for (const auto& l : h.levels) {
    r.A.push_back(l.A);
    r.b.push_back(l.lower);
  }
  return r;
}

}  // namespace

TEST_P(CascadeTest, EqualityHierarchyMatchesNullspaceProjection) {
  std::mt19937 rng(42);
  struct Case {
    int n;
    std::vector<int> rows, ranks;
  };
  const std::vector<Case> cases = {
      {7, {3, 3, 7}, {3, 3, 7}},  // well-conditioned, full rank
      {7, {6, 4}, {6, 4}},        // second level conflicts with the first
      {7, {4, 3, 7}, {2, 2, 7}},  // rank-deficient levels
      {12, {6, 3, 3, 3, 12}, {6, 3, 2, 3, 12}},
      {5, {2, 2, 2}, {2, 1, 2}},
      {3, {1, 1, 1, 1}, {1, 1, 1, 1}},  // more levels than freedom
  };
  auto s = solver();
  for (int trial = 0; trial < 5; ++trial)
    for (const auto& c : cases) {
      Hierarchy h = equalityHierarchy(rng, c.n, c.rows, c.ranks);
      const auto [A, b] = rowsAndTargets(h);
      const Eigen::VectorXd xref = test::nullspaceHierarchy(A, b, c.n);
      HierarchySolution sol;
      ASSERT_EQ(s->solve(h, sol), SolveStatus::Optimal);
      EXPECT_LT((sol.x - xref).norm(), 1e-5 * (1 + xref.norm())) << "n=" << c.n << " trial " << trial;
      for (std::size_t k = 0; k < h.levels.size(); ++k)
        EXPECT_NEAR(sol.levels[k].residual, residual(h.levels[k], xref), 1e-6);
    }
}

// Damping: each level minimises ‖w‖² + λ²‖x‖², then its directions of
// singular value σ >= κλ keep the values reached and the weaker ones are held
// softly; on equality hierarchies that is the damped null-space recursion of
// tests/reference.hpp (every solver: the native solver's damped mode and the
// damped cascades; κ = 0, 2, 8). And a task turning singular stays bounded
// and continuous.
TEST(Damping, MatchesTheDampedProjection) {
  for (const std::string backend : {"native", "proxqp", "eiquadprog", "qpoases"}) {
    std::mt19937 rng(43);
    struct Case {
      int n;
      std::vector<int> rows, ranks;
    };
    const std::vector<Case> cases = {
        {7, {3, 3, 7}, {3, 3, 7}}, {7, {6, 4}, {6, 4}}, {7, {4, 3, 7}, {2, 2, 7}}, {5, {2, 2, 2}, {2, 1, 2}}};
    int softlyHeld = 0;  // cases where the soft hold changes the answer
    for (double lambda : {0.1, 0.5})
      for (double kappa : {0.0, 2.0, 8.0}) {
        SolverSettings cs;
        cs.setDamping(lambda);
        cs.setSoftHold(kappa);
        auto s = makeSolver(backend, cs);
        for (int trial = 0; trial < 3; ++trial)
          for (const auto& c : cases) {
            // Levels scaled so that some directions fall below κλ.
            Hierarchy h = equalityHierarchy(rng, c.n, c.rows, c.ranks);
            for (Level& l : h.levels) {
              const double scale = std::uniform_real_distribution<double>(0.05, 1.5)(rng);
              l.A *= scale;
              l.lower *= scale;
              l.upper *= scale;
            }
            const auto [A, b] = rowsAndTargets(h);
            const Eigen::VectorXd xref = test::nullspaceHierarchy(A, b, c.n, lambda, kappa);
            const Eigen::VectorXd xexact = test::nullspaceHierarchy(A, b, c.n, lambda);
            const Eigen::VectorXd xstrict = test::nullspaceHierarchy(A, b, c.n);
            HierarchySolution sol;
            ASSERT_EQ(s->solve(h, sol), SolveStatus::Optimal);
            EXPECT_LT((sol.x - xref).norm(), 1e-5 * (1 + xref.norm()))
                << backend << " n=" << c.n << " lambda " << lambda << " kappa " << kappa;
            EXPECT_GT((xstrict - xref).norm(), 1e-3) << "the damping must change something";
            if ((xexact - xref).norm() > 1e-3) ++softlyHeld;
          }
      }
    EXPECT_GT(softlyHeld, 10) << backend << ": the soft hold must change something";
    // Rows [1 0; 1 ε] with ε from 0.02 to −0.02: undamped |x| ~ 0.1/ε; damped bounded, small steps.
    SolverSettings cs;
    cs.setDamping(0.05);
    auto s = makeSolver(backend, cs);
    Hierarchy h(2);
    h.addLevel("task", 2);
    h.levels[0].lower << 0.5, 0.6;
    h.levels[0].upper = h.levels[0].lower;
    HierarchySolution sol;
    Eigen::VectorXd prev;
    double biggest = 0.0, worstStep = 0.0;
    for (int k = 0; k <= 400; ++k) {
      h.levels[0].A << 1.0, 0.0, 1.0, 0.02 - 1e-4 * k;
      ASSERT_EQ(s->solve(h, sol), SolveStatus::Optimal);
      biggest = std::max(biggest, sol.x.norm());
      if (k > 0) worstStep = std::max(worstStep, (sol.x - prev).norm());
      prev = sol.x;
    }
    EXPECT_LT(biggest, 2.0) << backend;
    EXPECT_LT(worstStep, 0.05) << backend;
  }
}

namespace {

// One or two random levels appended (1 or 1 + extraRows rows each, targets in
// [-2, 2]): equality levels, the second one an inequality level (its upper
// bounds 0.5 above) when `inequality`.
void addLevelsBelow(Hierarchy& h, std::mt19937& rng, int extraRows, bool inequality) {
  std::uniform_int_distribution<int> coin(0, 1);
  const int below = 1 + coin(rng);
  for (int k = 0; k < below; ++k) {
    const int m = 1 + coin(rng) * extraRows;
    Level& l = h.addLevel("below" + std::to_string(k), m);
    l.A = randomMatrix(rng, m, h.n, m);
    l.lower = 2.0 * randomVector(rng, m);
    l.upper = l.lower;
    if (inequality && k > 0) l.upper.array() += 0.5;
  }
}

// The largest per-step change of x over c from −1e-3 to 1e-3 in 200 and in
// 400 steps; xAt(c) gives the solution at c (nothing: a point skipped).
struct Sweep {
  double coarse = 0.0, fine = 0.0;
  bool halves() const { return fine <= 0.6 * coarse + 1e-7; }
};
Sweep sweepC(const std::function<std::optional<Eigen::VectorXd>(double)>& xAt) {
  const auto largest = [&](int steps) {
    std::optional<Eigen::VectorXd> prev;
    double worst = 0.0;
    for (int i = 0; i <= steps; ++i) {
      const std::optional<Eigen::VectorXd> x = xAt(1e-3 * (2.0 * i / steps - 1.0));
      if (!x) continue;
      if (prev) worst = std::max(worst, (*x - *prev).norm());
      prev = x;
    }
    return worst;
  };
  Sweep s;
  s.coarse = largest(200);
  s.fine = largest(400);
  return s;
}

}  // namespace

// A damped level's inequality row that crosses its bound changes nothing
// abruptly below it: random hierarchies whose first level is one inequality
// row a x <= b, b swept through the value the damped level reaches (0) and
// back, with random equality and inequality levels below and sometimes a
// hard box. The largest per-step change of x halves when the step halves
// (every solver). Pinning a violated row at its value instead of keeping it
// as a bound jumps there.
TEST(Damping, AnInequalityRowCrossingItsBoundIsContinuous) {
  for (const std::string backend : {"native", "eiquadprog", "qpoases"}) {
    std::mt19937 rng(2024);
    std::uniform_int_distribution<int> dim(2, 7), coin(0, 1);
    SolverSettings cs;
    cs.setDamping(0.1);
    auto s = makeSolver(backend, cs);
    int trials = 0, halved = 0;
    for (int trial = 0; trial < 20; ++trial) {
      const int n = dim(rng);
      Hierarchy h(n);
      const bool box = coin(rng);
      if (box) {
        Level& hard = h.addLevel("box", n, true);
        hard.A.setIdentity();
        hard.lower.setConstant(-3.0);
        hard.upper.setConstant(3.0);
      }
      Level& cross = h.addLevel("cross", 1);
      cross.A = randomMatrix(rng, 1, n, 1);
      cross.lower.setConstant(-kInf);
      addLevelsBelow(h, rng, n - 1, true);
      const auto largestStep = [&](int steps) {
        HierarchySolution sol;
        Eigen::VectorXd prev;
        double worst = 0.0;
        for (int i = 0; i <= steps; ++i) {
          h.levels[box ? 1 : 0].upper.setConstant(1.0 - 2.0 * i / steps);
          EXPECT_EQ(s->solve(h, sol), SolveStatus::Optimal) << backend << " trial " << trial;
          if (i > 0) worst = std::max(worst, (sol.x - prev).norm());
          prev = sol.x;
        }
        return worst;
      };
      const double coarse = largestStep(200), fine = largestStep(400);
      ++trials;
      if (fine <= 0.6 * coarse + 1e-7) ++halved;
      EXPECT_LE(fine, 0.6 * coarse + 1e-7) << backend << " trial " << trial << " n " << n << ": largest step " << coarse
                                           << " at 1/200, " << fine << " at 1/400";
    }
    std::printf("%s, damped: largest step halves with the step in %d of %d sweeps\n", backend.c_str(), halved, trials);
  }
}

// A violated row whose weight in the freedom left passes through zero
// changes nothing abruptly below it: a hard box holds x_0 in [-1, 1], the
// first soft level asks x_0 + c uᵀx >= 5 (u random, orthogonal to x_0's
// axis), which no point reaches for |c| <= 1e-3, and random levels below pull
// x elsewhere; c sweeps from -1e-3 to 1e-3. The largest per-step change of x
// halves when the step halves (every solver), and the levels below add at
// most violationSlack of the row's violation. With no slack the row walls
// off uᵀx at the value its level reached on the side c gives, and the
// levels below jump as c changes sign.
TEST(Damping, AViolatedRowWhoseWeightChangesSignIsContinuous) {
  for (const std::string backend : {"native", "eiquadprog", "qpoases"}) {
    for (const double slack : {0.01, 0.0}) {
      std::mt19937 rng(77);
      std::uniform_int_distribution<int> dim(3, 7);
      SolverSettings cs;
      cs.setDamping(0.05);
      cs.native.violationSlack = cs.cascade.violationSlack = slack;
      auto s = makeSolver(backend, cs);
      int halved = 0;
      const int trials = 15;
      for (int trial = 0; trial < trials; ++trial) {
        const int n = dim(rng);
        Hierarchy h(n);
        Level& hard = h.addLevel("box", n, true);
        hard.A.setIdentity();
        hard.lower.setConstant(-3.0);
        hard.upper.setConstant(3.0);
        hard.lower[0] = -1.0;
        hard.upper[0] = 1.0;
        Eigen::VectorXd u = randomVector(rng, n);
        u[0] = 0.0;
        u.normalize();
        Level& wall = h.addLevel("wall", 1);
        wall.lower.setConstant(5.0);
        wall.upper.setConstant(kInf);
        addLevelsBelow(h, rng, n - 2, false);
        Hierarchy cut(n);  // the problem cut after the wall: its own violation
        cut.levels = {h.levels[0], h.levels[1]};
        auto alone = makeSolver(backend, cs);
        HierarchySolution sol, own;
        const Sweep sw = sweepC([&](double c) -> std::optional<Eigen::VectorXd> {
          Eigen::RowVectorXd a = c * u.transpose();
          a[0] = 1.0;
          h.levels[1].A = a;
          cut.levels[1].A = a;
          // (Without slack the wall passes through the point the levels
          // start from: the eiquadprog cascade fails on some of those.)
          const SolveStatus st = s->solve(h, sol);
          if (slack == 0.0 && st != SolveStatus::Optimal) return std::nullopt;
          EXPECT_EQ(st, SolveStatus::Optimal) << backend << " trial " << trial << " c " << c;
          EXPECT_EQ(alone->solve(cut, own), SolveStatus::Optimal) << backend << " trial " << trial;
          EXPECT_LE(residual(h.levels[1], sol.x), (1.0 + slack) * residual(cut.levels[1], own.x) + 1e-6)
              << backend << " trial " << trial << " c " << c;
          return sol.x;
        });
        if (sw.halves()) ++halved;
        if (slack > 0.0)
          EXPECT_TRUE(sw.halves()) << backend << " trial " << trial << " n " << n << ": largest step " << sw.coarse
                                   << " at 1/200, " << sw.fine << " at 1/400";
      }
      std::printf("%s, damped, slack %g: largest step halves with the step in %d of %d sweeps\n", backend.c_str(),
                  slack, halved, trials);
      if (slack == 0.0) EXPECT_LT(halved, trials) << backend << ": without slack some sweep should jump";
    }
  }
}

// A damped level's direction that it barely weighs (σ = 0.01 against λ =
// 0.05) holds the levels below softly, so nothing jumps where that direction
// turns against a bound: random n = 3..7, a hard box with x₀ >= 0, a level
// of n − 2 strong rows (random orthonormal ones, orthogonal to x₀'s axis e₀
// and to a random unit v ⟂ e₀) and one weak row σ (e₀ + c v)ᵀx = −σ that pushes x₀ onto its
// bound, and a posture level pulling along v; c sweeps from −1e-3 to 1e-3.
// Held exactly, the weak row leaves the posture the line along v − c e₀,
// on which x₀ >= 0 allows one side only, flipping as c changes sign: the
// posture's optimum jumps. Held softly (the default), the largest per-step
// change of x halves when the step halves (every solver), and the strong
// rows keep the values their level reached.
TEST(Damping, AWeakDirectionTurningAgainstABoundIsContinuous) {
  for (const std::string backend : {"native", "eiquadprog", "qpoases"}) {
    for (const double kappa : {NativeSettings{}.softHold, 0.0}) {
      std::mt19937 rng(91);
      std::uniform_int_distribution<int> dim(3, 7);
      SolverSettings cs;
      cs.setDamping(0.05);
      cs.setSoftHold(kappa);
      auto s = makeSolver(backend, cs), alone = makeSolver(backend, cs);
      int halved = 0;
      const int trials = 12;
      for (int trial = 0; trial < trials; ++trial) {
        const int n = dim(rng);
        Hierarchy h(n);
        Level& box = h.addLevel("box", n, true);
        box.A.setIdentity();
        box.lower.setConstant(-5.0);
        box.upper.setConstant(5.0);
        box.lower[0] = 0.0;
        Eigen::VectorXd v = randomVector(rng, n);
        v[0] = 0.0;
        v.normalize();
        Eigen::MatrixXd S = randomMatrix(rng, n - 2, n);
        for (int r = 0; r < n - 2; ++r) {  // orthogonal to e₀ and v
          S(r, 0) = 0.0;
          S.row(r) -= S.row(r).dot(v) * v.transpose();
        }
        const Eigen::HouseholderQR<Eigen::MatrixXd> qr(S.transpose());  // orthonormal rows: σ = 1
        S = (qr.householderQ() * Eigen::MatrixXd::Identity(n, n - 2)).transpose();
        const double sigma = 0.01;
        Level& task = h.addLevel("task", n - 1);
        task.lower.head(n - 2) = randomVector(rng, n - 2);
        task.lower[n - 2] = -sigma;
        task.upper = task.lower;
        Level& posture = h.addLevel("posture", n);
        posture.A.setIdentity();
        posture.lower = randomVector(rng, n) + 3.0 * v;
        posture.upper = posture.lower;
        Hierarchy cut(n);  // the problem cut after the task: the strong rows' values
        HierarchySolution sol, own;
        const Sweep sw = sweepC([&](double c) -> std::optional<Eigen::VectorXd> {
          h.levels[1].A.topRows(n - 2) = S;
          h.levels[1].A.row(n - 2) = sigma * (Eigen::VectorXd::Unit(n, 0) + c * v).transpose();
          cut.levels = {h.levels[0], h.levels[1]};
          EXPECT_EQ(s->solve(h, sol), SolveStatus::Optimal) << backend << " trial " << trial << " c " << c;
          EXPECT_EQ(alone->solve(cut, own), SolveStatus::Optimal) << backend << " trial " << trial;
          EXPECT_LT((S * (sol.x - own.x)).norm(), 1e-6) << backend << " trial " << trial << " c " << c;
          return sol.x;
        });
        if (sw.halves()) ++halved;
        if (kappa > 0.0)
          EXPECT_TRUE(sw.halves()) << backend << " trial " << trial << " n " << n << ": largest step " << sw.coarse
                                   << " at 1/200, " << sw.fine << " at 1/400";
      }
      std::printf("%s, damped, soft hold %g: largest step halves with the step in %d of %d sweeps\n", backend.c_str(),
                  kappa, halved, trials);
      if (kappa == 0.0) EXPECT_LT(halved, trials / 2) << backend << ": held exactly, the sweeps should jump";
    }
  }
}

// levelSolves counts the soft levels a solve optimised, the same for every
// solver: levels of free rows only and the hard level are not counted.
TEST(SolveCounts, LevelSolvesMeanTheSameForEverySolver) {
  std::mt19937 rng(11);
  SolverSettings damped;
  damped.setDamping(0.1);
  std::vector<std::unique_ptr<HierarchicalSolver>> solvers;
  for (const std::string name : {"native", "eiquadprog", "qpoases", "proxqp"}) solvers.push_back(makeSolver(name));
  solvers.push_back(makeSolver("native", damped));
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 8, levels = 2 + trial % 3;
    const bool hard = trial % 2;
    Hierarchy h(n);
    if (hard) {
      Level& box = h.addLevel("box", n, true);
      box.A.setIdentity();
      box.lower.setConstant(-10.0);
      box.upper.setConstant(10.0);
    }
    for (int k = 0; k < levels; ++k) {
      Level& l = h.addLevel("l" + std::to_string(k), 2);
      l.A = randomMatrix(rng, 2, n);
      l.lower = randomVector(rng, 2);
      l.upper = l.lower;
    }
    Level& free = h.addLevel("free", 1);
    free.A = randomMatrix(rng, 1, n);
    free.lower.setConstant(-kInf);
    free.upper.setConstant(kInf);
    for (auto& s : solvers) {
      HierarchySolution sol;
      ASSERT_EQ(s->solve(h, sol), SolveStatus::Optimal) << s->name();
      EXPECT_EQ(sol.levelSolves, levels) << s->name() << " trial " << trial;
    }
  }
}

TEST_P(CascadeTest, EqualityRanksAreReported) {
  std::mt19937 rng(7);
  Hierarchy h = equalityHierarchy(rng, 7, {4, 3, 7}, {2, 3, 7});
  HierarchySolution sol;
  auto s = solver();
  s->solve(h, sol);
  EXPECT_EQ(sol.levels[0].rank, 2);
  EXPECT_EQ(sol.levels[1].rank, 3);
  EXPECT_EQ(sol.levels[2].rank, 2);  // what is left of 7 after 2 + 3
}

// Tiny inequality hierarchies against exhaustive enumeration.
TEST_P(CascadeTest, InequalityHierarchyMatchesBruteForce) {
  std::mt19937 rng(1234);
  std::uniform_int_distribution<int> nDist(1, 3), rowsDist(1, 2), kindDist(0, 3);
  auto s = solver();
  int checked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int n = nDist(rng);
    Hierarchy h(n);
    const bool hard = trial % 3 == 0;
    const int L = hard ? 3 : 2 + trial % 2;
    for (int k = 0; k < L; ++k) {
      const int m = rowsDist(rng);
      Level& l = h.addLevel("l" + std::to_string(k), m, hard && k == 0);
      l.A = randomMatrix(rng, m, n);
      for (int i = 0; i < m; ++i) {
        const double c = randomVector(rng, 1)[0];
        switch (kindDist(rng)) {
          case 0: l.lower[i] = l.upper[i] = c; break;  // equality
          case 1:
            l.lower[i] = c - 0.3;
            l.upper[i] = c + 0.3;
            break;                         // box
          case 2: l.lower[i] = c; break;   // one-sided below
          default: l.upper[i] = c; break;  // one-sided above
        }
        if (l.hard) {  // keep the hard level feasible: an interval around a reachable value
          l.lower[i] = std::min(l.lower[i], c - 0.5);
          l.upper[i] = std::max(l.upper[i], c + 0.5);
          if (!std::isfinite(l.lower[i]) && !std::isfinite(l.upper[i])) l.upper[i] = c;
        }
      }
    }
    const auto ref = test::bruteForce(h);
    ASSERT_TRUE(ref.found);
    HierarchySolution sol;
    const SolveStatus st = s->solve(h, sol);
    if (h.hasHardLevel() && ref.residuals[0] > 1e-9) continue;  // hard level infeasible: other test
    ASSERT_EQ(st, SolveStatus::Optimal) << "trial " << trial;
    for (int k = 0; k < L; ++k)
      EXPECT_NEAR(sol.levels[k].residual, ref.residuals[k], 1e-5) << "trial " << trial << " level " << k;
    EXPECT_LT((sol.x - ref.x).norm(), 1e-4 * (1 + ref.x.norm())) << "trial " << trial;
    ++checked;
  }
  EXPECT_GE(checked, 30);
}

TEST_P(CascadeTest, LowerLevelsNeverChangeHigherResiduals) {
  std::mt19937 rng(99);
  auto s = solver();
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 6;
    Hierarchy h(n);
    Level& l1 = h.addLevel("box", 4);
    l1.A = randomMatrix(rng, 4, n);
    l1.lower = randomVector(rng, 4).array() - 0.2;
    l1.upper = l1.lower.array() + 0.1;
    Level& l2 = h.addLevel("eq", 3);
    l2.A = randomMatrix(rng, 3, n);
    l2.lower = l2.upper = randomVector(rng, 3);
    Level& l3 = h.addLevel("low", 4);
    l3.A = randomMatrix(rng, 4, n);
    l3.upper = randomVector(rng, 4);
    HierarchySolution a, b;
    s->solve(h, a);
    h.levels[2].A = randomMatrix(rng, 4, n) * 10.0;
    h.levels[2].upper = randomVector(rng, 4, 5.0);
    s->solve(h, b);
    EXPECT_NEAR(a.levels[0].residual, b.levels[0].residual, 1e-6);
    EXPECT_NEAR(a.levels[1].residual, b.levels[1].residual, 1e-6);
  }
}

TEST_P(CascadeTest, HardInfeasibleMinimisesHardResidualFirst) {
  Hierarchy h(2);
  Level& hard = h.addLevel("hard", 2, true);
  hard.A << 1, 0, 1, 0;  // x0 = 1 and x0 = 3: cannot both hold
  hard.lower << 1, 3;
  hard.upper << 1, 3;
  Level& task = h.addLevel("task", 2);
  task.A.setIdentity();
  task.lower << 0, 5;
  task.upper << 0, 5;
  HierarchySolution sol;
  EXPECT_EQ(solver()->solve(h, sol), SolveStatus::HardInfeasible);
  EXPECT_NEAR(sol.x[0], 2.0, 1e-5);  // least-squares compromise of the hard rows
  EXPECT_NEAR(sol.x[1], 5.0, 1e-5);  // the task still acts in the remaining freedom
  EXPECT_NEAR(sol.levels[0].residual, std::sqrt(2.0), 1e-5);
}

TEST_P(CascadeTest, HardLevelAloneAndInfiniteBounds) {
  Hierarchy h(3);
  Level& hard = h.addLevel("hard", 2, true);
  hard.A << 1, 1, 0, 0, 0, 1;
  hard.lower << 1, -kInf;
  hard.upper << kInf, -2;
  HierarchySolution sol;
  EXPECT_EQ(solver()->solve(h, sol), SolveStatus::Optimal);
  EXPECT_NEAR(sol.x[0], 0.5, 1e-6);
  EXPECT_NEAR(sol.x[1], 0.5, 1e-6);
  EXPECT_NEAR(sol.x[2], -2.0, 1e-6);
}

TEST_P(CascadeTest, EmptyAndFreeLevels) {
  Hierarchy h(2);
  h.addLevel("empty", 0);
  h.addLevel("free", 1).A << 1, 1;  // bounds stay infinite
  Level& t = h.addLevel("t", 1);
  t.A << 1, -1;
  t.lower << 2;
  t.upper << 2;
  HierarchySolution sol;
  EXPECT_EQ(solver()->solve(h, sol), SolveStatus::Optimal);
  EXPECT_EQ(sol.levels[0].status, LevelStatus::Empty);
  EXPECT_NEAR(sol.x[0], 1.0, 1e-6);
  EXPECT_NEAR(sol.x[1], -1.0, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Solvers, CascadeTest, ::testing::ValuesIn(solverNames()), paramName);

// All backends agree on mixed random problems of robot size.
TEST(BackendsAgree, RandomMixedHierarchies) {
  std::mt19937 rng(2024);
  std::vector<std::unique_ptr<HierarchicalSolver>> solvers;
  for (const auto& name : solverNames()) solvers.push_back(makeSolver(name));
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 7 + trial % 6;
    Hierarchy h(n);
    Level& box = h.addLevel("box", n, true);
    box.A.setIdentity();
    box.lower.setConstant(-2.0);
    box.upper.setConstant(2.0);
    Level& ineq = h.addLevel("ineq", 3);
    ineq.A = randomMatrix(rng, 3, n);
    ineq.lower = randomVector(rng, 3);
    Level& ee = h.addLevel("ee", 6);
    ee.A = randomMatrix(rng, 6, n, trial % 2 ? 6 : 4);
    ee.lower = ee.upper = randomVector(rng, 6, 3.0);
    Level& post = h.addLevel("posture", n);
    post.A.setIdentity();
    post.lower = post.upper = randomVector(rng, n);
    std::vector<HierarchySolution> sols(solvers.size());
    for (std::size_t i = 0; i < solvers.size(); ++i)
      ASSERT_EQ(solvers[i]->solve(h, sols[i]), SolveStatus::Optimal)
          << solvers[i]->name() << " trial " << trial << " " << toString(sols[i].levels[1].status)
          << toString(sols[i].levels[2].status) << toString(sols[i].levels[3].status);
    for (std::size_t i = 1; i < solvers.size(); ++i) {
      EXPECT_LT((sols[i].x - sols[0].x).norm(), 1e-5 * (1 + sols[0].x.norm()))
          << solvers[i]->name() << " vs " << solvers[0]->name() << " trial " << trial;
      for (std::size_t k = 0; k < h.levels.size(); ++k)
        EXPECT_NEAR(sols[i].levels[k].residual, sols[0].levels[k].residual, 1e-5);
    }
  }
}

// Every backend, one solver object solving each random problem three times
// in a row (a warm-started object, as in a controller) and a fresh one:
// each answer that says `optimal` is lexicographically as good as the
// native solver's and, where the levels agree, the same least-norm point;
// any other answer says it is not optimal. Moderate scales (the extreme ones
// are `make stress`'s).
TEST(BackendsAreHonest, OptimalMeansTheLexicographicOptimum) {
  for (const std::string name : {"eiquadprog", "proxqp", "qpoases"}) {
    std::mt19937 rng(77);
    test::RandomProblemSettings settings;
    settings.maxLogScale = 1.0;
    int answers = 0, notOptimal = 0, better = 0;
    const double tol = name == "proxqp" ? 1e-4 : 1e-5;
    for (int p = 0; p < 300; ++p) {
      const Hierarchy h = test::randomProblem(rng, settings);
      HierarchySolution ref;
      if (makeSolver("native")->solve(h, ref) != SolveStatus::Optimal) continue;
      auto reused = makeSolver(name);
      for (int rep = 0; rep < 4; ++rep) {
        HierarchySolution a;
        auto fresh = rep < 3 ? nullptr : makeSolver(name);
        const SolveStatus st = (fresh ? *fresh : *reused).solve(h, a);
        ++answers;
        if (st != SolveStatus::Optimal) {
          ++notOptimal;
          continue;
        }
        const int lex = test::lexCompare(h, a, ref, tol);
        EXPECT_LE(lex, 0) << name << " problem " << p << " solve " << rep << ": worse than native, said optimal";
        if (lex == 0) {
          EXPECT_LT((a.x - ref.x).norm(), 1e3 * tol * (1.0 + ref.x.norm()))
              << name << " problem " << p << " solve " << rep << ": another point, said optimal";
        }
        better += lex < 0;
      }
    }
    std::printf("[ honest ] %-10s %d answers: %d not optimal, %d better than native\n", name.c_str(), answers,
                notOptimal, better);
    // Honest failures are allowed, not many: a reused qpOASES object used to
    // fail one hot start in three (it is retried cold now).
    EXPECT_LE(notOptimal, name == "proxqp" ? answers / 10 : answers / 50) << name;
  }
}

TEST(Hierarchy, ValidateNamesTheProblem) {
  Hierarchy h(2);
  Level& l = h.addLevel("ee", 1);
  l.A << 1, std::nan("");
  try {
    h.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'ee'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("A[0][1]"), std::string::npos);
  }
  l.A << 1, 0;
  l.lower << 1;
  l.upper << 0;
  EXPECT_THROW(h.validate(), std::invalid_argument);
  l.upper << 2;
  EXPECT_NO_THROW(h.validate());
  h.levels[0].hard = false;
  h.addLevel("late-hard", 1, true);
  EXPECT_THROW(h.validate(), std::invalid_argument);
}

TEST(Solvers, Names) {
  EXPECT_THROW(makeSolver("gurobi"), std::invalid_argument);
  for (const auto& name : solverNames())
    EXPECT_EQ(makeSolver(name)->name().find(name) != std::string::npos, true) << name;
}

TEST(Solvers, SettingsReachEverySolver) {
  // withMaxIterations bounds the native solver as well as the cascades.
  const SolverSettings s = SolverSettings::withMaxIterations(3);
  EXPECT_EQ(s.native.maxIterations, 3);
  EXPECT_EQ(s.cascade.qp.maxIterations, 3);
  auto native = makeSolver("native", s);
  EXPECT_EQ(dynamic_cast<NativeSolver&>(*native).settings().maxIterations, 3);
  EXPECT_EQ(SolverSettings::withMaxIterations(0).native.maxIterations, NativeSettings{}.maxIterations);
  // A setting the chosen solver does not have is refused, not ignored.
  SolverSettings damped;
  damped.cascade.damping = 0.1;  // set for the cascades only
  EXPECT_THROW(makeSolver("native", damped), std::invalid_argument);
  EXPECT_NO_THROW(makeSolver("eiquadprog", damped));
  damped.native.damping = 0.1;
  EXPECT_EQ(dynamic_cast<NativeSolver&>(*makeSolver("native", damped)).settings().damping, 0.1);
  damped.cascade.damping = 0.0;  // for native only
  EXPECT_THROW(makeSolver("proxqp", damped), std::invalid_argument);
  NativeSettings bad;
  bad.damping = -1.0;
  EXPECT_THROW(NativeSolver{bad}, std::invalid_argument);
  SolverSettings budget;
  budget.native.timeBudget = 1e-3;
  EXPECT_THROW(makeSolver("qpoases", budget), std::invalid_argument);
  EXPECT_NO_THROW(makeSolver("native", budget));
}

TEST(Eiquadprog, DuplicatedHardRowsEnd) {
  // Found by `make stress` (seed 1, problem 174, n = 10): a hard level with a
  // duplicated row made eiquadprog's dual-step loop cycle without end. Its
  // rows are now merged before the solve; the answer agrees with native.
  const Hierarchy h = io::readProblemFile(HQP_TEST_DATA "/eiquadprog-duplicate-rows.json");
  HierarchySolution a, b;
  ASSERT_EQ(makeSolver("eiquadprog")->solve(h, a), SolveStatus::Optimal);
  ASSERT_EQ(makeSolver("native")->solve(h, b), SolveStatus::Optimal);
  for (std::size_t k = 0; k < h.levels.size(); ++k)
    EXPECT_NEAR(a.levels[k].residual, b.levels[k].residual, 1e-6 * (1.0 + b.levels[k].residual)) << "level " << k;
}

TEST(Eiquadprog, ConflictingParallelRowsAreInfeasible) {
  // x0 >= 1 and 2 x0 <= 0 on the hard level: merged, they cannot hold.
  Hierarchy h(2);
  Level& hard = h.addLevel("hard", 2, true);
  hard.A << 1, 0, 2, 0;
  hard.lower << 1, -kInf;
  hard.upper << kInf, 0;
  Level& task = h.addLevel("task", 1);
  task.A << 0, 1;
  task.lower << 0.5;
  task.upper << 0.5;
  HierarchySolution sol;
  EXPECT_EQ(makeSolver("eiquadprog")->solve(h, sol), SolveStatus::HardInfeasible);
  EXPECT_TRUE(sol.x.allFinite());
  EXPECT_NEAR(sol.x[1], 0.5, 1e-6);
}
