// Continuous transitions on random stacks: exact endpoints for every kind of
// request, continuity that scales with the tick, strict priority inside the
// transition problem, state-driven tasks through a swap. (Solve counts,
// sharing, reversal, errors, dumps: test-transition-requests.cpp.)
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <numeric>

#include "hqp/io/problem-file.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/transitions/transition-stack.hpp"
#include "reference.hpp"
#include "stack-helpers.hpp"
#include "transition-fixtures.hpp"

using namespace hqp;
using hqp::test::randomMatrix;
using hqp::test::randomVector;
using namespace hqp::test::transitions;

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
        if (join)
          next[level].push_back(T);
        else
          next.insert(next.begin() + level, std::vector<int>{T});
        r.stack->insert(T, level, !join, 0.0, 1.0);
        const Eigen::VectorXd x0 = plainSolution(*r.stack, old), x1 = plainSolution(*r.stack, next);
        r.stack->tick(0.0);
        EXPECT_LT((r.stack->x() - x0).norm(), tol(x0)) << "trial " << trial << " level " << level;
        r.stack->tick(0.5);
        r.stack->tick(1.0);
        EXPECT_LT((r.stack->x() - x1).norm(), tol(x1)) << "trial " << trial << " level " << level;
        EXPECT_EQ(r.stack->order(), next);
        EXPECT_EQ(r.stack->phase(T), TaskPhase::Settled);
        r.stack->tick(1.1);  // after the switch: the new stack itself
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
    r.stack->tick(0.0);
    Eigen::VectorXd x0 = plainSolution(*r.stack, old), x1 = plainSolution(*r.stack, without);
    EXPECT_LT((r.stack->x() - x0).norm(), tol(x0)) << "remove, trial " << trial;
    r.stack->tick(0.8);
    EXPECT_LT((r.stack->x() - x1).norm(), tol(x1)) << "remove, trial " << trial;
    EXPECT_EQ(r.stack->order(), without);
    // Replace level k by the spare task.
    r.stack->setOrder(old);
    auto replaced = old;
    replaced[k] = {r.ids[L]};
    r.stack->replace(r.ids[k], r.ids[L], 1.0, 0.5);
    r.stack->tick(1.0);
    x1 = plainSolution(*r.stack, replaced);
    EXPECT_LT((r.stack->x() - x0).norm(), tol(x0)) << "replace, trial " << trial;
    r.stack->tick(1.25);
    r.stack->tick(1.5);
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
    view.stack->tick(0.0);
    EXPECT_LT((view.stack->x() - x0).norm(), tol(x0));
    view.stack->tick(1.0);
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
    r.stack->tick(0.0);
    EXPECT_LT((r.stack->x() - x0).norm(), tol(x0)) << "trial " << trial;
    r.stack->tick(0.5);
    r.stack->tick(1.0);
    EXPECT_LT((r.stack->x() - x1).norm(), tol(x1)) << "trial " << trial;
    EXPECT_EQ(r.stack->order(), next);
    r.stack->tick(1.001);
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
    s.tick(0.0);
    EXPECT_LT((s.x() - x0).norm(), tol(x0)) << toString(rule);
    s.tick(2.5);
    EXPECT_EQ(s.hqpSolves(), paper ? 3 : 2);
    s.tick(5.0);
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
      if (kinds[i] == 0)
        L.lower = L.upper = c;
      else if (kinds[i] == 1) {
        L.lower = c.array() - 0.2;
        L.upper = c.array() + 0.2;
      } else {
        L.lower = c;
        L.upper.setConstant(kInf);
      }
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
    EXPECT_EQ(s.tick(t), SolveStatus::Optimal);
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
    r.stack->tick(0.4);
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
    r.stack->tick(0.4);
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
    EXPECT_EQ(s.tick(t), SolveStatus::Optimal) << "t = " << t;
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

// Bottom rows: the last level of every problem, after the tasks, through a
// reorder; a bad bottom row is refused by name.
TEST(Transitions, BottomRowsCloseEveryProblem) {
  std::mt19937 rng(9);
  TransitionStack s(6, factory());
  for (int i = 0; i < 3; ++i) randomTask(rng, s.taskRows(s.addTask("t" + std::to_string(i), 2)), i);
  s.setOrder({{0}, {1}, {2}});
  s.setBottomRows(6, "rest");
  Level& bottom = s.bottomRows();
  bottom.A.setIdentity();
  bottom.lower.setZero();
  bottom.upper.setZero();
  s.reorder({{2}, {1}, {0}}, 0.0, 1.0);
  for (double t : {0.0, 0.5, 1.0, 2.0, 3.0}) {
    ASSERT_EQ(s.tick(t), SolveStatus::Optimal) << "t=" << t;
    for (const auto& p : s.problems()) EXPECT_EQ(p.hierarchy->levels.back().name, "rest") << p.name << " t=" << t;
  }
  // With a full-rank task set first, the bottom level changes nothing: the
  // command is the plain hierarchy's.
  const Eigen::VectorXd withBottom = s.x();
  TransitionStack plain(6, factory());
  for (int i = 0; i < 3; ++i) {
    plain.addTask("t" + std::to_string(i), 2);
    plain.taskRows(i) = s.taskRows(i);
  }
  plain.setOrder({{2}, {1}, {0}});
  plain.tick(3.0);
  EXPECT_LT((withBottom - plain.x()).norm(), 1e-6 * (1.0 + plain.x().norm()));
  bottom.lower[0] = std::nan("");
  try {
    s.tick(3.1);
    FAIL() << "a NaN bottom bound was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bottom rows 'rest'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(s.setBottomRows(-1), std::invalid_argument);
}
