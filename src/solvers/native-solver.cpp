#include "hqp/solvers/native-solver.hpp"

#include "householder.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace hqp {

NativeSolver::NativeSolver(NativeSettings settings) : s_(settings) {
  if (!(s_.damping >= 0.0) || !std::isfinite(s_.damping))
    throw std::invalid_argument("NativeSettings::damping must be finite and >= 0");
}

void NativeSolver::reset() {
  warm_ = false;
  std::fill(lastRank_.begin(), lastRank_.end(), 0);
}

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
  banned_.assign(M_, 0);
  visitedKey_.assign(maxIterations(), 0);
  visitedRow_.assign(maxIterations(), -1);
  act_.assign(M_, 0);
  nAct_.assign(L_, 0);
  perm_.assign(M_, 0);
  rank_.assign(L_, 0);
  rdim_.assign(L_ + 1, 0);
  zOf_.assign(L_ + 1, 0);
  zStart_.assign(L_ + 1, 0);
  T_.setZero(std::max(n_, 1), std::max(M_, 1));
  tau_.setZero(std::max(M_, 1));
  Z_.assign(L_ + 1, Eigen::MatrixXd::Zero(n_, n_));
  Z_[0].setIdentity();
  qTrail_.setZero(std::max(n_, 1), std::max(n_, 1));
  basisB_.setup(n_);
  coneE_.setZero(std::max(n_, 1), std::max(M_, 1));
  coneW_.setZero(std::max(n_, 1), std::max(M_, 1));
  coneBt_.setZero(std::max(n_, 1), std::max(M_, 1));
  coneV_.setZero(std::max(n_, 1), std::max(n_, 1));
  for (Eigen::VectorXd* v : {&coneQ_, &coneR_, &coneB_, &coneTauB_}) v->setZero(std::max(n_, 1));
  for (Eigen::VectorXd* v : {&coneMu_, &coneZ_, &coneTau_}) v->setZero(std::max(M_, 1));
  coneIdx_.assign(std::max(M_, 1), 0);
  conePerm_.assign(std::max(M_, 1), 0);
  conePassive_.assign(std::max(M_, 1), 0);
  Ar_.setZero(M_, n_);
  ax_.setZero(M_);
  fullRank_.assign(L_, -1);
  seenA_.assign(L_, Eigen::MatrixXd());
  for (int k = 0; k < L_; ++k)
    if (rows_[k] >= n_) seenA_[k].setZero(rows_[k], n_);
  S_.setZero(std::max(M_, 1), std::max(n_, 1));
  lastRank_.assign(L_, 0);
  rankHint_.assign(L_, 0);
  factorsFinal_ = false;
  for (Eigen::VectorXd* v : {&x_, &xStar_, &d_, &g_, &h_}) v->setZero(n_);
  for (Eigen::VectorXd* v : {&target_, &w_, &mu_, &c_, &scale_}) v->setZero(M_);
  work_.setZero(std::max(n_, M_) + 1);
  setupDamped();
  warm_ = false;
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

bool NativeSolver::determines(const Hierarchy& h, int k) {
  // Equality rows of full column rank: a strictly convex level, whose
  // minimiser over what the levels above leave is a single point. The rank
  // is kept while the rows stay the same (a posture task's usually do).
  const Level& lv = h.levels[k];
  if (rows_[k] < n_) return false;
  for (int i = 0; i < rows_[k]; ++i)
    if (status_[off_[k] + i] != Equal) return false;
  Eigen::MatrixXd& seen = seenA_[k];
  if (fullRank_[k] >= 0 && std::equal(seen.data(), seen.data() + seen.size(), lv.A.data()))
    return fullRank_[k] == 1;
  seen = lv.A;
  basisB_.clear();
  for (int i = 0; i < rows_[k] && basisB_.rank() < n_; ++i) basisB_.add(lv.A.row(i).transpose(), s_.rankTolerance, 0.0);
  fullRank_[k] = basisB_.rank() == n_ ? 1 : 0;
  return fullRank_[k] == 1;
}

std::uint64_t NativeSolver::stateKey() const {
  std::uint64_t key = 1469598103934665603ull;  // FNV-1a over the row states
  for (int row = 0; row < M_; ++row) {
    const unsigned v = static_cast<unsigned>(status_[row] + 4) | (keep_[row] ? 16u : 0u) | (recent_[row] ? 32u : 0u);
    key = (key ^ v) * 1099511628211ull;
  }
  return key;
}

const double* NativeSolver::basis(int k) const {
  const int b = zOf_[k];
  return Z_[b].data() + static_cast<long>(zStart_[b]) * n_;
}

void NativeSolver::solveEquality(bool factored) {
  namespace hh = householder;
  xStar_.setZero();
  const int ldT = static_cast<int>(T_.rows());
  double* y = h_.data();
  int r = n_;
  for (int k = 0; k < L_; ++k) {
    rdim_[k] = r;
    if (!factored) {
      rank_[k] = 0;
      zOf_[k + 1] = zOf_[k];
    }
    const int a = nAct_[k];
    if (a == 0 || r == 0) continue;
    const double* Z = basis(k);
    const bool identity = zOf_[k] == 0;  // no level above took freedom: Z = I
    double* Mt = T_.data() + static_cast<long>(off_[k]) * ldT;  // r x a: (A_act Z)ᵀ
    const int* perm = &perm_[off_[k]];
    const double* tau = &tau_[off_[k]];
    if (!factored) {
      double maxNorm = 0.0;
      for (int j = 0; j < a; ++j) {
        const int row = act_[off_[k] + j];
        const double* arow = Ar_.data() + static_cast<long>(row) * n_;
        double* col = Mt + static_cast<long>(j) * ldT;
        if (identity)
          std::copy(arow, arow + n_, col);
        else
          for (int i = 0; i < r; ++i) col[i] = hh::dot(Z + static_cast<long>(i) * n_, arow, n_);
        maxNorm = std::max(maxNorm, scale_[row]);
      }
      // Rank with hysteresis: the rank of the last solve stays while its pivots
      // are above rankTolerance / rankHysteresis; more needs rankTolerance.
      const double tol = s_.rankTolerance * maxNorm;
      rank_[k] = hh::qrcp(Mt, ldT, r, a, tol, &perm_[off_[k]], &tau_[off_[k]], lastRank_[k],
                          tol / std::max(1.0, s_.rankHysteresis));
    }
    const int rho = rank_[k];
    if (rho == 0) continue;
    auto R = [&](int i, int j) { return Mt[i + static_cast<long>(j) * ldT]; };
    // Right-hand side in pivot order: target − A x of the rows so far.
    for (int j = 0; j < a; ++j) {
      const int row = act_[off_[k] + perm[j]];
      c_[j] = target_[row] - rowValue(row, xStar_);
    }
    // M z = c with M = P Rᵀ Qᵀ; y = Qᵀ z = (y1, 0) is the least-norm choice.
    if (rho == a) {  // Rᵀ y1 = c: forward substitution
      for (int j = 0; j < rho; ++j) {
        double v = c_[j];
        for (int i = 0; i < j; ++i) v -= R(i, j) * y[i];
        y[j] = v / R(j, j);
      }
    } else {  // more rows than rank: least squares on Rᵀ (a x rho), by a QR of its own
      const int ldS = static_cast<int>(S_.rows());
      double* S = S_.data();
      for (int j = 0; j < rho; ++j) {
        double* sc = S + static_cast<long>(j) * ldS;
        for (int i = 0; i < j; ++i) sc[i] = 0.0;
        for (int i = j; i < a; ++i) sc[i] = R(j, i);
      }
      for (int j = 0; j < rho; ++j) {
        double* sc = S + static_cast<long>(j) * ldS;
        const double t = hh::make(sc + j, a - j);
        hh::applyLeft(c_.data() + j, a, a - j, 1, sc + j + 1, t);
        if (j + 1 < rho) hh::applyLeft(sc + ldS + j, ldS, a - j, rho - j - 1, sc + j + 1, t);
      }
      hh::solveUpper(S, ldS, rho, c_.data(), y);  // R_S y1 = (Qᵀ c)_1
    }
    for (int i = rho; i < r; ++i) y[i] = 0.0;
    for (int j = rho - 1; j >= 0; --j) hh::applyLeft(y + j, r, r - j, 1, Mt + static_cast<long>(j) * ldT + j + 1, tau[j]);
    if (identity) {
      for (int i = 0; i < r; ++i) xStar_[i] += y[i];
    } else {
      for (int i = 0; i < r; ++i) {
        const double* z = Z + static_cast<long>(i) * n_;
        const double yi = y[i];
        for (int c = 0; c < n_; ++c) xStar_[c] += yi * z[c];
      }
    }
    if (rho < r && !factored) nextBasis(k, Z, identity, r, rho);
    if (!factored) zOf_[k + 1] = k + 1;
    r -= rho;
  }
  rdim_[L_] = r;
}

void NativeSolver::nextBasis(int k, const double* Z, bool identity, int r, int rho) {
  // The basis of what level k leaves: Z Q(:, rho..r−1), into Z_[k+1]'s
  // columns rho..r−1. Either Q's q = r − rho trailing columns, formed by the
  // reflections backwards on (0, I_q) (4 q S flops, S = Σ_{j<rho} (r − j)),
  // then times Z (2 n r q more, none when Z = I), or Z times every
  // reflection from the right (4 n S): the cheaper of the two.
  namespace hh = householder;
  const int ldT = static_cast<int>(T_.rows());
  const double* Mt = T_.data() + static_cast<long>(off_[k]) * ldT;
  const double* tau = &tau_[off_[k]];
  const int q = r - rho;
  const long S = static_cast<long>(rho) * r - static_cast<long>(rho) * (rho - 1) / 2;
  double* W = Z_[k + 1].data();
  zStart_[k + 1] = rho;
  if (identity || q * (4 * S + 2L * n_ * r) < 4L * n_ * S) {
    double* Y = identity ? W + static_cast<long>(rho) * n_ : qTrail_.data();  // r x q, leading dimension n
    for (int c = 0; c < q; ++c) {
      double* y = Y + static_cast<long>(c) * n_;
      std::fill(y, y + r, 0.0);
      y[rho + c] = 1.0;
    }
    for (int j = rho - 1; j >= 0; --j)  // rows < j of Y stay 0 until H_j
      hh::applyLeft(Y + j, n_, r - j, q, Mt + static_cast<long>(j) * ldT + j + 1, tau[j]);
    if (identity) return;
    for (int c = 0; c < q; ++c) {
      double* w = W + static_cast<long>(rho + c) * n_;
      const double* y = Y + static_cast<long>(c) * n_;
      std::fill(w, w + n_, 0.0);
      for (int i = 0; i < r; ++i) {
        const double* z = Z + static_cast<long>(i) * n_;
        const double yi = y[i];
        for (int l = 0; l < n_; ++l) w[l] += yi * z[l];
      }
    }
    return;
  }
  std::copy(Z, Z + static_cast<long>(r) * n_, W);
  for (int j = 0; j < rho; ++j)
    hh::applyRight(W + static_cast<long>(j) * n_, n_, n_, r - j, Mt + static_cast<long>(j) * ldT + j + 1, tau[j],
                   work_.data());
}

void NativeSolver::multipliers(int k, const Eigen::VectorXd& g) {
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
    const double* Z = basis(j);
    if (zOf_[j] == 0)  // Z = I
      std::copy(g_.data(), g_.data() + n_, hv);
    else
      for (int i = 0; i < r; ++i) hv[i] = hh::dot(Z + static_cast<long>(i) * n_, g_.data(), n_);
    for (int i = 0; i < rho; ++i) hh::applyLeft(hv + i, r, r - i, 1, Mt + static_cast<long>(i) * ldT + i + 1, tau_[off_[j] + i]);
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

void NativeSolver::noteRelease(int row) {
  releasedRow_ = row;
  releasedFrom_ = status_[row];
  releasedRecent_ = recent_[row];
  recent_[row] = 1;
}

bool NativeSolver::release(const Hierarchy& h) {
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

void NativeSolver::coneExtend(int k) {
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
      for (int r = 0; r < rho; ++r) hh::applyLeft(col + r, ld, n_ - r, 1, Bt + static_cast<long>(r) * ld + r + 1, coneTauB_[r]);
      coneBig_ = std::max(coneBig_, scale_[row]);
      ++nb;
    }
    if (nb == 0) continue;
    coneRho_ += hh::qrcp(Bt + static_cast<long>(rho) * ld + rho, ld, n_ - rho, nb, s_.rankTolerance * coneBig_,
                         conePerm_.data(), coneTauB_.data() + rho);
  }
}

bool NativeSolver::coneTest(int k, const Eigen::VectorXd& grad) {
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
      const int rk = householder::qrcp(coneW_.data(), ldW, dim, p, 1e-12 * (1.0 + gnorm), conePerm_.data(),
                                       coneTau_.data());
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

bool NativeSolver::fitsShape(const Hierarchy& h) const {
  bool same = h.n == n_ && static_cast<int>(h.levels.size()) == L_;
  for (int k = 0; same && k < L_; ++k) same = h.levels[k].rows() == rows_[k];
  return same;
}

namespace {
// Column-major rows (m x n) into row-major dst, their norms on the way. N > 0:
// n known at compile time (unrolled; the same sums in the same order).
template <int N>
void copyRowsWithNorms(const double* src, int m, int n, double* dst, double* norms) {
  const int cols = N > 0 ? N : n;
  for (int i = 0; i < m; ++i) {
    double sq = 0.0;
    for (int c = 0; c < cols; ++c) {
      const double v = src[i + static_cast<long>(c) * m];
      dst[static_cast<long>(i) * cols + c] = v;
      sq += v * v;
    }
    norms[i] = std::sqrt(sq);
  }
}
}  // namespace

void NativeSolver::loadRows(const Hierarchy& h) {
  if (!fitsShape(h)) setup(h);
  // Plain loops: for a few columns Eigen's block assignment costs more in
  // dispatch; a 7-joint arm's n unrolled.
  for (int k = 0; k < L_; ++k) {
    double* dst = Ar_.data() + static_cast<long>(off_[k]) * n_;
    if (n_ == 7)
      copyRowsWithNorms<7>(h.levels[k].A.data(), rows_[k], n_, dst, scale_.data() + off_[k]);
    else
      copyRowsWithNorms<0>(h.levels[k].A.data(), rows_[k], n_, dst, scale_.data() + off_[k]);
  }
}

SolveStatus NativeSolver::solve(const Hierarchy& h, HierarchySolution& out) { return solveStrict(h, out, nullptr); }

SolveStatus NativeSolver::solveSameRows(const Hierarchy& h, const HierarchicalSolver& donorBase, HierarchySolution& out) {
  const auto* d = dynamic_cast<const NativeSolver*>(&donorBase);
  const bool fits = s_.damping == 0.0 && d && d != this && d->n_ == h.n && d->rows_.size() == h.levels.size() &&
                    [&] {
                      for (std::size_t k = 0; k < h.levels.size(); ++k)
                        if (d->rows_[k] != h.levels[k].rows()) return false;
                      return true;
                    }();
  return solveStrict(h, out, fits ? d : nullptr);
}

SolveStatus NativeSolver::solveStrict(const Hierarchy& h, HierarchySolution& out, const NativeSolver* rowsFrom) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = s_.timeBudget > 0.0 ? Clock::now() : Clock::time_point{};
  reusedFactors_ = false;
  if (rowsFrom) {  // the donor's copy of these rows (same shape: no allocation)
    if (!fitsShape(h)) setup(h);
    Ar_ = rowsFrom->Ar_;
    scale_ = rowsFrom->scale_;
  } else {
    loadRows(h);
  }
  out.resize(n_, L_);
  factorsFinal_ = false;
  if (s_.damping > 0.0) return solveDamped(h, out, start, 0);
  ckReusable_ = false;
  std::copy(lastRank_.begin(), lastRank_.end(), rankHint_.begin());
  // Row kinds, scales; the working set kept from the last solve where it still fits.
  const bool warm = warm_ && s_.warmStart && x_.allFinite();
  if (!warm) x_.setZero();
  for (int k = 0; k < L_; ++k) {
    const Level& lv = h.levels[k];
    for (int i = 0; i < rows_[k]; ++i) {
      const int row = off_[k] + i;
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
  determined_ = L_;
  for (int k = 0; k < L_ && determined_ == L_; ++k)
    if (determines(h, k)) determined_ = k;
  // Off rows violated at the start join the working set.
  for (int row = 0; row < M_; ++row) {
    if (status_[row] != Off) continue;
    const Level& lv = h.levels[levelOf_[row]];
    const int i = local_[row];
    status_[row] = violatedSide(lv.lower[i], lv.upper[i], rowValue(row, x_));
  }
  const int maxIt = maxIterations();
  std::fill(keep_.begin(), keep_.end(), 0);
  std::fill(recent_.begin(), recent_.end(), 0);
  std::fill(banned_.begin(), banned_.end(), 0);
  nVisited_ = 0;
  SolveStatus status = SolveStatus::Optimal;
  int it = 0, solved = 0;  // solved: leading levels found optimal so far (they stay so, see the header)
  int resets = 0;          // times the anti-cycling memory was cleared at an unproven stop
  // The donor's factorization is this working set's when both are the same
  // and it was made with the same rank hints and tolerances.
  bool factored = rowsFrom && rowsFrom->factorsFinal_ && rowsFrom->status_ == status_ &&
                  rowsFrom->rankHint_ == lastRank_ && rowsFrom->s_.rankTolerance == s_.rankTolerance &&
                  rowsFrom->s_.rankHysteresis == s_.rankHysteresis;
  if (factored) {
    T_ = rowsFrom->T_;
    tau_ = rowsFrom->tau_;
    std::copy(rowsFrom->perm_.begin(), rowsFrom->perm_.end(), perm_.begin());
    std::copy(rowsFrom->rank_.begin(), rowsFrom->rank_.end(), rank_.begin());
    std::copy(rowsFrom->zOf_.begin(), rowsFrom->zOf_.end(), zOf_.begin());
    std::copy(rowsFrom->zStart_.begin(), rowsFrom->zStart_.end(), zStart_.begin());
    for (int k = 1; k <= L_; ++k)
      if (zOf_[k] == k) Z_[k] = rowsFrom->Z_[k];
    reusedFactors_ = true;
  }
  for (;;) {
    collect(h);
    solveEquality(factored);
    factored = false;
    d_ = xStar_ - x_;
    double step = 1.0;
    int block = -1;
    signed char blockAs = Off;
    for (int row = 0; row < M_; ++row) {
      if (status_[row] != Off) continue;
      const Level& lv = h.levels[levelOf_[row]];
      const int i = local_[row];
      const double ad = rowValue(row, d_);
      if (ad == 0.0) continue;
      const double v = rowValue(row, x_);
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
        std::copy(banned_.begin(), banned_.end(), keep_.begin());
        std::fill(recent_.begin(), recent_.end(), 0);
      }
      x_.noalias() += step * d_;
      status_[block] = blockAs;
    } else {
      x_ = xStar_;
      // The same working set and anti-cycling state as at an earlier release:
      // what was released there led back here (rounding in a degenerate or
      // conflicting level). That row stays for the rest of the solve.
      // (Keys only once a release happened: a steady tick releases nothing.)
      std::uint64_t key = 0;
      int seen = -1;
      if (nVisited_ > 0) {
        key = stateKey();
        for (int v = 0; v < nVisited_ && seen < 0; ++v)
          if (visitedKey_[v] == key) seen = v;
        if (seen >= 0) {
          banned_[visitedRow_[seen]] = 1;
          keep_[visitedRow_[seen]] = 1;
        }
      }
      releasedRow_ = -1;
      const bool released = release(h);
      if (released && seen < 0 && nVisited_ < static_cast<int>(visitedKey_.size())) {
        if (nVisited_ == 0) {  // the first: the key of the state before this release
          const int r = releasedRow_;
          std::swap(status_[r], releasedFrom_);
          std::swap(recent_[r], releasedRecent_);
          key = stateKey();
          std::swap(status_[r], releasedFrom_);
          std::swap(recent_[r], releasedRecent_);
        }
        visitedKey_[nVisited_] = key;
        visitedRow_[nVisited_++] = releasedRow_;
      }
      solved = std::max(solved, verified_);
      if (!released && resets < 2 && (doubt_ < L_ || std::find(keep_.begin(), keep_.end(), 1) != keep_.end())) {
        // Stopped with rows kept against cycling (that would leave, or whose
        // multipliers were not even tested): the levels from there are
        // unproven. Forget the anti-cycling memory and look again (at most
        // twice a solve; maxIterations bounds the rest).
        ++resets;
        std::fill(keep_.begin(), keep_.end(), 0);
        std::fill(recent_.begin(), recent_.end(), 0);
        std::fill(banned_.begin(), banned_.end(), 0);
        nVisited_ = 0;
        continue;
      }
      if (!released) {
        factorsFinal_ = true;  // the last factorization is the final working set's
        break;
      }
    }
    if (++it >= maxIt) {
      status = SolveStatus::IterationLimit;
      break;
    }
    if (s_.timeBudget > 0.0 &&
        std::chrono::duration<double>(Clock::now() - start).count() > s_.timeBudget) {
      status = SolveStatus::TimeLimit;
      break;
    }
  }
  lastIterations_ = it;
  return finish(h, out, status, solved, it);
}

SolveStatus NativeSolver::finish(const Hierarchy& h, HierarchySolution& out, SolveStatus status, int solved, int it) {
  std::copy(rank_.begin(), rank_.end(), lastRank_.begin());
  if (!x_.allFinite()) {
    status = SolveStatus::NumericalFailure;
    x_.setZero();
  }
  warm_ = status != SolveStatus::NumericalFailure;
  out.x = x_;
  const LevelStatus ls = status == SolveStatus::Optimal          ? LevelStatus::Optimal
                         : status == SolveStatus::IterationLimit ? LevelStatus::IterationLimit
                         : status == SolveStatus::TimeLimit      ? LevelStatus::TimeLimit
                                                                 : LevelStatus::NumericalFailure;
  if (status == SolveStatus::NumericalFailure) solved = 0;
  if (n_ == 7)  // rowValue() unrolled; otherwise Eigen's kernel costs fewer instructions
    for (int row = 0; row < M_; ++row) ax_[row] = rowValue(row, x_);
  else
    ax_.noalias() = Ar_ * x_;
  for (int k = 0; k < L_; ++k) {
    double sq = 0.0;  // r_k(x) = ‖v_k(x)‖ (as hqp::residual)
    const Level& lv = h.levels[k];
    for (int i = 0; i < rows_[k]; ++i) {
      const double v = rowViolation(lv.lower[i], lv.upper[i], ax_[off_[k] + i]);
      sq += v * v;
    }
    out.levels[k].residual = std::sqrt(sq);
    out.levels[k].rank = rank_[k];
    out.levels[k].status = rows_[k] == 0 ? LevelStatus::Empty : k < solved ? LevelStatus::Optimal : ls;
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
