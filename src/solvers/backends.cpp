#include "hqp/solvers/backends.hpp"

#include <stdexcept>

namespace hqp {

std::unique_ptr<QpBackend> makeProxqpBackend();
std::unique_ptr<QpBackend> makeEiquadprogBackend();
std::unique_ptr<QpBackend> makeQpoasesBackend();

const char* backendName(Backend b) {
  switch (b) {
    case Backend::Proxqp: return "proxqp";
    case Backend::Eiquadprog: return "eiquadprog";
    case Backend::Qpoases: return "qpoases";
  }
  return "unknown";
}

std::vector<Backend> allBackends() { return {Backend::Proxqp, Backend::Eiquadprog, Backend::Qpoases}; }

Backend backendFromName(std::string_view name) {
  for (Backend b : allBackends())
    if (name == backendName(b)) return b;
  throw std::invalid_argument("unknown QP backend '" + std::string(name) +
                              "' (expected one of: proxqp, eiquadprog, qpoases)");
}

std::unique_ptr<QpBackend> makeBackend(Backend b) {
  switch (b) {
    case Backend::Proxqp: return makeProxqpBackend();
    case Backend::Eiquadprog: return makeEiquadprogBackend();
    case Backend::Qpoases: return makeQpoasesBackend();
  }
  throw std::invalid_argument("unknown QP backend");
}

}  // namespace hqp
