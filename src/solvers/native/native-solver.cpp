// The native solver: set-up, the rows of a problem, the strict solve (the
// active-set loop: steps, blocking rows, releases, the anti-cycling memory)
// and its result. The equality solves are in equality.cpp, the optimality
// checks (multipliers, the cone test) in optimality.cpp, the damped mode in
// damped.cpp.
#include "native-impl.hpp"

#include "../householder.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace hqp {

NativeSolver::Impl::Impl(NativeSettings settings) : s_(settings) {
  if (!(s_.damping >= 0.0) || !std::isfinite(s_.damping))
    throw std::invalid_argument("NativeSettings::damping must be finite and >= 0");
  if (!(s_.violationSlack >= 0.0) || !std::isfinite(s_.violationSlack))
    throw std::invalid_argument("NativeSettings::violationSlack must be finite and >= 0");
  if (!(s_.softHold >= 0.0) || !std::isfinite(s_.softHold))
    throw std::invalid_argument("NativeSettings::softHold must be finite and >= 0");
}

void NativeSolver::Impl::reset() {
  warm_ = false;
  std::fill(lastRank_.begin(), lastRank_.end(), 0);
}

void NativeSolver::Impl::setup(const Hierarchy& shape) {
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
  span_.assign(L_, 0);
  colLo_.assign(std::max(M_, 1), 0);
  colIdx_.assign(std::max(M_, 1), 0);
  lead_ = 0;
  leadLevel_ = -1;
  xPerm_.assign(std::max(n_, 1), 0);
  leadOf_.assign(std::max(n_, 1), -1);
  leadOrder_.assign(std::max(M_, 1), 0);
  leadCol_.assign(std::max(M_, 1), 0);
  permWork_.setZero(std::max(n_, 1));
  zOf_.assign(L_ + 1, 0);
  T_.setZero(std::max(n_, 1), std::max(M_, 1));
  tau_.setZero(std::max(M_, 1));
  lift_.setZero(std::max(n_, 1));
  Up_.setZero(std::max(n_, 1), std::max(M_, 1));
  gHat_.setZero(std::max(n_, 1));
  xCoordinates_.setZero(std::max(n_, 1));
  zStart_.assign(L_ + 1, 0);
  Z_.assign(L_ + 1, Eigen::MatrixXd::Zero(n_, n_));
  Z_[0].setIdentity();
  qTrail_.setZero(std::max(n_, 1), std::max(n_, 1));
  basisB_.setup(n_);
  coneE_.setZero(std::max(n_, 1), std::max(M_, 1));
  coneW_.setZero(std::max(n_, kDependenceRows), std::max(M_, 1));
  coneBt_.setZero(std::max(n_, 1), std::max(M_, 1));
  coneV_.setZero(std::max(n_, 1), std::max(n_, 1));
  for (Eigen::VectorXd* v : {&coneQ_, &coneR_, &coneB_}) v->setZero(std::max(n_, kDependenceRows));
  coneTauB_.setZero(std::max(n_, 1));
  for (Eigen::VectorXd* v : {&coneMu_, &coneZ_, &coneTau_}) v->setZero(std::max(M_, 1));
  coneIdx_.assign(std::max(M_, 1), 0);
  conePerm_.assign(std::max(M_, 1), 0);
  conePassive_.assign(std::max(M_, 1), 0);
  mulTight_.assign(std::max(M_, 1), 0);
  mulPos_.assign(std::max(M_, 1), 0);
  mulPerm_.assign(std::max(n_, 1), 0);
  for (Eigen::MatrixXd* m : {&mulN_, &mulQr_, &mulBasis_}) m->setZero(std::max(M_, 1), std::max(n_, 1));
  for (Eigen::VectorXd* v : {&mulNorm_, &mulU_, &mulY_, &mulTau_}) v->setZero(std::max(n_, 1));
  mulRows_.setZero(std::max(n_, 1), std::max(M_, 1));
  mulGuess_.setZero(std::max(M_, 1));
  mulPassive_.assign(static_cast<std::size_t>(L_ + 1) * std::max(M_, 1), 0);
  depRows_.assign(kDependenceRows, 0);
  depPerm_.assign(kDependenceRows, 0);
  depTau_.setZero(kDependenceRows);
  depNull_.setZero(kDependenceRows, kDependenceRows);
  depE_.setZero(kDependenceRows, kDependenceRows);
  depTarget_.setZero(std::max(M_, 1));
  depStep_.setZero(std::max(n_, 1));
  depGain_.setZero(kDependenceRows);
  depRes_.setZero(std::max(M_, 1), kDependenceRows);
  depQr_.setZero(std::max(M_, 1), kDependenceRows);
  depSteps_.setZero(std::max(n_, 1), kDependenceRows);
  Ar_.setZero(M_, n_);
  single_.assign(std::max(M_, 1), kUnknownSingle);
  ax_.setZero(M_);
  fullRank_.assign(L_, -1);
  identity_.assign(L_, 0);
  seenA_.assign(L_, Eigen::MatrixXd());
  lastA_.resize(L_);
  for (int k = 0; k < L_; ++k) lastA_[k].setZero(rows_[k], n_);
  loaded_.assign(L_, 0);
  for (int k = 0; k < L_; ++k)
    if (rows_[k] >= n_) seenA_[k].setZero(rows_[k], n_);
  S_.setZero(std::max(M_, 1), std::max(n_, 1));
  sTau_.setZero(std::max(M_, 1));
  qrWork_.setZero(2 * std::max(M_, 1));
  levelNorm_.assign(L_, 0.0);
  lsStale_.assign(L_, 0);
  updated_.assign(L_, 0);
  lastRank_.assign(L_, 0);
  rankHint_.assign(L_, 0);
  factorsFinal_ = false;
  for (Eigen::VectorXd* v : {&x_, &xStar_, &d_, &g_, &h_}) v->setZero(n_);
  for (Eigen::VectorXd* v : {&target_, &w_, &mu_, &c_, &scale_}) v->setZero(M_);
  heldFrom_.assign(M_, 0);
  keptOn_.assign(std::max(n_, 1), L_);
  heldVars_.assign(std::max(n_, 1), 0);
  heldSupport_.assign(static_cast<std::size_t>(std::max(M_, 1)) * kHeldSupport, 0);
  work_.setZero(std::max(n_, M_) + 1);
  setupDamped();
  warm_ = false;
}

bool NativeSolver::Impl::fitsShape(const Hierarchy& h) const {
  bool same = h.n == n_ && static_cast<int>(h.levels.size()) == L_;
  for (int k = 0; same && k < L_; ++k) same = h.levels[k].rows() == rows_[k];
  return same;
}

namespace {
// Column-major rows (m x n) into row-major dst, their norms on the way. N > 0:
// n known at compile time (unrolled; the same sums in the same order). Four
// rows at a time: contiguous reads, and four sums instead of one chain.
template <int N>
void copyRowsWithNorms(const double* src, int m, int n, double* dst, double* norms) {
  const int cols = N > 0 ? N : n;
  int i = 0;
  for (; i + 4 <= m; i += 4) {
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    double* d0 = dst + static_cast<long>(i) * cols;
    double *d1 = d0 + cols, *d2 = d1 + cols, *d3 = d2 + cols;
    for (int c = 0; c < cols; ++c) {
      const double* p = src + i + static_cast<long>(c) * m;
      const double v0 = p[0], v1 = p[1], v2 = p[2], v3 = p[3];
      d0[c] = v0;
      d1[c] = v1;
      d2[c] = v2;
      d3[c] = v3;
      s0 += v0 * v0;
      s1 += v1 * v1;
      s2 += v2 * v2;
      s3 += v3 * v3;
    }
    norms[i] = std::sqrt(s0);
    norms[i + 1] = std::sqrt(s1);
    norms[i + 2] = std::sqrt(s2);
    norms[i + 3] = std::sqrt(s3);
  }
  for (; i < m; ++i) {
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

void NativeSolver::Impl::loadRows(const Hierarchy& h) {
  if (!fitsShape(h)) setup(h);
  // Plain loops: for a few columns Eigen's block assignment costs more in
  // dispatch; a 7-joint arm's n unrolled. A level whose rows are bitwise
  // those of the last load (a posture, bounds, a regularisation) is kept.
  for (int k = 0; k < L_; ++k) {
    const Eigen::MatrixXd& A = h.levels[k].A;
    const std::size_t bytes = sizeof(double) * static_cast<std::size_t>(A.size());
    if (bytes == 0 || (loaded_[k] && std::memcmp(A.data(), lastA_[k].data(), bytes) == 0)) continue;
    lastA_[k] = A;  // same size: no allocation
    loaded_[k] = 1;
    double* dst = Ar_.data() + static_cast<long>(off_[k]) * n_;
    if (n_ == 7)
      copyRowsWithNorms<7>(h.levels[k].A.data(), rows_[k], n_, dst, scale_.data() + off_[k]);
    else
      copyRowsWithNorms<0>(h.levels[k].A.data(), rows_[k], n_, dst, scale_.data() + off_[k]);
    std::fill(single_.begin() + off_[k], single_.begin() + off_[k + 1], kUnknownSingle);
  }
}

SolveStatus NativeSolver::Impl::solveReusing(const Hierarchy& h, const Reuse& hint, HierarchySolution& out) {
  if (!hint.donor) return solve(h, out);
  return hint.kind == Reuse::Kind::SameRows ? solveSameRows(h, *hint.donor, out)
                                            : solveSharedLevels(h, *hint.donor, hint.sharedLevels, out);
}

SolveStatus NativeSolver::Impl::solveSameRows(const Hierarchy& h, const HierarchicalSolver& donorBase,
                                              HierarchySolution& out) {
  const Impl* d = of(donorBase);
  const bool fits = s_.damping == 0.0 && d && d != this && d->n_ == h.n && d->rows_.size() == h.levels.size() && [&] {
    for (std::size_t k = 0; k < h.levels.size(); ++k)
      if (d->rows_[k] != h.levels[k].rows()) return false;
    return true;
  }();
  return solveStrict(h, out, fits ? d : nullptr);
}

HQP_MULTIVERSION SolveStatus NativeSolver::Impl::solveStrict(const Hierarchy& h, HierarchySolution& out,
                                                             const Impl* rowsFrom) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = s_.timeBudget > 0.0 ? Clock::now() : Clock::time_point{};
  reusedFactors_ = false;
  if (rowsFrom) {  // the donor's copy of these rows (same shape: no allocation)
    if (!fitsShape(h)) setup(h);
    Ar_ = rowsFrom->Ar_;
    scale_ = rowsFrom->scale_;
    std::copy(rowsFrom->single_.begin(), rowsFrom->single_.end(), single_.begin());
    std::fill(loaded_.begin(), loaded_.end(), 0);  // Ar_ is the donor's now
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
  // Off rows violated at the start join the working set; the others' A x
  // (ax_) serves the first ratio test, x being the same there.
  for (int row = 0; row < M_; ++row) {
    if (status_[row] != Off) continue;
    const Level& lv = h.levels[levelOf_[row]];
    const int i = local_[row];
    ax_[row] = rowValue(row, x_);
    status_[row] = violatedSide(lv.lower[i], lv.upper[i], ax_[row]);
  }
  bool xAsAtStart = true;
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
  const bool donorFactors = rowsFrom && rowsFrom->factorsFinal_ && rowsFrom->status_ == status_ &&
                            rowsFrom->rankHint_ == lastRank_ && rowsFrom->s_.rankTolerance == s_.rankTolerance &&
                            rowsFrom->s_.rankHysteresis == s_.rankHysteresis;
  // Levels whose factorization is the current working set's: an iteration
  // changes one row's status, and only its level and those below refactor.
  int factored = donorFactors ? L_ : 0;
  if (!donorFactors) explicitZ_ = s_.nullSpace == NullSpace::Basis;
  if (donorFactors) {
    T_ = rowsFrom->T_;
    tau_ = rowsFrom->tau_;
    std::copy(rowsFrom->perm_.begin(), rowsFrom->perm_.end(), perm_.begin());
    std::copy(rowsFrom->rank_.begin(), rowsFrom->rank_.end(), rank_.begin());
    std::copy(rowsFrom->span_.begin(), rowsFrom->span_.end(), span_.begin());
    lead_ = rowsFrom->lead_;
    leadLevel_ = rowsFrom->leadLevel_;
    std::copy(rowsFrom->xPerm_.begin(), rowsFrom->xPerm_.end(), xPerm_.begin());
    std::copy(rowsFrom->levelNorm_.begin(), rowsFrom->levelNorm_.end(), levelNorm_.begin());
    std::copy(rowsFrom->lsStale_.begin(), rowsFrom->lsStale_.end(), lsStale_.begin());
    std::copy(rowsFrom->updated_.begin(), rowsFrom->updated_.end(), updated_.begin());
    std::copy(rowsFrom->zOf_.begin(), rowsFrom->zOf_.end(), zOf_.begin());
    explicitZ_ = rowsFrom->explicitZ_;
    if (!explicitZ_) Up_ = rowsFrom->Up_;
    S_ = rowsFrom->S_;
    sTau_ = rowsFrom->sTau_;
    if (explicitZ_) {
      std::copy(rowsFrom->zStart_.begin(), rowsFrom->zStart_.end(), zStart_.begin());
      for (int k = 1; k <= L_; ++k)
        if (zOf_[k] == k) Z_[k] = rowsFrom->Z_[k];
    }
    reusedFactors_ = true;
  }
  for (;;) {
    collect(h);
    solveEquality(factored);
    factored = L_;
    d_ = xStar_ - x_;
    // The first row the step would violate; among rows it would violate at
    // once (at their bound already), the one it leaves fastest per unit of
    // its normal.
    double step = 1.0, blockRate = 0.0;
    int block = -1;
    signed char blockAs = Off;
    for (int row = 0; row < M_; ++row) {
      if (status_[row] != Off) continue;
      const Level& lv = h.levels[levelOf_[row]];
      const int i = local_[row];
      const double ad = rowValue(row, d_);
      if (ad == 0.0) continue;
      const double v = xAsAtStart ? ax_[row] : rowValue(row, x_);
      const bool lower = ad < 0.0;
      const double bound = lower ? lv.lower[i] : lv.upper[i];
      if (!std::isfinite(bound)) continue;
      const double t = std::max(0.0, (bound - v) / ad);
      if (t > step || (t == step && step > 0.0)) continue;
      const double rate = t == 0.0 ? std::abs(ad) / std::max(scale_[row], 1e-300) : 0.0;
      if (t < step || rate > blockRate) {
        step = t;
        block = row;
        blockAs = lower ? Lower : Upper;
        blockRate = rate;
      }
    }
    xAsAtStart = false;  // x moves below, in either branch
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
      if (!addDependentRow(block)) factored = std::min(factored, levelOf_[block]);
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
      // A row that moved to its other bound stays in the working set: the
      // same rows, another target.
      if (released && status_[releasedRow_] == Off) factored = std::min(factored, levelOf_[releasedRow_]);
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
        // The last factorization is the final working set's (bitwise a QR's
        // unless a level was updated).
        factorsFinal_ = std::find(updated_.begin(), updated_.end(), 1) == updated_.end();
        break;
      }
    }
    if (++it >= maxIt) {
      status = SolveStatus::IterationLimit;
      break;
    }
    if (s_.timeBudget > 0.0 && std::chrono::duration<double>(Clock::now() - start).count() > s_.timeBudget) {
      status = SolveStatus::TimeLimit;
      break;
    }
  }
  lastIterations_ = it;
  return finish(h, out, status, solved, it);
}

SolveStatus NativeSolver::Impl::finish(const Hierarchy& h, HierarchySolution& out, SolveStatus status, int solved,
                                       int it) {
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
  out.levelSolves = 0;  // the soft levels the one active-set loop optimised: those with a row that is not free
  for (int k = h.hasHardLevel() ? 1 : 0; k < L_; ++k) {
    const Level& lv = h.levels[k];
    for (int i = 0; i < rows_[k]; ++i)
      if (rowKind(lv.lower[i], lv.upper[i]) != RowKind::Free) {
        ++out.levelSolves;
        break;
      }
  }
  out.iterations = it;
  return status;
}

const NativeSolver::Impl* NativeSolver::Impl::of(const HierarchicalSolver& solver) {
  const auto* native = dynamic_cast<const NativeSolver*>(&solver);
  return native ? native->impl_.get() : nullptr;
}

// The public facade.
NativeSolver::NativeSolver(NativeSettings settings) : impl_(std::make_unique<Impl>(settings)) {}
NativeSolver::~NativeSolver() = default;
NativeSolver::NativeSolver(NativeSolver&&) noexcept = default;
NativeSolver& NativeSolver::operator=(NativeSolver&&) noexcept = default;
void NativeSolver::setup(const Hierarchy& shape) { impl_->setup(shape); }
SolveStatus NativeSolver::solve(const Hierarchy& h, HierarchySolution& out) { return impl_->solve(h, out); }
SolveStatus NativeSolver::solveReusing(const Hierarchy& h, const Reuse& hint, HierarchySolution& out) {
  return impl_->solveReusing(h, hint, out);
}
SolverCapabilities NativeSolver::capabilities() const {
  const double damping = impl_->s_.damping;
  return {damping > 0.0, damping == 0.0, !(damping > 0.0 && impl_->s_.softHold > 0.0)};
}
bool NativeSolver::lastReusedFactorization() const { return impl_->reusedFactors_; }
void NativeSolver::reset() { impl_->reset(); }
const NativeSettings& NativeSolver::settings() const { return impl_->s_; }
int NativeSolver::lastIterations() const { return impl_->lastIterations_; }

}  // namespace hqp
