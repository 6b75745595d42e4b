// The transition stack's requests and their bookkeeping on random stacks:
// solve counts, idle references skipped and levels shared (the same
// command), reversal, bad rows and bad requests refused with nothing
// changed, problem dumps, and the ends of reorders with state-driven tasks.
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
    s.tick(0.5);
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
// rows that fix x already is skipped: fewer solves, the same command. Where
// the solver holds weak directions softly (the damped mode's default), rows
// of rank n do not fix x and nothing is skipped.
TEST(Transitions, SkippingIdleReferencesGivesTheSameCommand) {
  SolverSettings damped, dampedExact;
  damped.native.damping = dampedExact.native.damping = 0.05;
  dampedExact.native.softHold = 0.0;
  const int n = 6;
  for (const auto& make :
       {factory(), solverFactory("native"), solverFactory("native", dampedExact), solverFactory("native", damped)}) {
    const bool skips = make()->capabilities().fullRankFixes;
    long solves[2] = {0, 0};
    for (int scenario = 0; scenario < 5; ++scenario) {
      std::vector<std::unique_ptr<TransitionStack>> stacks;
      for (bool skip : {false, true}) {
        std::mt19937 r2(300 + scenario);
        TransitionSettings settings;
        settings.skipIdleReferences = skip;
        auto s = std::make_unique<TransitionStack>(n, make, settings);
        // big: n equality rows (fixes x); a + d: n equality rows together.
        const int big = s->addTask("big", n), a = s->addTask("a", 2), b = s->addTask("b", 3), c = s->addTask("c", 2),
                  d = s->addTask("d", 4);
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
        for (auto& s : stacks) ASSERT_NE(s->tick(t), SolveStatus::NumericalFailure);
        EXPECT_LT((stacks[0]->x() - stacks[1]->x()).norm(), 1e-7 * (1 + stacks[0]->x().norm()))
            << "scenario " << scenario << " t=" << t;
        solves[0] += stacks[0]->hqpSolves();
        solves[1] += stacks[1]->hqpSolves();
        EXPECT_EQ(stacks[1]->problems().size(), static_cast<std::size_t>(stacks[1]->hqpSolves()));
      }
    }
    std::printf("[ skip ] hierarchies solved: %ld without skipping, %ld with\n", solves[0], solves[1]);
    if (skips)
      EXPECT_LT(solves[1], solves[0]);
    else
      EXPECT_EQ(solves[1], solves[0]);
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
        stacks[0]->tick(t);
        stacks[1]->tick(t);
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
  r.stack->tick(0.6);
  const double b = r.stack->beta(r.ids[1]);
  EXPECT_NEAR(b, 0.6, 1e-12);
  r.stack->remove(r.ids[1], 0.6, 1.0, Profile::Linear);
  EXPECT_EQ(r.stack->phase(r.ids[1]), TaskPhase::Removing);
  r.stack->tick(0.6);
  EXPECT_NEAR(r.stack->beta(r.ids[1]), b, 1e-12);  // no jump
  r.stack->tick(1.1);
  EXPECT_NEAR(r.stack->beta(r.ids[1]), 0.3, 1e-12);
  r.stack->tick(1.6);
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
      {"lower > upper", "task 't1': lower[0] = 2 > upper[0] = 1",
       [](Level& L) {
         L.lower[0] = 2;
         L.upper[0] = 1;
       }},
      {"lower +inf", "task 't1': lower[1] is +inf",
       [](Level& L) {
         L.lower[1] = kInf;
         L.upper[1] = kInf;
       }},
      {"upper -inf", "task 't1': upper[0] is -inf",
       [](Level& L) {
         L.lower[0] = -kInf;
         L.upper[0] = -kInf;
       }},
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
    s->tick(0.0);
    s->reorder({{2}, {0}, {1}}, 0.0, 1.0);
    s->tick(0.2);
    return s;
  };
  for (const Case& c : cases) {
    auto a = make(), b = make();
    const Level good = a->taskRows(1);
    c.spoil(a->taskRows(1));
    try {
      a->tick(0.4);
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << c.what << ": " << e.what();
    }
    a->taskRows(1) = good;
    for (double t : {0.4, 0.6, 1.2}) {
      ASSERT_EQ(a->tick(t), b->tick(t)) << c.what;
      for (int i = 0; i < 5; ++i) EXPECT_EQ(a->x()[i], b->x()[i]) << c.what << " t = " << t;
      EXPECT_EQ(a->beta(2), b->beta(2));
    }
  }
  // The hard rows, the time, the row counts.
  auto a = make(), b = make();
  a->hardRows().lower[3] = std::nan("");
  EXPECT_THROW(a->tick(0.4), std::invalid_argument);
  a->hardRows().lower[3] = -1.0;
  a->hardRows().upper[2] = -2.0;
  try {
    a->tick(0.4);
    ADD_FAILURE() << "hard lower > upper accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("hard rows 'box': lower[2] = -1 > upper[2] = -2"), std::string::npos)
        << e.what();
  }
  a->hardRows().upper[2] = 1.0;
  EXPECT_THROW(a->tick(std::nan("")), std::invalid_argument);
  EXPECT_THROW(a->tick(kInf), std::invalid_argument);
  EXPECT_THROW(a->setHardRows(-1), std::invalid_argument);
  EXPECT_EQ(a->hardRows().rows(), 5);
  EXPECT_THROW(a->insert(0, 0, true, std::nan(""), 1.0), std::invalid_argument);
  EXPECT_THROW(a->addTask("neg", -1), std::invalid_argument);
  EXPECT_EQ(a->tick(0.4), b->tick(0.4));
  EXPECT_EQ(a->x(), b->x());
  // A removed task's rows are no longer read.
  a->tick(1.5);
  a->remove(1, 1.5, 0.0);
  a->tick(1.5);
  a->taskRows(1).A(0, 0) = std::nan("");
  EXPECT_EQ(a->tick(1.6), SolveStatus::Optimal);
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
  EXPECT_THROW(s.insert(r.ids[0], 0, true, 0, 1), std::logic_error);       // already in
  EXPECT_THROW(s.insert(r.ids[2], 5, true, 0, 1), std::invalid_argument);  // level out of range
  EXPECT_THROW(s.insert(r.ids[2], 0, true, 0, -1), std::invalid_argument);
  EXPECT_THROW(s.remove(r.ids[2], 0, 1), std::logic_error);                  // not in the stack
  EXPECT_THROW(s.reorder({{r.ids[0]}}, 0, 1), std::invalid_argument);        // different tasks
  EXPECT_THROW(s.setBeta(r.ids[0], 0.5), std::logic_error);                  // not state-driven
  EXPECT_THROW(s.replace(r.ids[0], r.ids[0], 0, 1), std::invalid_argument);  // itself
  s.reorder({{r.ids[1]}, {r.ids[0]}}, 0, 1);
  // Valid, but not now: queued, started in order once they can.
  s.remove(r.ids[1], 0, 1);             // rising: waits for the reorder's end
  s.insert(r.ids[2], 0, true, 0, 0.5);  // behind it
  EXPECT_EQ(s.queuedRequests(), 2);
  const auto waiting = s.progress(0.0);
  EXPECT_EQ(waiting[r.ids[1]].queued, 1);
  EXPECT_EQ(waiting[r.ids[2]].queued, 1);
  EXPECT_THROW(s.replace(r.ids[0], r.ids[0], 0, 1), std::invalid_argument);  // still refused at once
  double started = -1.0;
  for (double t = 0.0; t < 4.0 && started < 0; t += 1e-3) {
    s.tick(t);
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
  s.tick(0.0);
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
  r.stack->tick(1.0);
  const Eigen::VectorXd x1 = plainSolution(*r.stack, {{r.ids[1]}, {r.ids[0]}});
  EXPECT_LT((r.stack->x() - x1).norm(), tol(x1));
  EXPECT_EQ(r.stack->phase(r.ids[1]), TaskPhase::Settled);
}

TEST(Transitions, ProblemsCanBeDumpedAndReplayed) {
  std::mt19937 rng(81);
  RandomStack r = makeStack(rng, 6, 3, true);
  r.stack->setOrder({{r.ids[0]}, {r.ids[1]}});
  r.stack->insert(r.ids[2], 1, true, 0.0, 1.0);
  r.stack->tick(0.5);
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
    EXPECT_EQ(s.tick(t), SolveStatus::Optimal);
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
    one.stack->tick(t);
    two.stack->tick(t);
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
  for (double t = 0.0; t < 0.5; t += 1e-3) r.stack->tick(t);  // the insertion rebases from 0.4 on
  EXPECT_TRUE(r.stack->busy());
  r.stack->setOrder({{r.ids[1]}, {r.ids[2]}});
  EXPECT_FALSE(r.stack->busy());
  EXPECT_EQ(r.stack->tick(0.5), SolveStatus::Optimal);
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
    ASSERT_EQ(r.stack->tick(t), SolveStatus::Optimal);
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
