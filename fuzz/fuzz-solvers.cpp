// libFuzzer target: the hierarchical solvers. Bytes -> a problem of bounded
// size (n <= 12, up to 5 levels of up to 6 rows, an optional hard level;
// zero, duplicate and scaled rows, equalities, boxes, one-sided and free
// rows, entries from 1e-3 to 1e3) -> every solver. Asserted for each:
//  - no crash, and a finite x whenever the status is optimal or hard_infeasible;
//  - "optimal" with a hard level: the hard rows hold;
//  - strict priority: level k's residual is no worse than what the same
//    solver reaches on levels 0..k alone (lower levels never cost a higher
//    one), to 1e-6 of the level's scale (1e-4 where the hard level cannot
//    hold and x grows to the size its conflicting rows ask for). Not asserted the other way: on ill-conditioned levels
//    (rows 1e-3 beside 1e3 in one level) the rank decision, and with it what a prefix reaches, may differ with the
//    active set; the fuzzer found such a case (native, a rank-4-vs-3 level; kept in fuzz/regressions/solvers/), the
//    remedy being damping or rank hysteresis.
// HQP_FUZZ_SOLVERS (comma-separated) picks the solvers ("native-damped": the
// native solver with damping 0.05 and every direction held exactly, soft
// hold 0: the strict-priority check holds there as the damped semantics
// defines it, with its violation slack; "native-soft": damping 0.05 with the
// default soft hold, whose lower levels may move a higher level's weak
// directions by design: every check but strict priority). The default, for libFuzzer, is native,
// native-damped, native-soft and qpoases: ProxQP's header-only templates, compiled
// with the fuzzer's instrumentation, take ~3 s per input (0 exec/s), and
// eiquadprog's active-set loop can cycle forever on degenerate input (the
// library's limitation: 1 problem in 100 000 of `make stress`). The replay of
// the corpus in `make test` runs all four (tests set HQP_FUZZ_SOLVERS; the
// sanitizer build leaves out ProxQP, minutes in Debug).
// HQP_FUZZ_DUMP=FILE writes the input's problem as an hqp-problem/1 file.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz-input.hpp"
#include "hqp/io/problem-file.hpp"
#include "hqp/solvers/make-solver.hpp"

namespace {

using hqp::Hierarchy;
using hqp::kInf;
using hqp::Level;
using hqp::SolveStatus;

Hierarchy problemFrom(hqp::fuzz::Bytes& in) {
  const int n = 1 + in.below(12);
  const int L = 1 + in.below(5);
  const bool hard = in.byte() & 1;
  Hierarchy h(n);
  for (int k = 0; k < L; ++k) {
    const int rows = in.below(7);
    Level& l = h.addLevel("l" + std::to_string(k), rows, hard && k == 0);
    for (int i = 0; i < rows; ++i) {
      const int kind = in.below(8);
      const double scale = std::pow(10.0, in.below(7) - 3);
      if (kind == 0) {
        l.A.row(i).setZero();
      } else if (kind == 1 && i > 0) {
        l.A.row(i) = l.A.row(i - 1);
      } else if (kind == 2 && i > 0) {
        l.A.row(i) = scale * l.A.row(i - 1);
      } else {
        for (int j = 0; j < n; ++j) l.A(i, j) = in.byte() < 64 ? 0.0 : scale * in.unit();
      }
      const double b = std::pow(10.0, in.below(5) - 2) * in.unit(), w = std::abs(in.unit()) * scale;
      switch (in.below(6)) {
        case 0: l.lower[i] = l.upper[i] = b; break;
        case 1:
          l.lower[i] = b - w;
          l.upper[i] = b + w;
          break;
        case 2:
          l.lower[i] = -kInf;
          l.upper[i] = b;
          break;
        case 3:
          l.lower[i] = b;
          l.upper[i] = kInf;
          break;
        case 4:
          l.lower[i] = -kInf;
          l.upper[i] = kInf;
          break;
        default: l.lower[i] = l.upper[i] = -b; break;
      }
    }
  }
  return h;
}

double levelScale(const Level& l, const Eigen::VectorXd& x) {
  double s = 1.0;
  for (int i = 0; i < l.rows(); ++i)
    for (double b : {l.lower[i], l.upper[i]})
      if (std::isfinite(b)) s = std::max(s, std::abs(b));
  if (l.rows() > 0) s = std::max(s, l.A.cwiseAbs().maxCoeff() * (1.0 + x.cwiseAbs().maxCoeff()));
  return s;
}

[[noreturn]] void bug(const std::string& solver, const std::string& what, const Hierarchy& h) {
  std::fprintf(stderr, "fuzz-solvers: %s: %s (n = %d, %zu levels)\n", solver.c_str(), what.c_str(), h.n,
               h.levels.size());
  std::abort();
}

std::vector<std::string> solversToFuzz() {
  std::vector<std::string> out;
  const char* env = std::getenv("HQP_FUZZ_SOLVERS");
  std::stringstream ss(env ? env : "native,native-damped,native-soft,qpoases");
  for (std::string name; std::getline(ss, name, ',');)
    if (!name.empty()) out.push_back(name);
  return out;
}

std::unique_ptr<hqp::HierarchicalSolver> makeFuzzSolver(const std::string& name) {
  if (name == "native-damped" || name == "native-soft") {
    hqp::SolverSettings s;
    s.native.damping = 0.05;
    if (name == "native-damped") s.native.softHold = 0.0;
    return hqp::makeSolver("native", s);
  }
  return hqp::makeSolver(name);
}

bool solved(SolveStatus s) { return s == SolveStatus::Optimal || s == SolveStatus::HardInfeasible; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::vector<std::string> names = solversToFuzz();
  hqp::fuzz::Bytes in(data, size);
  const Hierarchy h = problemFrom(in);
  if (const char* dump = std::getenv("HQP_FUZZ_DUMP")) hqp::io::writeProblemFile(h, dump);  // for `hqp solve`
  for (const auto& name : names) {
    auto solver = makeFuzzSolver(name);
    hqp::HierarchySolution sol;
    const SolveStatus st = solver->solve(h, sol);
    if (!solved(st)) continue;  // an honest failure status
    if (!sol.x.allFinite()) bug(name, std::string("non-finite x with status ") + hqp::toString(st), h);
    if (st == SolveStatus::Optimal && h.hasHardLevel()) {
      const Level& hard = h.levels[0];
      if (hqp::residual(hard, sol.x) > 1e-6 * levelScale(hard, sol.x))
        bug(name, "status optimal, but the hard level does not hold", h);
    }
    // Strict priority: levels below k leave level k's residual as it is on 0..k alone
    // (damped: they may add the violation slack to it).
    const double give = name == "native-damped" ? hqp::NativeSettings{}.violationSlack : 0.0;
    for (std::size_t k = 0; name != "native-soft" && k + 1 < h.levels.size(); ++k) {
      Hierarchy top(h.n);
      top.levels.assign(h.levels.begin(), h.levels.begin() + static_cast<long>(k) + 1);
      auto fresh = makeFuzzSolver(name);
      hqp::HierarchySolution part;
      if (fresh->solve(top, part) != st) continue;  // e.g. the prefix hit a limit the whole did not
      const double full = sol.levels[k].residual, alone = part.levels[k].residual;
      // Where the hard level cannot hold, x reaches |A|^-1 |b| of its
      // conflicting rows (1e5 and more here) and a level is only as exact as
      // the solvers' tolerances at that scale (README, "Solvers": 1e-4).
      const double rel = st == SolveStatus::HardInfeasible ? 1e-4 : 1e-6;
      const double tol = rel * std::max(levelScale(h.levels[k], sol.x), levelScale(h.levels[k], part.x));
      if (full > (1.0 + give) * alone + tol)
        bug(name,
            "level " + std::to_string(k) + " residual " + std::to_string(full) + " with the lower levels, " +
                std::to_string(alone) + " without them",
            h);
    }
  }
  return 0;
}
