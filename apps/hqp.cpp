// The hqp command-line tool.
//   hqp solve FILE [--solver NAME] [--json]
//   hqp demo [--out DIR] [--ticks N] [--solver NAME] [--no-plots]   (hqp run scenarios/reach.yaml)
//   hqp run SCENARIO [options]
//   hqp bench [--json] [--quick] [--filter S] [--alone]
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <new>
#include <nlohmann/json.hpp>

#include "bench-cases.hpp"
#include "hqp/io/problem-file.hpp"
#include "hqp/sim/scenario.hpp"
#ifdef HQP_COUNT_ALLOCATIONS
#include "hqp/diagnostics/alloc-counter.hpp"
#endif
#include "hqp/problem/conflicts.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/solvers/native-solver.hpp"

namespace {

int runSolve(const std::string& file, const std::string& solverName, int maxIterations, double timeBudget,
             double damping, double violationSlack, double softHold, bool asJson) {
  hqp::Hierarchy h;
  try {
    h = hqp::io::readProblemFile(file);
  } catch (const hqp::io::ProblemFileError& e) {
    std::cerr << "hqp solve: " << e.what() << "\n";
    return 2;
  }
  std::unique_ptr<hqp::HierarchicalSolver> solver;
  try {
    hqp::SolverSettings settings = hqp::SolverSettings::withMaxIterations(maxIterations);
    settings.native.timeBudget = timeBudget;
    settings.setDamping(damping);
    settings.setViolationSlack(violationSlack);
    settings.setSoftHold(softHold);
    solver = hqp::makeSolver(solverName, settings);
  } catch (const std::invalid_argument& e) {
    std::cerr << "hqp solve: --solver: " << e.what() << "\n";
    return 2;
  }
  solver->setup(h);
  hqp::HierarchySolution sol;
  const auto t0 = std::chrono::steady_clock::now();
  const hqp::SolveStatus status = solver->solve(h, sol);
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();

  nlohmann::json levels = nlohmann::json::array();
  for (std::size_t k = 0; k < h.levels.size(); ++k)
    levels.push_back({{"name", h.levels[k].name},
                      {"residual", sol.levels[k].residual},
                      {"rank", sol.levels[k].rank},
                      {"status", hqp::toString(sol.levels[k].status)}});
  std::vector<double> x(sol.x.data(), sol.x.data() + sol.x.size());
  const hqp::HardConflict conflict =
      status == hqp::SolveStatus::HardInfeasible ? hqp::hardConflict(h, sol.x) : hqp::HardConflict{};
  if (asJson) {
    nlohmann::json out = {{"status", hqp::toString(status)},
                          {"solver", solver->name()},
                          {"x", x},
                          {"levels", levels},
                          {"solve_time_us", us},
                          {"qp_solves", sol.qpSolves},
                          {"iterations", sol.iterations}};
    if (status == hqp::SolveStatus::HardInfeasible) {
      nlohmann::json rows = nlohmann::json::array();
      const auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
      for (const hqp::ConflictRow& r : conflict.rows)
        rows.push_back({{"name", r.name},
                        {"row", r.row},
                        {"value", r.value},
                        {"lower", num(r.lower)},
                        {"upper", num(r.upper)},
                        {"violation", r.violation}});
      out["conflict"] = {{"rows", rows}, {"certified", conflict.certified}, {"stationarity", conflict.stationarity}};
    }
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("status: %s  (solver %s, %d QP solves, %d iterations, %.1f us)\n", hqp::toString(status),
                solver->name().c_str(), sol.qpSolves, sol.iterations, us);
    std::printf("%-20s %14s %6s  %s\n", "level", "residual", "rank", "status");
    for (std::size_t k = 0; k < h.levels.size(); ++k)
      std::printf("%-20s %14.6g %6d  %s%s\n", h.levels[k].name.c_str(), sol.levels[k].residual, sol.levels[k].rank,
                  hqp::toString(sol.levels[k].status), h.levels[k].hard ? " (hard)" : "");
    if (status == hqp::SolveStatus::HardInfeasible) {
      std::printf("the hard level cannot hold: these %zu rows conflict (%s)\n", conflict.rows.size(),
                  conflict.certified ? "certified: their violations combine to 0" : "not certified");
      for (const hqp::ConflictRow& r : conflict.rows)
        std::printf("  %-40s %12.6g  %s by %.6g\n", r.name.c_str(), r.value,
                    r.violation > 0 ? "above its upper bound" : "below its lower bound", std::abs(r.violation));
    }
    std::printf("x =");
    for (double v : x) std::printf(" %.9g", v);
    std::printf("\n");
  }
  if (status == hqp::SolveStatus::IterationLimit || status == hqp::SolveStatus::NumericalFailure) return 3;
  return 0;
}

#ifdef HQP_COUNT_ALLOCATIONS
struct CountingProbe final : hqp::AllocationProbe {
  void start() override { hqp::diagnostics::startCountingAllocations(); }
  std::size_t stop() override { return hqp::diagnostics::stopCountingAllocations(); }
};
#endif

// A scenario by path, or by name from scenarios/ (here or in the source tree).
std::string findScenario(const std::string& arg) {
  namespace fs = std::filesystem;
  if (fs::exists(arg)) return arg;
  for (const std::string& dir : {std::string("scenarios"), std::string(HQP_SOURCE_DIR) + "/scenarios"})
    if (fs::exists(dir + "/" + arg + ".yaml")) return dir + "/" + arg + ".yaml";
  return arg;  // the runner reports that it cannot open it
}

// The frames a video is rendered from, per simulated second.
constexpr double kVideoFps = 25.0;

int runRun(const std::string& scenario, hqp::RunOptions opt, bool plots, bool video) {
  const std::string& out = opt.outDir;
  if (video) opt.videoFps = kVideoFps;
#ifdef HQP_COUNT_ALLOCATIONS
  CountingProbe probe;
  opt.allocations = &probe;
#endif
  const std::string path = findScenario(scenario);
  try {
    std::printf("hqp run %s%s%s%s -> %s\n", path.c_str(), opt.noTransition ? " (no transition)" : "",
                opt.noAvoidance ? " (no obstacle avoidance)" : "", opt.noJointBounds ? " (no joint bounds)" : "",
                out.c_str());
    const hqp::RunSummary s = hqp::runScenario(path, opt);
    std::printf(
        "%s: %ld ticks, max torque step %.4f N m, max |tau| %.2f N m, solve median %.1f us p99 %.1f us, "
        "%.3f allocations per tick, %d non-optimal ticks\n",
        s.scenario.c_str(), s.ticks, s.maxTorqueStep, s.maxAbsTorque, s.solveMedianUs, s.solveP99Us,
        s.heapAllocationsPerTick, s.nonOptimalTicks);
    if (std::isfinite(s.minObstacleDistance))
      std::printf("%s: min obstacle distance %.4f m%s\n", s.scenario.c_str(), s.minObstacleDistance,
                  s.minObstacleDistance < 0 ? " (collision)" : "");
  } catch (const hqp::ScenarioError& e) {
    std::cerr << "hqp run: " << e.what() << "\n";
    return 2;
  } catch (const hqp::RunError& e) {
    std::cerr << "hqp run: " << e.what() << "\n";
    return 3;
  } catch (const std::filesystem::filesystem_error& e) {  // --out cannot be written
    std::cerr << "hqp run: " << path << ": output directory '" << out << "': " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {  // a value the file passed the parser with
    std::cerr << "hqp run: " << path << ": " << e.what() << "\n";
    return 2;
  } catch (const std::ios_base::failure& e) {  // a directory or an unreadable file
    std::cerr << "hqp run: " << path << ": cannot read it: " << e.what() << "\n";
    return 2;
  }
  std::fflush(stdout);
  if (plots) {  // drawn by the Python package when it is there
    const std::string cmd = std::string("\"") + HQP_PYTHON + "\" -c 'import hqp.plot' 2>/dev/null && \"" + HQP_PYTHON +
                            "\" -m hqp.plot \"" + out + "\"";
    if (std::system(cmd.c_str()) != 0) std::printf("plots skipped: the hqp Python package is not importable\n");
  }
  if (video && std::filesystem::exists(out + "/frames.csv")) {  // rendered offscreen by MuJoCo's renderer (hqp.video)
    const std::string cmd = std::string("\"") + HQP_PYTHON + "\" -m hqp.video \"" + out + "\"";
    if (std::system(cmd.c_str()) != 0) std::printf("video skipped: hqp.video failed (see above)\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hqp: hierarchical quadratic programming for robot whole-body control"};
  app.require_subcommand(1);

  auto* solve = app.add_subcommand("solve", "Solve an hqp-problem/1 file and print x and per-level residuals");
  std::string file, solverName = hqp::defaultSolverName();
  bool asJson = false;
  int maxIterations = 0;
  solve->add_option("FILE", file, "problem file (hqp-problem/1 JSON)")->required();
  solve->add_option("--solver", solverName, "native | proxqp | eiquadprog | qpoases")->capture_default_str();
  solve
      ->add_option(
          "--max-iterations", maxIterations,
          "bound on working-set changes (native) or backend iterations per level (cascade); 0: the solver's default")
      ->check(CLI::NonNegativeNumber);
  double timeBudget = 0.0;
  solve
      ->add_option("--time-budget", timeBudget,
                   "seconds the native solve may take; on running out, the levels solved so far are kept "
                   "(status time_limit); 0: none")
      ->check(CLI::NonNegativeNumber);
  double damping = 0.0;
  solve
      ->add_option("--damping", damping,
                   "λ of damped least squares (every solver): soft levels minimise |w|² + λ²|x|²; 0: none")
      ->check(CLI::NonNegativeNumber);
  double violationSlack = hqp::NativeSettings{}.violationSlack;
  solve
      ->add_option("--violation-slack", violationSlack,
                   "with --damping: the levels below a violated inequality row may add this fraction of its "
                   "violation to it")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  double softHold = hqp::NativeSettings{}.softHold;
  solve
      ->add_option("--soft-hold", softHold,
                   "with --damping: a level's directions of singular value below this x λ hold the levels "
                   "below softly; 0: every direction exactly")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  solve->add_flag("--json", asJson, "print the result as JSON");

  auto* demo =
      app.add_subcommand("demo", "The Panda reaching, then swapping its tasks twice (hqp run scenarios/reach.yaml)");
  hqp::RunOptions demoOpt;
  demoOpt.outDir = "out/demo";
  int demoTicks = 11000;
  bool demoNoPlots = false;
  demo->add_option("--out", demoOpt.outDir, "output directory")->capture_default_str();
  demo->add_option("--ticks", demoTicks, "control ticks at 2 kHz (11000: the whole 5.5 s)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  demo->add_option("--solver", demoOpt.solver, "native | eiquadprog | proxqp | qpoases (default: the file's, native)");
  demo->add_flag("--no-plots", demoNoPlots, "skip the PNG plots");

  auto* run = app.add_subcommand("run", "Run a scenario file: log.csv, summary.json and plots in --out");
  std::string scenario;
  hqp::RunOptions runOpt;
  bool noPlots = false;
  run->add_option("SCENARIO", scenario, "scenario file, or a name from scenarios/")->required();
  run->add_option("--out", runOpt.outDir, "output directory")->capture_default_str();
  run->add_flag("--no-transition", runOpt.noTransition, "the same changes, abruptly");
  run->add_flag("--no-avoidance", runOpt.noAvoidance, "obstacles only watched: no avoidance task");
  run->add_flag("--no-joint-bounds", runOpt.noJointBounds, "the URDF's joint position and velocity bounds off");
  run->add_flag("--no-plots", noPlots, "skip the PNG plots and the video");
  bool noVideo = false;
  run->add_flag("--no-video", noVideo, "skip the video (DIR/video.mp4, or video.webp without ffmpeg)");
  run->add_option("--duration", runOpt.duration, "simulate only this long (s; 0: the scenario's duration)");
  run->add_option("--solver", runOpt.solver,
                  "a solver instead of the scenario's: native | eiquadprog | proxqp | qpoases");
  run->add_option("--plant", runOpt.plant, "a plant instead of the scenario's: aba | mujoco");
  run->add_option(
      "--dump-at", runOpt.dumpAt,
      "write the problems of the tick at this time (s) to OUT/problems/t=TIME/ for `hqp solve`; repeatable");

  auto* bench = app.add_subcommand("bench", "Time every solver on the benchmark cases (median, p99, ratio to native)");
  bool benchJson = false, benchQuick = false, benchAlone = false;
  std::string benchFilter;
  bench->add_flag("--json", benchJson, "print the results as JSON");
  bench->add_flag("--quick", benchQuick, "100 ticks per case instead of 2000 (a smoke test)");
  bench->add_option(
      "--filter", benchFilter,
      "only cases whose 'case/solver' contains this (a trailing '$': ends with it; alternatives separated by '|')");
  bench->add_flag("--alone", benchAlone,
                  "each solver's ticks by themselves, one solver after another (default: a case's solvers tick by "
                  "tick in a shuffled order, sharing the caches)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  // No exception leaves the tool: bad input exits 2, a run that fails 3.
  try {
    if (*solve) return runSolve(file, solverName, maxIterations, timeBudget, damping, violationSlack, softHold, asJson);
    if (*demo) {
      demoOpt.duration = demoTicks / 2000.0;  // reach.yaml runs at 2 kHz
      return runRun("reach", demoOpt, !demoNoPlots, !demoNoPlots);
    }
    if (*run) return runRun(scenario, runOpt, !noPlots, !noPlots && !noVideo);
    if (*bench) {
      const auto results = hqp::bench::runAll(benchQuick, benchFilter, benchAlone);
      std::printf("%s\n", benchJson ? hqp::bench::json(results).c_str() : hqp::bench::table(results).c_str());
      return 0;
    }
  } catch (const std::bad_alloc&) {
    std::cerr << "hqp: out of memory (a run or problem larger than this machine holds)\n";
    return 3;
  } catch (const std::invalid_argument& e) {
    std::cerr << "hqp: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "hqp: " << e.what() << "\n";
    return 3;
  }
  return 2;
}
