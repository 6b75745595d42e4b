#include "hqp/solvers/make-solver.hpp"

#include <stdexcept>

#include "hqp/solvers/backends.hpp"

namespace hqp {

std::vector<std::string> solverNames() { return {"native", "proxqp", "eiquadprog", "qpoases"}; }

const char* defaultSolverName() { return "native"; }

SolverSettings SolverSettings::withMaxIterations(int n) {
  SolverSettings s;
  if (n > 0) {
    s.cascade.qp.maxIterations = n;
    s.native.maxIterations = n;
  }
  return s;
}

std::unique_ptr<HierarchicalSolver> makeSolver(std::string_view name, const SolverSettings& settings) {
  // Settings that only one kind of solver has are refused by the other, not ignored.
  const bool native = name == "native";
  if (settings.cascade.damping != settings.native.damping &&
      (native ? settings.cascade.damping : settings.native.damping) > 0.0)
    throw std::invalid_argument(std::string("a damping is set for the ") + (native ? "cascade" : "native") +
                                " solvers only, not for '" + std::string(name) +
                                "' (SolverSettings::setDamping sets both)");
  if (!native && settings.native.timeBudget > 0.0)
    throw std::invalid_argument("a time budget is a setting of the native solver only, not of '" + std::string(name) +
                                "'");
  if (native) return std::make_unique<NativeSolver>(settings.native);
  const Backend b = [&] {
    try {
      return backendFromName(name);
    } catch (const std::invalid_argument&) {
      throw std::invalid_argument("unknown solver '" + std::string(name) +
                                  "' (expected one of: native, proxqp, eiquadprog, qpoases)");
    }
  }();
  return std::make_unique<CascadeSolver>([b] { return makeBackend(b); }, settings.cascade);
}

std::function<std::unique_ptr<HierarchicalSolver>()> solverFactory(std::string_view name,
                                                                   const SolverSettings& settings) {
  makeSolver(name, settings);  // validates the name
  return [n = std::string(name), settings] { return makeSolver(n, settings); };
}

}  // namespace hqp
