// qpOASES (the paper's solver, online active set) behind the QpBackend
// interface. SQProblem, since C changes between calls; hot-started from the
// previous active set when warmStart is on, cold (init) otherwise or after a
// failure. qpOASES takes row-major arrays, copied into buffers sized at setup.
#include <qpOASES.hpp>

#include <cmath>
#include <memory>

#include "hqp/solvers/qp-backend.hpp"

namespace hqp {
namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class QpoasesBackend final : public QpBackend {
 public:
  const char* name() const override { return "qpoases"; }
  // SQProblem::hotstart with new matrices re-wraps them in heap-allocated
  // matrix objects, so a solve allocates.
  BackendTraits traits() const override { return {true, false, false}; }

  void setup(int vars, int cons, const QpSettings& s) override {
    settings_ = s;
    vars_ = vars;
    cons_ = cons;
    H_.setZero(vars, vars);
    C_.setZero(cons, vars);
    l_.setZero(cons);
    u_.setZero(cons);
    xs_.setZero(vars);
    started_ = false;
    iterations_ = 0;
  }

  QpStatus solve(const DenseQp& qp, Eigen::VectorXd& x) override {
    H_ = qp.H;
    C_ = qp.C;
    l_ = qp.l.cwiseMax(-qpOASES::INFTY);
    u_ = qp.u.cwiseMin(qpOASES::INFTY);
    qpOASES::int_t nwsr = maxWorkingSetChanges();
    qpOASES::returnValue rv;
    if (started_ && settings_.warmStart) {
      rv = qp_->hotstart(H_.data(), qp.g.data(), C_.data(), nullptr, nullptr, l_.data(), u_.data(), nwsr);
      if (rv != qpOASES::SUCCESSFUL_RETURN && rv != qpOASES::RET_MAX_NWSR_REACHED) {
        // A failed hot start (a degenerate working set carried over) is
        // retried from scratch before anything is reported.
        fresh();
        nwsr = maxWorkingSetChanges();
        rv = qp_->init(H_.data(), qp.g.data(), C_.data(), nullptr, nullptr, l_.data(), u_.data(), nwsr);
      }
    } else {
      // A fresh problem for every cold start: SQProblem::reset() followed by
      // init() fails on this qpOASES build (RET_INIT_FAILED_HOTSTART).
      fresh();
      rv = qp_->init(H_.data(), qp.g.data(), C_.data(), nullptr, nullptr, l_.data(), u_.data(), nwsr);
    }
    iterations_ = static_cast<int>(nwsr);
    if (rv != qpOASES::SUCCESSFUL_RETURN) {
      started_ = false;
      if (rv == qpOASES::RET_MAX_NWSR_REACHED) return QpStatus::IterationLimit;
      if (qp_->isInfeasible() || rv == qpOASES::RET_INIT_FAILED_INFEASIBILITY ||
          rv == qpOASES::RET_HOTSTART_STOPPED_INFEASIBILITY)
        return QpStatus::Infeasible;
      return QpStatus::NumericalFailure;
    }
    started_ = true;
    qp_->getPrimalSolution(xs_.data());
    if (!xs_.allFinite()) {
      started_ = false;
      return QpStatus::NumericalFailure;
    }
    x = xs_;
    return QpStatus::Optimal;
  }

  int iterations() const override { return iterations_; }

 private:
  void fresh() {
    qp_ = std::make_unique<qpOASES::SQProblem>(vars_, cons_, qpOASES::HST_SEMIDEF);
    qpOASES::Options opt;
    opt.setToDefault();
    opt.printLevel = qpOASES::PL_NONE;
    opt.enableRegularisation = qpOASES::BT_TRUE;
    opt.terminationTolerance = std::max(settings_.tolerance, 1e-12);
    qp_->setOptions(opt);
  }

  qpOASES::int_t maxWorkingSetChanges() const { return settings_.maxIterations > 0 ? settings_.maxIterations : 10000; }

  QpSettings settings_;
  int vars_ = 0, cons_ = 0;
  std::unique_ptr<qpOASES::SQProblem> qp_;
  RowMajor H_, C_;
  Eigen::VectorXd l_, u_, xs_;
  bool started_ = false;
  int iterations_ = 0;
};

}  // namespace

std::unique_ptr<QpBackend> makeQpoasesBackend() { return std::make_unique<QpoasesBackend>(); }

}  // namespace hqp
