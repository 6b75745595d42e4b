#pragma once
// The benchmark cases, shared by `hqp bench` and `make bench`
// (Google Benchmark): the same problems for every solver, timed per solve
// (or per control tick), median and p99.
//
//   random/n{7,20,40,60,100}/L{3,5,8}: dense hierarchies drifting smoothly over the
//     ticks (warm start matters): a hard box on x, one-sided inequalities at
//     level 1, equality tasks of 6, 3, 3, ... rows below, a full-rank
//     posture last (L counts the levels below the box);
//   saturated/n{20,40,100}/L5: the same with the box at ±0.2, 40-55 % of
//     x at its bounds (a velocity box far from its targets);
//   panda-id/steady, panda-id/swap: the whole inverse-dynamics tick of the
//     Panda (dynamics, 3 tasks, 7 joint-limit tasks, transitions, solve),
//     steady and during the paper's non-adjacent swap T1≺T3≺T2 → T2≺T3≺T1
//     and back, each over half the ticks (the simulated plant steps between
//     ticks, untimed);
//   talos-ik: a fixed-base Talos (example-robot-data), 6 levels of IK;
//   talos-id/standing, g1-id/standing: the humanoids on both soles, inverse
//     dynamics with contact forces, feet | CoM | base orientation | hand |
//     posture | force regularisation, on the contact plant.
//
// Solvers: native; native-damped (λ = 0.01); the cascade with proxqp,
// eiquadprog, qpoases (hot started); qpoases-cold, the paper's use of qpOASES
// (a cold start for every level of every tick); tsid (TSID's own weighted
// formulation of the same tick, when built with TSID: panda-id/steady,
// bench/tsid-panda.cpp, and the humanoids standing, bench/tsid-humanoid.cpp);
// daqp (DAQP's hierarchical mode, when built with DAQP: the random cases
// with every row normalised, as DAQP solves them, bench/daqp-hierarchy.cpp)
// and native-unit (native on those same normalised cases, to compare with).

#include <algorithm>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hqp/diagnostics/percentile.hpp"
#include "hqp/transitions/transition-stack.hpp"

namespace hqp::bench {

/// Names the cases accept: native, native-damped, eiquadprog, proxqp, qpoases,
/// qpoases-cold, tsid when built with TSID, daqp and native-unit when built
/// with DAQP.
std::vector<std::string> benchSolvers();
/// Whether hqp-bench was built with TSID, with DAQP.
bool haveTsid();
bool haveDaqp();
/// DAQP's hierarchical mode as a solver (bench/daqp-hierarchy.cpp; only with DAQP).
std::unique_ptr<HierarchicalSolver> makeDaqpHierarchy();

/// One case, prepared for one solver: prepare() (untimed, may be empty)
/// sets up the next problem, tick() does one solve (or control tick) and
/// says whether its solver claimed an optimal answer.
struct Runner {
  std::function<void()> prepare;
  std::function<bool()> tick;
  int ticks = 2000;  ///< how many ticks the case is defined for (it cycles beyond)
  /// Where measured (a peer solver on the random cases): the share of ticks
  /// whose answer is native's, every level's residual and x within 1e-5
  /// (relative), native solving the same problem untimed in prepare().
  std::function<double()> agreement;
};

struct Case {
  std::string name;
  std::function<Runner(const std::string& solver)> make;
  int ticks = 2000;               ///< the ticks its runners are defined for
  bool tsid = false;              ///< whether it has a TSID version (the others run hqp's solvers only)
  std::vector<std::string> skip;  ///< solvers too slow to time here (seconds a case)
  bool daqp = false;  ///< whether DAQP's hierarchical mode (and native-unit beside it) runs it (a hard first level)
  bool accepts(const std::string& solver) const {
    return (solver != "tsid" || tsid) && ((solver != "daqp" && solver != "native-unit") || daqp) &&
           std::find(skip.begin(), skip.end(), solver) == skip.end();
  }
};

/// The Panda ID tick written with TSID (bench/tsid-panda.cpp; only with TSID).
Runner tsidPandaRunner(int ticks);
/// A humanoid of the standing cases: its robot, soles and hand, and the
/// contact and task settings both versions use.
struct Humanoid {
  const char* robot;
  const char* feet[2];
  const char* hand;
  double halfLength = 0.08, halfWidth = 0.04;  ///< m, the sole rectangle
  double friction = 0.7;
  double dt = 1e-3;  ///< s, the control period and the plant's step
};
const Humanoid& talosHumanoid();
const Humanoid& g1Humanoid();
/// The centre of mass's reference at t: `start` swayed 2 cm along y at 0.5 Hz
/// (position, velocity, acceleration).
void comSway(double t, const Eigen::Vector3d& start, Eigen::Vector3d& p, Eigen::Vector3d& v, Eigen::Vector3d& a);
/// The humanoids standing (bench/legged-cases.cpp): inverse dynamics with
/// both soles as surface contacts (four corner forces each, or with wrench
/// each sole's wrench in its wrench cone), five task levels, the contact plant.
Runner humanoidRunner(const Humanoid& h, const std::string& solver, int ticks, bool wrench = false);
/// The same tick written with TSID (bench/tsid-humanoid.cpp; only with TSID).
Runner tsidHumanoidRunner(const Humanoid& h, int ticks);
/// The solver behind a benchmark solver name (native-damped: λ = 0.01;
/// qpoases-cold: no warm start).
TransitionStack::SolverFactory factoryFor(const std::string& solver);

/// Every case; `quick` shortens them (tests).
std::vector<Case> allCases(bool quick = false);

struct Result {
  std::string bench, solver;
  double medianUs = 0, p99Us = 0;
  int ticks = 0;
  int notOptimal = 0;       ///< ticks whose solver did not claim an optimal answer (timed all the same)
  double agreement = -1.0;  ///< Runner::agreement, −1 where not measured
};

/// Whether "case/solver" is selected by a filter: a substring, or with a
/// trailing '$' a suffix ("talos-id/standing/native$" is not native-damped);
/// alternatives separated by '|' ("n7/L3/daqp|n7/L3/native-unit").
bool matchesFilter(const std::string& name, const std::string& filter);

/// Times every case with every solver (filter: as matchesFilter), printing
/// a progress line per case and solver to stderr. A case's solvers run tick
/// by tick in an order shuffled every tick (the machine's drift is shared;
/// each tick finds the caches holding the other solvers' data), or, alone,
/// one solver's ticks after another's (a controller by itself).
std::vector<Result> runAll(bool quick, const std::string& filter = "", bool alone = false);
/// The summary table, with each solver's ratio to native.
std::string table(const std::vector<Result>& results);
std::string json(const std::vector<Result>& results);
using diagnostics::percentile;

}  // namespace hqp::bench
