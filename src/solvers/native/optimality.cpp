// The native solver's optimality check at a full step: rows that leave
// (over-satisfied, or a wrong-signed multiplier below), and the cone test
// where the multipliers are not unique.
#include "native-impl.hpp"

#include "../householder.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace hqp {
HQP_MULTIVERSION void NativeSolver::Impl::multipliers(int k, const Eigen::VectorXd& g) {
  // Σ_{j<k} A_jᵀ μ_j = g, level by level from k − 1 up: the part of g in
  // span(Z_{j−1}) is level j's (rows above vanish there), μ_j = R⁻¹ Qᵀ Zᵀ g
  // through level j's factorization (the basic solution: dependent rows get 0).
  namespace hh = householder;
  const int ldT = static_cast<int>(T_.rows());
  g_ = g;
  double* hv = h_.data();
  for (int j = k - 1; j >= 0; --j) {
    const int a = nAct_[j], rho = rank_[j], r = rdim_[j];
    for (int i = 0; i < a; ++i) mu_[act_[off_[j] + i]] = 0.0;
    if (a == 0 || rho == 0) continue;
    const double* Mt = T_.data() + static_cast<long>(off_[j]) * ldT;
    if (zOf_[j] == 0) {  // Z = I
      std::copy(g_.data(), g_.data() + n_, hv);
    } else if (explicitZ_) {
      const double* Z = basis(j);
      for (int i = 0; i < r; ++i) hv[i] = hh::dot(Z + static_cast<long>(i) * n_, g_.data(), n_);
    } else {  // Zᵀ g
      double* v = lift_.data();
      std::copy(g_.data(), g_.data() + n_, v);
      projectDown(j, v, n_, 1);
      std::copy(v + (n_ - r), v + n_, hv);
    }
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

bool NativeSolver::Impl::release(const Hierarchy& h) {
  for (int k = 0; k < L_; ++k)
    for (int j = 0; j < nAct_[k]; ++j) {
      const int row = act_[off_[k] + j];
      w_[row] = target_[row] - rowValue(row, x_);
    }
  roundoff_ = 1e-14 * x_.norm();
  auto tight = [&](int row) { return std::abs(w_[row]) <= tightTol(row); };
  // verified_: the leading levels this check found optimal (a level where a
  // kept row would have left, doubt_, is not counted).
  doubt_ = L_;
  // Below a level that fixes x (determined_), nothing can change x: no checks.
  // fixedAbove: the cone test found x fixed by the non-tight working rows
  // above some level (equalities and rows held at a slack, which releasing
  // tight rows leaves as they are): no release helps any level below it.
  bool fixedAbove = false;
  coneK_ = -1;  // the cone test's basis starts over (at its first use)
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
        candidates = status_[row] != Equal && !keep_[row] && tight(row);
      }
    if (!candidates) continue;
    // The gradient of level k's objective (or of ½‖x‖² after the last level).
    Eigen::VectorXd& grad = d_;
    if (k < L_) {
      grad.setZero();
      for (int j = 0; j < nAct_[k]; ++j) {
        const int row = act_[off_[k] + j];
        // A row satisfied to tolerance has no gradient: its slack is rounding
        // (eps x 1e6 on a bound of 1e6 would ask for releases that block at
        // once and, kept against cycling, stop the releases lower levels need).
        if (tight(row)) continue;
        grad.noalias() -= w_[row] * Ar_.row(row).transpose();
      }
    } else {
      grad = x_;
    }
    const double gnorm = grad.norm();
    if (gnorm == 0.0) continue;
    multipliers(k, grad);
    const double tol = s_.multiplierTolerance * (1.0 + gnorm);
    int worst = -1;
    double most = 0.0;
    for (int j = 0; j < k; ++j)
      for (int i = 0; i < nAct_[j]; ++i) {
        const int row = act_[off_[j] + i];
        if (status_[row] == Equal || !tight(row)) continue;  // equalities and saturated rows stay
        const double wrong = status_[row] == Lower ? -mu_[row] : mu_[row];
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
      if (rows > rank && coneTest(k, grad)) {  // level k is optimal: no release helps it
        fixedAbove = coneFixed_;
        continue;
      }
      noteRelease(worst);
      status_[worst] = Off;
      return true;
    }
  }
  verified_ = std::min(L_, doubt_);
  return false;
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
      double* col = Bt + static_cast<long>(rho + nb) * ld;
      std::copy(a, a + n_, col);
      for (int r = 0; r < rho; ++r)
        hh::applyLeft(col + r, ld, n_ - r, 1, Bt + static_cast<long>(r) * ld + r + 1, coneTauB_[r]);
      coneBig_ = std::max(coneBig_, scale_[row]);
      ++nb;
    }
    if (nb == 0) continue;
    coneRho_ += hh::qrcp(Bt + static_cast<long>(rho) * ld + rho, ld, n_ - rho, nb, s_.rankTolerance * coneBig_,
                         conePerm_.data(), coneTauB_.data() + rho);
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
    householder::applyLeft(V.data() + j, ldV, n_ - j, dim, coneBt_.data() + static_cast<long>(j) * ldB + j + 1,
                           coneTauB_[j]);
  // q = Vᵀg; G: the tight rows (unit, signed inward) in P's coordinates.
  const double gnorm = grad.norm(), tol = s_.multiplierTolerance * (1.0 + gnorm);
  auto q = coneQ_.head(dim);
  q.noalias() = V.transpose() * grad;
  int mt = 0;
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < nAct_[j]; ++i) {
      const int row = act_[off_[j] + i];
      if (!tightInequality(row)) continue;
      const double sgn = (status_[row] == Lower ? 1.0 : -1.0) / std::max(scale_[row], 1e-300);
      coneE_.col(mt).head(dim).noalias() = sgn * V.transpose() * Ar_.row(row).transpose();
      ++mt;
    }
  // Nonnegative least squares (Lawson and Hanson): min ‖E μ − q‖, μ >= 0, E = Gᵀ.
  auto r = coneR_.head(dim);
  for (int i = 0; i < mt; ++i) {
    coneMu_[i] = 0.0;
    conePassive_[i] = 0;
  }
  r = q;
  for (int outer = 0; outer < 3 * mt + 3; ++outer) {
    int enter = -1;
    double most = tol;
    for (int i = 0; i < mt; ++i) {
      if (conePassive_[i]) continue;
      const double wi = coneE_.col(i).head(dim).dot(r);
      if (wi > most) {
        most = wi;
        enter = i;
      }
    }
    if (enter < 0) break;
    conePassive_[enter] = 1;
    for (int inner = 0; inner < mt + 1; ++inner) {
      // z: the least-squares solution on the passive columns (basic, by a pivoted QR).
      int p = 0;
      for (int i = 0; i < mt; ++i)
        if (conePassive_[i]) {
          coneIdx_[p] = i;
          coneW_.col(p).head(dim) = coneE_.col(i).head(dim);
          ++p;
        }
      const int ldW = static_cast<int>(coneW_.rows());
      const int rk =
          householder::qrcp(coneW_.data(), ldW, dim, p, 1e-12 * (1.0 + gnorm), conePerm_.data(), coneTau_.data());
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
    r = q;
    for (int i = 0; i < mt; ++i)
      if (coneMu_[i] != 0.0) r.noalias() -= coneMu_[i] * coneE_.col(i).head(dim);
  }
  // Vᵀg in the cone: no descent keeps the tight rows, level k is optimal.
  // Otherwise p = −V r descends, moving some tight rows inward, but perhaps
  // only several of them together; which one to release is left to the
  // basic multipliers and the step.
  return r.norm() <= tol;
}

}  // namespace hqp
