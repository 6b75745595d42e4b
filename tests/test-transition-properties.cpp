// Properties of every transition on random stacks with shared levels
// (DESIGN.md §3): reorders that split, merge and regroup levels, replaces of
// a task that shares its level. Exact endpoints on x and on every level's
// residual against the plain stacks solved apart (by the native solver, which
// tests/test-native.cpp checks against the cascades and brute force),
// continuity that halves with the tick, for every solver that claims
// `optimal`.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <random>

#include "hqp/solvers/make-solver.hpp"
#include "hqp/transitions/transition-stack.hpp"
#include "reference.hpp"
#include "stack-helpers.hpp"

using namespace hqp;
using hqp::test::plainProblem;
using hqp::test::randomTaskRows;

namespace {

using Structure = std::vector<std::vector<int>>;

int count(int full) { return std::getenv("HQP_FAST_TESTS") ? std::max(1, full / 10) : full; }

// `ids` in a random order, cut into levels at random (each cut with p = 1/2).
Structure randomGrouping(std::mt19937& rng, std::vector<int> ids) {
  std::shuffle(ids.begin(), ids.end(), rng);
  Structure st{{ids[0]}};
  std::bernoulli_distribution cut(0.5);
  for (std::size_t i = 1; i < ids.size(); ++i) {
    if (cut(rng)) st.push_back({});
    st.back().push_back(ids[i]);
  }
  return st;
}

// The same levels, the tasks of each in any order.
Structure sorted(Structure st) {
  for (auto& lv : st) std::sort(lv.begin(), lv.end());
  return st;
}

bool shared(const Structure& st) {
  return std::any_of(st.begin(), st.end(), [](const auto& lv) { return lv.size() > 1; });
}

int levelOf(const Structure& st, int id) {
  for (std::size_t k = 0; k < st.size(); ++k)
    if (std::find(st[k].begin(), st[k].end(), id) != st[k].end()) return static_cast<int>(k);
  return -1;
}

// The same ranks: every pair keeps its relation (nothing to transition).
bool sameRanks(const Structure& a, const Structure& b, const std::vector<int>& ids) {
  for (int x : ids)
    for (int y : ids) {
      const int da = levelOf(a, x) - levelOf(a, y), db = levelOf(b, x) - levelOf(b, y);
      if ((da > 0) != (db > 0) || (da == 0) != (db == 0)) return false;
    }
  return true;
}

struct Reference {
  Hierarchy h;
  HierarchySolution sol;
  bool ok = false;
};

Reference reference(TransitionStack& s, const Structure& st) {
  Reference r;
  r.h = plainProblem(s, st);
  r.ok = makeSolver("native")->solve(r.h, r.sol) == SolveStatus::Optimal;
  return r;
}

// What each solver is held to when it says `optimal` (docs/solvers.md, "Solvers"):
// x and every level's residual within `tolerance` relative of the reference;
// the share of ticks it may report as not optimal.
struct Claim {
  double tolerance;
  double notOptimalShare;
};
Claim claimOf(const std::string& solver) {
  if (solver == "native") return {1e-5, 0.0};
  if (solver == "proxqp") return {1e-4, 0.2};
  return {1e-5, 0.05};  // eiquadprog, qpoases
}

::testing::AssertionResult matches(const Eigen::VectorXd& x, const Reference& ref, double tolerance = 1e-5) {
  const double dx = (x - ref.sol.x).norm(), tx = tolerance * (1.0 + ref.sol.x.norm());
  if (dx > tx) return ::testing::AssertionFailure() << "|x - x_ref| = " << dx << " > " << tx;
  for (std::size_t k = 0; k < ref.h.levels.size(); ++k) {
    const double r = residual(ref.h.levels[k], x), r0 = ref.sol.levels[k].residual;
    if (std::abs(r - r0) > tolerance * (1.0 + r0))
      return ::testing::AssertionFailure() << "level " << k << " residual " << r << ", reference " << r0;
  }
  return ::testing::AssertionSuccess();
}

struct Trial {
  std::unique_ptr<TransitionStack> stack;
  std::vector<int> ids;
  Structure before, after;
  int spare = -1;  // a task not in `before` (for replace)
};

Trial makeTrial(std::mt19937& rng, const std::string& solver, int n, int tasks, bool hard) {
  Trial tr;
  tr.stack = std::make_unique<TransitionStack>(n, solverFactory(solver));
  std::uniform_int_distribution<int> rows(1, std::max(1, n / 2)), kind(0, 2);
  for (int i = 0; i <= tasks; ++i) {
    const int id = tr.stack->addTask("t" + std::to_string(i), rows(rng));
    randomTaskRows(rng, tr.stack->taskRows(id), kind(rng));
    if (i < tasks)
      tr.ids.push_back(id);
    else
      tr.spare = id;
  }
  if (hard) hqp::test::setHardBox(*tr.stack, n, 0.6);  // a box on x that cuts some tasks in half
  return tr;
}

// A reorder between random groupings, at least one of them with a shared level.
Trial reorderTrial(std::mt19937& rng, const std::string& solver, int index) {
  const int n = 3 + index % 10, tasks = 3 + index % 4;
  Trial tr = makeTrial(rng, solver, n, tasks, index % 2 == 1);
  do {
    tr.before = randomGrouping(rng, tr.ids);
    tr.after = randomGrouping(rng, tr.ids);
  } while (!(shared(tr.before) || shared(tr.after)) || sameRanks(tr.before, tr.after, tr.ids));
  return tr;
}

// A replace of a task that shares its level with others.
Trial replaceTrial(std::mt19937& rng, const std::string& solver, int index) {
  const int n = 3 + index % 10, tasks = 3 + index % 3;
  Trial tr = makeTrial(rng, solver, n, tasks, index % 2 == 0);
  do tr.before = randomGrouping(rng, tr.ids);
  while (!shared(tr.before));
  return tr;
}

// The task a replace trial replaces: one with level-mates, and the order after.
int replaced(const Trial& tr, Structure& after) {
  for (const auto& lv : tr.before)
    if (lv.size() > 1) {
      after = tr.before;
      const int k = levelOf(after, lv[0]);
      std::replace(after[k].begin(), after[k].end(), lv[0], tr.spare);
      return lv[0];
    }
  return -1;
}

// Largest |Δx| per tick of `dt` over a transition of 1 s requested at t = 0,
// from the tick before it to two ticks after its end (rows constant).
double maxStep(Trial& tr, bool reorder, double dt) {
  TransitionStack& s = *tr.stack;
  s.setOrder(tr.before);
  Structure after;
  const int old = reorder ? -1 : replaced(tr, after);
  s.tick(-dt);
  Eigen::VectorXd prev = s.x();
  if (reorder)
    s.reorder(tr.after, 0.0, 1.0);
  else
    s.replace(old, tr.spare, 0.0, 1.0);
  double worst = 0.0;
  const int ticks = static_cast<int>(std::lround(1.0 / dt)) + 2;
  for (int k = 0; k <= ticks; ++k) {
    s.tick(k * dt);
    worst = std::max(worst, (s.x() - prev).norm());
    prev = s.x();
  }
  return worst;
}

struct Tally {
  int checked = 0, splits = 0, merges = 0, nonAdjacent = 0, hard = 0;
  int ticks = 0, notOptimal = 0;  // ticks compared; those the solver reported as not optimal (not compared)
  double slowest = 0.0;           // s, the longest tick
};

// One tick at t compared with the plain stack `ref`, when the solver claims optimal.
void checkTick(TransitionStack& s, double t, const Reference& ref, const std::string& solver, const char* when,
               int trial, Tally& tally) {
  const auto start = std::chrono::steady_clock::now();
  const SolveStatus status = s.tick(t);
  tally.slowest =
      std::max(tally.slowest, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  ++tally.ticks;
  if (status != SolveStatus::Optimal) {
    ++tally.notOptimal;
    return;
  }
  EXPECT_TRUE(matches(s.x(), ref, claimOf(solver).tolerance)) << solver << " " << when << ", trial " << trial;
}

void expectClaimHeld(const std::string& solver, const Tally& t) {
  if (solver == "native") {
    EXPECT_EQ(t.notOptimal, 0);
  }
  EXPECT_LE(t.notOptimal, claimOf(solver).notOptimalShare * t.ticks) << solver << ": ticks not optimal";
}

void runReorders(const std::string& solver, int trials, unsigned seed, Tally& tally) {
  std::mt19937 rng(seed);
  for (int i = 0; i < trials; ++i) {
    Trial tr = reorderTrial(rng, solver, i);
    TransitionStack& s = *tr.stack;
    s.setOrder(tr.before);
    const Reference x0 = reference(s, tr.before), x1 = reference(s, tr.after);
    if (!x0.ok || !x1.ok) continue;
    s.reorder(tr.after, 0.0, 1.0, Profile::Quintic);
    checkTick(s, 0.0, x0, solver, "start", i, tally);
    s.tick(0.5);
    checkTick(s, 1.0, x1, solver, "end", i, tally);
    EXPECT_EQ(sorted(s.order()), sorted(tr.after)) << solver << " trial " << i;
    checkTick(s, 1.001, x1, solver, "after the end", i, tally);
    EXPECT_LE(s.hqpSolves(), 1);
    ++tally.checked;
    tally.hard += i % 2 == 1;
    // Split: two tasks of one level end in different levels; merge: the reverse.
    bool split = false, merge = false, far = false;
    for (int a : tr.ids)
      for (int b : tr.ids) {
        if (a == b) continue;
        const int oa = levelOf(tr.before, a), ob = levelOf(tr.before, b);
        const int na = levelOf(tr.after, a), nb = levelOf(tr.after, b);
        split |= oa == ob && na != nb;
        merge |= oa != ob && na == nb;
        far |= std::abs(na - oa) > 1;
      }
    tally.splits += split;
    tally.merges += merge;
    tally.nonAdjacent += far;
  }
}

}  // namespace

class TransitionProperties : public ::testing::TestWithParam<std::string> {};

TEST_P(TransitionProperties, ReordersWithSharedLevelsHaveExactEndpoints) {
  Tally t;
  runReorders(GetParam(), count(240), 101, t);
  EXPECT_GE(t.checked, count(200));
  EXPECT_GE(t.splits, count(60));
  EXPECT_GE(t.merges, count(60));
  EXPECT_GE(t.nonAdjacent, count(60));
  EXPECT_GE(t.hard, count(80));
  expectClaimHeld(GetParam(), t);
  std::printf(
      "%s: %d reorders (%d split, %d merge, %d non-adjacent, %d with a hard level), %d of %d ticks not "
      "optimal, slowest tick %.3g s\n",
      GetParam().c_str(), t.checked, t.splits, t.merges, t.nonAdjacent, t.hard, t.notOptimal, t.ticks, t.slowest);
}

TEST_P(TransitionProperties, ReplacesInSharedLevelsEndInTheReplacedPlace) {
  std::mt19937 rng(202);
  const std::string solver = GetParam();
  Tally t;
  for (int i = 0; i < count(60); ++i) {
    Trial tr = replaceTrial(rng, solver, i);
    TransitionStack& s = *tr.stack;
    Structure after;
    const int old = replaced(tr, after);
    s.setOrder(tr.before);
    const Reference x0 = reference(s, tr.before), x1 = reference(s, after);
    if (!x0.ok || !x1.ok) continue;
    s.replace(old, tr.spare, 0.0, 1.0);
    checkTick(s, 0.0, x0, solver, "start", i, t);
    s.tick(0.5);
    checkTick(s, 1.0, x1, solver, "end", i, t);
    EXPECT_EQ(sorted(s.order()), sorted(after)) << "trial " << i;
    checkTick(s, 1.001, x1, solver, "after the end", i, t);
    ++t.checked;
  }
  EXPECT_GE(t.checked, count(50));
  expectClaimHeld(solver, t);
  std::printf("%s: %d replaces, %d of %d ticks not optimal, slowest tick %.3g s\n", solver.c_str(), t.checked,
              t.notOptimal, t.ticks, t.slowest);
}

// The largest step per tick halves with the tick (ratio <= 0.75) for
// reorders and replaces with shared levels: no jump at the start, the end or
// the switch of structure.
class TransitionContinuity : public ::testing::TestWithParam<std::string> {};

TEST_P(TransitionContinuity, HalvesWithTheTick) {
  std::mt19937 rng(303);
  for (int i = 0; i < count(30); ++i) {
    for (bool reorder : {true, false}) {
      Trial tr = reorder ? reorderTrial(rng, GetParam(), i) : replaceTrial(rng, GetParam(), i);
      const double coarse = maxStep(tr, reorder, 2e-3);
      const double fine = maxStep(tr, reorder, 1e-3);
      if (coarse < 1e-6) continue;  // nothing moves
      EXPECT_LE(fine, 0.75 * coarse + 1e-5)
          << (reorder ? "reorder" : "replace") << ", trial " << i << ": " << fine << " vs " << coarse;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Solvers, TransitionProperties, ::testing::Values("native", "eiquadprog", "proxqp", "qpoases"),
                         [](const auto& info) { return info.param; });
// Continuity is the transitions' property; two solvers of different kinds
// suffice (the cascades' continuity on the Panda: tests/test-robot-transitions.cpp).
INSTANTIATE_TEST_SUITE_P(Solvers, TransitionContinuity, ::testing::Values("native", "eiquadprog"),
                         [](const auto& info) { return info.param; });
