// ProxQP (dense) behind the QpBackend interface. All rows go in as
// l <= C x <= u (equalities as l == u), so sizes never change after setup.
// Its answers are polished (the equality QP of the rows its multipliers
// hold, solved directly) and verified before they count as optimal; an
// unverified one must at least be complementary to 1e-5.
#include <proxsuite/proxqp/dense/dense.hpp>

#include <Eigen/LU>

#include <cmath>
#include <memory>

#include "hqp/solvers/qp-backend.hpp"

namespace hqp {
namespace {

constexpr double kBig = 1e20;              // ProxQP's stand-in for an infinite bound
constexpr double kComplementarity = 1e-5;  // relative, on |z_i| x (distance to its bound)
constexpr double kKktRegularization = 1e-13;
constexpr double kPolishTolerance = 1e-9;  // feasibility and multiplier signs of a polished answer

class ProxqpBackend final : public QpBackend {
 public:
  const char* name() const override { return "proxqp"; }
  BackendTraits traits() const override { return {true, true, false}; }

  void setup(int vars, int cons, const QpSettings& s) override {
    qp_ = std::make_unique<proxsuite::proxqp::dense::QP<double>>(vars, 0, cons);
    auto& st = qp_->settings;
    st.eps_abs = s.tolerance;
    st.eps_rel = 0.0;
    // Bounded: a degenerate level QP otherwise runs for seconds; an answer
    // at the bound is kept when its polished form is verified optimal.
    st.max_iter = s.maxIterations > 0 ? s.maxIterations : 300;
    st.max_iter_in = 200;
    st.verbose = false;
    st.compute_timings = false;
    st.initial_guess = s.warmStart ? proxsuite::proxqp::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT
                                   : proxsuite::proxqp::InitialGuessStatus::NO_INITIAL_GUESS;
    H_.setZero(vars, vars);
    C_.setZero(cons, vars);
    l_.setZero(cons);
    u_.setZero(cons);
    kkt_.setZero(vars + cons, vars + cons);
    rhs_.setZero(vars + cons);
    sol_.setZero(vars + cons);
    res_.setZero(vars + cons);
    corr_.setZero(vars + cons);
    lu_ = Eigen::PartialPivLU<Eigen::MatrixXd>(vars + cons);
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
                  proxsuite::nullopt, proxsuite::nullopt, proxsuite::nullopt, true);
    }
    qp_->solve();
    using proxsuite::proxqp::QPSolverOutput;
    switch (qp_->results.info.status) {
      case QPSolverOutput::PROXQP_SOLVED: break;
      case QPSolverOutput::PROXQP_MAX_ITER_REACHED:  // its multipliers may still show the optimal rows
        if (qp_->results.x.allFinite() && qp_->results.z.allFinite() && polish(qp)) {
          x = sol_.head(qp.vars());
          return QpStatus::Optimal;
        }
        return QpStatus::IterationLimit;
      case QPSolverOutput::PROXQP_PRIMAL_INFEASIBLE:
      case QPSolverOutput::PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE: return QpStatus::Infeasible;
      default: return QpStatus::NumericalFailure;
    }
    if (!qp_->results.x.allFinite()) return QpStatus::NumericalFailure;
    if (polish(qp)) {
      x = sol_.head(qp.vars());
      return QpStatus::Optimal;
    }
    if (!complementary(qp)) return QpStatus::NumericalFailure;
    x = qp_->results.x;
    return QpStatus::Optimal;
  }

  // ProxQP stops on small primal and dual residuals; a point whose
  // multipliers sit on rows that are not at the bound they push (not
  // complementary) passes them and is not optimal. Its duality-gap test does
  // not serve here: the stand-ins for infinite bounds (1e20) swamp the gap.
  // A multiplier z_i > 0 pushes row i down from its upper bound, z_i < 0 up
  // from its lower one; |z_i| times the distance to that bound must vanish.
  bool complementary(const DenseQp& qp) const {
    const auto& z = qp_->results.z;
    const Eigen::VectorXd& x = qp_->results.x;
    double zmax = 0.0;
    for (Eigen::Index i = 0; i < z.size(); ++i) zmax = std::max(zmax, std::abs(z[i]));
    for (Eigen::Index i = 0; i < z.size(); ++i) {
      if (std::abs(z[i]) <= kComplementarity * (1.0 + zmax)) continue;  // no push to speak of
      const double bound = z[i] > 0.0 ? qp.u[i] : qp.l[i];
      if (!std::isfinite(bound)) return false;  // pushing against no bound at all
      const double a = qp.C.row(i).dot(x);
      const double gap = std::abs(z[i]) * std::abs(a - bound);
      if (gap > kComplementarity * (1.0 + zmax) * (1.0 + std::abs(bound))) return false;
    }
    return true;
  }

  // ProxQP's answer is accurate to its tolerance on the scaled problem only
  // (1e-4 and worse on degenerate level QPs). Polishing: the rows its
  // multipliers push (and every equality) held at their bounds, the KKT
  // system of that equality QP solved directly (a fixed-size matrix: rows
  // not held are identity rows, so nothing allocates), kept only if it is
  // feasible and every multiplier pushes the right way, i.e. it is the
  // optimum of the QP itself.
  bool polish(const DenseQp& qp) {
    const int N = qp.vars(), M = qp.cons();
    const auto& z = qp_->results.z;
    double zmax = 0.0;
    for (int i = 0; i < M; ++i) zmax = std::max(zmax, std::abs(z[i]));
    kkt_.setZero();
    kkt_.topLeftCorner(N, N) = qp.H;
    rhs_.head(N) = -qp.g;
    for (int i = 0; i < M; ++i) {
      const bool equality = qp.l[i] == qp.u[i];
      const bool pushed = std::abs(z[i]) > kComplementarity * (1.0 + zmax);
      const double bound = equality ? qp.l[i] : z[i] > 0.0 ? qp.u[i] : qp.l[i];
      if ((equality || pushed) && std::isfinite(bound)) {
        kkt_.block(N + i, 0, 1, N) = qp.C.row(i);
        kkt_.block(0, N + i, N, 1) = qp.C.row(i).transpose();
        kkt_(N + i, N + i) = -kKktRegularization;  // dependent held rows stay solvable
        rhs_[N + i] = bound;
      } else {
        kkt_(N + i, N + i) = 1.0;  // not held: its multiplier is 0
        rhs_[N + i] = 0.0;
      }
    }
    lu_.compute(kkt_);
    sol_ = lu_.solve(rhs_);
    res_.noalias() = kkt_ * sol_;  // one step of refinement
    res_ = rhs_ - res_;
    corr_ = lu_.solve(res_);
    sol_ += corr_;
    if (!sol_.allFinite()) return false;
    // H z + g + C^T lambda = 0: lambda_i >= 0 pushes down from u_i, <= 0 up from l_i.
    for (int i = 0; i < M; ++i) {
      const double a = qp.C.row(i).dot(sol_.head(N)), lam = sol_[N + i];
      const double tol = kPolishTolerance * (1.0 + std::abs(a));
      if (a < qp.l[i] - tol || a > qp.u[i] + tol) return false;
      if (qp.l[i] != qp.u[i] && kkt_(N + i, N + i) != 1.0) {
        const bool atUpper = z[i] > 0.0;
        if (atUpper ? lam < -kPolishTolerance * (1.0 + zmax) : lam > kPolishTolerance * (1.0 + zmax)) return false;
      }
    }
    return true;
  }

  int iterations() const override { return qp_ ? static_cast<int>(qp_->results.info.iter) : 0; }

 private:
  std::unique_ptr<proxsuite::proxqp::dense::QP<double>> qp_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> H_, C_;
  Eigen::VectorXd l_, u_;
  Eigen::MatrixXd kkt_;  // polishing
  Eigen::VectorXd rhs_, sol_, res_, corr_;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu_;
  bool initialised_ = false;
};

}  // namespace

std::unique_ptr<QpBackend> makeProxqpBackend() { return std::make_unique<ProxqpBackend>(); }

}  // namespace hqp
