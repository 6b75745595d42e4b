#pragma once
// The QP backends the cascade can use, by name, and solvers by name.

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "hqp/solvers/cascade-solver.hpp"
#include "hqp/solvers/qp-backend.hpp"

namespace hqp {

enum class Backend { Proxqp, Eiquadprog, Qpoases };

/// "proxqp", "eiquadprog", "qpoases".
const char* backendName(Backend b);
/// Throws std::invalid_argument naming the valid backends.
Backend backendFromName(std::string_view name);
std::vector<Backend> allBackends();
std::unique_ptr<QpBackend> makeBackend(Backend b);

/// Names accepted by makeSolver(): the backends' names, and "native".
std::vector<std::string> solverNames();
/// The default solver: the fastest that is correct (see README, "Solvers").
const char* defaultSolverName();
/// "proxqp" | "eiquadprog" | "qpoases": the cascade on that backend.
/// "native" is reserved for the structure-exploiting solver, not built yet:
/// asking for it throws std::invalid_argument saying so.
std::unique_ptr<HierarchicalSolver> makeSolver(std::string_view name, const CascadeSettings& settings = {});
/// A function that makes such solvers (checked now: throws like makeSolver).
std::function<std::unique_ptr<HierarchicalSolver>()> solverFactory(std::string_view name,
                                                                  const CascadeSettings& settings = {});

}  // namespace hqp
