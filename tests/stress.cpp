// `make stress`: many random problems of every degenerate kind per solver
// (zero, duplicate and scaled rows, rank-deficient and conflicting levels,
// infeasible hard levels, infinite bounds, n from 1 to 100, scales 1e-6 to
// 1e6). Checks: finite x, an honest status (a hard level reported feasible
// holds), and records the worst solve time. Not part of `make test`.
//
// With --reference NAME (repeatable), every problem the solver calls optimal
// is solved by those solvers too, and the run counts the problems where
// every reference is optimal as well and the solver is lexicographically
// worse than each of them beyond 1e-4 of some level's scale (lexCompare,
// tests/lex-compare.hpp): a count, not a failure (see docs/solvers.md on scales).
//
// The solves run in a child process the parent watches: a solve that takes
// longer than --timeout seconds is a hang; the child is killed, the problem
// counted (and named, for HQP_STRESS_DUMP), and a new child goes on after it.
// A hang or a crash fails the run like a dishonest status does.
//
//   hqp-stress [--problems N] [--solver NAME]... [--seed S] [--timeout SECONDS] [--damping LAMBDA]
//              [--reference NAME]...
//
// --damping gives every solver that damping (the native solver's damped mode,
// the damped cascades).
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "hqp/io/problem-file.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "lex-compare.hpp"
#include "random-problems.hpp"

using namespace hqp;

namespace {

struct Record {  // one solved problem, child -> parent
  long problem;
  int status;
  int n;
  int nonFinite;
  int dishonest;
  int worse;  // optimal, yet worse than every reference (--reference)
  double us;
};

test::RandomProblemSettings settingsFor(long p) {
  test::RandomProblemSettings s;
  s.maxLogScale = 6.0;
  s.infeasibleHard = 0.05;
  s.maxN = p % 1000 == 999 ? 100 : 12;  // every thousandth problem is large
  return s;
}

// The child: problems [start, problems) of the seed's sequence, one record each.
[[noreturn]] void solveRange(const std::string& name, const SolverSettings& settings,
                             const std::vector<std::string>& references, unsigned seed, long start, long problems,
                             int fd) {
  auto solver = makeSolver(name, settings);
  std::vector<std::unique_ptr<HierarchicalSolver>> refs;
  for (const auto& r : references) refs.push_back(makeSolver(r, settings));
  HierarchySolution ref;
  std::mt19937 rng(seed);
  for (long p = 0; p < problems; ++p) {
    const Hierarchy h = test::randomProblem(rng, settingsFor(p));
    if (p < start) continue;  // the same sequence as the runs before
    if (std::getenv("HQP_STRESS_TRACE")) std::fprintf(stderr, "problem %ld n=%d\n", p, h.n);
    if (const char* dump = std::getenv("HQP_STRESS_DUMP"); dump && std::atol(dump) == p) {
      io::writeProblemFile(h, "stress-" + std::to_string(p) + ".json");  // for `hqp solve`
      std::fprintf(stderr, "wrote stress-%ld.json\n", p);
    }
    HierarchySolution sol;
    const auto t0 = std::chrono::steady_clock::now();
    const SolveStatus st = solver->solve(h, sol);
    Record r{p,
             static_cast<int>(st),
             h.n,
             0,
             0,
             0,
             std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count()};
    if (st == SolveStatus::Optimal && !refs.empty()) {
      r.worse = 1;
      for (auto& solverRef : refs)
        if (solverRef->solve(h, ref) != SolveStatus::Optimal || test::lexCompare(h, sol, ref, 1e-4) <= 0) r.worse = 0;
    }
    r.nonFinite = !sol.x.allFinite();
    if (st == SolveStatus::Optimal && h.hasHardLevel()) {
      double scale = 1.0;
      const Level& hard = h.levels[0];
      for (int i = 0; i < hard.rows(); ++i)
        for (double b : {hard.lower[i], hard.upper[i]})
          if (std::isfinite(b)) scale = std::max(scale, std::abs(b));
      r.dishonest = residual(hard, sol.x) > 1e-6 * scale;
    }
    if (write(fd, &r, sizeof r) != static_cast<ssize_t>(sizeof r)) _exit(4);
  }
  _exit(0);
}

}  // namespace

int main(int argc, char** argv) {
  long problems = 100000;
  unsigned seed = 1;
  double timeout = 20.0;  // ProxQP needs up to 11 s on the worst problems here
  SolverSettings settings;
  std::vector<std::string> solvers, references;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--problems") && i + 1 < argc)
      problems = std::atol(argv[++i]);
    else if (!std::strcmp(argv[i], "--solver") && i + 1 < argc)
      solvers.push_back(argv[++i]);
    else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc)
      seed = static_cast<unsigned>(std::atol(argv[++i]));
    else if (!std::strcmp(argv[i], "--timeout") && i + 1 < argc)
      timeout = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--reference") && i + 1 < argc)
      references.push_back(argv[++i]);
    else if (!std::strcmp(argv[i], "--damping") && i + 1 < argc)
      settings.setDamping(std::atof(argv[++i]));
    else {
      std::fprintf(stderr,
                   "usage: hqp-stress [--problems N] [--solver NAME]... [--seed S] [--timeout SECONDS] "
                   "[--damping LAMBDA] [--reference NAME]...\n");
      return 2;
    }
  }
  if (solvers.empty()) solvers = solverNames();
  try {
    for (const auto& name : solvers) makeSolver(name, settings);  // a bad name or setting fails here, before any child
    for (const auto& name : references) makeSolver(name, settings);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "hqp-stress: %s\n", e.what());
    return 2;
  }
  int failures = 0;
  for (const auto& name : solvers) {
    long counts[5] = {0, 0, 0, 0, 0}, nonFinite = 0, dishonest = 0, worse = 0, done = 0;
    std::vector<long> hangs, crashes, worseFirst;
    double worstUs = 0.0, totalUs = 0.0;
    int worstN = 0;
    long next = 0;  // the first problem without a record
    while (next < problems) {
      int fds[2];
      if (pipe(fds) != 0) return 3;
      const pid_t child = fork();
      if (child == 0) {
        close(fds[0]);
        solveRange(name, settings, references, seed, next, problems, fds[1]);
      }
      close(fds[1]);
      bool ended = false;
      while (!ended) {
        pollfd pfd{fds[0], POLLIN, 0};
        const int ready = poll(&pfd, 1, static_cast<int>(timeout * 1000));
        if (ready == 0) {  // no record in time: problem `next` hangs
          kill(child, SIGKILL);
          std::fprintf(stderr, "%s: problem %ld hangs (> %.0f s%s; HQP_STRESS_DUMP=%ld writes it)\n", name.c_str(),
                       next, timeout, references.empty() ? "" : ", it or a reference", next);
          hangs.push_back(next++);
          break;
        }
        Record r;
        const ssize_t got = read(fds[0], &r, sizeof r);
        if (got != static_cast<ssize_t>(sizeof r)) {  // the child ended
          ended = true;
          break;
        }
        ++done;
        ++counts[std::clamp(r.status, 0, 4)];
        nonFinite += r.nonFinite;
        dishonest += r.dishonest;
        worse += r.worse;
        if (r.worse && worseFirst.size() < 5) worseFirst.push_back(r.problem);
        totalUs += r.us;
        if (r.us > 1e6)
          std::fprintf(stderr, "%s: problem %ld (n = %d) took %.1f s, status %s\n", name.c_str(), r.problem, r.n,
                       r.us * 1e-6, toString(static_cast<SolveStatus>(r.status)));
        if (r.us > worstUs) {
          worstUs = r.us;
          worstN = r.n;
        }
        next = r.problem + 1;
      }
      close(fds[0]);
      int wstatus = 0;
      waitpid(child, &wstatus, 0);
      if (ended && next < problems) {  // died before its last problem
        std::fprintf(stderr, "%s: problem %ld crashed the solver (%s %d)\n", name.c_str(), next,
                     WIFSIGNALED(wstatus) ? "signal" : "exit",
                     WIFSIGNALED(wstatus) ? WTERMSIG(wstatus) : WEXITSTATUS(wstatus));
        crashes.push_back(next++);
      }
    }
    std::printf(
        "%-11s %ld problems: optimal %ld, hard_infeasible %ld, iteration_limit %ld, numerical_failure %ld, time_limit "
        "%ld; "
        "hangs %zu, crashes %zu; non-finite x %ld, 'optimal' with the hard level violated %ld; "
        "mean %.1f us, worst %.0f us (n = %d)\n",
        name.c_str(), problems, counts[0], counts[1], counts[2], counts[3], counts[4], hangs.size(), crashes.size(),
        nonFinite, dishonest, done ? totalUs / static_cast<double>(done) : 0.0, worstUs, worstN);
    if (!references.empty()) {
      std::printf("%-11s optimal, yet lexicographically worse than every reference beyond 1e-4: %ld", name.c_str(),
                  worse);
      for (std::size_t i = 0; i < worseFirst.size(); ++i) std::printf("%s%ld", i ? ", " : " (problems ", worseFirst[i]);
      std::printf("%s\n", worseFirst.empty() ? "" : worse > 5 ? ", ...)" : ")");
    }
    std::fflush(stdout);
    if (nonFinite || dishonest || !hangs.empty() || !crashes.empty()) ++failures;
  }
  return failures ? 1 : 0;
}
