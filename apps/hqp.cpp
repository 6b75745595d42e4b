// The hqp command-line tool.
//   hqp solve FILE [--solver NAME] [--json]
//   hqp demo [--out DIR] [--ticks N] [--solver NAME]
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "demo.hpp"
#include "hqp/io/problem-file.hpp"
#include "hqp/solvers/backends.hpp"

namespace {

int runSolve(const std::string& file, const std::string& solverName, bool asJson) {
  hqp::Hierarchy h;
  try {
    h = hqp::io::readProblemFile(file);
  } catch (const hqp::io::ProblemFileError& e) {
    std::cerr << "hqp solve: " << e.what() << "\n";
    return 2;
  }
  std::unique_ptr<hqp::HierarchicalSolver> solver;
  try {
    solver = hqp::makeSolver(solverName);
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
  if (asJson) {
    nlohmann::json out = {{"status", hqp::toString(status)}, {"solver", solver->name()},
                          {"x", x},           {"levels", levels},
                          {"solve_time_us", us}, {"qp_solves", sol.qpSolves}};
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("status: %s  (solver %s, %d QP solves, %.1f us)\n", hqp::toString(status),
                solver->name().c_str(), sol.qpSolves, us);
    std::printf("%-20s %14s %6s  %s\n", "level", "residual", "rank", "status");
    for (std::size_t k = 0; k < h.levels.size(); ++k)
      std::printf("%-20s %14.6g %6d  %s%s\n", h.levels[k].name.c_str(), sol.levels[k].residual,
                  sol.levels[k].rank, hqp::toString(sol.levels[k].status), h.levels[k].hard ? " (hard)" : "");
    std::printf("x =");
    for (double v : x) std::printf(" %.9g", v);
    std::printf("\n");
  }
  if (status == hqp::SolveStatus::IterationLimit || status == hqp::SolveStatus::NumericalFailure) return 3;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hqp: hierarchical quadratic programming for robot whole-body control"};
  app.require_subcommand(1);

  auto* solve = app.add_subcommand("solve", "Solve an hqp-problem/1 file and print x and per-level residuals");
  std::string file, solverName = hqp::defaultSolverName();
  bool asJson = false;
  solve->add_option("FILE", file, "problem file (hqp-problem/1 JSON)")->required();
  solve->add_option("--solver", solverName, "native | proxqp | eiquadprog | qpoases")->capture_default_str();
  solve->add_flag("--json", asJson, "print the result as JSON");

  auto* demo = app.add_subcommand("demo", "Panda reaching with a 3-level inverse-dynamics stack");
  hqp::apps::DemoOptions demoOpt;
  demo->add_option("--out", demoOpt.outDir, "output directory (log.csv)")->capture_default_str();
  demo->add_option("--ticks", demoOpt.ticks, "control ticks at 2 kHz")->capture_default_str();
  demo->add_option("--solver", demoOpt.solver, "eiquadprog | proxqp | qpoases")->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (*solve) return runSolve(file, solverName, asJson);
  if (*demo) return hqp::apps::runDemo(demoOpt);
  return 2;
}
