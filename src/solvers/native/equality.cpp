// The native solver's equality hierarchy of a working set: level by level
// in the null space left above (Householder QR with column pivoting: rank,
// least-squares least-norm step). The null space left above a level is
// kept as the reflections of the levels above, through which a level's rows
// reach it (projectDown) and x* comes back (liftUp), the steps in
// coordinates (native-impl.hpp); the first level's rows on one variable
// each (bounds) are pivots by a permutation of the variables, not by
// reflections (leadPivots). Or, with NativeSettings::nullSpace = Basis,
// formed (nextBasis: Z explicit), the steps in x.
#include "native-impl.hpp"

#include "../householder.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace hqp {
void NativeSolver::Impl::collect(const Hierarchy& h) {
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

bool NativeSolver::Impl::determines(const Hierarchy& h, int k) {
  // Equality rows of full column rank: a strictly convex level, whose
  // minimiser over what the levels above leave is a single point. The rank
  // is kept while the rows stay the same (a posture task's usually do).
  const Level& lv = h.levels[k];
  if (rows_[k] < n_) return false;
  for (int i = 0; i < rows_[k]; ++i)
    if (status_[off_[k] + i] != Equal) return false;
  Eigen::MatrixXd& seen = seenA_[k];
  if (fullRank_[k] >= 0 &&
      (seen.size() == 0 || std::memcmp(seen.data(), lv.A.data(), sizeof(double) * seen.size()) == 0))
    return fullRank_[k] == 1;
  seen = lv.A;
  bool unit = rows_[k] == n_;
  for (int j = 0; j < n_ && unit; ++j)
    for (int i = 0; i < n_ && unit; ++i) unit = lv.A(i, j) == (i == j ? 1.0 : 0.0);
  identity_[k] = unit;
  basisB_.clear();
  for (int i = 0; i < rows_[k] && basisB_.rank() < n_; ++i) basisB_.add(lv.A.row(i).transpose(), s_.rankTolerance, 0.0);
  fullRank_[k] = basisB_.rank() == n_ ? 1 : 0;
  return fullRank_[k] == 1;
}

std::uint64_t NativeSolver::Impl::stateKey() const {
  std::uint64_t key = 1469598103934665603ull;  // FNV-1a over the row states
  for (int row = 0; row < M_; ++row) {
    const unsigned v = static_cast<unsigned>(status_[row] + 4) | (keep_[row] ? 16u : 0u) | (recent_[row] ? 32u : 0u);
    key = (key ^ v) * 1099511628211ull;
  }
  return key;
}

const double* NativeSolver::Impl::basis(int k) const {
  const int b = zOf_[k];
  return Z_[b].data() + static_cast<long>(zStart_[b]) * n_;
}

namespace {
// The reflections of levels < k (projectDown's), as raw arrays.
struct Reflections {
  const double* T;
  int ldT, n;
  const double* tau;
  const int *off, *rdim, *span, *rank, *nAct;
  const int* xPerm;  // Π (native-impl.hpp), and its level's pivots taken by it
  int lead, leadLevel;
  double* work;  // n
};

// v[i] := v[from[i]] (Πᵀ v), and back (Π v).
inline void permuteDown(const int* from, int n, double* v, double* work) {
  for (int i = 0; i < n; ++i) work[i] = v[from[i]];
  std::copy(work, work + n, v);
}
inline void permuteUp(const int* from, int n, double* v, double* work) {
  for (int i = 0; i < n; ++i) work[from[i]] = v[i];
  std::copy(work, work + n, v);
}

// Level j's reflections reach entries [n − r_j, n − r_j + span_j) of a
// column; a column whose first nonzero entry (lo) is past them passes
// unchanged (a row on other variables than the level's rows).
template <int W>
[[gnu::always_inline]] inline void reflectDown(const Reflections& R, int k, double* A, int lda, int cols, int* lo,
                                               int* idx) {
  if (R.lead > 0 && k > R.leadLevel)
    for (int c = 0; c < cols; ++c) permuteDown(R.xPerm, R.n, A + static_cast<long>(c) * lda, R.work);
  for (int c = 0; c < cols; ++c) {
    const double* a = A + static_cast<long>(c) * lda;
    int l = 0;
    while (l < R.n && a[l] == 0.0) ++l;
    lo[c] = l;
  }
  for (int j = 0; j < k; ++j) {
    const int r = R.rdim[j], rho = R.rank[j], span = R.span[j];
    if (R.nAct[j] == 0 || r == 0 || rho == 0) continue;
    const int begin = R.n - r, end = begin + span;
    int m = 0;
    for (int c = 0; c < cols; ++c)
      if (lo[c] < end) {
        idx[m++] = c;
        lo[c] = std::min(lo[c], begin);
      }
    if (m == 0) continue;
    const double* Mt = R.T + static_cast<long>(R.off[j]) * R.ldT;
    double* seg = A + begin;
    for (int i = j == R.leadLevel ? R.lead : 0; i < rho; ++i) {
      const double* ess = Mt + static_cast<long>(i) * R.ldT + i + 1;
      if (m == cols)
        householder::applyLeftWide<W>(seg + i, lda, span - i, cols, ess, R.tau[R.off[j] + i]);
      else
        householder::applyLeftWideAt<W>(seg + i, lda, span - i, idx, m, ess, R.tau[R.off[j] + i]);
    }
  }
}

void reflectDownBase(const Reflections& R, int k, double* A, int lda, int cols, int* lo, int* idx) {
  reflectDown<2>(R, k, A, lda, cols, lo, idx);
}
// A level's QR (householder::qrcp) on the wide kernels.
int qrcpBase(double* A, int lda, int rows, int cols, double tol, int* perm, double* tau, int keep, double tolKeep,
             double* work) {
  return householder::qrcp<2>(A, lda, rows, cols, tol, perm, tau, keep, tolKeep, work);
}
#if HQP_DISPATCH_V3
HQP_TARGET_V3 void reflectDownV3(const Reflections& R, int k, double* A, int lda, int cols, int* lo, int* idx) {
  reflectDown<4>(R, k, A, lda, cols, lo, idx);
}
HQP_TARGET_V3 int qrcpV3(double* A, int lda, int rows, int cols, double tol, int* perm, double* tau, int keep,
                         double tolKeep, double* work) {
  return householder::qrcp<4>(A, lda, rows, cols, tol, perm, tau, keep, tolKeep, work);
}
const bool kHaveV3 = [] {
  __builtin_cpu_init();
  return __builtin_cpu_supports("x86-64-v3") != 0;
}();
#endif
void reflectBase(double* A, int lda, int rows, int cols, const double* ess, double tau) {
  householder::applyLeftWide<2>(A, lda, rows, cols, ess, tau);
}
#if HQP_DISPATCH_V3
HQP_TARGET_V3 void reflectV3(double* A, int lda, int rows, int cols, const double* ess, double tau) {
  householder::applyLeftWide<4>(A, lda, rows, cols, ess, tau);
}
#endif
}  // namespace

int NativeSolver::Impl::wideQr(double* A, int lda, int rows, int cols, double tol, int* perm, double* tau, int keep,
                               double tolKeep, double* work) {
#if HQP_DISPATCH_V3
  if (kHaveV3) return qrcpV3(A, lda, rows, cols, tol, perm, tau, keep, tolKeep, work);
#endif
  return qrcpBase(A, lda, rows, cols, tol, perm, tau, keep, tolKeep, work);
}

void NativeSolver::Impl::wideReflect(double* A, int lda, int rows, int cols, const double* ess, double tau) {
#if HQP_DISPATCH_V3
  if (kHaveV3) return reflectV3(A, lda, rows, cols, ess, tau);
#endif
  reflectBase(A, lda, rows, cols, ess, tau);
}

void NativeSolver::Impl::projectDown(int k, double* A, int lda, int cols) const {
  const Reflections R{T_.data(),
                      static_cast<int>(T_.rows()),
                      n_,
                      tau_.data(),
                      off_.data(),
                      rdim_.data(),
                      span_.data(),
                      rank_.data(),
                      nAct_.data(),
                      xPerm_.data(),
                      lead_,
                      leadLevel_,
                      permWork_.data()};
  int* lo = colLo_.data();
  int* idx = colIdx_.data();
#if HQP_DISPATCH_V3
  if (kHaveV3) return reflectDownV3(R, k, A, lda, cols, lo, idx);
#endif
  reflectDownBase(R, k, A, lda, cols, lo, idx);
}

HQP_MULTIVERSION void NativeSolver::Impl::liftUp(int k, double* v) const {
  namespace hh = householder;
  const int ldT = static_cast<int>(T_.rows());
  for (int j = k - 1; j >= 0; --j) {
    const int r = rdim_[j], rho = rank_[j];
    if (nAct_[j] == 0 || r == 0 || rho == 0) continue;
    const double* Mt = T_.data() + static_cast<long>(off_[j]) * ldT;
    double* seg = v + (n_ - r);
    for (int i = rho - 1; i >= (j == leadLevel_ ? lead_ : 0); --i)
      hh::applyLeft(seg + i, n_, span_[j] - i, 1, Mt + static_cast<long>(i) * ldT + i + 1, tau_[off_[j] + i]);
  }
  if (lead_ > 0 && k > leadLevel_) permuteUp(xPerm_.data(), n_, v, permWork_.data());
}

int NativeSolver::Impl::leadPivots(int k, double tol, double tolKeep) {
  const int a = nAct_[k];
  int f = 0;
  for (int j = 0; j < a; ++j) {
    const int row = act_[off_[k] + j];
    const int v = singleRow(row);
    leadCol_[j] = 0;
    if (v < 0 || leadOf_[v] >= 0 || !(std::abs(Ar_(row, v)) > (f < lastRank_[k] ? tolKeep : tol))) continue;
    leadOf_[v] = f;
    leadCol_[j] = 1;
    xPerm_[f] = v;
    leadOrder_[f++] = j;
  }
  if (f == 0) return 0;
  for (int v = 0, i = f; v < n_; ++v)
    if (leadOf_[v] < 0) xPerm_[i++] = v;
  for (int p = 0; p < f; ++p) leadOf_[xPerm_[p]] = -1;
  for (int j = 0, p = f; j < a; ++j)
    if (!leadCol_[j]) leadOrder_[p++] = j;
  const int ldT = static_cast<int>(T_.rows());
  double* Mt = T_.data() + static_cast<long>(off_[k]) * ldT;
  for (int p = 0; p < a; ++p) {
    const double* arow = Ar_.data() + static_cast<long>(act_[off_[k] + leadOrder_[p]]) * n_;
    double* col = Mt + static_cast<long>(p) * ldT;
    if (p < f) {  // c e_p
      std::fill(col, col + n_, 0.0);
      col[p] = arow[xPerm_[p]];
    } else {
      for (int i = 0; i < n_; ++i) col[i] = arow[xPerm_[i]];
    }
  }
  lead_ = f;
  leadLevel_ = k;
  return f;
}

HQP_MULTIVERSION void NativeSolver::Impl::solveEquality(int factoredLevels) {
  namespace hh = householder;
  xStar_.setZero();  // without explicitZ_: its coordinates until the end
  const int ldT = static_cast<int>(T_.rows());
  int r = n_, lifted = L_;  // x* = Q s through the reflections of levels < lifted
  if (leadLevel_ >= factoredLevels) {
    lead_ = 0;
    leadLevel_ = -1;
  }
  for (int k = 0; k < L_; ++k) {
    const bool factored = k < factoredLevels;
    rdim_[k] = r;
    if (!factored) {
      rank_[k] = 0;
      zOf_[k + 1] = zOf_[k];
    }
    const int a = nAct_[k];
    if (a == 0 || r == 0) continue;
    const bool identity = zOf_[k] == 0;  // no level above took freedom: Z = I
    const double* Z = explicitZ_ ? basis(k) : nullptr;
    if (k == determined_ && identity_[k]) {
      // Rows I x = t, every one an equality: x* += Z Zᵀ (t − x*), rank r,
      // nothing left below; no factorization (no check uses this level's).
      // In coordinates Zᵀ x* = 0: the entries below the blocks above are Zᵀ t.
      double* v = lift_.data();
      for (int i = 0; i < n_; ++i) v[i] = target_[off_[k] + i] - (explicitZ_ ? xStar_[i] : 0.0);
      toNullSpace(k, v, h_.data());
      if (explicitZ_) {
        addFromNullSpace(k, h_.data(), xStar_);
      } else {
        std::copy(h_.data(), h_.data() + r, xStar_.data() + (n_ - r));
        lifted = k;
      }
      rank_[k] = span_[k] = r;
      zOf_[k + 1] = k + 1;
      r = 0;
      continue;
    }
    double* Mt = T_.data() + static_cast<long>(off_[k]) * ldT;  // r x a: (A_act Z)ᵀ
    if (!factored) {
      double maxNorm = 0.0;
      for (int j = 0; j < a; ++j) maxNorm = std::max(maxNorm, scale_[act_[off_[k] + j]]);
      // Rank with hysteresis: the rank of the last solve stays while its pivots
      // are above rankTolerance / rankHysteresis; more needs rankTolerance.
      const double tol = s_.rankTolerance * maxNorm, tolKeep = tol / std::max(1.0, s_.rankHysteresis);
      const int first = identity && !explicitZ_ && leadLevel_ < 0 ? leadPivots(k, tol, tolKeep) : 0;
      if (first == 0)
        for (int j = 0; j < a; ++j) {
          const double* arow = Ar_.data() + static_cast<long>(act_[off_[k] + j]) * n_;
          double* col = Mt + static_cast<long>(j) * ldT;
          if (identity || !explicitZ_)
            std::copy(arow, arow + n_, col);
          else
            for (int i = 0; i < r; ++i) col[i] = hh::dot(Z + static_cast<long>(i) * n_, arow, n_);
        }
      if (!identity && !explicitZ_) {  // (A_act Z)ᵀ: the rows through the reflections above, their last r entries
        projectDown(k, Mt, ldT, a);
        for (int j = 0; j < a; ++j) {
          double* col = Mt + static_cast<long>(j) * ldT;
          std::copy(col, col + (n_ - r), Up_.data() + static_cast<long>(off_[k] + j) * n_);
          std::copy(col + (n_ - r), col + n_, col);
        }
      }
      int span = 0;  // the rows' last nonzero coordinate, + 1
      for (int j = 0; j < a && span < r; ++j) {
        const double* col = Mt + static_cast<long>(j) * ldT;
        int e = r;
        while (e > span && col[e - 1] == 0.0) --e;
        span = e;
      }
      span_[k] = span;
      levelNorm_[k] = maxNorm;
      lsStale_[k] = 0;
      updated_[k] = 0;
      int* perm = &perm_[off_[k]];
      double* tau = &tau_[off_[k]];
      if (first == 0) {
        rank_[k] = wideQr(Mt, ldT, span, a, tol, perm, tau, lastRank_[k], tolKeep, qrWork_.data());
      } else {
        // The lead columns are R's already; the others' QR below their
        // entries [0, first), which then follow its column order.
        double* rest = Mt + static_cast<long>(first) * ldT;
        rank_[k] = first + wideQr(rest + first, ldT, span - first, a - first, tol, perm + first, tau + first,
                                  std::max(0, lastRank_[k] - first), tolKeep, qrWork_.data());
        double* row = qrWork_.data();
        for (int i = 0; i < first; ++i) {
          for (int c = 0; c < a - first; ++c) row[c] = rest[i + static_cast<long>(perm[first + c]) * ldT];
          for (int c = 0; c < a - first; ++c) rest[i + static_cast<long>(c) * ldT] = row[c];
        }
        for (int p = 0; p < first; ++p) {
          perm[p] = leadOrder_[p];
          tau[p] = 0.0;
        }
        for (int p = first; p < a; ++p) perm[p] = leadOrder_[first + perm[p]];
      }
    }
    const int rho = rank_[k];
    if (rho == 0) continue;
    if ((!factored || lsStale_[k]) && rho < a) factorLeastSquares(k);
    lsStale_[k] = 0;
    levelStep(k, target_.data(), xStar_);
    if (explicitZ_ && rho < r && !factored) nextBasis(k, Z, identity, r, rho);
    if (!factored) zOf_[k + 1] = k + 1;
    r -= rho;
  }
  rdim_[L_] = r;
  if (!explicitZ_) {
    xCoordinates_ = xStar_;
    liftUp(lifted, xStar_.data());
  }
}

double NativeSolver::Impl::rowOnStep(int k, int p, const double* s) const {
  const int up = n_ - rdim_[k], rho = rank_[k];
  const int ldT = static_cast<int>(T_.rows());
  const double* R = T_.data() + static_cast<long>(off_[k] + p) * ldT;  // R's column p (on and above the diagonal)
  double v = householder::dot(Up_.data() + static_cast<long>(off_[k] + perm_[off_[k] + p]) * n_, s, up);
  for (int l = 0; l <= std::min(p, rho - 1); ++l) v += R[l] * s[up + l];
  return v;
}

HQP_MULTIVERSION void NativeSolver::Impl::levelStep(int k, const double* target, Eigen::VectorXd& s) {
  namespace hh = householder;
  const int a = nAct_[k], r = rdim_[k], rho = rank_[k];
  if (a == 0 || r == 0 || rho == 0) return;
  const int ldT = static_cast<int>(T_.rows());
  const double* Mt = T_.data() + static_cast<long>(off_[k]) * ldT;
  const int* perm = &perm_[off_[k]];
  const double* tau = &tau_[off_[k]];
  double* y = h_.data();
  const int up = n_ - r;  // in coordinates: the blocks above
  auto R = [&](int i, int j) { return Mt[i + static_cast<long>(j) * ldT]; };
  // Right-hand side in pivot order: target − A s of the rows so far.
  for (int j = 0; j < a; ++j) {
    const int row = act_[off_[k] + perm[j]];
    const double as =
        explicitZ_ ? rowValue(row, s) : hh::dot(Up_.data() + static_cast<long>(off_[k] + perm[j]) * n_, s.data(), up);
    c_[j] = target[row] - as;
  }
  // M z = c with M = P Rᵀ Qᵀ; y = Qᵀ z = (y1, 0) is the least-norm choice.
  if (rho == a) {  // Rᵀ y1 = c: forward substitution
    for (int j = 0; j < rho; ++j) {
      double v = c_[j];
      for (int i = 0; i < j; ++i) v -= R(i, j) * y[i];
      y[j] = v / R(j, j);
    }
  } else {  // more rows than rank: least squares on Rᵀ (a x rho), by its QR (factorLeastSquares)
    const int ldS = static_cast<int>(S_.rows());
    const double* S = S_.data() + off_[k];
    for (int j = 0; j < rho; ++j)
      hh::applyLeft(c_.data() + j, a, a - j, 1, S + static_cast<long>(j) * ldS + j + 1, sTau_[off_[k] + j]);
    hh::solveUpper(S, ldS, rho, c_.data(), y);  // R_S y1 = (Qᵀ c)_1
  }
  if (!explicitZ_) {  // in coordinates the step is (y1, 0) on level k's block
    for (int i = 0; i < rho; ++i) s[up + i] += y[i];
    return;
  }
  for (int i = rho; i < r; ++i) y[i] = 0.0;
  for (int j = rho - 1; j >= 0; --j) hh::applyLeft(y + j, r, r - j, 1, Mt + static_cast<long>(j) * ldT + j + 1, tau[j]);
  addFromNullSpace(k, y, s);
}

bool NativeSolver::Impl::addDependentRow(int row) {
  namespace hh = householder;
  const int j = levelOf_[row], a = nAct_[j], rho = rank_[j], r = rdim_[j], up = n_ - r;
  if (explicitZ_ || a == 0 || rho == 0 || r == 0 || (j == determined_ && identity_[j]) ||
      !(scale_[row] <= levelNorm_[j]))
    return false;
  // Its column: down through the levels above, then through level j's reflections.
  double* v = lift_.data();
  std::copy(Ar_.data() + static_cast<long>(row) * n_, Ar_.data() + static_cast<long>(row + 1) * n_, v);
  if (zOf_[j] != 0)
    projectDown(j, v, n_, 1);
  else if (j == leadLevel_)
    permuteDown(xPerm_.data(), n_, v, permWork_.data());
  double* tail = v + up;
  const int ldT = static_cast<int>(T_.rows());
  double* Mt = T_.data() + static_cast<long>(off_[j]) * ldT;
  for (int i = j == leadLevel_ ? lead_ : 0; i < rho; ++i)
    hh::applyLeft(tail + i, r, r - i, 1, Mt + static_cast<long>(i) * ldT + i + 1, tau_[off_[j] + i]);
  const double tol = s_.rankTolerance * levelNorm_[j];
  const double next = rho < lastRank_[j] ? tol / std::max(1.0, s_.rankHysteresis) : tol;  // the QR's next pivot test
  if (!(std::sqrt(hh::dot(tail + rho, tail + rho, r - rho)) <= 0.01 * next)) return false;
  // Its place among the level's working rows (collect() keeps the stacked order).
  int q = 0;
  while (q < a && act_[off_[j] + q] < row) ++q;
  int* perm = &perm_[off_[j]];
  for (int p = 0; p < a; ++p)
    if (perm[p] >= q) ++perm[p];
  perm[a] = q;
  std::copy(tail, tail + r, Mt + static_cast<long>(a) * ldT);
  double* U = Up_.data() + static_cast<long>(off_[j]) * n_;
  for (int c = a; c > q; --c)
    std::copy(U + static_cast<long>(c - 1) * n_, U + static_cast<long>(c - 1) * n_ + up, U + static_cast<long>(c) * n_);
  std::copy(v, v + up, U + static_cast<long>(q) * n_);
  lsStale_[j] = updated_[j] = 1;
  return true;
}

HQP_MULTIVERSION void NativeSolver::Impl::factorLeastSquares(int k) {
  namespace hh = householder;
  const int a = nAct_[k], rho = rank_[k];
  const int ldT = static_cast<int>(T_.rows()), ldS = static_cast<int>(S_.rows());
  const double* Mt = T_.data() + static_cast<long>(off_[k]) * ldT;
  double* S = S_.data() + off_[k];
  for (int j = 0; j < rho; ++j) {
    double* sc = S + static_cast<long>(j) * ldS;
    for (int i = 0; i < j; ++i) sc[i] = 0.0;
    for (int i = j; i < a; ++i) sc[i] = Mt[j + static_cast<long>(i) * ldT];
  }
  for (int j = 0; j < rho; ++j) {
    double* sc = S + static_cast<long>(j) * ldS;
    const double t = hh::make(sc + j, a - j);
    sTau_[off_[k] + j] = t;
    if (j + 1 < rho) hh::applyLeft(sc + ldS + j, ldS, a - j, rho - j - 1, sc + j + 1, t);
  }
}

HQP_MULTIVERSION void NativeSolver::Impl::toNullSpace(int k, const double* v, double* y) {
  const int r = rdim_[k];
  if (zOf_[k] == 0) {  // no level above took freedom: Z = I
    std::copy(v, v + n_, y);
  } else if (explicitZ_) {
    const double* Z = basis(k);
    for (int i = 0; i < r; ++i) y[i] = householder::dot(Z + static_cast<long>(i) * n_, v, n_);
  } else {  // through the reflections above: the last r entries
    double* w = lift_.data();
    if (w != v) std::copy(v, v + n_, w);
    projectDown(k, w, n_, 1);
    std::copy(w + (n_ - r), w + n_, y);
  }
}

HQP_MULTIVERSION void NativeSolver::Impl::addFromNullSpace(int k, const double* y, Eigen::VectorXd& x) {
  const int r = rdim_[k];
  if (zOf_[k] == 0) {
    for (int i = 0; i < r; ++i) x[i] += y[i];
  } else if (explicitZ_) {
    const double* Z = basis(k);
    for (int i = 0; i < r; ++i) {
      const double* z = Z + static_cast<long>(i) * n_;
      const double yi = y[i];
      for (int c = 0; c < n_; ++c) x[c] += yi * z[c];
    }
  } else {
    double* v = lift_.data();
    std::fill(v, v + (n_ - r), 0.0);
    std::copy(y, y + r, v + (n_ - r));
    liftUp(k, v);
    for (int c = 0; c < n_; ++c) x[c] += v[c];
  }
}

HQP_MULTIVERSION void NativeSolver::Impl::nextBasis(int k, const double* Z, bool identity, int r, int rho) {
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

}  // namespace hqp
