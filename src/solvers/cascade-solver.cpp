#include "hqp/solvers/cascade-solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "jacobi.hpp"

namespace hqp {

void DenseQp::resize(int vars, int cons) {
  H.setZero(vars, vars);
  g.setZero(vars);
  C.setZero(cons, vars);
  l.setConstant(cons, -kInf);
  u.setConstant(cons, kInf);
}

void HierarchySolution::resize(int n, int levelCount) {
  if (x.size() != n) x.setZero(n);
  if (static_cast<int>(levels.size()) != levelCount) levels.resize(levelCount);
}

int HierarchySolution::solvedLevels() const {
  int k = 0;
  while (k < static_cast<int>(levels.size()) &&
         (levels[k].status == LevelStatus::Optimal || levels[k].status == LevelStatus::Empty))
    ++k;
  return k;
}

namespace {
bool allFree(const Level& l) {
  for (int i = 0; i < l.rows(); ++i)
    if (rowKind(l.lower[i], l.upper[i]) != RowKind::Free) return false;
  return true;
}

LevelStatus toLevelStatus(QpStatus s) {
  switch (s) {
    case QpStatus::Optimal: return LevelStatus::Optimal;
    case QpStatus::IterationLimit: return LevelStatus::IterationLimit;
    default: return LevelStatus::NumericalFailure;
  }
}
SolveStatus toSolveStatus(QpStatus s) {
  return s == QpStatus::IterationLimit ? SolveStatus::IterationLimit : SolveStatus::NumericalFailure;
}
}  // namespace

CascadeSolver::CascadeSolver(BackendFactory factory, CascadeSettings settings)
    : factory_(std::move(factory)), settings_(settings) {
  if (!factory_) throw std::invalid_argument("CascadeSolver: empty backend factory");
  if (!(settings_.damping >= 0.0) || !std::isfinite(settings_.damping))
    throw std::invalid_argument("CascadeSettings::damping must be finite and >= 0");
  if (!(settings_.violationSlack >= 0.0) || !std::isfinite(settings_.violationSlack))
    throw std::invalid_argument("CascadeSettings::violationSlack must be finite and >= 0");
  if (!(settings_.softHold >= 0.0) || !std::isfinite(settings_.softHold))
    throw std::invalid_argument("CascadeSettings::softHold must be finite and >= 0");
  const auto probe = factory_();
  backendName_ = probe->name();
  imposeHardFirst_ = !probe->traits().feasibleConstraintsOnly;
}

std::string CascadeSolver::name() const { return "cascade/" + backendName_; }

BackendTraits CascadeSolver::backendTraits() const { return factory_()->traits(); }

bool CascadeSolver::shapeMatches(const Hierarchy& h) const {
  if (h.n != n_ || h.levels.size() != rows_.size() || h.hasHardLevel() != hard_) return false;
  for (std::size_t k = 0; k < rows_.size(); ++k)
    if (h.levels[k].rows() != rows_[k]) return false;
  return true;
}

void CascadeSolver::setup(const Hierarchy& shape) {
  n_ = shape.n;
  hard_ = shape.hasHardLevel();
  const int L = static_cast<int>(shape.levels.size());
  rows_.assign(L, 0);
  offset_.assign(L + 1, 0);
  for (int k = 0; k < L; ++k) {
    rows_[k] = shape.levels[k].rows();
    offset_[k + 1] = offset_[k] + rows_[k];
  }
  const int M = offset_[L];
  fixedLower_.setConstant(M, -kInf);
  fixedUpper_.setConstant(M, kInf);
  fixedA_.setZero(M, n_);
  int maxRows = 0, maxSoft = 0;
  for (int k = 0; k < L; ++k) {
    maxRows = std::max(maxRows, rows_[k]);
    maxSoft += std::min(rows_[k], n_);
  }
  softD_.setZero(std::max(n_, 1), std::max(maxSoft, 1));
  softF_.setZero(std::max(n_, 1), std::max(maxRows, 1));
  softC_.setZero(std::max(maxSoft, 1));
  softW_.setZero(std::max(maxSoft, 1));
  softWork_.setZero(std::max(n_, 1));
  nSoft_ = 0;
  softEnd_.assign(L, 0);
  eqRows_.assign(std::max(maxRows, 1), 0);
  stages_.clear();
  stages_.resize(L);
  for (int k = 0; k < L; ++k) {
    const int m = rows_[k];
    if (m == 0 || n_ == 0) continue;
    Stage& st = stages_[k];
    const int vars = n_ + m, cons = offset_[k] + m;
    st.qp.resize(vars, cons);
    const bool soft = !(hard_ && k == 0);
    st.qp.H.diagonal().head(n_).setConstant(soft && settings_.damping > 0.0 ? settings_.damping * settings_.damping
                                                                            : settings_.regularization);
    st.qp.H.diagonal().tail(m).setOnes();
    st.qp.C.bottomRightCorner(m, m).setIdentity();
    st.backend = factory_();
    st.backend->setup(vars, cons, settings_.qp);
    st.z.setZero(vars);
  }
  if (n_ > 0) {
    final_.qp.resize(n_, M);
    final_.qp.H.setIdentity();
    final_.backend = factory_();
    final_.backend->setup(n_, M, settings_.qp);
    final_.z.setZero(n_);
  }
  xPrev_.setZero(n_);
  basis_.setup(n_);
  fixedEq_.setup(n_);
  ckX_.setZero(n_, L);
  ckEqRank_.assign(L, 0);
  ckStatus_.assign(L, SolveStatus::Optimal);
  ckLevelStatus_.assign(L, LevelStatus::NotSolved);
  ckValid_.assign(L, 0);
}

void CascadeSolver::imposeHard(const Hierarchy& h) {
  const Level& l0 = h.levels[0];
  fixedLower_.head(rows_[0]) = l0.lower;
  fixedUpper_.head(rows_[0]) = l0.upper;
  fixedA_.topRows(rows_[0]) = l0.A;
  for (int i = 0; i < rows_[0]; ++i)
    if (l0.lower[i] == l0.upper[i]) fixedEq_.add(l0.A.row(i).transpose(), settings_.rankTolerance);
}

void CascadeSolver::fixEquality(const Level& lv, int i, int r, const Eigen::VectorXd& x) {
  // A row in the span of the equalities already fixed is implied by them
  // (all were fixed at values of one point): drop it, so backends never see
  // linearly dependent equalities.
  if (fixedEq_.add(lv.A.row(i).transpose(), settings_.rankTolerance)) {
    fixedLower_[r] = fixedUpper_[r] = lv.A.row(i).dot(x);
  } else {
    fixedLower_[r] = -kInf;
    fixedUpper_[r] = kInf;
  }
}

void CascadeSolver::fixLevel(const Hierarchy& h, int k, const Eigen::VectorXd& x) {
  const Level& lv = h.levels[k];
  // The slack is for the levels below that optimise something; the final
  // least-norm stage must not trade the last such level's violation for norm.
  const double give = k < lastOptimising_ ? settings_.violationSlack : 0.0;
  const bool soft = holdsSoftly(k);
  int equalities = 0;
  if (rows_[k] > 0) fixedA_.middleRows(offset_[k], rows_[k]) = lv.A;
  for (int i = 0; i < rows_[k]; ++i) {
    const double lo = lv.lower[i], up = lv.upper[i];
    const int r = offset_[k] + i;
    switch (rowKind(lo, up)) {
      case RowKind::Free:
        fixedLower_[r] = -kInf;
        fixedUpper_[r] = kInf;
        break;
      case RowKind::Equality:
        if (soft)
          eqRows_[equalities++] = r;
        else
          fixEquality(lv, i, r, x);
        break;
      case RowKind::Inequality: {
        const double a = lv.A.row(i).dot(x);
        const double below = lo - a, above = a - up;
        const bool violated = (below > settings_.fixTolerance * (1.0 + std::abs(lo))) ||
                              (above > settings_.fixTolerance * (1.0 + std::abs(up)));
        // Strict: the violation of every optimal point is the same, so the
        // row is pinned there. Damped: the levels below may lessen it and add
        // at most violationSlack of it (continuous as the row crosses its
        // bound and as its weight in the freedom left passes through zero).
        if (violated && settings_.damping <= 0.0) {
          fixEquality(lv, i, r, x);
        } else {
          fixedLower_[r] = below > 0.0 ? a - give * below : lo;
          fixedUpper_[r] = above > 0.0 ? a + give * above : up;
        }
        break;
      }
    }
  }
  if (soft) holdSoftly(h, k, x, equalities);
  softEnd_[k] = nSoft_;
}

void CascadeSolver::holdSoftly(const Hierarchy& h, int k, const Eigen::VectorXd& x, int m) {
  // The equality rows' parts in the freedom the fixed equalities leave,
  // turned into σ_j d_j by one-sided Jacobi (d_j the level's singular
  // directions there). σ >= κλ: fixed exactly (a row of its own, in the
  // slots of the level's equality rows); weaker: held with weight ω in the
  // levels below (NativeSettings::softHold).
  const Level& lv = h.levels[k];
  double big = 0.0;
  for (int j = 0; j < m; ++j) {
    const int r = eqRows_[j];
    softWork_ = lv.A.row(r - offset_[k]).transpose();
    big = std::max(big, softWork_.norm());
    fixedEq_.removeProjection(softWork_);
    softF_.col(j) = softWork_;
    fixedLower_[r] = -kInf;  // free unless a strong direction takes the slot
    fixedUpper_[r] = kInf;
  }
  jacobi::orthogonaliseColumns(softF_.data(), static_cast<int>(softF_.rows()), n_, m);
  const double lambda = settings_.damping, strong = settings_.softHold * lambda;
  int slot = 0;
  for (int j = 0; j < m; ++j) {
    const double sigma = softF_.col(j).norm();
    if (!(sigma > 1e-10 * big)) continue;  // no direction
    const double ratio = sigma / strong;
    const double omega = ratio < 1.0 ? (sigma / lambda) * (sigma / lambda) / (1.0 - ratio * ratio) : 0.0;
    softWork_ = softF_.col(j) / sigma;
    if (ratio >= 1.0 || omega >= 1e12) {
      if (!fixedEq_.add(softWork_, settings_.rankTolerance)) continue;
      const int r = eqRows_[slot++];
      fixedA_.row(r) = softWork_.transpose();
      fixedLower_[r] = fixedUpper_[r] = softWork_.dot(x);
      continue;
    }
    softD_.col(nSoft_) = softWork_;
    softC_[nSoft_] = softWork_.dot(x);
    softW_[nSoft_] = omega;
    ++nSoft_;
  }
}

QpStatus CascadeSolver::solveLevel(const Hierarchy& h, int k, Stage& st, HierarchySolution& out) {
  DenseQp& qp = st.qp;
  const int prev = offset_[k], m = rows_[k];
  if (prev > 0) qp.C.topLeftCorner(prev, n_) = fixedA_.topRows(prev);
  if (holdsSoftly(k)) {  // the directions held softly above weigh in this level's objective
    const int held = k > 0 ? softEnd_[k - 1] : 0;
    auto Hx = qp.H.topLeftCorner(n_, n_);
    Hx.setZero();
    Hx.diagonal().setConstant(settings_.damping * settings_.damping);
    qp.g.head(n_).setZero();
    for (int j = 0; j < held; ++j) {
      const double* d = softD_.data() + static_cast<long>(j) * softD_.rows();
      const double w = softW_[j];
      for (int c = 0; c < n_; ++c) {
        for (int r = 0; r < n_; ++r) Hx(r, c) += w * d[r] * d[c];
        qp.g[c] -= w * softC_[j] * d[c];
      }
    }
  }
  qp.l.head(prev) = fixedLower_.head(prev);
  qp.u.head(prev) = fixedUpper_.head(prev);
  qp.C.block(prev, 0, m, n_) = h.levels[k].A;
  qp.l.tail(m) = h.levels[k].lower;
  qp.u.tail(m) = h.levels[k].upper;
  const QpStatus s = st.backend->solve(qp, st.z);
  ++out.qpSolves;
  if (!(hard_ && k == 0)) ++out.levelSolves;  // soft levels only
  out.iterations += st.backend->iterations();
  return s;
}

QpStatus CascadeSolver::solveLeastNorm(const Hierarchy& h, int levelsFixed, HierarchySolution& out) {
  DenseQp& qp = final_.qp;
  if (qp.cons() == 0) {  // nothing to honour: the least-norm point is 0
    final_.z.setZero();
    return QpStatus::Optimal;
  }
  const int L = static_cast<int>(rows_.size());
  for (int j = 0; j < L; ++j) {
    if (rows_[j] == 0) continue;
    if (j < levelsFixed)
      qp.C.block(offset_[j], 0, rows_[j], n_) = fixedA_.middleRows(offset_[j], rows_[j]);
    else
      qp.C.block(offset_[j], 0, rows_[j], n_) = h.levels[j].A;
  }
  const int fixedRows = offset_[levelsFixed];
  qp.l.head(fixedRows) = fixedLower_.head(fixedRows);
  qp.u.head(fixedRows) = fixedUpper_.head(fixedRows);
  qp.l.tail(qp.cons() - fixedRows).setConstant(-kInf);
  qp.u.tail(qp.cons() - fixedRows).setConstant(kInf);
  const QpStatus s = final_.backend->solve(qp, final_.z);
  ++out.qpSolves;
  out.iterations += final_.backend->iterations();
  return s;
}

SolveStatus CascadeSolver::solve(const Hierarchy& h, HierarchySolution& out) {
  if (!shapeMatches(h)) setup(h);
  return run(h, out, 0);
}

SolveStatus CascadeSolver::solveReusing(const Hierarchy& h, const Reuse& hint, HierarchySolution& out) {
  if (hint.kind == Reuse::Kind::SharedLevels && hint.donor)
    return solveSharedLevels(h, *hint.donor, hint.sharedLevels, out);
  return solve(h, out);
}

SolveStatus CascadeSolver::solveSharedLevels(const Hierarchy& h, const HierarchicalSolver& donorBase, int sharedLevels,
                                             HierarchySolution& out) {
  if (!shapeMatches(h)) setup(h);
  const auto* donor = dynamic_cast<const CascadeSolver*>(&donorBase);
  if (!donor || donor == this || sharedLevels <= 0 || donor->n_ != n_ || donor->hard_ != hard_ ||
      sharedLevels > static_cast<int>(rows_.size()) || sharedLevels > static_cast<int>(donor->rows_.size()) ||
      donor->backendName_ != backendName_)
    return run(h, out, 0);
  const int k = sharedLevels - 1;
  if (k >= static_cast<int>(donor->ckValid_.size()) || !donor->ckValid_[k]) return run(h, out, 0);
  for (int j = 0; j < sharedLevels; ++j)
    if (donor->rows_[j] != rows_[j]) return run(h, out, 0);
  // Start from the donor's state after its first `sharedLevels` levels.
  const int L = static_cast<int>(rows_.size());
  out.resize(n_, L);
  for (auto& lr : out.levels) lr = LevelResult{};
  for (int j = 0; j < sharedLevels; ++j) out.levels[j].status = donor->ckLevelStatus_[j];
  fixedEq_.copyPrefix(donor->fixedEq_, donor->ckEqRank_[k]);
  fixedLower_.head(offset_[sharedLevels]) = donor->fixedLower_.head(offset_[sharedLevels]);
  fixedUpper_.head(offset_[sharedLevels]) = donor->fixedUpper_.head(offset_[sharedLevels]);
  fixedA_.topRows(offset_[sharedLevels]) = donor->fixedA_.topRows(offset_[sharedLevels]);
  nSoft_ = donor->softEnd_[k];
  softD_.leftCols(nSoft_) = donor->softD_.leftCols(nSoft_);
  softC_.head(nSoft_) = donor->softC_.head(nSoft_);
  softW_.head(nSoft_) = donor->softW_.head(nSoft_);
  std::copy(donor->softEnd_.begin(), donor->softEnd_.begin() + sharedLevels, softEnd_.begin());
  xPrev_ = donor->ckX_.col(k);
  out.status = donor->ckStatus_[k];
  return run(h, out, sharedLevels);
}

void CascadeSolver::checkpoint(int k, const HierarchySolution& out) {
  ckX_.col(k) = xPrev_;
  ckEqRank_[k] = fixedEq_.rank();
  ckStatus_[k] = out.status;
  ckValid_[k] = 1;
  for (int j = 0; j <= k; ++j) ckLevelStatus_[j] = out.levels[j].status;
}

SolveStatus CascadeSolver::run(const Hierarchy& h, HierarchySolution& out, int start) {
  const int L = static_cast<int>(rows_.size());
  lastOptimising_ = -1;
  for (int k = 0; k < L; ++k)
    if (!allFree(h.levels[k])) lastOptimising_ = k;
  std::fill(ckValid_.begin(), ckValid_.end(), 0);
  out.qpSolves = 0;
  out.levelSolves = 0;
  out.iterations = 0;
  if (start == 0) {
    out.resize(n_, L);
    out.status = SolveStatus::Optimal;
    for (auto& lr : out.levels) lr = LevelResult{};
    fixedEq_.clear();
    nSoft_ = 0;
  }

  const double hardTol = settings_.hardTolerance;
  auto hardResidualTooLarge = [&](const Eigen::Ref<const Eigen::VectorXd>& x) {
    const Level& l0 = h.levels[0];
    const double scale =
        1.0 + std::max(l0.lower.cwiseAbs().unaryExpr([](double v) { return std::isinf(v) ? 0.0 : v; }).maxCoeff(),
                       l0.upper.cwiseAbs().unaryExpr([](double v) { return std::isinf(v) ? 0.0 : v; }).maxCoeff());
    return residual(l0, x) > hardTol * scale;
  };

  if (n_ == 0) {
    out.x.resize(0);
    if (hard_ && rows_[0] > 0 && hardResidualTooLarge(out.x)) out.status = SolveStatus::HardInfeasible;
    for (int k = 0; k < L; ++k) {
      out.levels[k].residual = residual(h.levels[k], out.x);
      out.levels[k].status = rows_[k] ? LevelStatus::Optimal : LevelStatus::Empty;
    }
    return out.status;
  }

  // Solves the hard level in slack form (when imposing its rows failed) and
  // fixes it. Backends differ in how they report an infeasible QP (ProxQP may
  // run to its iteration limit), so the slack solve decides: the status is
  // HardInfeasible only if the least hard residual is above tolerance.
  auto relaxHard = [&]() -> bool {
    const QpStatus s = solveLevel(h, 0, stages_[0], out);
    if (s != QpStatus::Optimal) {
      out.levels[0].status = toLevelStatus(s);
      out.status = toSolveStatus(s);
      return false;
    }
    xPrev_ = stages_[0].z.head(n_);
    if (hardResidualTooLarge(xPrev_)) out.status = SolveStatus::HardInfeasible;
    fixedEq_.clear();  // held only the imposed hard rows
    fixLevel(h, 0, xPrev_);
    out.levels[0].status = LevelStatus::Optimal;
    return true;
  };

  int first = start;
  bool hardImposed = false;  // hard rows imposed with their own bounds, not yet checked
  bool failed = false;
  bool determined = start > 0 && fixedEq_.rank() == n_;  // the fixed equalities leave no freedom
  if (hard_ && start == 0) {
    first = 1;
    if (rows_[0] == 0) {
      out.levels[0].status = LevelStatus::Empty;
    } else if (!imposeHardFirst_) {
      failed = !relaxHard();
      if (!failed) checkpoint(0, out);
      determined = !failed && fixedEq_.rank() == n_;
    } else {
      imposeHard(h);
      hardImposed = true;
      out.levels[0].status = LevelStatus::Optimal;
    }
  }
  int levelsFixed = failed ? 0 : first;
  for (int k = first; k < L && !failed && !determined; ++k) {
    if (rows_[k] == 0 || allFree(h.levels[k])) {  // no bound to meet: nothing to solve
      if (rows_[k] > 0) fixLevel(h, k, xPrev_);
      softEnd_[k] = nSoft_;
      out.levels[k].status = rows_[k] ? LevelStatus::Optimal : LevelStatus::Empty;
      levelsFixed = k + 1;
      if (!hardImposed) checkpoint(k, out);
      continue;
    }
    Stage& st = stages_[k];
    QpStatus s = solveLevel(h, k, st, out);
    if (hardImposed) {
      if (s != QpStatus::Optimal || hardResidualTooLarge(st.z.head(n_))) {
        if (!relaxHard()) {
          failed = true;
          levelsFixed = 0;
          break;
        }
        s = solveLevel(h, k, st, out);
      }
      hardImposed = false;
    }
    if (s != QpStatus::Optimal) {
      out.levels[k].status = toLevelStatus(s);
      if (out.status == SolveStatus::Optimal || out.status == SolveStatus::HardInfeasible)
        out.status = toSolveStatus(s);
      failed = true;
      break;
    }
    xPrev_ = st.z.head(n_);
    fixLevel(h, k, xPrev_);
    out.levels[k].status = LevelStatus::Optimal;
    levelsFixed = k + 1;
    checkpoint(k, out);
    if (fixedEq_.rank() == n_) determined = true;
  }
  if (determined) {
    // No freedom left: x is determined, lower levels cannot change it.
    for (int j = levelsFixed; j < L; ++j) out.levels[j].status = rows_[j] ? LevelStatus::Optimal : LevelStatus::Empty;
  }

  // Every damped level's solution is a point; with directions held softly
  // the least-norm stage would trade them for norm: the last level's x stands.
  const bool lastStands = determined || (nSoft_ > 0 && !hardImposed && !failed);
  QpStatus fs = lastStands ? QpStatus::Optimal : solveLeastNorm(h, levelsFixed, out);
  if (lastStands) final_.z = xPrev_;
  if (hardImposed && (fs != QpStatus::Optimal || hardResidualTooLarge(final_.z))) {
    // Only a hard level with rows: it could not hold as constraints.
    if (relaxHard())
      fs = solveLeastNorm(h, levelsFixed, out);
    else
      levelsFixed = 0;
  }
  if (fs == QpStatus::Optimal) {
    out.x = final_.z;
  } else {
    // Keep the last point that honours every level solved so far.
    out.x = xPrev_;
    if (out.status == SolveStatus::Optimal || out.status == SolveStatus::HardInfeasible) out.status = toSolveStatus(fs);
  }
  for (int k = 0; k < L; ++k) out.levels[k].residual = residual(h.levels[k], out.x);
  // The answer is checked, not trusted: a backend's tolerance is relative to
  // its objective, so on a level with a large residual it may give up some
  // of the hard level; that is not an optimal answer.
  if (out.status == SolveStatus::Optimal && hard_ && rows_[0] > 0 && hardResidualTooLarge(out.x)) {
    out.status = SolveStatus::NumericalFailure;
    out.levels[0].status = LevelStatus::NumericalFailure;
  }
  computeRanks(h, out);
  return out.status;
}

void CascadeSolver::computeRanks(const Hierarchy& h, HierarchySolution& out) {
  basis_.clear();
  const double tol = settings_.activeTolerance;
  for (std::size_t k = 0; k < h.levels.size(); ++k) {
    const Level& lv = h.levels[k];
    int added = 0;
    if (out.levels[k].status == LevelStatus::Optimal) {
      for (int i = 0; i < lv.rows(); ++i) {
        const double lo = lv.lower[i], up = lv.upper[i];
        const RowKind kind = rowKind(lo, up);
        if (kind == RowKind::Free) continue;
        const double a = lv.A.row(i).dot(out.x);
        const bool active =
            kind == RowKind::Equality || a <= lo + tol * (1.0 + std::abs(lo)) || a >= up - tol * (1.0 + std::abs(up));
        if (active && basis_.add(lv.A.row(i).transpose(), settings_.rankTolerance)) ++added;
      }
    }
    out.levels[k].rank = added;
  }
}

}  // namespace hqp
