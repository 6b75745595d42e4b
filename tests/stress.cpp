// `make stress`: many random problems of every degenerate kind per solver
// (zero, duplicate and scaled rows, rank-deficient and conflicting levels,
// infeasible hard levels, infinite bounds, n from 1 to 100, scales 1e-6 to
// 1e6). Checks: finite x, an honest status (a hard level reported feasible
// holds), and records the worst solve time. Not part of `make test`.
//
//   hqp-stress [--problems N] [--solver NAME]... [--seed S]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "hqp/io/problem-file.hpp"
#include "hqp/solvers/backends.hpp"
#include "random-problems.hpp"

using namespace hqp;

int main(int argc, char** argv) {
  long problems = 100000;
  unsigned seed = 1;
  std::vector<std::string> solvers;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--problems") && i + 1 < argc) problems = std::atol(argv[++i]);
    else if (!std::strcmp(argv[i], "--solver") && i + 1 < argc) solvers.push_back(argv[++i]);
    else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) seed = static_cast<unsigned>(std::atol(argv[++i]));
    else {
      std::fprintf(stderr, "usage: hqp-stress [--problems N] [--solver NAME]... [--seed S]\n");
      return 2;
    }
  }
  if (solvers.empty()) solvers = solverNames();
  int failures = 0;
  for (const auto& name : solvers) {
    auto solver = makeSolver(name);
    std::mt19937 rng(seed);
    long counts[4] = {0, 0, 0, 0}, nonFinite = 0, dishonest = 0;
    double worstUs = 0.0, totalUs = 0.0;
    int worstN = 0;
    for (long p = 0; p < problems; ++p) {
      test::RandomProblemSettings s;
      s.maxLogScale = 6.0;
      s.infeasibleHard = 0.05;
      s.maxN = p % 1000 == 999 ? 100 : 12;  // every thousandth problem is large
      const Hierarchy h = test::randomProblem(rng, s);
      HierarchySolution sol;
      if (std::getenv("HQP_STRESS_TRACE")) std::fprintf(stderr, "problem %ld n=%d\n", p, h.n);
      if (const char* dump = std::getenv("HQP_STRESS_DUMP"); dump && std::atol(dump) == p) {
        io::writeProblemFile(h, "stress-" + std::to_string(p) + ".json");  // for `hqp solve`
        std::fprintf(stderr, "wrote stress-%ld.json\n", p);
      }
      const auto t0 = std::chrono::steady_clock::now();
      const SolveStatus st = solver->solve(h, sol);
      const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
      totalUs += us;
      if (us > 1e6)
        std::fprintf(stderr, "%s: problem %ld (n = %d, %zu levels) took %.1f s, status %s\n", name.c_str(), p, h.n,
                     h.levels.size(), us * 1e-6, toString(st));
      if (us > worstUs) {
        worstUs = us;
        worstN = h.n;
      }
      ++counts[static_cast<int>(st) & 3];
      if (!sol.x.allFinite()) ++nonFinite;
      if (st == SolveStatus::Optimal && h.hasHardLevel()) {
        double scale = 1.0;
        const Level& hard = h.levels[0];
        for (int i = 0; i < hard.rows(); ++i)
          for (double b : {hard.lower[i], hard.upper[i]})
            if (std::isfinite(b)) scale = std::max(scale, std::abs(b));
        if (residual(hard, sol.x) > 1e-6 * scale) ++dishonest;
      }
    }
    std::printf("%-11s %ld problems: optimal %ld, hard_infeasible %ld, iteration_limit %ld, numerical_failure %ld; "
                "non-finite x %ld, 'optimal' with the hard level violated %ld; mean %.1f us, worst %.0f us (n = %d)\n",
                name.c_str(), problems, counts[0], counts[1], counts[2], counts[3], nonFinite, dishonest,
                totalUs / static_cast<double>(problems), worstUs, worstN);
    std::fflush(stdout);
    if (nonFinite || dishonest) ++failures;
  }
  return failures ? 1 : 0;
}
