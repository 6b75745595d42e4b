// Naming the hard rows that conflict (hqp/problem/conflicts.hpp): random
// hard levels with conflicts planted among rows that hold with room to
// spare, solved by every solver. The rows named are exactly the planted
// ones, the certificate checks, and an independent solver finds those rows
// alone infeasible; a problem whose hard level holds names nothing.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "hqp/io/problem-file.hpp"
#include "hqp/problem/conflicts.hpp"
#include "hqp/solvers/make-solver.hpp"

using namespace hqp;

namespace {

struct Planted {
  Hierarchy h;
  std::set<std::string> conflicting;
};

// n variables; loose rows that hold at x0 with a margin of 10 (unit rows);
// `groups` conflicts of 2..4 rows each: a_1..a_{k-1} random, a_k = −Σ c_i a_i
// (c_i > 0), bounds a_i x <= u_i and a_k x <= u_k with u_k = −Σ c_i u_i − gap.
// Rows are shuffled; the soft levels are random equalities.
Planted plant(std::mt19937& rng, int groups) {
  std::uniform_int_distribution<int> nDist(4, 10), kDist(2, 4), looseDist(0, 8);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const int n = nDist(rng);
  Eigen::VectorXd x0(n);
  for (int j = 0; j < n; ++j) x0[j] = g(rng);
  struct Row {
    Eigen::RowVectorXd a;
    double lo, up;
    std::string name;
  };
  std::vector<Row> rows;
  const auto unit = [&] {
    Eigen::RowVectorXd a(n);
    for (int j = 0; j < n; ++j) a[j] = g(rng);
    return Eigen::RowVectorXd(a / a.norm());
  };
  Planted p;
  for (int gi = 0; gi < groups; ++gi) {
    const int k = std::min(kDist(rng), n);
    Eigen::RowVectorXd last = Eigen::RowVectorXd::Zero(n);
    double sum = 0.0;
    for (int i = 0; i + 1 < k; ++i) {
      const Eigen::RowVectorXd a = unit();
      const double c = 0.5 + u01(rng), up = a.dot(x0) + 0.2 * g(rng);
      const std::string name = "conflict" + std::to_string(gi) + ".row" + std::to_string(i);
      rows.push_back({a, -kInf, up, name});
      p.conflicting.insert(name);
      last -= c * a;
      sum += c * up;
    }
    const double scale = last.norm(), gap = 0.05 + u01(rng);
    const std::string name = "conflict" + std::to_string(gi) + ".row" + std::to_string(k - 1);
    rows.push_back({last / scale, -kInf, (-sum - gap) / scale, name});
    p.conflicting.insert(name);
  }
  const int loose = looseDist(rng);
  for (int i = 0; i < loose; ++i) {
    const Eigen::RowVectorXd a = unit();
    const double v = a.dot(x0);
    if (u01(rng) < 0.3)
      rows.push_back({a, v, v, "equality" + std::to_string(i)});
    else
      rows.push_back({a, v - 10.0 - u01(rng), v + 10.0 + u01(rng), "loose" + std::to_string(i)});
  }
  std::shuffle(rows.begin(), rows.end(), rng);
  p.h = Hierarchy(n);
  Level& hard = p.h.addLevel("hard", static_cast<int>(rows.size()), true);
  for (int i = 0; i < hard.rows(); ++i) {
    hard.A.row(i) = rows[i].a;
    hard.lower[i] = rows[i].lo;
    hard.upper[i] = rows[i].up;
    hard.rowNames.push_back(rows[i].name);
  }
  for (int lv = 0; lv < 2; ++lv) {
    Level& L = p.h.addLevel("soft" + std::to_string(lv), 2);
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < n; ++j) L.A(i, j) = g(rng);
      L.lower[i] = L.upper[i] = g(rng);
    }
  }
  return p;
}

std::set<std::string> namesOf(const HardConflict& c) {
  std::set<std::string> s;
  for (const ConflictRow& r : c.rows) s.insert(r.name);
  return s;
}

}  // namespace

// An equality row that holds at x0 can also be violated at the point of least
// violation (it may pull against a conflict); the rows named must then still
// be a conflict, and contain every planted row that is not decoupled. The
// exact-set check applies to problems without equality rows.
TEST(HardConflict, NamesThePlantedConflictsWithEverySolver) {
  std::mt19937 rng(20261222);
  int exact = 0, cases = 0, proxFailures = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Planted p = plant(rng, 1 + trial % 2);
    bool equalities = false;
    for (const std::string& name : p.h.levels[0].rowNames) equalities |= name.rfind("equality", 0) == 0;
    for (const std::string& name : solverNames()) {
      auto solver = makeSolver(name);
      solver->setup(p.h);
      HierarchySolution sol;
      const SolveStatus st = solver->solve(p.h, sol);
      if (name == "proxqp" && (st == SolveStatus::NumericalFailure || st == SolveStatus::IterationLimit)) {
        ++proxFailures;  // documented: ProxQP's cascade gives up on some problems (docs/solvers.md)
        continue;
      }
      ASSERT_EQ(st, SolveStatus::HardInfeasible) << name << " trial " << trial;
      const HardConflict c = hardConflict(p.h, sol.x);
      ++cases;
      EXPECT_TRUE(c.certified) << name << " trial " << trial << ": stationarity " << c.stationarity << ", gap "
                               << c.gap;
      for (std::size_t i = 1; i < c.rows.size(); ++i)
        EXPECT_GE(std::abs(c.rows[i - 1].violation), std::abs(c.rows[i].violation));
      for (const ConflictRow& r : c.rows) {
        EXPECT_EQ(r.name, p.h.levels[0].rowNames[r.row]);
        EXPECT_GT(r.violation > 0 ? r.value - r.upper : r.lower - r.value, 0.0) << r.name;
      }
      const std::set<std::string> named = namesOf(c);
      if (!equalities) {
        EXPECT_EQ(named, p.conflicting) << name << " trial " << trial;
        exact += named == p.conflicting;
      }
      // Independently: the named rows alone, solved by another solver, cannot hold.
      Hierarchy alone(p.h.n);
      Level& L = alone.addLevel("named", static_cast<int>(c.rows.size()), true);
      for (int i = 0; i < L.rows(); ++i) {
        L.A.row(i) = p.h.levels[0].A.row(c.rows[i].row);
        L.lower[i] = c.rows[i].lower;
        L.upper[i] = c.rows[i].upper;
      }
      auto other = makeSolver(name == "eiquadprog" ? "native" : "eiquadprog");
      other->setup(alone);
      HierarchySolution os;
      EXPECT_EQ(other->solve(alone, os), SolveStatus::HardInfeasible) << name << " trial " << trial;
    }
  }
  EXPECT_GT(exact, cases / 4);
  EXPECT_LT(proxFailures, 20);
  std::printf("%d solves named their conflicts, %d of them exactly the planted rows; proxqp gave up on %d\n", cases,
              exact, proxFailures);
}

TEST(HardConflict, AHardLevelThatHoldsNamesNothing) {
  std::mt19937 rng(7);
  Planted p = plant(rng, 1);
  Level& hard = p.h.levels[0];
  for (int i = 0; i < hard.rows(); ++i) hard.upper[i] = kInf;  // every planted row was an upper bound
  auto solver = makeSolver("native");
  solver->setup(p.h);
  HierarchySolution sol;
  ASSERT_EQ(solver->solve(p.h, sol), SolveStatus::Optimal);
  const HardConflict c = hardConflict(p.h, sol.x);
  EXPECT_TRUE(c.rows.empty());
  EXPECT_FALSE(c.certified);
  EXPECT_TRUE(hardConflict(Hierarchy(3), Eigen::VectorXd::Zero(3)).rows.empty());
  EXPECT_THROW(hardConflict(p.h, Eigen::VectorXd::Zero(p.h.n + 1)), std::invalid_argument);
}

TEST(HardConflict, RowNamesRoundTripThroughProblemFiles) {
  std::mt19937 rng(3);
  const Planted p = plant(rng, 1);
  const Hierarchy back = io::parseProblem(io::writeProblem(p.h));
  EXPECT_EQ(back.levels[0].rowNames, p.h.levels[0].rowNames);
  EXPECT_TRUE(back.levels[1].rowNames.empty());
  EXPECT_EQ(rowName(back.levels[1], 1), "soft0[1]");
  Hierarchy wrong = p.h;
  wrong.levels[0].rowNames.pop_back();
  EXPECT_THROW(wrong.validate(), std::invalid_argument);
}
