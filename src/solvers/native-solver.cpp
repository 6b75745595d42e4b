#include "hqp/solvers/native-solver.hpp"

#include <Eigen/Householder>
#include <algorithm>
#include <cmath>

namespace hqp {

NativeSolver::NativeSolver(NativeSettings settings) : s_(settings) {}

void NativeSolver::reset() { warm_ = false; }

void NativeSolver::setup(const Hierarchy& shape) {
  n_ = shape.n;
  L_ = static_cast<int>(shape.levels.size());
  rows_.assign(L_, 0);
  off_.assign(L_ + 1, 0);
  for (int k = 0; k < L_; ++k) {
    rows_[k] = shape.levels[k].rows();
    off_[k + 1] = off_[k] + rows_[k];
  }
  M_ = off_[L_];
  levelOf_.resize(M_);
  local_.resize(M_);
  for (int k = 0; k < L_; ++k)
    for (int i = 0; i < rows_[k]; ++i) {
      levelOf_[off_[k] + i] = k;
      local_[off_[k] + i] = i;
    }
  status_.assign(M_, Off);
  keep_.assign(M_, 0);
  recent_.assign(M_, 0);
  act_.assign(M_, 0);
  nAct_.assign(L_, 0);
  perm_.assign(M_, 0);
  rank_.assign(L_, 0);
  rdim_.assign(L_ + 1, 0);
  zOf_.assign(L_ + 1, 0);
  T_.setZero(std::max(n_, 1), std::max(M_, 1));
  tau_.setZero(std::max(M_, 1));
  Z_.assign(L_ + 1, Eigen::MatrixXd::Zero(n_, n_));
  Z_[0].setIdentity();
  W_.setZero(n_, n_);
  S_.setZero(std::max(M_, 1), std::max(n_, 1));
  for (Eigen::VectorXd* v : {&x_, &xStar_, &d_, &g_, &h_}) v->setZero(n_);
  for (Eigen::VectorXd* v : {&target_, &w_, &mu_, &c_, &scale_}) v->setZero(M_);
  work_.setZero(std::max(n_, M_) + 1);
  warm_ = false;
}

double NativeSolver::rowValue(const Hierarchy& h, int row, const Eigen::VectorXd& x) const {
  return h.levels[levelOf_[row]].A.row(local_[row]).dot(x);
}

void NativeSolver::collect(const Hierarchy& h) {
  for (int k = 0; k < L_; ++k) {
    const Level& lv = h.levels[k];
    int cnt = 0;
    for (int i = 0; i < rows_[k]; ++i) {
      const int row = off_[k] + i;
      if (status_[row] == Off) continue;
      act_[off_[k] + cnt++] = row;
      target_[row] = status_[row] == Upper ? lv.upper[i] : lv.lower[i];
    }
    nAct_[k] = cnt;
  }
}

int NativeSolver::qrcp(int k, int r, int a, double tol) {
  auto Mt = T_.block(0, off_[k], r, a);
  int* perm = &perm_[off_[k]];
  for (int j = 0; j < a; ++j) perm[j] = j;
  const int steps = std::min(r, a);
  for (int j = 0; j < steps; ++j) {
    int p = j;
    double best = -1.0;
    for (int c = j; c < a; ++c) {
      const double nrm = Mt.col(c).tail(r - j).squaredNorm();
      if (nrm > best) {
        best = nrm;
        p = c;
      }
    }
    if (std::sqrt(best) <= tol) return j;
    if (p != j) {
      Mt.col(j).swap(Mt.col(p));
      std::swap(perm[j], perm[p]);
    }
    double t, beta;
    Mt.col(j).tail(r - j).makeHouseholderInPlace(t, beta);
    tau_[off_[k] + j] = t;
    Mt(j, j) = beta;
    if (j + 1 < a)
      Mt.block(j, j + 1, r - j, a - j - 1).applyHouseholderOnTheLeft(Mt.col(j).tail(r - j - 1), t, work_.data());
  }
  return steps;
}

void NativeSolver::solveEquality(const Hierarchy& h) {
  xStar_.setZero();
  int r = n_;
  for (int k = 0; k < L_; ++k) {
    rdim_[k] = r;
    rank_[k] = 0;
    zOf_[k + 1] = zOf_[k];
    const int a = nAct_[k];
    if (a == 0 || r == 0) continue;
    const Eigen::MatrixXd& Z = Z_[zOf_[k]];
    const Level& lv = h.levels[k];
    auto Mt = T_.block(0, off_[k], r, a);
    double maxNorm = 0.0;
    for (int j = 0; j < a; ++j) {
      const int row = act_[off_[k] + j];
      Mt.col(j).noalias() = Z.leftCols(r).transpose() * lv.A.row(local_[row]).transpose();
      maxNorm = std::max(maxNorm, scale_[row]);
    }
    const int rho = qrcp(k, r, a, s_.rankTolerance * maxNorm);
    rank_[k] = rho;
    if (rho == 0) continue;
    // Right-hand side in pivot order: target − A x of the rows so far.
    for (int j = 0; j < a; ++j) {
      const int row = act_[off_[k] + perm_[off_[k] + j]];
      c_[j] = target_[row] - lv.A.row(local_[row]).dot(xStar_);
    }
    // M z = c with M = P Rᵀ Qᵀ; y = Qᵀ z = (y1, 0) is the least-norm choice.
    auto y = h_.head(r);
    if (rho == a) {
      y.head(rho) = c_.head(rho);
      Mt.topLeftCorner(rho, rho).triangularView<Eigen::Upper>().transpose().solveInPlace(y.head(rho));
    } else {  // more rows than rank: least squares on Rᵀ (a x rho), by a QR of its own
      auto S = S_.topLeftCorner(a, rho);
      S = Mt.topLeftCorner(rho, a).transpose();
      S.topRows(rho).triangularView<Eigen::StrictlyUpper>().setZero();
      for (int j = 0; j < rho; ++j) {
        double t, beta;
        S.col(j).tail(a - j).makeHouseholderInPlace(t, beta);
        S(j, j) = beta;
        c_.segment(j, a - j).applyHouseholderOnTheLeft(S.col(j).tail(a - j - 1), t, work_.data());
        if (j + 1 < rho)
          S.block(j, j + 1, a - j, rho - j - 1).applyHouseholderOnTheLeft(S.col(j).tail(a - j - 1), t, work_.data());
      }
      y.head(rho) = c_.head(rho);
      S.topLeftCorner(rho, rho).triangularView<Eigen::Upper>().solveInPlace(y.head(rho));
    }
    y.tail(r - rho).setZero();
    for (int j = rho - 1; j >= 0; --j)
      y.tail(r - j).applyHouseholderOnTheLeft(Mt.col(j).tail(r - j - 1), tau_[off_[k] + j], work_.data());
    xStar_.noalias() += Z.leftCols(r) * y;
    if (rho < r) {  // the basis of what is left: Z Q(:, rho:)
      W_.leftCols(r) = Z.leftCols(r);
      for (int j = 0; j < rho; ++j)
        W_.middleCols(j, r - j).applyHouseholderOnTheRight(Mt.col(j).tail(r - j - 1), tau_[off_[k] + j], work_.data());
      Z_[k + 1].leftCols(r - rho) = W_.middleCols(rho, r - rho);
    }
    zOf_[k + 1] = k + 1;
    r -= rho;
  }
  rdim_[L_] = r;
}

void NativeSolver::multipliers(const Hierarchy& h, int k, const Eigen::VectorXd& g) {
  // Σ_{j<k} A_jᵀ μ_j = g, level by level from k − 1 up: the part of g in
  // span(Z_{j−1}) is level j's (rows above vanish there), μ_j = R⁻¹ Qᵀ Zᵀ g
  // through level j's factorization (the basic solution: dependent rows get 0).
  g_ = g;
  for (int j = k - 1; j >= 0; --j) {
    const int a = nAct_[j], rho = rank_[j], r = rdim_[j];
    for (int i = 0; i < a; ++i) mu_[act_[off_[j] + i]] = 0.0;
    if (a == 0 || rho == 0) continue;
    const auto Mt = T_.block(0, off_[j], r, a);
    auto hv = h_.head(r);
    hv.noalias() = Z_[zOf_[j]].leftCols(r).transpose() * g_;
    for (int i = 0; i < rho; ++i)
      hv.tail(r - i).applyHouseholderOnTheLeft(Mt.col(i).tail(r - i - 1), tau_[off_[j] + i], work_.data());
    Mt.topLeftCorner(rho, rho).triangularView<Eigen::Upper>().solveInPlace(hv.head(rho));
    const Level& lv = h.levels[j];
    for (int i = 0; i < rho; ++i) {
      const int row = act_[off_[j] + perm_[off_[j] + i]];
      mu_[row] = hv[i];
      g_.noalias() -= hv[i] * lv.A.row(local_[row]).transpose();
    }
  }
}

bool NativeSolver::release(const Hierarchy& h) {
  for (int k = 0; k < L_; ++k)
    for (int j = 0; j < nAct_[k]; ++j) {
      const int row = act_[off_[k] + j];
      w_[row] = target_[row] - rowValue(h, row, x_);
    }
  auto tight = [&](int row) { return std::abs(w_[row]) <= s_.feasibilityTolerance * (1.0 + std::abs(target_[row])); };
  for (int k = 0; k <= L_; ++k) {
    if (k < L_) {  // the level's own rows: over-satisfied ones leave
      int worst = -1;
      double most = 0.0;
      for (int j = 0; j < nAct_[k]; ++j) {
        const int row = act_[off_[k] + j];
        const double tol = s_.multiplierTolerance * 1e-3 * (1.0 + std::abs(target_[row]));
        const double over = status_[row] == Lower ? -w_[row] : status_[row] == Upper ? w_[row] : 0.0;
        if (over > tol && over > most && !keep_[row]) {
          most = over;
          worst = row;
        }
      }
      if (worst >= 0) {
        // Inside its interval it leaves; past the other bound it moves there.
        const Level& lv = h.levels[k];
        const int i = local_[worst];
        const double v = target_[worst] - w_[worst];
        const double tolOther = s_.feasibilityTolerance;
        recent_[worst] = 1;
        if (status_[worst] == Lower && v > lv.upper[i] + tolOther * (1.0 + std::abs(lv.upper[i])))
          status_[worst] = Upper;
        else if (status_[worst] == Upper && v < lv.lower[i] - tolOther * (1.0 + std::abs(lv.lower[i])))
          status_[worst] = Lower;
        else
          status_[worst] = Off;
        return true;
      }
    }
    if (k == 0) continue;
    // Only tight inequality rows above can be released for level k: none, no multipliers needed.
    bool candidates = false;
    for (int j = 0; j < k && !candidates; ++j)
      for (int i = 0; i < nAct_[j] && !candidates; ++i) {
        const int row = act_[off_[j] + i];
        candidates = status_[row] != Equal && !keep_[row] && tight(row);
      }
    if (!candidates) continue;
    // The gradient of level k's objective (or of ½‖x‖² after the last level).
    Eigen::VectorXd& grad = d_;
    if (k < L_) {
      grad.setZero();
      const Level& lv = h.levels[k];
      for (int j = 0; j < nAct_[k]; ++j) {
        const int row = act_[off_[k] + j];
        grad.noalias() -= w_[row] * lv.A.row(local_[row]).transpose();
      }
    } else {
      grad = x_;
    }
    const double gnorm = grad.norm();
    if (gnorm == 0.0) continue;
    multipliers(h, k, grad);
    const double tol = s_.multiplierTolerance * (1.0 + gnorm);
    int worst = -1;
    double most = 0.0;
    for (int j = 0; j < k; ++j)
      for (int i = 0; i < nAct_[j]; ++i) {
        const int row = act_[off_[j] + i];
        if (status_[row] == Equal || !tight(row)) continue;  // equalities and saturated rows stay
        const double wrong = status_[row] == Lower ? -mu_[row] : mu_[row];
        if (wrong > tol && wrong > most && !keep_[row]) {
          most = wrong;
          worst = row;
        }
      }
    if (worst >= 0) {
      recent_[worst] = 1;
      status_[worst] = Off;
      return true;
    }
  }
  return false;
}

SolveStatus NativeSolver::solve(const Hierarchy& h, HierarchySolution& out) {
  bool same = h.n == n_ && static_cast<int>(h.levels.size()) == L_;
  for (int k = 0; same && k < L_; ++k) same = h.levels[k].rows() == rows_[k];
  if (!same) setup(h);
  out.resize(n_, L_);
  // Row kinds, scales; the working set kept from the last solve where it still fits.
  const bool warm = warm_ && s_.warmStart && x_.allFinite();
  if (!warm) x_.setZero();
  for (int k = 0; k < L_; ++k) {
    const Level& lv = h.levels[k];
    for (int i = 0; i < rows_[k]; ++i) {
      const int row = off_[k] + i;
      scale_[row] = lv.A.row(i).norm();
      const double lo = lv.lower[i], up = lv.upper[i];
      signed char& st = status_[row];
      switch (rowKind(lo, up)) {
        case RowKind::Free: st = Off; break;
        case RowKind::Equality: st = Equal; break;
        case RowKind::Inequality:
          if (!warm || st == Equal || (st == Lower && std::isinf(lo)) || (st == Upper && std::isinf(up))) st = Off;
          break;
      }
    }
  }
  // Off rows violated at the start join the working set.
  for (int row = 0; row < M_; ++row) {
    if (status_[row] != Off) continue;
    const Level& lv = h.levels[levelOf_[row]];
    const int i = local_[row];
    const double v = rowValue(h, row, x_);
    if (v < lv.lower[i] - s_.feasibilityTolerance * (1.0 + std::abs(lv.lower[i])))
      status_[row] = Lower;
    else if (v > lv.upper[i] + s_.feasibilityTolerance * (1.0 + std::abs(lv.upper[i])))
      status_[row] = Upper;
  }
  const int maxIt = s_.maxIterations > 0 ? s_.maxIterations : 50 + 4 * (M_ + n_);
  std::fill(keep_.begin(), keep_.end(), 0);
  std::fill(recent_.begin(), recent_.end(), 0);
  SolveStatus status = SolveStatus::Optimal;
  int it = 0;
  for (;;) {
    collect(h);
    solveEquality(h);
    d_ = xStar_ - x_;
    double step = 1.0;
    int block = -1;
    signed char blockAs = Off;
    for (int row = 0; row < M_; ++row) {
      if (status_[row] != Off) continue;
      const Level& lv = h.levels[levelOf_[row]];
      const int i = local_[row];
      const double ad = lv.A.row(i).dot(d_);
      if (ad == 0.0) continue;
      const double v = lv.A.row(i).dot(x_);
      if (ad < 0.0 && std::isfinite(lv.lower[i])) {
        const double t = std::max(0.0, (lv.lower[i] - v) / ad);
        if (t < step) {
          step = t;
          block = row;
          blockAs = Lower;
        }
      } else if (ad > 0.0 && std::isfinite(lv.upper[i])) {
        const double t = std::max(0.0, (lv.upper[i] - v) / ad);
        if (t < step) {
          step = t;
          block = row;
          blockAs = Upper;
        }
      }
    }
    const double move = d_.norm(), negligible = 1e-12 * (1.0 + x_.norm());
    const bool tiny = step <= 1e-6 || step * move <= negligible;
    // x stays (the working set changed where a dependent row takes over): no
    // step, so no blocking from rounding noise; look for the next release.
    if (move <= negligible) block = -1;
    if (block >= 0) {
      if (tiny) {
        // A row released since the last real progress blocks (almost) at
        // once: its multiplier was no real descent direction (rows dependent
        // across levels make the basic multipliers ambiguous, rounding does
        // the rest). It stays until x makes real progress.
        if (recent_[block]) keep_[block] = 1;
      } else {
        std::fill(keep_.begin(), keep_.end(), 0);
        std::fill(recent_.begin(), recent_.end(), 0);
      }
      x_.noalias() += step * d_;
      status_[block] = blockAs;
    } else {
      x_ = xStar_;
      if (!release(h)) break;
    }
    if (++it >= maxIt) {
      status = SolveStatus::IterationLimit;
      break;
    }
  }
  lastIterations_ = it;
  if (!x_.allFinite()) {
    status = SolveStatus::NumericalFailure;
    x_.setZero();
  }
  warm_ = status != SolveStatus::NumericalFailure;
  out.x = x_;
  const LevelStatus ls = status == SolveStatus::Optimal          ? LevelStatus::Optimal
                         : status == SolveStatus::IterationLimit ? LevelStatus::IterationLimit
                                                                 : LevelStatus::NumericalFailure;
  for (int k = 0; k < L_; ++k) {
    out.levels[k].residual = residual(h.levels[k], x_);
    out.levels[k].rank = rank_[k];
    out.levels[k].status = rows_[k] == 0 ? LevelStatus::Empty : ls;
  }
  if (status == SolveStatus::Optimal && h.hasHardLevel()) {
    const Level& hard = h.levels[0];
    double scale = 1.0;
    for (int i = 0; i < hard.rows(); ++i)
      for (double b : {hard.lower[i], hard.upper[i]})
        if (std::isfinite(b)) scale = std::max(scale, 1.0 + std::abs(b));
    if (out.levels[0].residual > s_.hardTolerance * scale) status = SolveStatus::HardInfeasible;
  }
  out.status = status;
  out.qpSolves = 1;
  out.levelSolves = 1;
  out.iterations = it;
  return status;
}

}  // namespace hqp
