// Continuous transitions on random stacks: exact endpoints for every kind of
// request, continuity that scales with the tick, strict priority inside the
// transition problem, concurrency, solve counts, reversal and errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <numeric>

#include "hqp/io/problem-file.hpp"
#include "hqp/solvers/backends.hpp"
#include "hqp/transitions/transition-stack.hpp"
#include "reference.hpp"
#include "stack-helpers.hpp"

using namespace hqp;
using hqp::test::randomMatrix;
using hqp::test::randomVector;

namespace {

TransitionStack::SolverFactory factory() {
  return [] { return makeSolver("eiquadprog"); };
}

void randomTask(std::mt19937& rng, Level& rows, int kind) { hqp::test::randomTaskRows(rng, rows, kind); }

// The plain solution of a structure (an independent solve of the same rows).
Eigen::VectorXd plainSolution(TransitionStack& s, const std::vector<std::vector<int>>& structure) {
  HierarchySolution sol;
  makeSolver("eiquadprog")->solve(hqp::test::plainProblem(s, structure), sol);
  return sol.x;
}

struct RandomStack {
  std::unique_ptr<TransitionStack> stack;
  std::vector<int> ids;
};

RandomStack makeStack(std::mt19937& rng, int n, int tasks, bool hard) {
  RandomStack r;
  r.stack = std::make_unique<TransitionStack>(n, factory());
  std::uniform_int_distribution<int> rows(1, std::max(1, n / 2)), kind(0, 2);
  for (int i = 0; i < tasks; ++i) {
    const int id = r.stack->addTask("t" + std::to_string(i), rows(rng));
    randomTask(rng, r.stack->taskRows(id), kind(rng));
    r.ids.push_back(id);
  }
  if (hard) {
    r.stack->setHardRows(n);
    Level& H = r.stack->hardRows();
    H.A.setIdentity();
    H.lower.setConstant(-1.5);
    H.upper.setConstant(1.5);
  }
  return r;
}

double tol(const Eigen::VectorXd& x) { return 1e-5 * (1.0 + x.norm()); }

}  // namespace

TEST(Activation, ProfilesAreMonotoneWithExactEnds) {
  for (Profile p : {Profile::Linear, Profile::Cubic, Profile::Quintic, Profile::Sigmoid}) {
    EXPECT_DOUBLE_EQ(shape(p, 0.0), 0.0) << toString(p);
    EXPECT_NEAR(shape(p, 1.0), 1.0, 1e-15) << toString(p);
    double prev = 0.0;
    for (int i = 1; i < 1000; ++i) {
      const double s = i / 1000.0, v = shape(p, s);
      EXPECT_GE(v, prev - 1e-15);
      EXPECT_NEAR((shape(p, s + 1e-7) - shape(p, s - 1e-7)) / 2e-7, shapeSlope(p, s), 1e-5)
          << toString(p) << " s=" << s;
      EXPECT_NEAR((shapeSlope(p, s + 1e-6) - shapeSlope(p, s - 1e-6)) / 2e-6, shapeCurvature(p, s), 1e-4)
          << toString(p) << " s=" << s;
      prev = v;
    }
    EXPECT_EQ(profileFromName(toString(p)), p);
  }
  EXPECT_NEAR(shapeSlope(Profile::Cubic, 0.0), 0.0, 1e-15);
  EXPECT_NEAR(shapeSlope(Profile::Quintic, 1.0), 0.0, 1e-15);
  EXPECT_THROW(profileFromName("step"), std::invalid_argument);
}

TEST(Activation, TimedAndBuffer) {
  const TimedActivation a{2.0, 0.5, 0.2, 1.0, Profile::Linear};
  EXPECT_DOUBLE_EQ(a.at(1.0), 0.2);
  EXPECT_DOUBLE_EQ(a.at(2.25), 0.6);
  EXPECT_DOUBLE_EQ(a.at(3.0), 1.0);
  EXPECT_TRUE(a.finished(2.5));
  EXPECT_DOUBLE_EQ(a.remaining(2.1), 0.4);
  const BufferActivation rising{1.0, 2.0, Profile::Cubic}, falling{2.0, 1.0, Profile::Cubic};
  EXPECT_DOUBLE_EQ(rising.at(0.5), 0.0);
  EXPECT_DOUBLE_EQ(rising.at(1.5), 0.5);
  EXPECT_DOUBLE_EQ(rising.at(2.5), 1.0);
  EXPECT_DOUBLE_EQ(falling.at(2.5), 0.0);
  EXPECT_DOUBLE_EQ(falling.at(0.5), 1.0);
  EXPECT_DOUBLE_EQ(falling.at(1.5), 0.5);
  // Switched instead of continuous, at either edge and in either direction:
  // 0 before the switch, 1 past it, the profile's value at it.
  for (const BufferActivation& b : {rising, falling})
    for (const double edge : {b.off, b.on}) {
      const BufferActivation sw = b.switchedAt(true, edge);
      const double dir = b.on > b.off ? 1.0 : -1.0;
      EXPECT_EQ(sw.at(edge - 1e-9 * dir), 0.0);
      EXPECT_EQ(sw.at(edge + 1e-9 * dir), 1.0);
      EXPECT_EQ(sw.at(edge), b.at(edge));
      EXPECT_EQ(sw.at(b.on + dir), 1.0);
      EXPECT_EQ(sw.at(b.off - dir), 0.0);
    }
  EXPECT_FALSE(rising.switchedAt(false, 1.0).switchAt.has_value());
}

TEST(Transitions, InsertAtEveryLevelHasExactEndpoints) {
  std::mt19937 rng(1);
  int checked = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const int n = 3 + trial % 10, L = 2 + trial % 5;
    RandomStack r = makeStack(rng, n, L + 1, trial % 2 == 0);
    std::vector<std::vector<int>> old;
    for (int i = 0; i < L; ++i) old.push_back({r.ids[i]});
    const int T = r.ids[L];
    for (int level = 0; level <= L; ++level) {
      for (bool join : {false, true}) {
        if (join && level == L) continue;
        r.stack->setOrder(old);
        auto next = old;
        if (join) next[level].push_back(T);
        else next.insert(next.begin() + level, std::vector<int>{T});
        r.stack->insert(T, level, !join, 0.0, 1.0);
        const Eigen::VectorXd x0 = plainSolution(*r.stack, old), x1 = plainSolution(*r.stack, next);
        r.stack->solve(0.0);
        EXPECT_LT((r.stack->x() - x0).norm(), tol(x0)) << "trial " << trial << " level " << level;
        r.stack->solve(0.5);
        r.stack->solve(1.0);
        EXPECT_LT((r.stack->x() - x1).norm(), tol(x1)) << "trial " << trial << " level " << level;
        EXPECT_EQ(r.stack->order(), next);
        EXPECT_EQ(r.stack->phase(T), TaskPhase::Settled);
        r.stack->solve(1.1);  // after the switch: the new stack itself
        EXPECT_LT((r.stack->x() - x1).norm(), tol(x1));
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 60);
}

TEST(Transitions, RemoveAndReplaceHaveExactEndpoints) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 3 + trial % 10, L = 2 + trial % 4;
    RandomStack r = makeStack(rng, n, L + 1, trial % 3 == 0);
    std::vector<std::vector<int>> old;
    for (int i = 0; i < L; ++i) old.push_back({r.ids[i]});
    const int k = trial % L;
    // Remove level k.
    r.stack->setOrder(old);
    auto without = old;
    without.erase(without.begin() + k);
    r.stack->remove(r.ids[k], 0.0, 0.8);
    r.stack->solve(0.0);
    Eigen::VectorXd x0 = plainSolution(*r.stack, old), x1 = plainSolution(*r.stack, without);
    EXPECT_LT((r.stack->x() - x0).norm(), tol(x0)) << "remove, trial " << trial;
    r.stack->solve(0.8);
    EXPECT_LT((r.stack->x() - x1).norm(), tol(x1)) << "remove, trial " << trial;
    EXPECT_EQ(r.stack->order(), without);
    // Replace level k by the spare task.
    r.stack->setOrder(old);
    auto replaced = old;
    replaced[k] = {r.ids[L]};
    r.stack->replace(r.ids[k], r.ids[L], 1.0, 0.5);
    r.stack->solve(1.0);
    x1 = plainSolution(*r.stack, replaced);
    EXPECT_LT((r.stack->x() - x0).norm(), tol(x0)) << "replace, trial " << trial;
    r.stack->solve(1.25);
    r.stack->solve(1.5);
    EXPECT_LT((r.stack->x() - x1).norm(), tol(x1)) << "replace, trial " << trial;
    EXPECT_EQ(r.stack->order(), replaced);
  }
}

TEST(Transitions, PaperScaledAuxiliaryKeepsEndpoints) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 10; ++trial) {
    const int n = 4 + trial % 6;
    auto stack = std::make_unique<TransitionStack>(n, factory(), TransitionSettings{true});
    std::vector<int> ids;
    for (int i = 0; i < 3; ++i) {
      ids.push_back(stack->addTask("t" + std::to_string(i), 2));
      randomTask(rng, stack->taskRows(ids.back()), i + trial);
    }
    stack->setOrder({{ids[0]}, {ids[1]}});
    RandomStack view{std::move(stack), ids};
    const Eigen::VectorXd x0 = plainSolution(*view.stack, {{ids[0]}, {ids[1]}});
    const Eigen::VectorXd x1 = plainSolution(*view.stack, {{ids[2]}, {ids[1]}});
    view.stack->replace(ids[0], ids[2], 0.0, 1.0);
    view.stack->solve(0.0);
    EXPECT_LT((view.stack->x() - x0).norm(), tol(x0));
    view.stack->solve(1.0);
    EXPECT_LT((view.stack->x() - x1).norm(), tol(x1));
  }
}

TEST(Transitions, RandomReordersHaveExactEndpoints) {
  std::mt19937 rng(4);
  int nonAdjacent = 0, mixed = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 3 + trial % 10, L = 2 + trial % 5;
    RandomStack r = makeStack(rng, n, L, trial % 2 == 1);
    std::vector<int> perm(L);
    std::iota(perm.begin(), perm.end(), 0);
    do std::shuffle(perm.begin(), perm.end(), rng);
    while (std::is_sorted(perm.begin(), perm.end()));
    std::vector<std::vector<int>> old, next;
    for (int i = 0; i < L; ++i) {
      old.push_back({r.ids[i]});
      next.push_back({r.ids[perm[i]]});
    }
    bool adjacentSwap = true;
    int moved = 0;
    for (int i = 0; i < L; ++i) moved += perm[i] != i;
    adjacentSwap = moved == 2;
    nonAdjacent += !adjacentSwap;
    r.stack->setOrder(old);
    r.stack->reorder(next, 0.0, 1.0, Profile::Quintic);
    int fall = 0, rise = 0;
    for (int id : r.ids) {
      fall += r.stack->phase(id) == TaskPhase::Falling;
      rise += r.stack->phase(id) == TaskPhase::Rising;
    }
    mixed += fall > 1 || rise > 1;
    const Eigen::VectorXd x0 = plainSolution(*r.stack, old), x1 = plainSolution(*r.stack, next);
    r.stack->solve(0.0);
    EXPECT_LT((r.stack->x() - x0).norm(), tol(x0)) << "trial " << trial;
    r.stack->solve(0.5);
    r.stack->solve(1.0);
    EXPECT_LT((r.stack->x() - x1).norm(), tol(x1)) << "trial " << trial;
    EXPECT_EQ(r.stack->order(), next);
    r.stack->solve(1.001);
    EXPECT_LT((r.stack->x() - x1).norm(), tol(x1)) << "after the switch, trial " << trial;
  }
  EXPECT_GT(nonAdjacent, 10);
  EXPECT_GT(mixed, 5);
}

TEST(Transitions, PaperFigure10NonAdjacentReorder) {
  // T1 ≺ T3 ≺ T2 → T2 ≺ T3 ≺ T1 in one transition. Default rule: T2 and T3
  // gain (over T1, and T2 over T3), so they rise; T1 keeps its bounds. The
  // paper's: T1 falls, T2 rises, T3 gains over T1 and loses to T2: it falls.
  for (ReorderRule rule : {ReorderRule::RiseFromOld, ReorderRule::Paper}) {
    std::mt19937 rng(5);
    TransitionSettings settings;
    settings.reorderRule = rule;
    settings.skipIdleReferences = false;  // count every problem
    TransitionStack s(7, factory(), settings);
    const int T1 = s.addTask("T1", 2), T2 = s.addTask("T2", 2), T3 = s.addTask("T3", 2);
    for (int id : {T1, T2, T3}) randomTask(rng, s.taskRows(id), 0);
    s.setOrder({{T1}, {T3}, {T2}});
    const Eigen::VectorXd x0 = plainSolution(s, {{T1}, {T3}, {T2}}), x1 = plainSolution(s, {{T2}, {T3}, {T1}});
    s.reorder({{T2}, {T3}, {T1}}, 0.0, 5.0);
    const bool paper = rule == ReorderRule::Paper;
    EXPECT_EQ(s.phase(T1), paper ? TaskPhase::Falling : TaskPhase::Settled);
    EXPECT_EQ(s.phase(T2), TaskPhase::Rising);
    EXPECT_EQ(s.phase(T3), paper ? TaskPhase::Falling : TaskPhase::Rising);
    s.solve(0.0);
    EXPECT_LT((s.x() - x0).norm(), tol(x0)) << toString(rule);
    s.solve(2.5);
    EXPECT_EQ(s.hqpSolves(), paper ? 3 : 2);
    s.solve(5.0);
    EXPECT_LT((s.x() - x1).norm(), tol(x1)) << toString(rule);
  }
}

TEST(Transitions, ThePapersReorderRuleIsRefusedForASharedLevel) {
  std::mt19937 rng(6);
  TransitionSettings settings;
  settings.reorderRule = ReorderRule::Paper;
  TransitionStack s(5, factory(), settings);
  const int a = s.addTask("a", 1), b = s.addTask("b", 1), c = s.addTask("c", 1);
  for (int id : {a, b, c}) randomTask(rng, s.taskRows(id), 0);
  s.setOrder({{a}, {b}, {c}});
  try {
    s.reorder({{c}, {a, b}}, 0.0, 1.0);
    ADD_FAILURE() << "a merge accepted by the paper's rule";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("level 1 of the new order holds 2 tasks"), std::string::npos) << e.what();
  }
  EXPECT_EQ(s.order(), (std::vector<std::vector<int>>{{a}, {b}, {c}}));
  EXPECT_FALSE(s.busy());
  s.reorder({{c}, {b}, {a}}, 0.0, 1.0);  // one task per level: accepted
  EXPECT_TRUE(s.busy());
  EXPECT_EQ(reorderRuleFromName("paper"), ReorderRule::Paper);
  EXPECT_EQ(reorderRuleFromName(toString(ReorderRule::RiseFromOld)), ReorderRule::RiseFromOld);
  EXPECT_THROW(reorderRuleFromName("fall"), std::invalid_argument);
}

namespace {
// Smoothly varying rows: A(t) = A0 + 0.3 sin(t) A1, targets likewise.
struct Drifting {
  std::vector<Eigen::MatrixXd> A0, A1;
  std::vector<Eigen::VectorXd> c0, c1;
  std::vector<int> kinds;
  void apply(TransitionStack& s, const std::vector<int>& ids, double t) const {
    for (std::size_t i = 0; i < ids.size(); ++i) {
      Level& L = s.taskRows(ids[i]);
      L.A = A0[i] + 0.3 * std::sin(t) * A1[i];
      const Eigen::VectorXd c = c0[i] + 0.3 * std::cos(1.3 * t) * c1[i];
      if (kinds[i] == 0) L.lower = L.upper = c;
      else if (kinds[i] == 1) { L.lower = c.array() - 0.2; L.upper = c.array() + 0.2; }
      else { L.lower = c; L.upper.setConstant(kInf); }
    }
  }
};

// Largest per-tick change of x around the transitions: an insertion at
// 0.1 s and a swap at 0.2 s, both of `duration`, measured over [0.05, 0.75]
// s (outside it the plain hierarchy may have jumps of its own: active-set
// and rank changes of the drifting random problem).
double maxStep(double dt, double duration, unsigned seed) {
  std::mt19937 rng(seed);
  const int n = 7;
  TransitionStack s(n, factory());
  Drifting d;
  std::vector<int> ids;
  for (int i = 0; i < 4; ++i) {
    const int m = i == 3 ? n : 3;
    ids.push_back(s.addTask("t" + std::to_string(i), m));
    d.A0.push_back(randomMatrix(rng, m, n));
    d.A1.push_back(randomMatrix(rng, m, n));
    d.c0.push_back(randomVector(rng, m));
    d.c1.push_back(randomVector(rng, m));
    d.kinds.push_back(i == 3 ? 0 : i % 3);
  }
  s.setOrder({{ids[0]}, {ids[1]}, {ids[3]}});
  Eigen::VectorXd prev;
  double worst = 0.0;
  for (double t = 0.0; t <= 1.0 + 1e-12; t += dt) {
    if (std::abs(t - 0.1) < dt / 2) s.insert(ids[2], 0, true, t, duration);
    if (std::abs(t - 0.2) < dt / 2) s.reorder({{ids[2]}, {ids[1]}, {ids[0]}, {ids[3]}}, t, duration);
    d.apply(s, ids, t);
    EXPECT_EQ(s.solve(t), SolveStatus::Optimal);
    if (prev.size() && t > 0.05 && t < 0.75) worst = std::max(worst, (s.x() - prev).norm());
    prev = s.x();
  }
  return worst;
}
}  // namespace

TEST(Transitions, ContinuityScalesWithTheTick) {
  for (unsigned seed : {11u, 12u, 13u}) {
    const double coarse = maxStep(2e-3, 0.4, seed), fine = maxStep(1e-3, 0.4, seed);
    const double abrupt = maxStep(1e-3, 0.0, seed);
    EXPECT_LT(fine, 0.65 * coarse) << "seed " << seed;  // ~half
    EXPECT_GT(fine, 0.35 * coarse) << "seed " << seed;
    EXPECT_GT(abrupt, 10.0 * fine) << "seed " << seed;  // switching without transition jumps
  }
}

TEST(Transitions, StrictPriorityInsideTheTransitionProblem) {
  std::mt19937 rng(21);
  for (int trial = 0; trial < 10; ++trial) {
    RandomStack r = makeStack(rng, 8, 4, true);
    r.stack->setOrder({{r.ids[0]}, {r.ids[1]}, {r.ids[2]}});
    r.stack->insert(r.ids[3], 2, true, 0.0, 1.0);  // between t1 and t2
    r.stack->solve(0.4);
    std::vector<double> before;
    for (const auto& l : r.stack->solution().levels) before.push_back(l.residual);
    // (a) The transition problem is a strict hierarchy: perturbing its last
    // level changes no residual above it.
    Hierarchy h = *r.stack->problems()[0].hierarchy;
    h.levels.back().A = randomMatrix(rng, h.levels.back().rows(), h.n) * 5.0;
    HierarchySolution sol;
    makeSolver("eiquadprog")->solve(h, sol);
    for (std::size_t k = 0; k + 1 < h.levels.size(); ++k)
      EXPECT_NEAR(sol.levels[k].residual, before[k], 1e-6) << "trial " << trial << " level " << k;
    // (b) End to end: a change of the lowest task reaches the transitioning
    // task only through its reference; levels above it are untouched.
    randomTask(rng, r.stack->taskRows(r.ids[2]), trial);
    r.stack->taskRows(r.ids[2]).A *= 5.0;
    r.stack->solve(0.4);
    const auto& after = r.stack->solution().levels;  // [hard, t0, t1, t3 (inserting), t2]
    for (std::size_t k = 0; k < 3; ++k)
      EXPECT_NEAR(after[k].residual, before[k], 1e-6) << "trial " << trial << " level " << k;
  }
}

namespace {
// Seven 1-row state-driven limits at the top (one level), EE 3-D and posture
// below, swapped by a timed reorder at `swapAt` for 1 s. Each limit's β
// follows a synthetic signal through a buffer, with its own phase, from
// `signalsFrom` on; from 1.3 s to 1.7 s every signal moves smoothly out of its
// buffer. Returns the largest per-tick change of x.
struct SevenResult {
  double worst = 0.0;
  bool swapped = false;
};
SevenResult sevenLimitsAndASwap(double dt, double swapAt, double signalsFrom, double until = 2.0) {
  const int n = 7;
  std::mt19937 rng(31);
  TransitionStack s(n, factory());
  std::vector<int> limits;
  for (int j = 0; j < 7; ++j) {
    limits.push_back(s.addTask("limit" + std::to_string(j), 1));
    Level& L = s.taskRows(limits.back());
    L.A.setZero();
    L.A(0, j) = 1.0;
    L.lower << -0.1;
    L.upper << 0.1;
  }
  const int ee = s.addTask("ee", 3), post = s.addTask("posture", n);
  randomTask(rng, s.taskRows(ee), 0);
  randomTask(rng, s.taskRows(post), 0);
  s.setOrder({{ee}, {post}});
  for (int j = 0; j < 7; ++j) s.insertStateDriven(limits[j], 0, j == 0);  // one level, all seven
  SevenResult res;
  Eigen::VectorXd prev;
  for (double t = 0.0; t <= until + 1e-12; t += dt) {
    const double on = shape(Profile::Quintic, (t - signalsFrom) / 0.1);
    const double off = shape(Profile::Quintic, (t - 1.3) / 0.4);
    for (int j = 0; j < 7; ++j) {
      const BufferActivation buf{0.3, 0.9, Profile::Cubic};
      const double sig = on * (1.0 - off) * std::sin(2.0 * t + j) - (1.0 - on * (1.0 - off));
      s.setBeta(limits[j], buf.at(sig));
    }
    if (std::abs(t - swapAt) < dt / 2) s.reorder({s.order()[0], {post}, {ee}}, t, 1.0);
    EXPECT_EQ(s.solve(t), SolveStatus::Optimal) << "t = " << t;
    if (prev.size()) res.worst = std::max(res.worst, (s.x() - prev).norm());
    prev = s.x();
  }
  res.swapped = s.order().back() == std::vector<int>{ee} && !s.busy();
  return res;
}
}  // namespace

TEST(Transitions, SevenStateDrivenInsertionsAndASwap) {
  // The limits wake up after the swap has started (an obstacle appearing
  // during a swap): every exit is exact and the command is continuous.
  const SevenResult coarse = sevenLimitsAndASwap(2e-3, 0.3, 0.4), fine = sevenLimitsAndASwap(1e-3, 0.3, 0.4);
  EXPECT_LT(fine.worst, 0.7 * coarse.worst);
  EXPECT_GT(fine.worst, 0.3 * coarse.worst);
  EXPECT_TRUE(fine.swapped);
}

TEST(Transitions, LimitsActiveBeforeASwapRebaseExactly) {
  // Limits already mid-buffer when the swap starts, in the chain before it:
  // at its end the swap rebases (their references move over 1 s to the new
  // order's view), limits that end behind it rebase too (0.25 s each), and
  // every one leaves exactly: the command continuous.
  const SevenResult coarse = sevenLimitsAndASwap(2e-3, 0.5, 0.0, 3.5), fine = sevenLimitsAndASwap(1e-3, 0.5, 0.0, 3.5);
  EXPECT_TRUE(fine.swapped);
  EXPECT_TRUE(coarse.swapped);
  EXPECT_LT(fine.worst, 0.7 * coarse.worst);
  EXPECT_GT(fine.worst, 0.3 * coarse.worst);
  std::printf("[ concurrency ] limits before the swap: largest step %.4f (dt 2 ms) / %.4f (dt 1 ms)\n", coarse.worst,
              fine.worst);
}

// The paper's cases, counted in level QPs (the paper's unit: one QP per
// level of each hierarchy), without and with sharing of identical levels.
TEST(Transitions, SolveCounts) {
  struct Count {
    int hqp, levels;
  };
  auto count = [](bool share, int kind, ReorderRule rule = ReorderRule::RiseFromOld) {
    std::mt19937 rng(41);
    TransitionSettings settings{false, share};
    settings.reorderRule = rule;
    TransitionStack s(6, factory(), settings);
    std::vector<int> ids;
    for (int i = 0; i < 3; ++i) {
      ids.push_back(s.addTask("t" + std::to_string(i), 2));
      randomTask(rng, s.taskRows(ids.back()), 0);
    }
    switch (kind) {
      case 0:  // insert T2 below T1 in a one-task stack
        s.setOrder({{ids[0]}});
        s.insert(ids[1], 1, true, 0.0, 1.0);
        break;
      case 1:  // insert T2 above T1
        s.setOrder({{ids[0]}});
        s.insert(ids[1], 0, true, 0.0, 1.0);
        break;
      case 2:  // replace T1 by T3 in a one-task stack
        s.setOrder({{ids[0]}});
        s.replace(ids[0], ids[2], 0.0, 1.0);
        break;
      case 3:  // swap T1 and T2
        s.setOrder({{ids[0]}, {ids[1]}});
        s.reorder({{ids[1]}, {ids[0]}}, 0.0, 1.0);
        break;
      default:  // swap the lower two of three: the top level is shared
        s.setOrder({{ids[0]}, {ids[1]}, {ids[2]}});
        s.reorder({{ids[0]}, {ids[2]}, {ids[1]}}, 0.0, 1.0);
        break;
    }
    s.solve(0.5);
    return Count{s.hqpSolves(), s.levelSolves()};
  };
  const char* names[] = {"insert below", "insert above", "replace", "swap 2", "swap lower 2 of 3"};
  for (int kind = 0; kind < 5; ++kind) {
    const Count plain = count(false, kind), shared = count(true, kind);
    std::printf("[ counts ] %-18s hierarchies %d, level QPs %d without sharing, %d with\n", names[kind], plain.hqp,
                plain.levels, shared.levels);
    EXPECT_LE(shared.levels, plain.levels);
    if (kind == 0 || kind == 4) {  // kind 0: T1 solved once
      EXPECT_LT(shared.levels, plain.levels);
    }
  }
  EXPECT_EQ(count(false, 0).hqp, 2);
  EXPECT_EQ(count(false, 2).hqp, 3);
  EXPECT_EQ(count(false, 3).hqp, 2);  // the old order's problem and the main one
  EXPECT_EQ(count(false, 3).levels, 4);
  EXPECT_EQ(count(false, 3, ReorderRule::Paper).hqp, 3);
  EXPECT_EQ(count(false, 3, ReorderRule::Paper).levels, 6);  // the paper's six for a swap of two tasks
}

// An auxiliary problem whose references sit, in the main problem, below
// rows that fix x already is skipped: fewer solves, the same command.
TEST(Transitions, SkippingIdleReferencesGivesTheSameCommand) {
  SolverSettings damped;
  damped.native.damping = 0.05;
  const int n = 6;
  for (const auto& make : {factory(), solverFactory("native"), solverFactory("native", damped)}) {
    long solves[2] = {0, 0};
    for (int scenario = 0; scenario < 5; ++scenario) {
      std::vector<std::unique_ptr<TransitionStack>> stacks;
      for (bool skip : {false, true}) {
        std::mt19937 r2(300 + scenario);
        TransitionSettings settings;
        settings.skipIdleReferences = skip;
        auto s = std::make_unique<TransitionStack>(n, make, settings);
        // big: n equality rows (fixes x); a + d: n equality rows together.
        const int big = s->addTask("big", n), a = s->addTask("a", 2), b = s->addTask("b", 3),
                  c = s->addTask("c", 2), d = s->addTask("d", 4);
        for (int id : {big, a, b, c, d}) randomTask(r2, s->taskRows(id), id == b ? 1 : 0);
        switch (scenario) {
          case 0:  // the old order's rising tasks sit below big: its problem is idle
            s->setOrder({{big}, {a}, {b}});
            s->reorder({{a}, {b}, {big}}, 0.0, 1.0);
            break;
          case 1:  // a and d fix x together; b rises below them
            s->setOrder({{a}, {d}, {b}});
            s->reorder({{b}, {d}, {a}}, 0.0, 1.0);
            break;
          case 2:  // c inserted below big: the stack without it gives the same x
            s->setOrder({{big}, {a}});
            s->insert(c, 1, true, 0.0, 1.0);
            break;
          case 3:  // b removed at the top: its reference matters
            s->setOrder({{b}, {a}, {d}, {c}});
            s->remove(b, 0.0, 1.0);
            break;
          default:  // c rises below a and b (rank 2 of equalities): its reference matters
            s->setOrder({{a}, {b}, {c}});
            s->reorder({{c}, {b}, {a}}, 0.0, 1.0);
            break;
        }
        stacks.push_back(std::move(s));
      }
      for (double t : {0.0, 0.2, 0.5, 0.8, 1.0, 1.1}) {
        for (auto& s : stacks) ASSERT_NE(s->solve(t), SolveStatus::NumericalFailure);
        EXPECT_LT((stacks[0]->x() - stacks[1]->x()).norm(), 1e-7 * (1 + stacks[0]->x().norm()))
            << "scenario " << scenario << " t=" << t;
        solves[0] += stacks[0]->hqpSolves();
        solves[1] += stacks[1]->hqpSolves();
        EXPECT_EQ(stacks[1]->problems().size(), static_cast<std::size_t>(stacks[1]->hqpSolves()));
      }
    }
    std::printf("[ skip ] hierarchies solved: %ld without skipping, %ld with\n", solves[0], solves[1]);
    EXPECT_LT(solves[1], solves[0]);
  }
}

// Sharing changes the work, not the answer.
TEST(Transitions, SharingGivesTheSameCommand) {
  // The cascade (eiquadprog) and the native solver's damped mode reuse the
  // levels a problem shares with one solved before it in the tick.
  SolverSettings damped;
  damped.native.damping = 0.05;
  for (const auto& make : {factory(), solverFactory("native", damped)}) {
    long levelSolves[2] = {0, 0};
    for (int trial = 0; trial < 6; ++trial) {
      std::vector<std::unique_ptr<TransitionStack>> stacks;
      for (bool share : {false, true}) {
        std::mt19937 r2(100 + trial);
        auto s = std::make_unique<TransitionStack>(7, make, TransitionSettings{false, share});
        for (int i = 0; i < 5; ++i) {
          s->addTask("t" + std::to_string(i), 2 + i % 2);
          randomTask(r2, s->taskRows(i), i + trial);
        }
        s->setOrder({{0}, {1}, {2}, {3}});
        stacks.push_back(std::move(s));
      }
      for (auto& s : stacks) {
        s->insert(4, 2, true, 0.0, 1.0);
        s->reorder({{0}, {1}, {4}, {3}, {2}}, 0.0, 1.0);
      }
      for (double t : {0.0, 0.3, 0.7, 1.0}) {
        stacks[0]->solve(t);
        stacks[1]->solve(t);
        EXPECT_LT((stacks[0]->x() - stacks[1]->x()).norm(), 1e-7 * (1 + stacks[0]->x().norm())) << "t=" << t;
        levelSolves[0] += stacks[0]->levelSolves();
        levelSolves[1] += stacks[1]->levelSolves();
      }
    }
    EXPECT_LT(levelSolves[1], levelSolves[0]);  // the sharing saves level solves
  }
}

TEST(Transitions, ReversalContinuesFromTheCurrentBeta) {
  std::mt19937 rng(51);
  RandomStack r = makeStack(rng, 5, 2, false);
  r.stack->setOrder({{r.ids[0]}});
  r.stack->insert(r.ids[1], 0, true, 0.0, 1.0, Profile::Linear);
  r.stack->solve(0.6);
  const double b = r.stack->beta(r.ids[1]);
  EXPECT_NEAR(b, 0.6, 1e-12);
  r.stack->remove(r.ids[1], 0.6, 1.0, Profile::Linear);
  EXPECT_EQ(r.stack->phase(r.ids[1]), TaskPhase::Removing);
  r.stack->solve(0.6);
  EXPECT_NEAR(r.stack->beta(r.ids[1]), b, 1e-12);  // no jump
  r.stack->solve(1.1);
  EXPECT_NEAR(r.stack->beta(r.ids[1]), 0.3, 1e-12);
  r.stack->solve(1.6);
  EXPECT_EQ(r.stack->phase(r.ids[1]), TaskPhase::Absent);
  EXPECT_EQ(r.stack->order().size(), 1u);
}

// Bad rows at a tick: a clear exception naming the task and the field, and
// the stack exactly as it was (compared bitwise with a twin that never saw
// the bad tick), mid-transition.
TEST(Transitions, BadRowsAreRefusedAndChangeNothing) {
  struct Case {
    const char* what;
    const char* expect;
    std::function<void(Level&)> spoil;
  };
  const double nan = std::nan("");
  const std::vector<Case> cases = {
      {"NaN in A", "task 't1': A[0][1] is not finite", [&](Level& L) { L.A(0, 1) = nan; }},
      {"Inf in A", "task 't1': A[1][0] is not finite", [](Level& L) { L.A(1, 0) = kInf; }},
      {"NaN lower", "task 't1': bound of row 1 is NaN", [&](Level& L) { L.lower[1] = nan; }},
      {"NaN upper", "task 't1': bound of row 0 is NaN", [&](Level& L) { L.upper[0] = nan; }},
      {"lower > upper", "task 't1': lower[0] = 2 > upper[0] = 1", [](Level& L) { L.lower[0] = 2; L.upper[0] = 1; }},
      {"lower +inf", "task 't1': lower[1] is +inf", [](Level& L) { L.lower[1] = kInf; L.upper[1] = kInf; }},
      {"upper -inf", "task 't1': upper[0] is -inf", [](Level& L) { L.lower[0] = -kInf; L.upper[0] = -kInf; }},
      {"rows", "task 't1': A has 3 rows, expected 2", [](Level& L) { L.A.setOnes(3, L.A.cols()); }},
      {"columns", "task 't1': A has 4 columns, expected n = 5", [](Level& L) { L.A.setOnes(L.A.rows(), 4); }},
      {"bounds size", "task 't1': A has 2 rows but lower has 3", [](Level& L) { L.lower.setZero(3); }},
  };
  auto make = [] {
    std::mt19937 rng(62);
    auto s = std::make_unique<TransitionStack>(5, factory());
    for (int i = 0; i < 3; ++i) randomTask(rng, s->taskRows(s->addTask("t" + std::to_string(i), 2)), i);
    s->setHardRows(5, "box");
    s->hardRows().A.setIdentity();
    s->hardRows().lower.setConstant(-1.0);
    s->hardRows().upper.setConstant(1.0);
    s->setOrder({{0}, {1}, {2}});
    s->solve(0.0);
    s->reorder({{2}, {0}, {1}}, 0.0, 1.0);
    s->solve(0.2);
    return s;
  };
  for (const Case& c : cases) {
    auto a = make(), b = make();
    const Level good = a->taskRows(1);
    c.spoil(a->taskRows(1));
    try {
      a->solve(0.4);
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << c.what << ": " << e.what();
    }
    a->taskRows(1) = good;
    for (double t : {0.4, 0.6, 1.2}) {
      ASSERT_EQ(a->solve(t), b->solve(t)) << c.what;
      for (int i = 0; i < 5; ++i) EXPECT_EQ(a->x()[i], b->x()[i]) << c.what << " t = " << t;
      EXPECT_EQ(a->beta(2), b->beta(2));
    }
  }
  // The hard rows, the time, the row counts.
  auto a = make(), b = make();
  a->hardRows().lower[3] = std::nan("");
  EXPECT_THROW(a->solve(0.4), std::invalid_argument);
  a->hardRows().lower[3] = -1.0;
  a->hardRows().upper[2] = -2.0;
  try {
    a->solve(0.4);
    ADD_FAILURE() << "hard lower > upper accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("hard rows 'box': lower[2] = -1 > upper[2] = -2"), std::string::npos)
        << e.what();
  }
  a->hardRows().upper[2] = 1.0;
  EXPECT_THROW(a->solve(std::nan("")), std::invalid_argument);
  EXPECT_THROW(a->solve(kInf), std::invalid_argument);
  EXPECT_THROW(a->setHardRows(-1), std::invalid_argument);
  EXPECT_EQ(a->hardRows().rows(), 5);
  EXPECT_THROW(a->insert(0, 0, true, std::nan(""), 1.0), std::invalid_argument);
  EXPECT_THROW(a->addTask("neg", -1), std::invalid_argument);
  EXPECT_EQ(a->solve(0.4), b->solve(0.4));
  EXPECT_EQ(a->x(), b->x());
  // A removed task's rows are no longer read.
  a->solve(1.5);
  a->remove(1, 1.5, 0.0);
  a->solve(1.5);
  a->taskRows(1).A(0, 0) = std::nan("");
  EXPECT_EQ(a->solve(1.6), SolveStatus::Optimal);
  EXPECT_TRUE(a->x().allFinite());
}

TEST(Transitions, BadRequestsAreRefusedClearly) {
  std::mt19937 rng(61);
  RandomStack r = makeStack(rng, 4, 3, false);
  TransitionStack& s = *r.stack;
  EXPECT_THROW(s.addTask("t0", 2), std::invalid_argument);  // duplicate name
  EXPECT_THROW(s.setOrder({{r.ids[0]}, {r.ids[0]}}), std::invalid_argument);
  EXPECT_THROW(s.setOrder({{99}}), std::invalid_argument);
  s.setOrder({{r.ids[0]}, {r.ids[1]}});
  EXPECT_THROW(s.insert(r.ids[0], 0, true, 0, 1), std::logic_error);   // already in
  EXPECT_THROW(s.insert(r.ids[2], 5, true, 0, 1), std::invalid_argument);  // level out of range
  EXPECT_THROW(s.insert(r.ids[2], 0, true, 0, -1), std::invalid_argument);
  EXPECT_THROW(s.remove(r.ids[2], 0, 1), std::logic_error);  // not in the stack
  EXPECT_THROW(s.reorder({{r.ids[0]}}, 0, 1), std::invalid_argument);  // different tasks
  EXPECT_THROW(s.setBeta(r.ids[0], 0.5), std::logic_error);  // not state-driven
  EXPECT_THROW(s.replace(r.ids[0], r.ids[0], 0, 1), std::invalid_argument);  // itself
  s.reorder({{r.ids[1]}, {r.ids[0]}}, 0, 1);
  // Valid, but not now: queued, started in order once they can.
  s.remove(r.ids[1], 0, 1);            // rising: waits for the reorder's end
  s.insert(r.ids[2], 0, true, 0, 0.5);  // behind it
  EXPECT_EQ(s.queuedRequests(), 2);
  const auto waiting = s.progress(0.0);
  EXPECT_EQ(waiting[r.ids[1]].queued, 1);
  EXPECT_EQ(waiting[r.ids[2]].queued, 1);
  EXPECT_THROW(s.replace(r.ids[0], r.ids[0], 0, 1), std::invalid_argument);  // still refused at once
  double started = -1.0;
  for (double t = 0.0; t < 4.0 && started < 0; t += 1e-3) {
    s.solve(t);
    if (s.tookUpQueue()) started = t;
  }
  EXPECT_GE(started, 1.0);  // not before the reorder's end
  EXPECT_EQ(s.queuedRequests(), 0);
  EXPECT_EQ(s.phase(r.ids[1]), TaskPhase::Removing);
  EXPECT_EQ(s.phase(r.ids[2]), TaskPhase::Inserting);
  EXPECT_TRUE(s.droppedRequests().empty());
}

// A state-driven task cannot change rank in a reorder (its β is the
// caller's): refused at once, so no request waits for it forever.
TEST(Transitions, AReorderThatMovesAStateDrivenTaskIsRefused) {
  std::mt19937 rng(63);
  RandomStack r = makeStack(rng, 5, 3, false);
  TransitionStack& s = *r.stack;
  const int limit = r.ids[0], a = r.ids[1], b = r.ids[2];
  s.setOrder({{a}, {b}});
  s.insertStateDriven(limit, 0, true, 0.5);
  s.solve(0.0);
  EXPECT_THROW(s.reorder({{a}, {limit}, {b}}, 0.0, 1.0), std::invalid_argument);
  EXPECT_EQ(s.queuedRequests(), 0);
  s.reorder({{limit}, {b}, {a}}, 0.0, 1.0);  // it keeps its rank: fine
  EXPECT_TRUE(s.busy());
}

TEST(Transitions, ZeroDurationIsAnImmediateSwitch) {
  std::mt19937 rng(71);
  RandomStack r = makeStack(rng, 5, 2, false);
  r.stack->setOrder({{r.ids[0]}});
  r.stack->insert(r.ids[1], 0, true, 1.0, 0.0);
  r.stack->solve(1.0);
  const Eigen::VectorXd x1 = plainSolution(*r.stack, {{r.ids[1]}, {r.ids[0]}});
  EXPECT_LT((r.stack->x() - x1).norm(), tol(x1));
  EXPECT_EQ(r.stack->phase(r.ids[1]), TaskPhase::Settled);
}

TEST(Transitions, ProblemsCanBeDumpedAndReplayed) {
  std::mt19937 rng(81);
  RandomStack r = makeStack(rng, 6, 3, true);
  r.stack->setOrder({{r.ids[0]}, {r.ids[1]}});
  r.stack->insert(r.ids[2], 1, true, 0.0, 1.0);
  r.stack->solve(0.5);
  const auto problems = r.stack->problems();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_EQ(problems[0].name, "main");
  EXPECT_EQ(problems[1].name, "without:t2");
  const Hierarchy replay = io::parseProblem(io::writeProblem(*problems[0].hierarchy));
  HierarchySolution sol;
  makeSolver("proxqp")->solve(replay, sol);
  EXPECT_LT((sol.x - r.stack->x()).norm(), tol(sol.x));
}

namespace {
// A state-driven task idle at 0 through a reorder, then rising smoothly:
// its reference must come from the new order (the slots the reorder built
// for it at its request), or its start jumps to the old order's solution.
double idleThroughAReorder(double dt) {
  const int n = 6;
  std::mt19937 rng(17);
  TransitionStack s(n, factory());
  const int a = s.addTask("a", 4), b = s.addTask("b", 4), lim = s.addTask("limit", 1);  // a and b conflict
  randomTask(rng, s.taskRows(a), 0);
  randomTask(rng, s.taskRows(b), 0);
  Level& L = s.taskRows(lim);
  L.A.setZero();
  L.A(0, 0) = 1.0;
  L.lower << -0.05;
  L.upper << 0.05;
  s.setOrder({{a}, {b}});
  s.insertStateDriven(lim, 0, true);
  double worst = 0.0;
  Eigen::VectorXd prev;
  for (double t = 0.0; t <= 1.2 + 1e-12; t += dt) {
    if (std::abs(t - 0.1) < dt / 2) s.reorder({{lim}, {b}, {a}}, t, 0.3);
    s.setBeta(lim, shape(Profile::Cubic, (t - 0.6) / 0.4));
    EXPECT_EQ(s.solve(t), SolveStatus::Optimal);
    if (prev.size()) worst = std::max(worst, (s.x() - prev).norm());
    prev = s.x();
  }
  EXPECT_FALSE(s.busy());
  return worst;
}
}  // namespace

TEST(Transitions, AStateDrivenTaskIdleThroughAReorderStartsSmoothly) {
  const double coarse = idleThroughAReorder(2e-3), fine = idleThroughAReorder(1e-3);
  EXPECT_LT(fine, 0.7 * coarse);
  EXPECT_GT(fine, 0.3 * coarse);
}

TEST(Transitions, ARefusedRequestChangesNothing) {
  // Two identical stacks; one also receives requests that are refused while
  // a removal holds its end in front of an insertion that rebases behind it.
  // A refusal must not touch the running transitions: the commands agree.
  std::mt19937 rng(23);
  RandomStack one = makeStack(rng, 6, 5, false);  // the fifth task waits outside
  std::mt19937 rng2(23);
  RandomStack two = makeStack(rng2, 6, 5, false);
  for (RandomStack* r : {&one, &two}) r->stack->setOrder({{r->ids[0]}, {r->ids[1]}, {r->ids[2]}});
  int refused = 0;
  for (double t = 0.0; t <= 1.0 + 1e-12; t += 1e-3) {
    for (RandomStack* r : {&one, &two}) {
      if (std::abs(t - 0.0) < 5e-4) r->stack->remove(r->ids[0], t, 0.3);
      if (std::abs(t - 0.1) < 5e-4) r->stack->insert(r->ids[3], 1, true, t, 0.3);
    }
    if (std::abs(t - 0.5) < 5e-4) {
      // Queued behind the running removal, then no longer valid when their
      // turn comes (the reorder names the removed task; no level 99): dropped.
      const auto order = two.stack->order();
      std::vector<std::vector<int>> reversed(order.rbegin(), order.rend());
      two.stack->reorder(reversed, t, 0.3);
      two.stack->insert(two.ids[4], 99, true, t, 0.3);
      EXPECT_EQ(two.stack->queuedRequests(), 2);
      EXPECT_ANY_THROW(two.stack->replace(two.ids[1], two.ids[1], t, 0.3));  // never valid: at once
      refused += 1;
    }
    one.stack->solve(t);
    two.stack->solve(t);
    ASSERT_LT((one.stack->x() - two.stack->x()).norm(), 1e-12) << "t = " << t;
  }
  EXPECT_EQ(refused, 1);
  ASSERT_EQ(two.stack->droppedRequests().size(), 2u);
  EXPECT_NE(two.stack->droppedRequests()[0].find("reorder"), std::string::npos);
  EXPECT_NE(two.stack->droppedRequests()[1].find("level 99 out of range"), std::string::npos);
  EXPECT_EQ(two.stack->queuedRequests(), 0);
  EXPECT_FALSE(two.stack->busy());
}

TEST(Transitions, SetOrderDuringARebaseStartsClean) {
  // setOrder() drops every transition, a running rebase included.
  std::mt19937 rng(29);
  RandomStack r = makeStack(rng, 6, 4, false);
  r.stack->setOrder({{r.ids[0]}, {r.ids[1]}, {r.ids[2]}});
  r.stack->remove(r.ids[0], 0.0, 0.3);
  r.stack->insert(r.ids[3], 1, true, 0.1, 0.3);
  for (double t = 0.0; t < 0.5; t += 1e-3) r.stack->solve(t);  // the insertion rebases from 0.4 on
  EXPECT_TRUE(r.stack->busy());
  r.stack->setOrder({{r.ids[1]}, {r.ids[2]}});
  EXPECT_FALSE(r.stack->busy());
  EXPECT_EQ(r.stack->solve(0.5), SolveStatus::Optimal);
  EXPECT_LT((r.stack->x() - plainSolution(*r.stack, {{r.ids[1]}, {r.ids[2]}})).norm(), tol(r.stack->x()));
}

TEST(Transitions, TheCommandSolvesTheMainProblemWhenAReorderEnds) {
  // Found by the soak (a 2 N·m torque spike for one tick at t = 130.03 s): a
  // reorder leaving the chain hands its new-order problem to the main one, and
  // did so within the tick, so x() for that tick was the auxiliary problem's
  // answer (a removal running behind it seen at full strength), not the main
  // problem's. Every tick, x() must be the solution of mainProblem(), and
  // continuous.
  std::mt19937 rng(31);
  RandomStack r = makeStack(rng, 6, 3, false);
  const int a = r.ids[0], b = r.ids[1], c = r.ids[2];
  r.stack->setOrder({{a}, {b}, {c}});
  auto reference = makeSolver("eiquadprog");
  double worst = 0.0, worstStep = 0.0, stepAtEnd = 0.0;
  Eigen::VectorXd prev;
  int ends = 0;
  bool wasBusy = false;
  for (double t = 0.0; t <= 2.0 + 1e-12; t += 1e-3) {
    if (std::abs(t - 0.0) < 5e-4) r.stack->reorder({{b}, {a}, {c}}, t, 0.3);
    if (std::abs(t - 0.1) < 5e-4) r.stack->remove(c, t, 0.4);  // behind the reorder in the chain
    const bool busy = r.stack->busy();
    ASSERT_EQ(r.stack->solve(t), SolveStatus::Optimal);
    const double step = prev.size() ? (r.stack->x() - prev).norm() : 0.0;
    prev = r.stack->x();
    worstStep = std::max(worstStep, step);
    if (busy && !r.stack->busy()) {  // the reorder leaves last, alone, in the tick the removal leaves
      ++ends;
      stepAtEnd = step;
    }
    HierarchySolution ref;
    reference->solve(r.stack->mainProblem(), ref);
    worst = std::max(worst, (r.stack->x() - ref.x).norm() / (1.0 + ref.x.norm()));
    wasBusy = wasBusy || r.stack->busy();
  }
  EXPECT_TRUE(wasBusy);
  EXPECT_EQ(ends, 1);
  EXPECT_FALSE(r.stack->busy());
  EXPECT_LT(worst, 1e-6);
  // The rows are constant: x moves only by the blends, ~3.5e-4 per tick here
  // (the handover gave 9.4e-2 in the tick the reorder left, and back); the
  // last tick moves by what the end of the removal's cubic profile leaves
  // (~2e-6 here).
  EXPECT_LT(worstStep, 2e-3);
  EXPECT_LT(stepAtEnd, 1e-5);
}
