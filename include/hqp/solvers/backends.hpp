#pragma once
// The QP backends the cascade can use, by name (solvers by name:
// hqp/solvers/make-solver.hpp).

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "hqp/solvers/qp-backend.hpp"

namespace hqp {

enum class Backend { Proxqp, Eiquadprog, Qpoases };

/// "proxqp", "eiquadprog", "qpoases".
const char* backendName(Backend b);
/// Throws std::invalid_argument naming the valid backends.
Backend backendFromName(std::string_view name);
std::vector<Backend> allBackends();
std::unique_ptr<QpBackend> makeBackend(Backend b);

}  // namespace hqp
