#pragma once
// Solvers by name: "native" (hqp's hierarchical solver) or a cascade over a
// QP backend ("proxqp", "eiquadprog", "qpoases"), with the settings of
// either kind; a factory of them for the controllers and transition stacks.

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "hqp/solvers/cascade-solver.hpp"
#include "hqp/solvers/native-solver.hpp"

namespace hqp {

/// Names accepted by makeSolver(): the backends' names, and "native".
std::vector<std::string> solverNames();
/// The default solver: the fastest that is correct (see README, "Solvers").
const char* defaultSolverName();
/// Settings of every kind of solver; makeSolver uses the part its solver reads.
struct SolverSettings {
  CascadeSettings cascade;  ///< "proxqp", "eiquadprog", "qpoases"
  NativeSettings native;    ///< "native"
  SolverSettings() = default;
  SolverSettings(const CascadeSettings& c) : cascade(c) {}  // NOLINT: a cascade's settings alone
  /// The same bound on working-set changes (native) and backend iterations
  /// per level (cascade); <= 0 keeps each solver's default.
  static SolverSettings withMaxIterations(int n);
  /// The same damping λ for every kind of solver (NativeSettings::damping,
  /// CascadeSettings::damping); returns *this.
  SolverSettings& setDamping(double lambda) {
    cascade.damping = native.damping = lambda;
    return *this;
  }
  /// The damped mode's violation slack (NativeSettings::violationSlack) for every solver.
  SolverSettings& setViolationSlack(double rho) {
    cascade.violationSlack = native.violationSlack = rho;
    return *this;
  }
  /// The damped mode's soft hold κ (NativeSettings::softHold) for every solver.
  SolverSettings& setSoftHold(double kappa) {
    cascade.softHold = native.softHold = kappa;
    return *this;
  }
};

/// "native": hqp's hierarchical solver; "proxqp" | "eiquadprog" | "qpoases":
/// the cascade on that backend. Throws std::invalid_argument for another name,
/// and for a setting the chosen solver does not have (a time budget for a
/// cascade) or that only the other kind's settings carry (a damping).
std::unique_ptr<HierarchicalSolver> makeSolver(std::string_view name, const SolverSettings& settings = {});
/// A function that makes such solvers (checked now: throws like makeSolver).
std::function<std::unique_ptr<HierarchicalSolver>()> solverFactory(std::string_view name,
                                                                   const SolverSettings& settings = {});

}  // namespace hqp
