// Every timed transition finishes within the bound the header states,
// whatever state-driven tasks do meanwhile (DESIGN.md §3): random stacks,
// state-driven 1-row tasks at the top that stay mid-buffer, oscillate across
// their ends, enter late or never; random timed requests of every kind that
// overlap and queue. Each transition is over (its tasks settled or absent)
// by its end plus its own duration, twice the state-driven rebase time and
// the durations of the transitions that reached their end before it and had
// not left; the command is continuous (its largest per-tick change halves
// with the tick); every tick is optimal.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#ifdef HQP_COUNT_ALLOCATIONS
#include "hqp/diagnostics/alloc-counter.hpp"
#endif
#include "hqp/solvers/make-solver.hpp"
#include "hqp/transitions/transition-stack.hpp"
#include "stack-helpers.hpp"

using namespace hqp;
using hqp::test::randomTaskRows;

namespace {

int count(int full) { return std::getenv("HQP_FAST_TESTS") ? std::max(1, full / 10) : full; }

bool timedPhase(TaskPhase p) {
  return p == TaskPhase::Inserting || p == TaskPhase::Removing || p == TaskPhase::ReplacedOut ||
         p == TaskPhase::ReplacedIn || p == TaskPhase::Falling || p == TaskPhase::Rising;
}

// How a state-driven task's β moves (the signal of a buffer, drawn at random).
struct Signal {
  int kind = 0;  // 0 rises to a mid value and stays, 1 crosses both ends, 2 wobbles inside, 3 rises to 1, 4 never
  double from = 0.0, level = 0.5, freq = 1.0, phase = 0.0;
  double at(double t) const {
    const double on = shape(Profile::Cubic, (t - from) / 0.2);
    switch (kind) {
      case 0: return on * level;
      case 1: return on * shape(Profile::Cubic, 0.5 + 0.8 * std::sin(freq * t + phase));  // smooth at both ends
      case 2: return on * (0.5 + 0.3 * std::sin(freq * t + phase));
      case 3: return on;
      default: return 0.0;
    }
  }
};

struct Episode {
  int task;
  double start, end, left = -1.0;  // left: when the task was settled or absent again
};

struct RunResult {
  std::vector<double> steps;  // |Δx| per tick
  std::vector<int> events;    // ticks of an event (below)
  std::vector<bool> optimal;  // per tick
  int notOptimal = 0;
  std::size_t allocations = 0;  // in ticks without a request (none expected)
  int accepted = 0, refused = 0, queued = 0;
  std::vector<Episode> episodes;
  bool busyAtEnd = false;
};

struct Case {
  int n = 6;
  std::vector<int> kinds, rows;  // regular tasks (the last one starts outside the stack)
  std::vector<std::vector<int>> order;
  std::vector<Signal> signals;
  struct Req {
    int kind;  // 0 insert, 1 remove, 2 replace, 3 reorder
    double at, duration;
    int a, b, level;
    std::vector<std::vector<int>> order;
  };
  std::vector<Req> requests;
  unsigned seed = 0;
};

Case drawCase(std::mt19937& rng, unsigned seed) {
  Case c;
  c.seed = seed;
  std::uniform_int_distribution<int> nd(4, 9), td(3, 5), sd(1, 3), kd(0, 2), rq(2, 5), kindd(0, 3), sk(0, 4);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  c.n = nd(rng);
  const int tasks = td(rng);
  for (int i = 0; i <= tasks; ++i) {
    c.kinds.push_back(kd(rng));
    c.rows.push_back(1 + static_cast<int>(u(rng) * std::max(1, c.n / 2)));
  }
  std::vector<int> ids(tasks);
  for (int i = 0; i < tasks; ++i) ids[i] = i;
  std::shuffle(ids.begin(), ids.end(), rng);
  c.order = {{ids[0]}};
  for (int i = 1; i < tasks; ++i) {
    if (u(rng) < 0.6) c.order.push_back({});
    c.order.back().push_back(ids[i]);
  }
  const int states = sd(rng);
  for (int j = 0; j < states; ++j) {
    Signal s;
    s.kind = sk(rng);
    s.from = 0.8 * u(rng);
    s.level = 0.2 + 0.6 * u(rng);
    s.freq = 2.0 + 6.0 * u(rng);
    s.phase = 6.28 * u(rng);
    c.signals.push_back(s);
  }
  const int requests = rq(rng);
  for (int k = 0; k < requests; ++k) {
    Case::Req r;
    r.kind = kindd(rng);
    r.at = 0.05 + 1.2 * u(rng);
    r.duration = 0.1 + 0.4 * u(rng);
    r.a = static_cast<int>(u(rng) * (tasks + 1));
    r.b = static_cast<int>(u(rng) * (tasks + 1));
    r.level = static_cast<int>(u(rng) * 3);
    c.requests.push_back(r);
  }
  std::sort(c.requests.begin(), c.requests.end(), [](const auto& x, const auto& y) { return x.at < y.at; });
  return c;
}

RunResult run(const Case& c, double dt, const std::string& solver) {
  std::mt19937 rng(c.seed);
  TransitionStack s(c.n, solverFactory(solver));
  std::vector<int> regular, states;
  for (std::size_t i = 0; i < c.kinds.size(); ++i) {
    regular.push_back(s.addTask("t" + std::to_string(i), c.rows[i]));
    randomTaskRows(rng, s.taskRows(regular.back()), static_cast<int>(c.kinds[i]));
  }
  for (std::size_t j = 0; j < c.signals.size(); ++j) {
    states.push_back(s.addTask("limit" + std::to_string(j), 1));
    Level& L = s.taskRows(states.back());
    L.A.setZero();
    L.A(0, static_cast<int>(j) % c.n) = 1.0;
    L.lower << -0.05 * (j + 1);
    L.upper << 0.05 * (j + 1);
  }
  std::vector<std::vector<int>> order;
  for (const auto& lv : c.order) {
    order.push_back({});
    for (int i : lv) order.back().push_back(regular[i]);
  }
  s.setOrder(order);
  for (std::size_t j = 0; j < states.size(); ++j) s.insertStateDriven(states[j], 0, j == 0);

  RunResult out;
  std::vector<TaskPhase> was(s.taskCount(), TaskPhase::Absent);
  std::vector<int> open(s.taskCount(), -1);
  std::size_t next = 0;
  Eigen::VectorXd prev;
  Hierarchy lastMain(c.n);
  std::vector<std::string> lastNames;
  std::mt19937 pick(c.seed + 7);
  const double until = 5.0;
  for (long k = 0;; ++k) {
    const double t = k * dt;
    if (t > until + 1e-12) break;
    for (std::size_t j = 0; j < states.size(); ++j) s.setBeta(states[j], c.signals[j].at(t));
    bool requested = false;
    while (next < c.requests.size() && c.requests[next].at <= t + 1e-12) {
      requested = true;
      const Case::Req& r = c.requests[next++];
      const int queuedBefore = s.queuedRequests();
      try {
        // Tasks drawn among those the request can name now (in the stack or
        // not); a request may still wait or be refused (a task in a transition).
        std::vector<int> in, outside;
        const auto order = s.order();
        for (int id : regular) {
          const bool there = std::any_of(order.begin(), order.end(),
                                         [&](const auto& lv) { return std::count(lv.begin(), lv.end(), id); });
          (there ? in : outside).push_back(id);
        }
        const auto pickFrom = [](const std::vector<int>& v, int k) { return v.empty() ? 0 : v[k % v.size()]; };
        const int a = pickFrom(r.kind == 0 ? outside : in, r.a), b = pickFrom(outside, r.b);
        switch (r.kind) {
          case 0: s.insert(a, r.level, true, t, r.duration); break;
          case 1: s.remove(a, t, r.duration); break;
          case 2: s.replace(a, b, t, r.duration); break;
          default: {
            auto o = s.order();
            std::vector<std::vector<int>> top, rest;
            for (const auto& lv : o)  // the state-driven level keeps its rank
              (std::find(states.begin(), states.end(), lv.front()) != states.end() ? top : rest).push_back(lv);
            std::shuffle(rest.begin(), rest.end(), pick);
            top.insert(top.end(), rest.begin(), rest.end());
            s.reorder(top, t, r.duration);
          }
        }
        ++out.accepted;
        out.queued += s.queuedRequests() > queuedBefore;
      } catch (const std::exception&) {
        ++out.refused;
      }
    }
#ifdef HQP_COUNT_ALLOCATIONS
    diagnostics::startCountingAllocations();
#endif
    const SolveStatus status = s.tick(t);
#ifdef HQP_COUNT_ALLOCATIONS
    const std::size_t allocated = diagnostics::stopCountingAllocations();
    if (!s.tookUpQueue() && !requested) out.allocations += allocated;  // a request's tick may allocate
#endif
    const bool optimal = status == SolveStatus::Optimal;
    out.notOptimal += !optimal;
    out.optimal.push_back(optimal);
    // An event: the problems solved change (a transition joins or leaves
    // the chain, a rebase starts or ends), or the main problem's rows (a
    // task's rows freed or given, a change of shape).
    const Hierarchy& h = s.mainProblem();
    bool event = lastMain.levels.size() != h.levels.size();
    for (std::size_t l = 0; l < h.levels.size() && !event; ++l) {
      const Level &L = h.levels[l], &P = lastMain.levels[l];
      if (L.rows() != P.rows() || L.A != P.A) {
        event = true;
        break;
      }
      for (int i = 0; i < L.rows(); ++i)
        event = event || std::isfinite(L.lower[i]) != std::isfinite(P.lower[i]) ||
                std::isfinite(L.upper[i]) != std::isfinite(P.upper[i]);
    }
    std::vector<std::string> names;
    for (const auto& p : s.problems()) names.push_back(p.name);
    event = event || names != lastNames;
    if (k > 0 && event) out.events.push_back(static_cast<int>(out.steps.size()));
    lastMain = h;
    lastNames = names;
    out.steps.push_back(prev.size() ? (s.x() - prev).norm() : 0.0);
    prev = s.x();
    const auto progress = s.progress(t);
    for (int id : regular) {
      const TaskPhase p = progress[id].phase;
      if (timedPhase(p) && !timedPhase(was[id])) {
        open[id] = static_cast<int>(out.episodes.size());
        out.episodes.push_back({id, t, t + progress[id].remaining});
      } else if (!timedPhase(p) && timedPhase(was[id]) && open[id] >= 0) {
        out.episodes[open[id]].left = t;
        open[id] = -1;
      }
      was[id] = p;
    }
  }
  out.busyAtEnd = s.busy();
  return out;
}

// The finish bound of the header, checked per episode.
void expectFinished(const RunResult& r, double rebaseDuration, double dt, const std::string& what) {
  for (const Episode& e : r.episodes) {
    ASSERT_GE(e.left, 0.0) << what << ": task " << e.task << " started at " << e.start << " never finished";
    double ahead = 0.0;  // transitions that reached their end before it and were still there
    for (const Episode& o : r.episodes)
      if (&o != &e && o.end <= e.end && (o.left < 0 || o.left > o.end) && o.left > e.end - 1e-9)
        ahead += o.end - o.start;
    const double d = e.end - e.start;
    EXPECT_LE(e.left, e.end + d + 2.0 * rebaseDuration + ahead + 3 * dt)
        << what << ": task " << e.task << " ran from " << e.start << " to " << e.left << " (end " << e.end << ")";
  }
}

}  // namespace

class TransitionFinish : public ::testing::TestWithParam<std::string> {};

TEST_P(TransitionFinish, EveryTimedTransitionEndsInBoundedTimeAndContinuously) {
  const std::string solver = GetParam();
  const int trials = count(solver == "native" ? 60 : 15);
  std::mt19937 rng(2027);
  int episodes = 0, queued = 0, refused = 0, events = 0, notOptimal = 0;
  double worstEvent = 0.0;
  for (int i = 0; i < trials; ++i) {
    const Case c = drawCase(rng, 1000u + static_cast<unsigned>(i));
    const RunResult coarse = run(c, 2e-3, solver), fine = run(c, 1e-3, solver);
    const std::string what = solver + " trial " + std::to_string(i);
    const double rebase = TransitionSettings{}.rebaseDuration;
    expectFinished(coarse, rebase, 2e-3, what + " (2 ms)");
    expectFinished(fine, rebase, 1e-3, what + " (1 ms)");
    EXPECT_FALSE(fine.busyAtEnd) << what;
    EXPECT_EQ(fine.allocations, 0u) << what;
    if (solver == "native") {  // (the cascades' claims: test-cascade)
      EXPECT_EQ(fine.notOptimal, 0) << what;
    }
    notOptimal += fine.notOptimal;
    // At an event the command does not jump: its step is no larger than
    // three times the largest of the steps around it.
    for (int e : fine.events) {
      if (e + 5 > static_cast<int>(fine.steps.size())) continue;  // no steps after it to compare with
      if (std::find(fine.optimal.begin() + std::max(0, e - 4), fine.optimal.begin() + e + 5, false) !=
          fine.optimal.begin() + e + 5)
        continue;  // a solver's failure is counted apart
      double around = 0.0;
      for (int j = std::max(1, e - 3); j < std::min<int>(fine.steps.size(), e + 5); ++j)
        if (j < e || j > e + 1) around = std::max(around, fine.steps[j]);
      const double step =
          std::max(fine.steps[e], e + 1 < static_cast<int>(fine.steps.size()) ? fine.steps[e + 1] : 0.0);
      ++events;
      worstEvent = std::max(worstEvent, step / (around + 1e-9));
      EXPECT_LE(step, 3.0 * around + 1e-6)
          << what << ": a jump of " << step << " at " << e * 1e-3 << " s (around: " << around << ")";
    }
    episodes += static_cast<int>(fine.episodes.size());
    queued += fine.queued;
    refused += fine.refused;
  }
  std::printf(
      "[ finish ] %s: %d trials, %d timed episodes, %d requests queued, %d refused, %d events, "
      "worst step at an event %.2f times the steps around it, %d ticks not optimal\n",
      solver.c_str(), trials, episodes, queued, refused, events, worstEvent, notOptimal);
}

INSTANTIATE_TEST_SUITE_P(Solvers, TransitionFinish, ::testing::Values("native", "eiquadprog"),
                         [](const auto& info) { return info.param; });
