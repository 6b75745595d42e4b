// eiquadprog (Goldfarb-Idnani dual active set, EiquadprogFast) behind the
// QpBackend interface. It needs H positive definite (the cascade regularises).
// Every row l <= C x <= u becomes the two one-sided rows C x - l >= 0 and
// u - C x >= 0 (an infinite side becomes the inert row 0 x + 1 >= 0), so an
// equality is a pair of opposite inequalities and the solver's sizes never
// change: nothing is allocated after setup(). The dual method adds only
// violated rows, so dependent rows (duplicates, equalities implied by
// others) are harmless, unlike eiquadprog's equality block, which must be
// linearly independent.
//
// Those rows are first cleaned: eiquadprog counts only primal steps against
// its iteration limit, and its dual-step loop can cycle without end on
// degenerate input (a hard level with a duplicated row, for one). Each row is scaled to unit norm, rows parallel to an
// earlier row are merged into it (bounds intersected), zero rows are checked and dropped.
#include <eiquadprog/eiquadprog-fast.hpp>

#include <algorithm>
#include <cmath>
#include <memory>

#include "hqp/solvers/qp-backend.hpp"

namespace hqp {
namespace {

class EiquadprogBackend final : public QpBackend {
 public:
  const char* name() const override { return "eiquadprog"; }
  BackendTraits traits() const override { return {false, true, true, true}; }

  void setup(int vars, int cons, const QpSettings& s) override {
    solver_.reset(vars, 0, 2 * cons);
    solver_.setMaxIter(s.maxIterations > 0 ? s.maxIterations : 10000);
    CE_.setZero(0, vars);
    ce0_.setZero(0);
    CI_.setZero(2 * cons, vars);
    ci0_.setZero(2 * cons);
    xs_.setZero(vars);
    N_.setZero(cons, vars);
    nl_.setZero(cons);
    nu_.setZero(cons);
    key_.setZero(cons);
    probe_ =
        Eigen::VectorXd::LinSpaced(vars, 1.0, 2.0).cwiseSqrt();  // a fixed direction no row is likely orthogonal to
  }

  QpStatus solve(const DenseQp& qp, Eigen::VectorXd& x) override {
    const int M = qp.cons();
    int kept = 0;
    for (int i = 0; i < M; ++i) {
      double lo = qp.l[i], up = qp.u[i];
      if (std::isinf(lo) && std::isinf(up)) continue;
      const double norm = qp.C.row(i).norm();
      if (!(norm > 0.0)) {  // 0 x within [l, u], or no x is
        const double tol = kMergeTol * (1.0 + std::max(std::isfinite(lo) ? std::abs(lo) : 0.0,
                                                       std::isfinite(up) ? std::abs(up) : 0.0));
        if (lo > tol || up < -tol) return QpStatus::Infeasible;
        continue;
      }
      N_.row(kept) = qp.C.row(i) / norm;
      lo /= norm;
      up /= norm;
      const double key = N_.row(kept).dot(probe_);
      int j = 0;
      double sign = 1.0;
      for (; j < kept; ++j) {  // an earlier row along the same line?
        if (std::abs(std::abs(key_[j]) - std::abs(key)) > 1e-9 * (1.0 + std::abs(key))) continue;
        sign = key_[j] * key >= 0.0 ? 1.0 : -1.0;
        if ((N_.row(j) - sign * N_.row(kept)).cwiseAbs().maxCoeff() <= kParallelTol) break;
      }
      if (j == kept) {
        key_[kept] = key;
        nl_[kept] = lo;
        nu_[kept] = up;
        ++kept;
        continue;
      }
      if (sign < 0.0) {  // -n x within [l, u]: n x within [-u, -l]
        const double t = lo;
        lo = -up;
        up = -t;
      }
      nl_[j] = std::max(nl_[j], lo);
      nu_[j] = std::min(nu_[j], up);
      if (nl_[j] > nu_[j]) {  // equal up to rounding (rows fixed at one point), or truly in conflict
        if (nl_[j] - nu_[j] > kMergeTol * (1.0 + std::abs(nl_[j]))) return QpStatus::Infeasible;
        nl_[j] = nu_[j] = 0.5 * (nl_[j] + nu_[j]);
      }
    }
    for (int i = 0; i < M; ++i) {
      if (i < kept && std::isfinite(nl_[i])) {  // N x - l >= 0
        CI_.row(2 * i) = N_.row(i);
        ci0_[2 * i] = -nl_[i];
      } else {
        CI_.row(2 * i).setZero();
        ci0_[2 * i] = 1.0;
      }
      if (i < kept && std::isfinite(nu_[i])) {  // u - N x >= 0
        CI_.row(2 * i + 1) = -N_.row(i);
        ci0_[2 * i + 1] = nu_[i];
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
  static constexpr double kParallelTol = 1e-12;  // unit rows this close are one row
  static constexpr double kMergeTol = 1e-9;      // bounds this far apart (relative) still meet
  eiquadprog::solvers::EiquadprogFast solver_;
  Eigen::MatrixXd CE_, CI_;
  Eigen::VectorXd ce0_, ci0_, xs_;
  Eigen::MatrixXd N_;              // the cleaned rows, unit norm
  Eigen::VectorXd nl_, nu_, key_;  // their bounds, and each row's product with probe_
  Eigen::VectorXd probe_;
};

}  // namespace

std::unique_ptr<QpBackend> makeEiquadprogBackend() { return std::make_unique<EiquadprogBackend>(); }

}  // namespace hqp
