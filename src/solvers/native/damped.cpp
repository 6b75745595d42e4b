// The native solver's damped mode (NativeSettings::damping = λ > 0): the
// semantics of the damped cascade (CascadeSolver with CascadeSettings::damping),
// solved level by level in the null space of what the levels above fixed.
//
// Level k minimises  ½ Σ_i dist(a_i x, [l_i, u_i])² + ½ λ² ‖x‖²  (its rows
// soft) plus the soft holds of the levels above, subject to the levels
// above: their equality rows' singular directions in the freedom left (by
// one-sided Jacobi) with σ >= κλ (NativeSettings::softHold) are fixed at the
// values reached (the frozen span: x = x₀ + Z d with Z an orthonormal basis
// of its complement, grown by one Householder reflection per direction), the
// weaker ones d are held softly, ½ ω (dᵀx − dᵀx_k)² in every level below
// (rows of the stacked least squares); their inequality rows keep their bounds, widened to hold
// the value reached and NativeSettings::violationSlack of its violation
// beyond (the constraint rows): a lower level may lessen a violation above
// it and add at most that fraction to it, and nothing jumps as a row crosses
// its bound or as a violated row's weight in the freedom left passes
// through zero. A damped level's solution is a single point, so (unlike the plain
// hierarchy) a constraint row that holds level k at its bound is level k's
// active constraint, never part of a higher level's least squares.
//
// Each level is a strictly convex piecewise-quadratic problem, solved by a
// primal active-set method from the point the level above left (feasible
// for every constraint row): the rows in the least squares are the level's
// equality rows and its inequality rows violated at the current point; the
// working set W holds constraint rows at a bound. An iteration solves
//   min_e ‖A_S Y e − (t_S − A_S x)‖² + λ² ‖e + Yᵀ x‖²,  Y = null(C_W) within Z,
// as one stacked least-squares problem (a Householder QR, full rank since
// λ > 0; with fewer rows m than freedom q, through a QR of (A_S Y)ᵀ and an
// m x m damped problem instead), steps toward it until a constraint row or an off inequality row of
// the level reaches its bound, and drops rows the step took inside. At a full
// step with no such change, a constraint row leaves W when its multiplier has
// the wrong sign; none: the level is optimal and freezes. Every iteration
// lowers the level's objective (the least-squares surrogate equals it at the
// start of each step and bounds it above along the step), so levels finished
// are final: lower levels never change their equality rows' values in the
// directions held exactly nor add to the violation of their inequality rows
// (beyond the slack); directions held softly they change at a cost.
//
// The hard level is solved the same way with a tiny damping (1e-9 of its
// largest row norm): it only has to reach a point of least violation, from
// which the soft levels start; its rows then freeze or constrain like any
// level's. Since every soft level's solution is a point, the last one is
// also the least-norm point of what all levels leave: no final stage.
//
// A level's rank is the number of directions it fixes exactly (with
// NativeSettings::rankHysteresis on that decision where κ = 0); the last
// level's are only counted (singular values, no directions: no level below
// holds them). Iterations are counted
// over all levels against maxIterations, with the time budget checked after
// each; an early exit keeps the levels finished (status Optimal) and the
// point reached, feasible for them. solveReusing starts a problem whose first
// levels equal a donor's from the donor's state after them (checkpoints of x
// per level; the basis columns of later levels only refine the donor's null
// space block), so a transition's shared prefix is solved once per tick.

#include <algorithm>
#include <chrono>
#include <cmath>

#include "../householder.hpp"
#include "../jacobi.hpp"
#include "native-impl.hpp"

namespace hqp {

namespace hh = householder;

namespace {
// A softly held direction this heavy is held exactly instead (its weight
// differs from an exact hold by less than the rounding of the solve).
constexpr double kHardWeight = 1e12;

// out[c · stride] = a · M's column c (n x cols, column-major), c < cols; a
// row on the one variable v (v >= 0: a bound, a posture's joint, a force)
// reads M's row v instead of a dot product of length n (the same values).
[[gnu::always_inline]] inline void rowOnColumns(const double* a, int v, int n, const double* M, int cols, double* out,
                                                long stride) {
  if (v >= 0)
    for (int c = 0; c < cols; ++c) out[c * stride] = a[v] * M[v + static_cast<long>(c) * n];
  else
    for (int c = 0; c < cols; ++c) out[c * stride] = hh::dot(a, M + static_cast<long>(c) * n, n);
}
}  // namespace

void NativeSolver::Impl::setupDamped() {
  const int n1 = std::max(n_, 1);
  int maxRows = 0, maxSoft = 0;
  for (int k = 0; k < L_; ++k) {
    maxRows = std::max(maxRows, rows_[k]);
    maxSoft += std::min(rows_[k], n_);
  }
  U_.setIdentity(n_, n_);
  nF_ = 0;
  nW_ = 0;
  role_.assign(M_, RoleNone);
  wasFrozen_.assign(M_, 0);
  frozen_.assign(L_, 0);
  wList_.assign(n1, 0);
  cLo_.setZero(M_);
  cUp_.setZero(M_);
  Bt_.setZero(n1, n1);
  Y_.setZero(n1, n1);
  G_.setZero(maxRows + maxSoft + n1, n1);
  tauW_.setZero(n1);
  tauG_.setZero(n1);
  u_.setZero(n1);
  Sm_.setZero(2 * n1, n1);
  rhs_.setZero(maxRows + maxSoft + n1);
  softD_.setZero(n1, std::max(maxSoft, 1));
  softF_.setZero(n1, std::max(maxRows, 1));
  softC_.setZero(std::max(maxSoft, 1));
  softW_.setZero(std::max(maxSoft, 1));
  nSoft_ = 0;
  softEnd_.assign(L_, 0);
  eqRows_.assign(std::max(maxRows, 1), 0);
  e_.setZero(n1);
  p_.setZero(n_);
  ckX_.setZero(n_, L_);
  ckLevels_ = 0;
  ckReusable_ = false;
}

HQP_MULTIVERSION int NativeSolver::Impl::dampedNullSpace(bool formY) {
  // Bt = Zᵀ C_Wᵀ = Q R (Householder, in place); a W row whose column is
  // (numerically) in the span of the ones before it is implied by them and
  // leaves W. Y = Z Q: its columns from nW_ on span the null space of C_W in Z.
  // Rows [0, wDone_) of W are factored already and Y_ holds Z H_0 ⋯ H_{yDone_−1}
  // (the same products, in the same order, as from scratch); without formY
  // Y_ is left as it is (dampedFormY, or the steps through Z and Q).
  const int nz = n_ - nF_;
  const double* Z = U_.data() + static_cast<long>(nF_) * n_;
  const int ldB = static_cast<int>(Bt_.rows());
  int j = wDone_;
  for (int w = wDone_; w < nW_; ++w) {
    const int row = wList_[w];
    const double* a = Ar_.data() + static_cast<long>(row) * n_;
    double* col = Bt_.data() + static_cast<long>(j) * ldB;
    rowOnColumns(a, singleRow(row), n_, Z, nz, col, 1);  // Zᵀ a
    for (int c = 0; c < j; ++c)
      hh::applyLeft(col + c, ldB, nz - c, 1, Bt_.data() + static_cast<long>(c) * ldB + c + 1, tauW_[c]);
    if (j >= nz || std::sqrt(hh::dot(col + j, col + j, nz - j)) <= s_.rankTolerance * scale_[row]) {
      status_[row] = Off;
      continue;
    }
    tauW_[j] = hh::make(col + j, nz - j);
    wList_[j++] = row;
  }
  nW_ = wDone_ = j;
  if (formY) dampedFormY();
  return nz - j;
}

HQP_MULTIVERSION void NativeSolver::Impl::dampedFormY() {
  const int nz = n_ - nF_, ldB = static_cast<int>(Bt_.rows());
  if (!yFormed_) {
    if (nz > 0) Y_.leftCols(nz) = U_.middleCols(nF_, nz);
    yDone_ = 0;
    yFormed_ = true;
  }
  for (int c = yDone_; c < nW_; ++c)
    hh::applyRight(Y_.data() + static_cast<long>(c) * n_, n_, n_, nz - c,
                   Bt_.data() + static_cast<long>(c) * ldB + c + 1, tauW_[c], work_.data());
  yDone_ = nW_;
}

HQP_MULTIVERSION void NativeSolver::Impl::toFreedom(const double* v, double* c) const {
  const int nz = n_ - nF_, ldB = static_cast<int>(Bt_.rows());
  const double* Z = U_.data() + static_cast<long>(nF_) * n_;
  for (int i = 0; i < nz; ++i) c[i] = hh::dot(Z + static_cast<long>(i) * n_, v, n_);
  for (int w = 0; w < nW_; ++w)
    hh::applyLeft(c + w, nz, nz - w, 1, Bt_.data() + static_cast<long>(w) * ldB + w + 1, tauW_[w]);
}

HQP_MULTIVERSION void NativeSolver::Impl::fromFreedom(double* c, double* v) const {
  const int nz = n_ - nF_, ldB = static_cast<int>(Bt_.rows());
  const double* Z = U_.data() + static_cast<long>(nF_) * n_;
  for (int w = nW_ - 1; w >= 0; --w)
    hh::applyLeft(c + w, nz, nz - w, 1, Bt_.data() + static_cast<long>(w) * ldB + w + 1, tauW_[w]);
  for (int i = 0; i < n_; ++i) v[i] = 0.0;
  for (int j = 0; j < nz; ++j) {
    const double cj = c[j];
    const double* z = Z + static_cast<long>(j) * n_;
    for (int i = 0; i < n_; ++i) v[i] += cj * z[i];
  }
}

HQP_MULTIVERSION bool NativeSolver::Impl::impliedInFreedom(int row, int q) {
  // A row whose component in the freedom left (the null space of C_W in Z:
  // Y's columns from nW_ on) is below the rank tolerance is one that
  // dampedNullSpace() would drop from W as implied: it must not block a
  // step either, or the step stops at it, W drops it, and so on forever.
  const double* a = Ar_.data() + static_cast<long>(row) * n_;
  double c2 = 0.0;
  if (!yFormed_ || yDone_ < nW_) {  // Y not formed: through Z and Q
    toFreedom(a, work_.data());
    c2 = hh::dot(work_.data() + nW_, work_.data() + nW_, q);
  } else {
    for (int j = nW_; j < nW_ + q; ++j) {
      const double d = hh::dot(Y_.data() + static_cast<long>(j) * n_, a, n_);
      c2 += d * d;
    }
  }
  return std::sqrt(c2) <= s_.rankTolerance * scale_[row];
}

double NativeSolver::Impl::dampedTarget(const Level& lv, int row) const {
  const int i = local_[row];
  return status_[row] == Upper ? lv.upper[i] : lv.lower[i];
}

HQP_MULTIVERSION void NativeSolver::Impl::dampedStep(const Hierarchy& h, int k, double lambda, int q) {
  p_.setZero();
  if (q == 0) return;
  const Level& lv = h.levels[k];
  const double* Y = Y_.data() + static_cast<long>(nW_) * n_;
  const int ldG = static_cast<int>(G_.rows());
  double* G = G_.data();
  int m = nSoft_;
  for (int i = 0; i < rows_[k]; ++i) {
    const int row = off_[k] + i;
    if (role_[row] == RoleOwn && status_[row] != Off) ++m;
  }
  if (m < q) {
    dampedStepFewRows(lv, k, lambda, q);
    return;
  }
  m = 0;
  for (int i = 0; i < rows_[k]; ++i) {
    const int row = off_[k] + i;
    if (role_[row] != RoleOwn || status_[row] == Off) continue;
    const double* a = Ar_.data() + static_cast<long>(row) * n_;
    rowOnColumns(a, singleRow(row), n_, Y, q, G + m, ldG);
    rhs_[m] = dampedTarget(lv, row) - hh::dot(a, x_.data(), n_);
    ++m;
  }
  for (int j = 0; j < nSoft_; ++j, ++m) {  // the directions held softly above
    const double* d = softD_.data() + static_cast<long>(j) * n_;
    const double w = softW_[j];
    for (int c = 0; c < q; ++c) G[m + static_cast<long>(c) * ldG] = w * hh::dot(d, Y + static_cast<long>(c) * n_, n_);
    rhs_[m] = w * (softC_[j] - hh::dot(d, x_.data(), n_));
  }
  for (int c = 0; c < q; ++c) {
    double* col = G + static_cast<long>(c) * ldG + m;
    for (int r = 0; r < q; ++r) col[r] = r == c ? lambda : 0.0;
    rhs_[m + c] = -lambda * hh::dot(Y + static_cast<long>(c) * n_, x_.data(), n_);
  }
  const int rows = m + q;
  for (int c = 0; c < q; ++c) {
    double* col = G + static_cast<long>(c) * ldG;
    const double tau = hh::make(col + c, rows - c);
    if (c + 1 < q) hh::applyLeft(col + ldG + c, ldG, rows - c, q - c - 1, col + c + 1, tau);
    hh::applyLeft(rhs_.data() + c, rows, rows - c, 1, col + c + 1, tau);
  }
  hh::solveUpper(G, ldG, q, rhs_.data(), e_.data());
  for (int c = 0; c < q; ++c) {
    const double ec = e_[c];
    const double* y = Y + static_cast<long>(c) * n_;
    for (int i = 0; i < n_; ++i) p_[i] += ec * y[i];
  }
}

HQP_MULTIVERSION void NativeSolver::Impl::dampedStepFewRows(const Level& lv, int k, double lambda, int q) {
  // Fewer rows m in the least squares than freedom q (a task below a box):
  // with f = e + Yᵀx the problem is min ‖G f − b‖² + λ²‖f‖², b = r + G Yᵀx;
  // Gᵀ = Q₁ R₁ (Householder, q x m) gives f = Q₁ u, u the m x m damped least
  // squares [R₁ᵀ; λI] u ≈ [b; 0]: O(q m²) instead of the stacked O((m + q) q²).
  const double* Y = Y_.data() + static_cast<long>(nW_) * n_;
  const int ldG = static_cast<int>(G_.rows()), ldS = static_cast<int>(Sm_.rows());
  double* Gt = G_.data();  // q x m: column s = Yᵀ a_s
  double* c = e_.data();   // Yᵀ x, then e
  for (int j = 0; j < q; ++j) c[j] = hh::dot(Y + static_cast<long>(j) * n_, x_.data(), n_);
  int m = 0;
  for (int i = 0; i < rows_[k]; ++i) {
    const int row = off_[k] + i;
    if (role_[row] != RoleOwn || status_[row] == Off) continue;
    const double* a = Ar_.data() + static_cast<long>(row) * n_;
    double* col = Gt + static_cast<long>(m) * ldG;
    rowOnColumns(a, singleRow(row), n_, Y, q, col, 1);
    rhs_[m] = dampedTarget(lv, row) - hh::dot(a, x_.data(), n_) + hh::dot(col, c, q);
    ++m;
  }
  for (int s = 0; s < nSoft_; ++s, ++m) {  // the directions held softly above
    const double* d = softD_.data() + static_cast<long>(s) * n_;
    const double w = softW_[s];
    double* col = Gt + static_cast<long>(m) * ldG;
    for (int j = 0; j < q; ++j) col[j] = w * hh::dot(d, Y + static_cast<long>(j) * n_, n_);
    rhs_[m] = w * (softC_[s] - hh::dot(d, x_.data(), n_)) + hh::dot(col, c, q);
  }
  for (int j = 0; j < m; ++j) {
    double* col = Gt + static_cast<long>(j) * ldG;
    tauG_[j] = hh::make(col + j, q - j);
    if (j + 1 < m) hh::applyLeft(col + ldG + j, ldG, q - j, m - j - 1, col + j + 1, tauG_[j]);
  }
  // [R₁ᵀ; λI] (2m x m) and its QR; R₁(j, i) sits at Gt[j + i ldG], j <= i.
  double* S = Sm_.data();
  for (int j = 0; j < m; ++j) {
    double* col = S + static_cast<long>(j) * ldS;
    for (int i = 0; i < m; ++i) col[i] = i >= j ? Gt[j + static_cast<long>(i) * ldG] : 0.0;
    for (int i = 0; i < m; ++i) col[m + i] = i == j ? lambda : 0.0;
    rhs_[m + j] = 0.0;
  }
  for (int j = 0; j < m; ++j) {
    double* col = S + static_cast<long>(j) * ldS;
    const double tau = hh::make(col + j, 2 * m - j);
    if (j + 1 < m) hh::applyLeft(col + ldS + j, ldS, 2 * m - j, m - j - 1, col + j + 1, tau);
    hh::applyLeft(rhs_.data() + j, 2 * m, 2 * m - j, 1, col + j + 1, tau);
  }
  double* v = u_.data();  // u, then Q₁ (u; 0) = f
  hh::solveUpper(S, ldS, m, rhs_.data(), v);
  for (int j = m; j < q; ++j) v[j] = 0.0;
  for (int j = m - 1; j >= 0; --j) hh::applyLeft(v + j, q, q - j, 1, Gt + static_cast<long>(j) * ldG + j + 1, tauG_[j]);
  for (int j = 0; j < q; ++j) {
    const double ej = v[j] - c[j];
    const double* y = Y + static_cast<long>(j) * n_;
    for (int i = 0; i < n_; ++i) p_[i] += ej * y[i];
  }
}

bool NativeSolver::Impl::dampedUpdateOwn(const Hierarchy& h, int k) {
  // Inequality rows of level k in the least squares when violated, out of it
  // when the step took them inside (by more than the tolerance).
  const Level& lv = h.levels[k];
  bool changed = false;
  for (int i = 0; i < rows_[k]; ++i) {
    const int row = off_[k] + i;
    signed char& st = status_[row];
    if (role_[row] != RoleOwn || st == Equal) continue;
    const double lo = lv.lower[i], up = lv.upper[i], v = rowValue(row, x_);
    signed char want = violatedSide(lo, up, v);
    // Within the tolerance of its bound a row keeps its place (in or out).
    if (want == Off && !((st == Lower && v > lo + feasTol(lo)) || (st == Upper && v < up - feasTol(up)))) want = st;
    if (want != st) {
      st = want;
      changed = true;
    }
  }
  return changed;
}

HQP_MULTIVERSION int NativeSolver::Impl::dampedRelease(const Hierarchy& h, int k, double lambda) {
  // KKT of level k on the working set: Zᵀ (g + C_Wᵀ μ) = 0, g the gradient
  // of its objective; a row at its upper bound needs μ >= 0, at its lower μ <= 0.
  if (nW_ == 0) return -1;
  const Level& lv = h.levels[k];
  g_ = (lambda * lambda) * x_;
  for (int i = 0; i < rows_[k]; ++i) {
    const int row = off_[k] + i;
    if (role_[row] != RoleOwn || status_[row] == Off) continue;
    const double r = rowValue(row, x_) - dampedTarget(lv, row);
    g_.noalias() += r * Ar_.row(row).transpose();
  }
  for (int j = 0; j < nSoft_; ++j) {
    const double* d = softD_.data() + static_cast<long>(j) * n_;
    const double r = softW_[j] * softW_[j] * (hh::dot(d, x_.data(), n_) - softC_[j]);
    for (int i = 0; i < n_; ++i) g_[i] += r * d[i];
  }
  const int nz = n_ - nF_;
  const double* Z = U_.data() + static_cast<long>(nF_) * n_;
  const int ldB = static_cast<int>(Bt_.rows());
  for (int i = 0; i < nz; ++i) h_[i] = hh::dot(Z + static_cast<long>(i) * n_, g_.data(), n_);
  for (int c = 0; c < nW_; ++c)
    hh::applyLeft(h_.data() + c, nz, nz - c, 1, Bt_.data() + static_cast<long>(c) * ldB + c + 1, tauW_[c]);
  for (int c = 0; c < nW_; ++c) h_[c] = -h_[c];
  hh::solveUpper(Bt_.data(), ldB, nW_, h_.data(), mu_.data());
  const double tol = s_.multiplierTolerance * (1.0 + g_.norm());
  int worst = -1;
  double worstBy = tol;
  for (int c = 0; c < nW_; ++c) {
    const int row = wList_[c];
    const double m = mu_[c] * scale_[row];  // the multiplier of the unit-norm row
    const double wrong = status_[row] == Upper ? -m : m;
    if (wrong > worstBy) {
      worstBy = wrong;
      worst = c;
    }
  }
  return worst;
}

HQP_MULTIVERSION void NativeSolver::Impl::dampedFreeze(const Hierarchy& h, int k) {
  const Level& lv = h.levels[k];
  const double hyst = std::max(1.0, s_.rankHysteresis);
  const bool soft = s_.softHold > 0.0 && !(k == 0 && h.hasHardLevel());
  // No level below the last one: its directions are only counted (its rank).
  const bool last = k + 1 == L_ && soft;
  int equalities = 0;
  for (int i = 0; i < rows_[k]; ++i) {
    const int row = off_[k] + i;
    if (role_[row] != RoleOwn) continue;
    const double lo = lv.lower[i], up = lv.upper[i], v = rowValue(row, x_);
    const bool equality = status_[row] == Equal;
    status_[row] = Off;
    if (!equality) {  // an inequality keeps its bounds, widened to hold v (and its slack), for the levels below
      role_[row] = RoleConstraint;
      wasFrozen_[row] = 0;
      const double give = s_.violationSlack;
      cLo_[row] = v < lo ? v - give * (lo - v) : lo;
      cUp_[row] = v > up ? v + give * (v - up) : up;
      continue;
    }
    role_[row] = RoleFrozen;
    if (soft) {
      wasFrozen_[row] = 0;
      eqRows_[equalities++] = row;
      continue;
    }
    const int nz = n_ - nF_;
    if (nz == 0) continue;
    // Its component in Z; if independent, a reflection turns Z so that its
    // first column is that direction, which then joins the frozen span.
    zCoordinates(Ar_.data() + static_cast<long>(row) * n_);
    const double tol = s_.rankTolerance * scale_[row] / (wasFrozen_[row] ? hyst : 1.0);
    const bool independent = std::sqrt(hh::dot(h_.data(), h_.data(), nz)) > tol;
    wasFrozen_[row] = independent;
    if (independent) freezeCoordinates(k);
  }
  if (equalities == 0) return;
  if (last)
    frozen_[k] += dampedStrongDirections(equalities);
  else
    dampedHoldSoftly(k, equalities);
}

HQP_MULTIVERSION int NativeSolver::Impl::dampedStrongDirections(int equalities) {
  // The singular values of E Z (one-sided Jacobi on its smaller side, no
  // singular vectors): how many directions dampedHoldSoftly would hold exactly.
  const int nz = n_ - nF_;
  if (nz == 0) return 0;
  // Rows I x = t, every one an equality: E Z = Z, its singular values all 1.
  if (dampedIdentity_ && equalities == n_) return s_.rankTolerance < 1.0 && dampedWeight(1.0) == HUGE_VAL ? nz : 0;
  const bool rowsSide = equalities > nz;  // Jacobi on B = E Z's nz columns, else on (E Z)ᵀ's
  const int len = rowsSide ? equalities : nz, cols = rowsSide ? nz : equalities;
  double* B = G_.data();  // len x cols, leading dimension len (workspace)
  double big = 0.0;
  for (int j = 0; j < equalities; ++j) {
    const int row = eqRows_[j];
    big = std::max(big, scale_[row]);
    zCoordinates(Ar_.data() + static_cast<long>(row) * n_);
    for (int c = 0; c < nz; ++c) B[rowsSide ? j + static_cast<long>(c) * len : c + static_cast<long>(j) * len] = h_[c];
  }
  jacobi::orthogonaliseColumns(B, len, len, cols);
  int count = 0;
  for (int j = 0; j < cols; ++j) {
    const double* b = B + static_cast<long>(j) * len;
    const double sigma = std::sqrt(hh::dot(b, b, len));
    if (sigma > s_.rankTolerance * big && dampedWeight(sigma) == HUGE_VAL) ++count;
  }
  return count;
}

double NativeSolver::Impl::dampedWeight(double sigma) const {
  const double lambda = s_.damping, r = sigma / (s_.softHold * lambda);
  if (r >= 1.0) return HUGE_VAL;
  const double omega = (sigma / lambda) * (sigma / lambda) / (1.0 - r * r);
  return omega >= kHardWeight ? HUGE_VAL : omega;
}

HQP_MULTIVERSION void NativeSolver::Impl::dampedHoldSoftly(int k, int equalities) {
  // The level's singular directions in the freedom left, by one-sided
  // Jacobi on whichever side is smaller: on F = Z Zᵀ Eᵀ (n x m, its columns
  // turn into σ_j d_j) when m <= nz, else on B = E Z (m x nz, its columns
  // turn into σ_j u_j, and the rotations into the identity give v_j: d_j =
  // Z v_j). Strong directions join the frozen span (one reflection each),
  // weak ones are held with their weight.
  const int nz = n_ - nF_;
  if (nz == 0) return;
  double* F = softF_.data();
  double big = 0.0;
  const bool rowsSide = equalities > nz;  // Jacobi on B's nz columns
  double* B = G_.data();                  // m x nz, leading dimension m (workspace)
  double* V = Y_.data();                  // nz x nz
  for (int j = 0; j < equalities; ++j) {
    const int row = eqRows_[j];
    big = std::max(big, scale_[row]);
    zCoordinates(Ar_.data() + static_cast<long>(row) * n_);
    if (rowsSide) {
      for (int c = 0; c < nz; ++c) B[j + static_cast<long>(c) * equalities] = h_[c];
      continue;
    }
    fromZ(h_.data(), 1.0, F + static_cast<long>(j) * n_);
  }
  int count = equalities;
  if (rowsSide) {
    for (int c = 0; c < nz; ++c)
      for (int i = 0; i < nz; ++i) V[i + static_cast<long>(c) * nz] = i == c ? 1.0 : 0.0;
    jacobi::orthogonaliseColumns(B, equalities, equalities, nz, V, nz, nz);
    // F's column c = σ_c d_c = Z (σ_c v_c), σ_c = |B's column c|.
    for (int c = 0; c < nz; ++c) {
      const double* bc = B + static_cast<long>(c) * equalities;
      fromZ(V + static_cast<long>(c) * nz, std::sqrt(hh::dot(bc, bc, equalities)), F + static_cast<long>(c) * n_);
    }
    count = nz;
  } else {
    jacobi::orthogonaliseColumns(F, n_, n_, equalities);
  }
  int nStrong = 0;
  for (int j = 0; j < count; ++j) {
    double* f = F + static_cast<long>(j) * n_;
    const double sigma = std::sqrt(hh::dot(f, f, n_));
    if (!(sigma > s_.rankTolerance * big)) continue;  // no direction
    for (int i = 0; i < n_; ++i) f[i] /= sigma;
    const double omega = dampedWeight(sigma);
    if (omega == HUGE_VAL) {  // held exactly: moved to the front for the reflections
      if (j != nStrong) {
        double* g = F + static_cast<long>(nStrong) * n_;
        for (int i = 0; i < n_; ++i) std::swap(f[i], g[i]);
      }
      ++nStrong;
      continue;
    }
    double* d = softD_.data() + static_cast<long>(nSoft_) * n_;
    for (int i = 0; i < n_; ++i) d[i] = f[i];
    softC_[nSoft_] = hh::dot(d, x_.data(), n_);
    softW_[nSoft_] = std::sqrt(omega);
    ++nSoft_;
  }
  for (int j = 0; j < nStrong && nF_ < n_; ++j) {
    zCoordinates(F + static_cast<long>(j) * n_);
    freezeCoordinates(k);
  }
}

HQP_MULTIVERSION void NativeSolver::Impl::zCoordinates(const double* a) {
  const double* Z = U_.data() + static_cast<long>(nF_) * n_;
  for (int c = 0; c < n_ - nF_; ++c) h_[c] = hh::dot(Z + static_cast<long>(c) * n_, a, n_);
}

HQP_MULTIVERSION void NativeSolver::Impl::freezeCoordinates(int k) {
  // A reflection turns Z so that its first column is the direction h_
  // gives; that column joins the frozen span.
  const int nz = n_ - nF_;
  double* Z = U_.data() + static_cast<long>(nF_) * n_;
  const double tau = hh::make(h_.data(), nz);
  hh::applyRight(Z, n_, n_, nz, h_.data() + 1, tau, work_.data());
  ++nF_;
  ++frozen_[k];
}

void NativeSolver::Impl::fromZ(const double* coords, double scale, double* out) const {
  const double* Z = U_.data() + static_cast<long>(nF_) * n_;
  for (int i = 0; i < n_; ++i) out[i] = 0.0;
  for (int c = 0; c < n_ - nF_; ++c) {
    const double w = scale * coords[c];
    const double* z = Z + static_cast<long>(c) * n_;
    for (int i = 0; i < n_; ++i) out[i] += w * z[i];
  }
}

SolveStatus NativeSolver::Impl::solveSharedLevels(const Hierarchy& h, const HierarchicalSolver& donorBase, int shared,
                                                  HierarchySolution& out) {
  const Impl* d = of(donorBase);
  const int L = static_cast<int>(h.levels.size());
  bool fits = s_.damping > 0.0 && d && d != this && shared > 0 && shared <= L && d->ckReusable_ &&
              d->ckLevels_ >= shared && d->n_ == h.n && d->s_.damping == s_.damping &&
              d->s_.violationSlack == s_.violationSlack && d->s_.softHold == s_.softHold &&
              d->s_.rankTolerance == s_.rankTolerance && d->s_.feasibilityTolerance == s_.feasibilityTolerance &&
              d->s_.rankHysteresis == s_.rankHysteresis;
  for (int k = 0; fits && k < shared; ++k) fits = d->rows_[k] == h.levels[k].rows();
  if (!fits) return solve(h, out);
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = s_.timeBudget > 0.0 ? Clock::now() : Clock::time_point{};
  loadRows(h);
  out.resize(n_, L_);
  // The donor's state after its level shared − 1. Later levels only turned its
  // null-space block and froze directions inside it: columns [0, nF) are as
  // they were then, and [nF, n) still span that null space.
  const int rowsAbove = off_[shared];
  x_ = d->ckX_.col(shared - 1);
  U_ = d->U_;
  nF_ = 0;
  for (int k = 0; k < L_; ++k) {
    frozen_[k] = k < shared ? d->frozen_[k] : 0;
    nF_ += frozen_[k];
  }
  std::copy(d->role_.begin(), d->role_.begin() + rowsAbove, role_.begin());
  std::copy(d->wasFrozen_.begin(), d->wasFrozen_.begin() + rowsAbove, wasFrozen_.begin());
  cLo_.head(rowsAbove) = d->cLo_.head(rowsAbove);
  cUp_.head(rowsAbove) = d->cUp_.head(rowsAbove);
  ckX_.leftCols(shared) = d->ckX_.leftCols(shared);
  nSoft_ = d->softEnd_[shared - 1];
  softD_.leftCols(nSoft_) = d->softD_.leftCols(nSoft_);
  softC_.head(nSoft_) = d->softC_.head(nSoft_);
  softW_.head(nSoft_) = d->softW_.head(nSoft_);
  std::copy(d->softEnd_.begin(), d->softEnd_.begin() + shared, softEnd_.begin());
  return solveDamped(h, out, start, shared);
}

SolveStatus NativeSolver::Impl::solveDamped(const Hierarchy& h, HierarchySolution& out,
                                            std::chrono::steady_clock::time_point start, int first) {
  using Clock = std::chrono::steady_clock;
  if (first == 0) {
    const bool warm = warm_ && s_.warmStart && x_.allFinite();
    if (!warm) x_.setZero();
    U_.setIdentity();
    nF_ = 0;
    nSoft_ = 0;
    std::fill(frozen_.begin(), frozen_.end(), 0);
  }
  nW_ = 0;  // a working set is only a start: every level may begin without one
  std::fill(role_.begin() + off_[first], role_.end(), RoleNone);
  std::fill(status_.begin(), status_.end(), Off);
  ckLevels_ = first;
  ckReusable_ = false;
  const int maxIt = s_.maxIterations > 0 ? s_.maxIterations : 50 + 4 * (M_ + n_);
  SolveStatus status = SolveStatus::Optimal;
  int it = 0, solved = first, levelSolves = 0;  // solved: leading levels finished (final, see the file comment)
  bool stopped = false;
  for (int k = first; k < L_ && !stopped; ++k) {
    if (nF_ == n_) {  // x is fixed: no level below can change it
      for (int j = k; j < L_; ++j) {
        ckX_.col(j) = x_;
        softEnd_[j] = nSoft_;
      }
      ckLevels_ = L_;
      solved = L_;
      break;
    }
    const Level& lv = h.levels[k];
    double lambda = s_.damping;
    if (k == 0 && h.hasHardLevel()) {
      double big = 0.0;
      for (int i = 0; i < rows_[0]; ++i) big = std::max(big, scale_[i]);
      lambda = 1e-9 * std::max(big, 1e-300);
    }
    bool any = false;
    for (int i = 0; i < rows_[k]; ++i) {
      const int row = off_[k] + i;
      switch (rowKind(lv.lower[i], lv.upper[i])) {
        case RowKind::Free: break;
        case RowKind::Equality:
          role_[row] = RoleOwn;
          status_[row] = Equal;
          any = true;
          break;
        case RowKind::Inequality:
          role_[row] = RoleOwn;
          any = true;
          break;
      }
    }
    dampedIdentity_ = rows_[k] == n_;  // rows I x = t, every one an equality
    for (int i = 0; i < rows_[k] && dampedIdentity_; ++i) {
      const int row = off_[k] + i;
      dampedIdentity_ = status_[row] == Equal && singleRow(row) == i && Ar_(row, i) == 1.0;
    }
    dampedUpdateOwn(h, k);
    wDone_ = yDone_ = 0;  // Z is new (the levels above froze directions), and Y_ was a workspace
    yFormed_ = false;
    for (;;) {
      if (!any) break;
      const int q = dampedNullSpace(!dampedIdentity_);
      if (dampedIdentity_ && q > 0 && nSoft_ < q) {
        dampedStepIdentity(lv, lambda, q);
      } else {
        if (dampedIdentity_) dampedFormY();
        dampedStep(h, k, lambda, q);
      }
      const double pn = p_.norm();
      double step = 1.0;
      int block = -1;
      signed char blockAs = Off;
      for (int row = 0; row < off_[k + 1] && pn > 0.0; ++row) {
        if (status_[row] != Off || (role_[row] != RoleConstraint && role_[row] != RoleOwn)) continue;
        const bool own = role_[row] == RoleOwn;
        const double lo = own ? lv.lower[local_[row]] : cLo_[row];
        const double up = own ? lv.upper[local_[row]] : cUp_[row];
        const double ad = rowValue(row, p_);
        if (std::abs(ad) <= 1e-12 * scale_[row] * pn) continue;  // moves along it
        if (std::abs(ad) <= s_.rankTolerance * scale_[row] * pn && impliedInFreedom(row, q)) continue;
        const double v = rowValue(row, x_);
        if (ad < 0.0 && std::isfinite(lo)) {
          const double t = std::max(0.0, (lo - v) / ad);
          if (t < step) {
            step = t;
            block = row;
            blockAs = Lower;
          }
        } else if (ad > 0.0 && std::isfinite(up)) {
          const double t = std::max(0.0, (up - v) / ad);
          if (t < step) {
            step = t;
            block = row;
            blockAs = Upper;
          }
        }
      }
      x_.noalias() += step * p_;
      bool changed = false;
      if (block >= 0) {
        status_[block] = blockAs;
        if (role_[block] == RoleConstraint) wList_[nW_++] = block;
        changed = true;
      }
      if (dampedUpdateOwn(h, k)) changed = true;
      if (!changed) {
        const int c = dampedRelease(h, k, lambda);
        if (c < 0) break;  // level k is optimal
        status_[wList_[c]] = Off;
        for (int j = c + 1; j < nW_; ++j) wList_[j - 1] = wList_[j];
        --nW_;
        wDone_ = std::min(wDone_, c);  // the rows before it keep their columns
        if (yFormed_ && yDone_ > c) {
          // Y_ back to Z H_0 ⋯ H_{c−1}: the reflections from c undone (each
          // its own inverse) where fewer than those before c, else formed again.
          if (yDone_ - c < c) {
            const int nz = n_ - nF_, ldB = static_cast<int>(Bt_.rows());
            for (int w = yDone_ - 1; w >= c; --w)
              hh::applyRight(Y_.data() + static_cast<long>(w) * n_, n_, n_, nz - w,
                             Bt_.data() + static_cast<long>(w) * ldB + w + 1, tauW_[w], work_.data());
            yDone_ = c;
          } else {
            yFormed_ = false;
          }
        }
      }
      if (++it >= maxIt) {
        status = SolveStatus::IterationLimit;
        stopped = true;
        break;
      }
      if (s_.timeBudget > 0.0 && std::chrono::duration<double>(Clock::now() - start).count() > s_.timeBudget) {
        status = SolveStatus::TimeLimit;
        stopped = true;
        break;
      }
    }
    if (stopped) break;
    dampedFreeze(h, k);
    softEnd_[k] = nSoft_;
    if (any && !(k == 0 && h.hasHardLevel())) ++levelSolves;
    ckX_.col(k) = x_;
    ckLevels_ = solved = k + 1;
  }
  lastIterations_ = it;
  for (int k = 0; k < L_; ++k) rank_[k] = frozen_[k];
  const SolveStatus st = finish(h, out, status, solved, it);
  ckReusable_ = st == SolveStatus::Optimal || st == SolveStatus::HardInfeasible;
  out.levelSolves = levelSolves;
  return st;
}

}  // namespace hqp
