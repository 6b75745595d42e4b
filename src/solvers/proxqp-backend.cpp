// ProxQP (dense) behind the QpBackend interface. All rows go in as
// l <= C x <= u (equalities as l == u), so sizes never change after setup.
#include <proxsuite/proxqp/dense/dense.hpp>

#include <cmath>
#include <memory>

#include "hqp/solvers/qp-backend.hpp"

namespace hqp {
namespace {

constexpr double kBig = 1e20;  // ProxQP's stand-in for an infinite bound

class ProxqpBackend final : public QpBackend {
 public:
  const char* name() const override { return "proxqp"; }
  BackendTraits traits() const override { return {true, true, false}; }

  void setup(int vars, int cons, const QpSettings& s) override {
    qp_ = std::make_unique<proxsuite::proxqp::dense::QP<double>>(vars, 0, cons);
    auto& st = qp_->settings;
    st.eps_abs = s.tolerance;
    st.eps_rel = 0.0;
    st.max_iter = s.maxIterations;
    st.verbose = false;
    st.compute_timings = false;
    st.initial_guess = s.warmStart ? proxsuite::proxqp::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT
                                   : proxsuite::proxqp::InitialGuessStatus::NO_INITIAL_GUESS;
    H_.setZero(vars, vars);
    C_.setZero(cons, vars);
    l_.setZero(cons);
    u_.setZero(cons);
    initialised_ = false;
  }

  QpStatus solve(const DenseQp& qp, Eigen::VectorXd& x) override {
    // ProxQP's dense matrices are row-major: a column-major argument would be
    // copied into a temporary on every call.
    H_ = qp.H;
    C_ = qp.C;
    l_ = qp.l.cwiseMax(-kBig);
    u_ = qp.u.cwiseMin(kBig);
    if (!initialised_) {
      qp_->init(H_, qp.g, proxsuite::nullopt, proxsuite::nullopt, C_, l_, u_);
      initialised_ = true;
    } else {
      // QP::update() copies vector arguments through a temporary (.eval()),
      // which allocates; the model's vectors are public and sized already,
      // so write them in place and pass only the matrices (setup() re-reads
      // the whole model for scaling).
      qp_->model.g = qp.g;
      qp_->model.l = l_;
      qp_->model.u = u_;
      qp_->update(H_, proxsuite::nullopt, proxsuite::nullopt, proxsuite::nullopt, C_, proxsuite::nullopt,
                  proxsuite::nullopt);
    }
    qp_->solve();
    using proxsuite::proxqp::QPSolverOutput;
    switch (qp_->results.info.status) {
      case QPSolverOutput::PROXQP_SOLVED: break;
      case QPSolverOutput::PROXQP_MAX_ITER_REACHED: return QpStatus::IterationLimit;
      case QPSolverOutput::PROXQP_PRIMAL_INFEASIBLE:
      case QPSolverOutput::PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE: return QpStatus::Infeasible;
      default: return QpStatus::NumericalFailure;
    }
    if (!qp_->results.x.allFinite()) return QpStatus::NumericalFailure;
    x = qp_->results.x;
    return QpStatus::Optimal;
  }

  int iterations() const override { return qp_ ? static_cast<int>(qp_->results.info.iter) : 0; }

 private:
  std::unique_ptr<proxsuite::proxqp::dense::QP<double>> qp_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> H_, C_;
  Eigen::VectorXd l_, u_;
  bool initialised_ = false;
};

}  // namespace

std::unique_ptr<QpBackend> makeProxqpBackend() { return std::make_unique<ProxqpBackend>(); }

}  // namespace hqp
