// eiquadprog (Goldfarb-Idnani dual active set, EiquadprogFast) behind the
// QpBackend interface. It needs H positive definite and linearly independent
// equalities: equality rows (l == u) are filtered to an independent subset
// (the dropped ones are checked after the solve), bilateral rows become two
// one-sided rows, infinite sides are dropped. Its matrices are sized by the
// number of rows of each kind, so a solve allocates when those counts change
// between calls (e.g. an inequality row becomes an equality); otherwise not.
#include <eiquadprog/eiquadprog-fast.hpp>

#include <cmath>
#include <memory>

#include "hqp/solvers/orthogonal-basis.hpp"
#include "hqp/solvers/qp-backend.hpp"

namespace hqp {
namespace {

class EiquadprogBackend final : public QpBackend {
 public:
  const char* name() const override { return "eiquadprog"; }
  BackendTraits traits() const override { return {false, false, true}; }

  void setup(int vars, int cons, const QpSettings& s) override {
    settings_ = s;
    vars_ = vars;
    basis_.setup(vars);
    eqRows_.resize(cons);
    nEq_ = nIn_ = -1;
    xs_.setZero(vars);
    solver_.setMaxIter(s.maxIterations);
  }

  QpStatus solve(const DenseQp& qp, Eigen::VectorXd& x) override {
    const int M = qp.cons();
    basis_.clear();
    int nEq = 0, nIn = 0;
    for (int i = 0; i < M; ++i) {
      eqRows_[i] = 0;
      if (qp.l[i] == qp.u[i]) {
        if (basis_.add(qp.C.row(i).transpose(), 1e-10)) {
          eqRows_[i] = 1;
          ++nEq;
        } else {
          eqRows_[i] = 2;  // dependent: checked after the solve
        }
      } else {
        nIn += std::isfinite(qp.l[i]) + std::isfinite(qp.u[i]);
      }
    }
    if (nEq != nEq_ || nIn != nIn_) {
      solver_.reset(vars_, nEq, nIn);
      CE_.resize(nEq, vars_);
      ce0_.resize(nEq);
      CI_.resize(nIn, vars_);
      ci0_.resize(nIn);
      nEq_ = nEq;
      nIn_ = nIn;
    }
    int e = 0, c = 0;
    for (int i = 0; i < M; ++i) {
      if (eqRows_[i] == 1) {  // C x - b = 0
        CE_.row(e) = qp.C.row(i);
        ce0_[e++] = -qp.l[i];
      } else if (eqRows_[i] == 0) {
        if (std::isfinite(qp.l[i])) {  // C x - l >= 0
          CI_.row(c) = qp.C.row(i);
          ci0_[c++] = -qp.l[i];
        }
        if (std::isfinite(qp.u[i])) {  // -C x + u >= 0
          CI_.row(c) = -qp.C.row(i);
          ci0_[c++] = qp.u[i];
        }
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
    // Dependent equalities were implied only if they were consistent.
    for (int i = 0; i < M; ++i)
      if (eqRows_[i] == 2) {
        const double r = qp.C.row(i).dot(xs_) - qp.l[i];
        if (std::abs(r) > 1e-7 * (1.0 + std::abs(qp.l[i]))) return QpStatus::Infeasible;
      }
    x = xs_;
    return QpStatus::Optimal;
  }

  int iterations() const override { return solver_.getIteratios(); }

 private:
  QpSettings settings_;
  int vars_ = 0;
  eiquadprog::solvers::EiquadprogFast solver_;
  OrthogonalBasis basis_;
  Eigen::VectorXi eqRows_;
  int nEq_ = -1, nIn_ = -1;
  Eigen::MatrixXd CE_, CI_;
  Eigen::VectorXd ce0_, ci0_, xs_;
};

}  // namespace

std::unique_ptr<QpBackend> makeEiquadprogBackend() { return std::make_unique<EiquadprogBackend>(); }

}  // namespace hqp
