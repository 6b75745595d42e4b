#pragma once
// One interface for the dense QP solvers the cascade calls:
//
//   minimise  1/2 x^T H x + g^T x   subject to   l <= C x <= u
//
// l, u may hold +-infinity; l_i == u_i is an equality row. The HQP -> QP
// assembly lives in the cascade (written once); a backend only translates
// this form into its library's.

#include <Eigen/Core>

#include "hqp/solvers/status.hpp"

namespace hqp {

struct DenseQp {
  Eigen::MatrixXd H;  ///< (N x N), symmetric positive semi-definite
  Eigen::VectorXd g;  ///< (N)
  Eigen::MatrixXd C;  ///< (M x N)
  Eigen::VectorXd l;  ///< (M)
  Eigen::VectorXd u;  ///< (M)

  void resize(int vars, int cons);
  int vars() const { return static_cast<int>(H.rows()); }
  int cons() const { return static_cast<int>(C.rows()); }
};

struct QpSettings {
  double tolerance = 1e-9;  ///< primal/dual feasibility tolerance passed to the backend
  /// Backend iteration bound: working-set changes (eiquadprog, qpOASES) or
  /// outer ALM iterations, each of at most 200 inner ones (ProxQP). <= 0:
  /// the backend's default, 10 000 changes or 300 outer iterations.
  int maxIterations = 0;
  bool warmStart = true;  ///< start from the previous solve of this instance where supported
};

/// What a backend can do, stated by the backend itself.
struct BackendTraits {
  bool warmStart;              ///< uses the previous solution/active set when warmStart is on
  bool allocationFreeSolve;    ///< solve() allocates nothing when sizes do not change (tested)
  bool needsPositiveDefinite;  ///< H must be positive definite (the cascade regularises)
  /// Given constraints that cannot hold together, solve() may not return
  /// (eiquadprog's dual active set can cycle there without counting
  /// iterations): the cascade then solves a hard level in slack form first
  /// and gives it as constraints only the values that level reached.
  bool feasibleConstraintsOnly = false;
};

class QpBackend {
 public:
  virtual ~QpBackend() = default;
  virtual const char* name() const = 0;
  virtual BackendTraits traits() const = 0;
  /// Allocates for problems of this size. Must precede solve().
  virtual void setup(int vars, int cons, const QpSettings& settings) = 0;
  /// Solves `qp` (sizes as set up) into x (size vars). x is untouched on failure
  /// only if the status says so; read the status first.
  virtual QpStatus solve(const DenseQp& qp, Eigen::VectorXd& x) = 0;
  /// Iterations of the last solve.
  virtual int iterations() const = 0;
};

}  // namespace hqp
