// eiquadprog (Goldfarb-Idnani dual active set, EiquadprogFast) behind the
// QpBackend interface. It needs H positive definite (the cascade regularises).
// Every row l <= C x <= u becomes the two one-sided rows C x - l >= 0 and
// u - C x >= 0 (an infinite side becomes the inert row 0 x + 1 >= 0), so an
// equality is a pair of opposite inequalities and the solver's sizes never
// change: nothing is allocated after setup(). The dual method adds only
// violated rows, so dependent rows (duplicates, equalities implied by
// others) are harmless, unlike eiquadprog's equality block, which must be
// linearly independent.
#include <eiquadprog/eiquadprog-fast.hpp>

#include <cmath>
#include <memory>

#include "hqp/solvers/qp-backend.hpp"

namespace hqp {
namespace {

class EiquadprogBackend final : public QpBackend {
 public:
  const char* name() const override { return "eiquadprog"; }
  BackendTraits traits() const override { return {false, true, true}; }

  void setup(int vars, int cons, const QpSettings& s) override {
    solver_.reset(vars, 0, 2 * cons);
    solver_.setMaxIter(s.maxIterations);
    CE_.setZero(0, vars);
    ce0_.setZero(0);
    CI_.setZero(2 * cons, vars);
    ci0_.setZero(2 * cons);
    xs_.setZero(vars);
  }

  QpStatus solve(const DenseQp& qp, Eigen::VectorXd& x) override {
    const int M = qp.cons();
    for (int i = 0; i < M; ++i) {
      if (std::isfinite(qp.l[i])) {  // C x - l >= 0
        CI_.row(2 * i) = qp.C.row(i);
        ci0_[2 * i] = -qp.l[i];
      } else {
        CI_.row(2 * i).setZero();
        ci0_[2 * i] = 1.0;
      }
      if (std::isfinite(qp.u[i])) {  // u - C x >= 0
        CI_.row(2 * i + 1) = -qp.C.row(i);
        ci0_[2 * i + 1] = qp.u[i];
      } else {
        CI_.row(2 * i + 1).setZero();
        ci0_[2 * i + 1] = 1.0;
      }
    }
    const auto st = solver_.solve_quadprog(qp.H, qp.g, CE_, ce0_, CI_, ci0_, xs_);
    switch (st) {
      case eiquadprog::solvers::EIQUADPROG_FAST_OPTIMAL: break;
      case eiquadprog::solvers::EIQUADPROG_FAST_INFEASIBLE: return QpStatus::Infeasible;
      case eiquadprog::solvers::EIQUADPROG_FAST_MAX_ITER_REACHED: return QpStatus::IterationLimit;
      default: return QpStatus::NumericalFailure;
    }
    if (!xs_.allFinite()) return QpStatus::NumericalFailure;
    x = xs_;
    return QpStatus::Optimal;
  }

  int iterations() const override { return solver_.getIteratios(); }

 private:
  eiquadprog::solvers::EiquadprogFast solver_;
  Eigen::MatrixXd CE_, CI_;
  Eigen::VectorXd ce0_, ci0_, xs_;
};

}  // namespace

std::unique_ptr<QpBackend> makeEiquadprogBackend() { return std::make_unique<EiquadprogBackend>(); }

}  // namespace hqp
