// The native solver's optimality check at a full step: rows that leave
// (over-satisfied, or a wrong-signed multiplier below), and the cone test
// where the multipliers are not unique.
#include "native-impl.hpp"

#include "../householder.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hqp {
HQP_MULTIVERSION void NativeSolver::Impl::multipliers(int k, const Eigen::VectorXd& g, bool coordinates) {
  // Σ_{j<k} A_jᵀ μ_j = g, level by level from k − 1 up: the part of g in
  // span(Z_{j−1}) is level j's (rows above vanish there), μ_j = R⁻¹ Qᵀ Zᵀ g
  // through level j's factorization (the basic solution: dependent rows get 0).
  // Without explicitZ_ in coordinates (native-impl.hpp): g's coordinates
  // once, then level j's part is its block, and A_jᵀ μ_j leaves the blocks
  // above as its rows' columns of Up_ say.
  namespace hh = householder;
  const int ldT = static_cast<int>(T_.rows());
  g_ = g;
  double* hv = h_.data();
  if (!explicitZ_) {
    if (coordinates) {
      std::copy(gHat_.data(), gHat_.data() + (n_ - rdim_[k]), g_.data());
    } else {
      projectDown(k, g_.data(), n_, 1);
      gHat_ = g_;
    }
    for (int j = k - 1; j >= 0; --j) {
      const int a = nAct_[j], rho = rank_[j], up = n_ - rdim_[j];
      for (int i = 0; i < a; ++i) mu_[act_[off_[j] + i]] = 0.0;
      if (a == 0 || rho == 0) continue;
      const double* Mt = T_.data() + static_cast<long>(off_[j]) * ldT;
      hh::solveUpper(Mt, ldT, rho, g_.data() + up, hv);  // R μ = the block
      for (int i = 0; i < rho; ++i) {
        const int p = off_[j] + perm_[off_[j] + i];
        mu_[act_[p]] = hv[i];
        const double* u = Up_.data() + static_cast<long>(p) * n_;
        for (int l = 0; l < up; ++l) g_[l] -= hv[i] * u[l];
      }
    }
    return;
  }
  for (int j = k - 1; j >= 0; --j) {
    const int a = nAct_[j], rho = rank_[j], r = rdim_[j];
    for (int i = 0; i < a; ++i) mu_[act_[off_[j] + i]] = 0.0;
    if (a == 0 || rho == 0) continue;
    const double* Mt = T_.data() + static_cast<long>(off_[j]) * ldT;
    toNullSpace(j, g_.data(), hv);  // Zᵀ g
    for (int i = 0; i < rho; ++i)
      hh::applyLeft(hv + i, r, r - i, 1, Mt + static_cast<long>(i) * ldT + i + 1, tau_[off_[j] + i]);
    for (int i = rho - 1; i >= 0; --i) {  // R μ = (Qᵀ Zᵀ g)_1
      double v = hv[i];
      for (int l = i + 1; l < rho; ++l) v -= Mt[i + static_cast<long>(l) * ldT] * hv[l];
      hv[i] = v / Mt[i + static_cast<long>(i) * ldT];
    }
    for (int i = 0; i < rho; ++i) {
      const int row = act_[off_[j] + perm_[off_[j] + i]];
      mu_[row] = hv[i];
      g_.noalias() -= hv[i] * Ar_.row(row).transpose();
    }
  }
}

void NativeSolver::Impl::noteRelease(int row) {
  releasedRow_ = row;
  releasedFrom_ = status_[row];
  releasedRecent_ = recent_[row];
  recent_[row] = 1;
}

int NativeSolver::Impl::scanSingle(int row) const {
  const double* a = Ar_.data() + static_cast<long>(row) * n_;
  int at = -1;
  for (int c = 0; c < n_; ++c)
    if (a[c] != 0.0) {
      if (at >= 0) return single_[row] = -1;
      at = c;
    }
  return single_[row] = at;
}

void NativeSolver::Impl::findHeldRows() {
  // The variables of the tight rows on at most kHeldSupport of them (denser
  // rows are left to the multipliers), then the first level keeping each
  // alone, then each such row's first level held. release() checks levels
  // up to determined_ only: the rows of the levels above it are all it asks
  // about, and only their rows can keep one of them for a level it checks.
  const int checked = std::min(L_, determined_);
  int vars = 0;
  bool cleared = false;  // keptOn_: L_ + 1 (no tight row's variable) until a tight row is seen
  for (int k = 0; k < checked; ++k)
    for (int j = 0; j < nAct_[k]; ++j) {
      const int row = act_[off_[k] + j];
      if (!tightInequality(row)) continue;
      if (!cleared) std::fill(keptOn_.begin(), keptOn_.end(), L_ + 1);
      cleared = true;
      heldFrom_[row] = L_ + 1;
      const double* a = Ar_.data() + static_cast<long>(row) * n_;
      int* on = heldSupport_.data() + static_cast<long>(row) * kHeldSupport;
      int count = 0;
      if (singleRow(row) >= 0) {  // a bound: its variable known
        on[0] = singleRow(row);
        count = 1;
      } else {
        for (int c = 0; c < n_ && count <= kHeldSupport; ++c)
          if (a[c] != 0.0) {
            if (count < kHeldSupport) on[count] = c;
            ++count;
          }
      }
      if (count == 0 || count > kHeldSupport) continue;
      heldFrom_[row] = -count;  // its support, to look at below
      for (int i = 0; i < count; ++i) {
        const int c = on[i];
        if (keptOn_[c] == L_) continue;  // listed already
        heldVars_[vars++] = c;
        keptOn_[c] = L_;
      }
    }
  if (vars == 0) return;
  int open = vars;  // variables still without a keeping row
  for (int k = 0; k < checked && open > 0; ++k)
    for (int j = 0; j < nAct_[k]; ++j) {
      const int row = act_[off_[k] + j];
      if (tightInequality(row)) continue;
      // A row on one variable has no other nonzero: the first listed
      // variable it is nonzero on is the only one to look at.
      const double* a = Ar_.data() + static_cast<long>(row) * n_;
      for (int v = 0; v < vars; ++v) {
        const int c = heldVars_[v];
        if (a[c] == 0.0) continue;
        if (keptOn_[c] == L_ && singleRow(row) == c) {
          keptOn_[c] = k;
          --open;
        }
        break;
      }
    }
  for (int k = 0; k < checked; ++k)
    for (int j = 0; j < nAct_[k]; ++j) {
      const int row = act_[off_[k] + j];
      if (!tightInequality(row) || heldFrom_[row] >= 0) continue;
      const int* on = heldSupport_.data() + static_cast<long>(row) * kHeldSupport;
      int from = 0;
      for (int i = 0; i < -heldFrom_[row]; ++i) from = std::max(from, keptOn_[on[i]] + 1);
      heldFrom_[row] = from;
    }
}

HQP_MULTIVERSION bool NativeSolver::Impl::release(const Hierarchy& h) {
  for (int k = 0; k < L_; ++k)
    for (int j = 0; j < nAct_[k]; ++j) {
      const int row = act_[off_[k] + j];
      w_[row] = target_[row] - rowValue(row, x_);
    }
  roundoff_ = 1e-14 * x_.norm();
  auto tight = [&](int row) { return std::abs(w_[row]) <= tightTol(row); };
  findHeldRows();
  // verified_: the leading levels this check found optimal (a level where a
  // kept row would have left, doubt_, is not counted).
  doubt_ = L_;
  // Below a level that fixes x (determined_), nothing can change x: no checks.
  // fixedAbove: the cone test found x fixed by the non-tight working rows
  // above some level (equalities and rows held at a slack, which releasing
  // tight rows leaves as they are): no release helps any level below it.
  bool fixedAbove = false;
  coneK_ = -1;                // the cone test's basis starts over (at its first use)
  depK_ = 0;                  // and so do coneByDependence's steps
  mulK_ = mulM_ = mulD_ = 0;  // and coneByMultipliers' dependencies
  mulFailed_ = false;
  depM_ = 0;
  depRowsAbove_ = 0;
  depBig_ = 0.0;
  const double xnorm = x_.norm();
  for (int k = 0; k <= std::min(L_, determined_); ++k) {
    verified_ = std::min(k, doubt_);
    if (k < L_) {  // the level's own rows: over-satisfied ones leave
      int worst = -1;
      double most = 0.0;
      for (int j = 0; j < nAct_[k]; ++j) {
        const int row = act_[off_[k] + j];
        // Over-satisfied beyond rounding, which scales with the bound and
        // with |a||x| (a floor of 1 would keep rows of small norm at a bound
        // they should leave, and fix their neighbours' slacks for lower levels).
        const double tol = s_.multiplierTolerance * 1e-5 * (std::abs(target_[row]) + scale_[row] * xnorm);
        const double over = status_[row] == Lower ? -w_[row] : status_[row] == Upper ? w_[row] : 0.0;
        if (over > tol && keep_[row]) doubt_ = std::min(doubt_, k);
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
        noteRelease(worst);
        if (status_[worst] == Lower && v > lv.upper[i] + tolOther * (1.0 + std::abs(lv.upper[i])))
          status_[worst] = Upper;
        else if (status_[worst] == Upper && v < lv.lower[i] - tolOther * (1.0 + std::abs(lv.lower[i])))
          status_[worst] = Lower;
        else
          status_[worst] = Off;
        return true;
      }
    }
    if (k == 0 || fixedAbove) continue;
    // Only tight inequality rows above can be released for level k: none, no multipliers needed.
    bool candidates = false;
    for (int j = 0; j < k && !candidates; ++j)
      for (int i = 0; i < nAct_[j] && !candidates; ++i) {
        const int row = act_[off_[j] + i];
        candidates = status_[row] != Equal && !keep_[row] && tight(row) && !heldByKeptRows(row, k);
      }
    if (!candidates) continue;
    // The gradient of level k's objective (or of ½‖x‖² after the last level);
    // in coordinates also its part on the blocks above (gHat_), from the
    // level's rows there (Up_) or x*'s (xCoordinates_), where they are kept.
    Eigen::VectorXd& grad = d_;
    bool coordinates = false;
    if (k < L_) {
      const int up = n_ - rdim_[k];
      coordinates = !explicitZ_ && rdim_[k] > 0 && !(k == determined_ && identity_[k]);
      if (coordinates) std::fill(gHat_.data(), gHat_.data() + up, 0.0);
      grad.setZero();
      for (int j = 0; j < nAct_[k]; ++j) {
        const int row = act_[off_[k] + j];
        // A row satisfied to tolerance has no gradient: its slack is rounding
        // (eps x 1e6 on a bound of 1e6 would ask for releases that block at
        // once and, kept against cycling, stop the releases lower levels need).
        if (tight(row)) continue;
        grad.noalias() -= w_[row] * Ar_.row(row).transpose();
        if (coordinates) {
          const double* u = Up_.data() + static_cast<long>(off_[k] + j) * n_;
          for (int l = 0; l < up; ++l) gHat_[l] -= w_[row] * u[l];
        }
      }
    } else {
      grad = x_;
      coordinates = !explicitZ_;
      if (coordinates) gHat_ = xCoordinates_;
    }
    const double gnorm = grad.norm();
    if (gnorm == 0.0) continue;
    multipliers(k, grad, coordinates);
    const double tol = s_.multiplierTolerance * (1.0 + gnorm);
    int worst = -1;
    double most = 0.0;
    for (int j = 0; j < k; ++j)
      for (int i = 0; i < nAct_[j]; ++i) {
        const int row = act_[off_[j] + i];
        // Equalities and saturated rows stay; a row held by kept rows gives them its multiplier.
        if (status_[row] == Equal || !tight(row) || heldByKeptRows(row, k)) continue;
        // Its part of the gradient, μ ‖a‖: a row of norm 1e9 with μ = 1e-11 weighs as much as a unit row with 0.01.
        const double wrong = (status_[row] == Lower ? -mu_[row] : mu_[row]) * scale_[row];
        if (wrong > tol && keep_[row]) doubt_ = std::min(doubt_, k);
        if (wrong > tol && wrong > most && !keep_[row]) {
          most = wrong;
          worst = row;
        }
      }
    if (worst >= 0) {
      // Rows of levels < k that depend on each other make the multipliers
      // ambiguous: a wrong sign of the basic ones may be no descent at all.
      int rows = 0, rank = 0;
      for (int j = 0; j < k; ++j) {
        rows += nAct_[j];
        rank += rank_[j];
      }
      if (rows > rank) {
        int freeing = worst;
        const ConeTest how = s_.coneTest;
        int decided = -1;
        if (how == ConeTest::Auto || how == ConeTest::ByMultipliers) decided = coneByMultipliers(k, grad);
        if (decided < 0 && (how == ConeTest::Auto || how == ConeTest::ByDependence))
          decided = coneByDependence(k, grad, freeing);
        if (decided == 1 || (decided < 0 && coneTest(k, grad))) {  // level k is optimal: no release helps it
          fixedAbove = coneFixed_;
          continue;
        }
        if (decided == 0) worst = freeing;
      }
      noteRelease(worst);
      status_[worst] = Off;
      return true;
    }
  }
  verified_ = std::min(L_, doubt_);
  return false;
}

HQP_MULTIVERSION void NativeSolver::Impl::addDependencies(int j) {
  // Level j's tight rows join the list (nothing on the dependencies so far:
  // those are of rows above level j), then one dependency per working row of
  // level j without a pivot: its vector's basic multipliers, as
  // multipliers() finds them, on its level's pivots (its coordinates there
  // are its column of R) and then, through the rest of its coordinates, on
  // the levels above.
  namespace hh = householder;
  for (int i = 0; i < nAct_[j]; ++i) {
    const int row = act_[off_[j] + i];
    if (!tightInequality(row)) continue;
    mulPos_[row] = mulM_;
    mulTight_[mulM_] = row;
    for (int c = 0; c < mulD_; ++c) mulN_(mulM_, c) = 0.0;
    ++mulM_;
  }
  const int a = nAct_[j], rho = rank_[j];
  if (a == rho) return;
  if (explicitZ_) {  // no coordinates to take the rows' dependencies from
    mulFailed_ = true;
    return;
  }
  const int ldT = static_cast<int>(T_.rows());
  double* u = mulU_.data();
  double* y = mulY_.data();
  for (int p = rho; p < a; ++p) {
    const int row = act_[off_[j] + perm_[off_[j] + p]];
    double* col = mulN_.col(mulD_).data();
    std::fill(col, col + mulM_, 0.0);
    double norm2 = 0.0;
    // The entry of row r of the dependency, ν_r, times its norm.
    auto put = [&](int r, double nu) {
      const double v = nu * scale_[r];
      norm2 += v * v;
      const int at = mulPos_[r];
      if (at >= 0 && at < mulM_ && mulTight_[at] == r) col[at] = v;
    };
    put(row, 1.0);
    // Pivots of level jj take (R μ = the block of u) off u's blocks above.
    auto level = [&](int jj, const double* block) {
      const int rr = rank_[jj], up = n_ - rdim_[jj];
      const double* Mt = T_.data() + static_cast<long>(off_[jj]) * ldT;
      hh::solveUpper(Mt, ldT, rr, block, y);
      for (int i = 0; i < rr; ++i) {
        const int q = off_[jj] + perm_[off_[jj] + i];
        put(act_[q], -y[i]);
        const double* w = Up_.data() + static_cast<long>(q) * n_;
        for (int l = 0; l < up; ++l) u[l] -= y[i] * w[l];
      }
    };
    if (rdim_[j] == 0) {  // x fixed above level j: its rows, not in coordinates, go down together
      if (p == rho) {
        for (int i = rho; i < a; ++i) {
          const double* ar = Ar_.data() + static_cast<long>(act_[off_[j] + perm_[off_[j] + i]]) * n_;
          std::copy(ar, ar + n_, mulRows_.col(i - rho).data());
        }
        projectDown(j, mulRows_.data(), static_cast<int>(mulRows_.rows()), a - rho);
      }
      std::copy(mulRows_.col(p - rho).data(), mulRows_.col(p - rho).data() + n_, u);
    } else {
      const double* w = Up_.data() + static_cast<long>(off_[j] + perm_[off_[j] + p]) * n_;
      std::copy(w, w + (n_ - rdim_[j]), u);
      if (rho > 0) level(j, T_.data() + static_cast<long>(off_[j] + p) * ldT);
    }
    for (int jj = j - 1; jj >= 0; --jj)
      if (nAct_[jj] > 0 && rank_[jj] > 0) level(jj, u + (n_ - rdim_[jj]));
    mulNorm_[mulD_] = std::sqrt(norm2);
    ++mulD_;
  }
}

HQP_MULTIVERSION int NativeSolver::Impl::coneByMultipliers(int k, const Eigen::VectorXd& grad) {
  // Every μ with Wᵀμ = grad (W: the working rows of levels < k, which at
  // the full step grad lies in the row space of) is the basic one plus Nc,
  // N the dependencies (Wᵀ N = 0). Level k is optimal iff some c gives every
  // tight row t the right sign, s_t (μ + N c)_t >= 0 (s_t = +1 at a lower
  // bound, −1 at an upper one). By Farkas, iff no motion δ of the tight rows
  // alone (the other working rows kept: W p = (0, δ), i.e. N_Tᵀ δ = 0, N_T
  // the tight rows' share of N) moves them inward (s_t δ_t >= 0) with slope
  // μ_Tᵀ δ < 0: with B a basis of null(N_Tᵀ), optimal iff Bᵀμ_T is a
  // nonnegative combination of the rows s_t B(t, :), a nonnegative least
  // squares. Entries per unit distance along each row's normal (times its
  // norm), as the multipliers' test weighs a row. −1 where a dependency's
  // share on the tight rows is neither clearly zero nor clearly not.
  if (mulFailed_) return -1;
  int dependencies = 0;  // rows less rank above level k: more than n go to the other tests at once
  for (int j = 0; j < k; ++j) dependencies += nAct_[j] - rank_[j];
  if (dependencies > n_) {
    mulFailed_ = true;
    return -1;
  }
  for (; mulK_ < k && !mulFailed_; ++mulK_) addDependencies(mulK_);
  if (mulFailed_ || mulM_ == 0) return -1;
  const int m = mulM_, d = mulD_, ld = static_cast<int>(mulQr_.rows());
  for (int c = 0; c < d; ++c) {
    const double inv = 1.0 / std::max(mulNorm_[c], 1e-300);
    for (int t = 0; t < m; ++t) mulQr_(t, c) = inv * mulN_(t, c);
  }
  const int rho = d == 0 ? 0 : wideQr(mulQr_.data(), ld, m, d, 1e-9, mulPerm_.data(), mulTau_.data());
  if (rho > 0 && !(std::abs(mulQr_(rho - 1, rho - 1)) >= 1e-6)) return -1;
  const int dim = m - rho;  // the tight rows' motions that keep the other working rows
  if (dim > n_) return -1;
  if (dim == 0) {  // no tight row can move: x stays where W holds it
    coneFixed_ = rdim_[k] == 0;
    return 1;
  }
  // B = Q's last dim columns, Q = H_0 ⋯ H_{rho−1} (the last reflection first).
  const int ldB = static_cast<int>(mulBasis_.rows());
  double* B = mulBasis_.data();
  for (int c = 0; c < dim; ++c) {
    double* b = B + static_cast<long>(c) * ldB;
    std::fill(b, b + m, 0.0);
    b[rho + c] = 1.0;
  }
  for (int j = rho - 1; j >= 0; --j)
    wideReflect(B + j, ldB, m - j, dim, mulQr_.data() + static_cast<long>(j) * ld + j + 1, mulTau_[j]);
  const int ldE = static_cast<int>(coneE_.rows());
  for (int c = 0; c < dim; ++c) coneQ_[c] = 0.0;
  for (int t = 0; t < m; ++t) {
    const int row = mulTight_[t];
    const double gamma = mu_[row] * scale_[row], sgn = status_[row] == Lower ? 1.0 : -1.0;
    for (int c = 0; c < dim; ++c) {
      const double b = B[t + static_cast<long>(c) * ldB];
      coneQ_[c] += b * gamma;
      coneE_(c, t) = sgn * b;
    }
    mulGuess_[t] = sgn * gamma;  // q = Σ_t (s_t γ_t) E(:, t)
  }
  // The NNLS starts from the rows that ended passive in this level's last
  // test (from tick to tick mostly its answer), else from the right signs.
  char* last = mulPassive_.data() + static_cast<long>(k) * M_;
  bool seen = false;
  for (int t = 0; t < m && !seen; ++t) seen = last[mulTight_[t]] != 0;
  if (seen)
    for (int t = 0; t < m; ++t) mulGuess_[t] = last[mulTight_[t]];
  const double gnorm = grad.norm(), tol = s_.multiplierTolerance * (1.0 + gnorm);
  const bool optimal = inCone(dim, m, coneE_.data(), ldE, tol, gnorm, mulGuess_.data());
  for (int t = 0; t < m; ++t) last[mulTight_[t]] = conePassive_[t];
  if (optimal) {
    coneFixed_ = false;
    return 1;
  }
  // Not optimal: a release by the basic multipliers, as after the full test.
  return 0;
}

HQP_MULTIVERSION int NativeSolver::Impl::coneByDependence(int k, const Eigen::VectorXd& grad, int& worst) {
  // Level k can improve iff some p keeps W's rows (the working rows of
  // levels < k) but the tight ones t_i, moves those inward and has
  // gradᵀp < 0. Such p have W p = Σ c_i e_{t_i}, which W's hierarchy
  // (its factorization, levelStep) solves exactly iff its residual Σ c_i r_i
  // vanishes (r_i: the residual of the target e_{t_i}, reached by the step
  // p_i; both linear in the target). So c ranges over null(R), R = (r_i),
  // the direction is Σ c_i p_i, its slope Σ c_i gradᵀp_i, and inward means
  // s_i c_i >= 0 (s_i = +1 at a lower bound, −1 at an upper one): with N a
  // basis of null(R), level k is optimal iff Nᵀγ (γ_i = gradᵀp_i) is a
  // nonnegative combination of the rows s_i N(i, :) (Farkas; a nonnegative
  // least squares of at most kDependenceRows). Where every r_i is zero the
  // rows move alone and it is the sign of each s_i γ_i. null(W) needs no
  // look: at the full step the gradient is orthogonal to it. −1 where a
  // residual is neither clearly zero nor clearly not (the cone test
  // decides); P = {0} (coneFixed_) when null(W) is and no c moves.
  // The steps and residuals grow level by level over one release() pass
  // (a tight row's step starts at its own level: the levels above hold 0).
  if (depM_ > kDependenceRows) return -1;
  if (depK_ == 0) {
    // Once a pass: the cheaper of the two, in rough flops for this level (the
    // later ones grow either incrementally). The cone test: the rows above
    // through their QR; this: per tight row, a step through every level
    // above (its rows, its reflections, and back through those above, or
    // through Z) and the rows' residuals. (In coordinates the steps need
    // no way back; counting it anyway keeps the shortcut where it is the
    // faster on the random cases of `hqp bench`.)
    double rowsAbove = 0.0, rankAbove = 0.0, reflections = 0.0, back = 0.0;
    int tight = 0;
    for (int j = 0; j < k; ++j) {
      rowsAbove += nAct_[j];
      rankAbove += rank_[j];
      for (int i = 0; i < nAct_[j]; ++i) tight += tightInequality(act_[off_[j] + i]);
      const double own = 4.0 * rank_[j] * rdim_[j];
      back += explicitZ_ ? 2.0 * rdim_[j] * n_ : reflections;
      reflections += own;
    }
    const double shortcut = tight * (4.0 * rowsAbove * n_ + reflections + back);
    const double cone = 2.0 * rowsAbove * n_ * std::min<double>(rankAbove + 1.0, n_);
    if (tight > kDependenceRows || (s_.coneTest == ConeTest::Auto && shortcut >= cone)) {
      depM_ = kDependenceRows + 1;
      return -1;
    }
  }
  for (; depK_ < k; ++depK_) {
    const int j = depK_;
    for (int i = 0; i < nAct_[j]; ++i) {
      const int row = act_[off_[j] + i];
      depBig_ = std::max(depBig_, scale_[row]);
      if (!tightInequality(row)) continue;
      if (depM_ == kDependenceRows) {
        depM_ = kDependenceRows + 1;  // too many for this pass
        return -1;
      }
      depRows_[depM_] = row;
      depSteps_.col(depM_).setZero();
      std::fill(depRes_.col(depM_).data(), depRes_.col(depM_).data() + depRowsAbove_, 0.0);
      ++depM_;
    }
    for (int t = 0; t < depM_; ++t) {
      depTarget_[depRows_[t]] = 1.0;
      depStep_ = depSteps_.col(t);
      levelStep(j, depTarget_.data(), depStep_);
      depSteps_.col(t) = depStep_;
      depTarget_[depRows_[t]] = 0.0;
      double* res = depRes_.col(t).data() + depRowsAbove_;
      if (explicitZ_ || rdim_[j] == 0) {
        // In x (x fixed above level j: its rows were not taken down, the step is lifted).
        const Eigen::VectorXd* x = &depStep_;
        if (!explicitZ_) {
          lift_ = depStep_;
          liftUp(j, lift_.data());
          x = &lift_;
        }
        for (int i = 0; i < nAct_[j]; ++i) {
          const int row = act_[off_[j] + i];
          res[i] = rowValue(row, *x) - (row == depRows_[t] ? 1.0 : 0.0);
        }
      } else {  // in coordinates, by pivot position
        for (int p = 0; p < nAct_[j]; ++p) {
          const int row = act_[off_[j] + perm_[off_[j] + p]];
          res[p] = rowOnStep(j, p, depStep_.data()) - (row == depRows_[t] ? 1.0 : 0.0);
        }
      }
    }
    depRowsAbove_ += nAct_[j];
  }
  const int m = depM_, rowsAbove = depRowsAbove_;
  int fixed = 0;
  double most = 0.0;
  for (int t = 0; t < m; ++t) {
    const double* res = depRes_.col(t).data();
    double* qr = depQr_.col(t).data();
    const double rn = std::sqrt(householder::dot(res, res, rowsAbove));
    const double zero = 1e-10 + 1e-12 * depBig_ * depSteps_.col(t).norm();
    // Per unit distance along the row's normal (c_t scaled by its norm), as
    // the multipliers' test and the full cone test weigh a row.
    const double norm = scale_[depRows_[t]];
    depGain_[t] = norm * (explicitZ_ ? grad.dot(depSteps_.col(t))
                                     : householder::dot(gHat_.data(), depSteps_.col(t).data(), n_ - rdim_[k]));
    if (rn <= zero) {
      std::fill(qr, qr + rowsAbove, 0.0);
    } else if (rn >= std::max(1e-4, 1e3 * zero)) {
      for (int w = 0; w < rowsAbove; ++w) qr[w] = norm * res[w];
      ++fixed;
      most = std::max(most, norm * rn);
    } else {
      return -1;
    }
  }
  const double tol = s_.multiplierTolerance * (1.0 + grad.norm());
  // N: null(R) from R's pivoted QR, R P = Q (R11 R12; 0 0): the columns
  // P (−R11⁻¹ R12 e_j; e_j), as rows of depNull_ (d x m).
  const int ld = static_cast<int>(depQr_.rows());
  const int rho =
      fixed == 0 ? 0 : wideQr(depQr_.data(), ld, rowsAbove, m, 1e-9 * most, depPerm_.data(), depTau_.data());
  const int d = m - rho;
  if (d == 0) {  // no tight row can move: x stays where W holds it
    coneFixed_ = rdim_[k] == 0;
    return 1;
  }
  const int* perm = fixed == 0 ? nullptr : depPerm_.data();
  for (int c = 0; c < d; ++c) {
    double* y = depNull_.data() + static_cast<long>(c) * kDependenceRows;  // N's column c, in pivot order
    std::fill(y, y + m, 0.0);
    y[rho + c] = 1.0;
    for (int i = rho - 1; i >= 0; --i) {  // R11 y1 = −R12 e_c
      double v = -depQr_(i, rho + c);
      for (int l = i + 1; l < rho; ++l) v -= depQr_(i, l) * y[l];
      y[i] = v / depQr_(i, i);
    }
  }
  // E = (s_i N(i, :)ᵀ) (d x m), q = Nᵀγ; in the cone: optimal.
  for (int i = 0; i < m; ++i) {
    const int t = perm ? perm[i] : i;  // the tight row at pivot position i
    const double sgn = status_[depRows_[t]] == Lower ? 1.0 : -1.0;
    for (int c = 0; c < d; ++c) depE_(c, t) = sgn * depNull_(i, c);
  }
  for (int c = 0; c < d; ++c) {
    double v = 0.0;
    for (int i = 0; i < m; ++i) v += depNull_(i, c) * depGain_[perm ? perm[i] : i];
    coneQ_[c] = v;
  }
  if (inCone(d, m, depE_.data(), static_cast<int>(depE_.rows()), tol, grad.norm())) {
    coneFixed_ = false;
    return 1;
  }
  // Not optimal: the descent z = −r (r = q − E μ, coneR_) moves row t by
  // s_t (N z)_t inward; release the one it moves most that is not kept.
  int freeing = -1;
  double inward = 0.0;
  for (int i = 0; i < m; ++i) {
    const int t = perm ? perm[i] : i;
    double v = 0.0;
    for (int c = 0; c < d; ++c) v -= depE_(c, t) * coneR_[c];
    if (v > inward && !keep_[depRows_[t]]) {
      inward = v;
      freeing = depRows_[t];
    }
  }
  if (freeing >= 0) worst = freeing;
  return 0;
}

HQP_MULTIVERSION void NativeSolver::Impl::coneExtend(int k) {
  // B(k): the non-tight working rows of levels < k, as columns of Bᵀ in a
  // Householder QR with column pivoting, grown level by level over one
  // release() pass (the levels above k' < k are a prefix of those above k):
  // a level's rows get the reflections so far, then a pivoted QR of their
  // part below the rank reached; dependent ones are dropped. P = null(B) is
  // spanned by the last n − coneRho_ columns of Q (coneTest forms them).
  namespace hh = householder;
  const int ld = static_cast<int>(coneBt_.rows());
  double* Bt = coneBt_.data();
  if (coneK_ < 0) {
    coneK_ = coneRho_ = 0;
    coneBig_ = 0.0;
  }
  for (; coneK_ < k && coneRho_ < n_; ++coneK_) {
    const int j = coneK_, rho = coneRho_;
    int nb = 0;
    for (int i = 0; i < nAct_[j]; ++i) {
      const int row = act_[off_[j] + i];
      if (tightInequality(row)) continue;
      const double* a = Ar_.data() + static_cast<long>(row) * n_;
      std::copy(a, a + n_, Bt + static_cast<long>(rho + nb) * ld);
      coneBig_ = std::max(coneBig_, scale_[row]);
      ++nb;
    }
    if (nb == 0) continue;
    double* cols = Bt + static_cast<long>(rho) * ld;
    for (int r = 0; r < rho; ++r)
      wideReflect(cols + r, ld, n_ - r, nb, Bt + static_cast<long>(r) * ld + r + 1, coneTauB_[r]);
    coneRho_ +=
        wideQr(cols + rho, ld, n_ - rho, nb, s_.rankTolerance * coneBig_, conePerm_.data(), coneTauB_.data() + rho);
  }
}

HQP_MULTIVERSION bool NativeSolver::Impl::coneTest(int k, const Eigen::VectorXd& grad) {
  // The directions that keep every level < k as it is, apart from tight
  // inequality rows moving inward: P = null(B), B the other working rows of
  // levels < k (equalities, and rows held at a nonzero slack, which a lexicographic
  // optimum fixes). Level k improves iff some p in P has gradᵀp < 0 and
  // moves no tight row outward (Farkas: iff Vᵀg is no nonnegative
  // combination of the tight rows' (TV)ᵀ, V a basis of P; a nonnegative
  // least-squares problem decides it). Returns whether level k is optimal.
  // V: an orthonormal basis of P, from B's QR (grown over this release() pass).
  coneExtend(k);
  coneFixed_ = coneRho_ == n_;
  if (coneFixed_) return true;  // P = {0}: the rows that stay fix x
  const int dim = n_ - coneRho_, rho = coneRho_;
  const int ldV = static_cast<int>(coneV_.rows()), ldB = static_cast<int>(coneBt_.rows());
  auto V = coneV_.leftCols(dim);
  V.setZero();
  for (int c = 0; c < dim; ++c) V(rho + c, c) = 1.0;
  for (int j = rho - 1; j >= 0; --j)  // Q = H_0 ⋯ H_{rho−1}: the last reflection first
    wideReflect(V.data() + j, ldV, n_ - j, dim, coneBt_.data() + static_cast<long>(j) * ldB + j + 1, coneTauB_[j]);
  // q = Vᵀg; G: the tight rows (unit, signed inward) in P's coordinates.
  const double gnorm = grad.norm(), tol = s_.multiplierTolerance * (1.0 + gnorm);
  coneQ_.head(dim).noalias() = V.transpose() * grad;
  int mt = 0;
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < nAct_[j]; ++i) {
      const int row = act_[off_[j] + i];
      if (!tightInequality(row)) continue;
      const double sgn = (status_[row] == Lower ? 1.0 : -1.0) / std::max(scale_[row], 1e-300);
      coneE_.col(mt).head(dim).noalias() = sgn * V.transpose() * Ar_.row(row).transpose();
      ++mt;
    }
  // Vᵀg in the cone (E = Gᵀ): no descent keeps the tight rows, level k is optimal.
  // Otherwise p = −V r descends, moving some tight rows inward, but perhaps
  // only several of them together; which one to release is left to the
  // basic multipliers and the step.
  return inCone(dim, mt, coneE_.data(), static_cast<int>(coneE_.rows()), tol, gnorm);
}

HQP_MULTIVERSION bool NativeSolver::Impl::inCone(int dim, int mt, const double* Ep, int ldE, double tol, double gnorm,
                                                 const double* guess) {
  // Nonnegative least squares (Lawson and Hanson): min ‖E μ − q‖, μ >= 0.
  const Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>> E(Ep, dim, mt, Eigen::OuterStride<>(ldE));
  auto q = coneQ_.head(dim);
  auto r = coneR_.head(dim);
  // z: the least-squares solution on the passive columns (basic, by a pivoted QR); returns how many.
  auto leastSquares = [&] {
    int p = 0;
    for (int i = 0; i < mt; ++i)
      if (conePassive_[i]) {
        coneIdx_[p] = i;
        coneW_.col(p).head(dim) = E.col(i);
        ++p;
      }
    const int ldW = static_cast<int>(coneW_.rows());
    const int rk = wideQr(coneW_.data(), ldW, dim, p, 1e-12 * (1.0 + gnorm), conePerm_.data(), coneTau_.data());
    auto b = coneB_.head(dim);
    b = q;
    for (int j = 0; j < rk; ++j)
      householder::applyLeft(b.data() + j, dim, dim - j, 1, coneW_.data() + static_cast<long>(j) * ldW + j + 1,
                             coneTau_[j]);
    for (int j = 0; j < p; ++j) coneZ_[coneIdx_[j]] = 0.0;
    for (int j = rk - 1; j >= 0; --j) {
      double v = b[j];
      for (int l = j + 1; l < rk; ++l) v -= coneW_(j, l) * coneZ_[coneIdx_[conePerm_[l]]];
      coneZ_[coneIdx_[conePerm_[j]]] = v / coneW_(j, j);
    }
    return p;
  };
  auto residual = [&] {
    r = q;
    for (int i = 0; i < mt; ++i)
      if (coneMu_[i] != 0.0) r.noalias() -= coneMu_[i] * E.col(i);
  };
  int passive = 0;
  for (int i = 0; i < mt; ++i) {
    coneMu_[i] = 0.0;
    conePassive_[i] = guess && guess[i] > 0.0;
    passive += conePassive_[i];
  }
  // A guess's positive entries as the passive set, where their least squares is positive there.
  if (passive > 0) {
    const int p = leastSquares();
    bool positive = true;
    for (int j = 0; j < p && positive; ++j) positive = coneZ_[coneIdx_[j]] > 0.0;
    for (int j = 0; j < p; ++j) {
      const int i = coneIdx_[j];
      if (positive)
        coneMu_[i] = coneZ_[i];
      else
        conePassive_[i] = 0;
    }
  }
  residual();
  for (int outer = 0; outer < 3 * mt + 3; ++outer) {
    int enter = -1;
    double most = tol;
    for (int i = 0; i < mt; ++i) {
      if (conePassive_[i]) continue;
      const double wi = E.col(i).dot(r);
      if (wi > most) {
        most = wi;
        enter = i;
      }
    }
    if (enter < 0) break;
    conePassive_[enter] = 1;
    for (int inner = 0; inner < mt + 1; ++inner) {
      const int p = leastSquares();
      double alpha = 1.0;
      for (int j = 0; j < p; ++j) {
        const int i = coneIdx_[j];
        if (coneZ_[i] <= 0.0) alpha = std::min(alpha, coneMu_[i] / std::max(coneMu_[i] - coneZ_[i], 1e-300));
      }
      for (int j = 0; j < p; ++j) {
        const int i = coneIdx_[j];
        coneMu_[i] += alpha * (coneZ_[i] - coneMu_[i]);
        if (alpha < 1.0 && coneMu_[i] <= 1e-15) {
          coneMu_[i] = 0.0;
          conePassive_[i] = 0;
        }
      }
      if (alpha >= 1.0) break;
    }
    residual();
  }
  return r.norm() <= tol;
}

}  // namespace hqp
