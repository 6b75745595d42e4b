// DAQP's hierarchical mode (darnstrom/daqp; its C sources from the PyPI
// sdist, built by `make bench-deps`) behind the HierarchicalSolver
// interface, for the benchmark only: the levels stacked with their break
// points, the first level hard (DAQP's rule; the random cases have a hard
// box first), the others soft; the workspace set up once and updated
// (daqp_update_ldp: rows and bounds) every tick, so DAQP warm-starts from
// its last working set. DAQP normalises every row: where a level conflicts
// with those above it, it minimises the normalised violations, so its x
// agrees with the others only on problems without such conflicts. A first
// level I x in [l, u] (the random cases' box) goes in as DAQP's simple
// bounds.
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

extern "C" {
#include "api.h"
#include "utils.h"
}

#include "bench-cases.hpp"
#include "hqp/problem/hierarchy.hpp"

namespace hqp::bench {

namespace {

class DaqpHierarchy final : public HierarchicalSolver {
 public:
  ~DaqpHierarchy() override { release(); }
  std::string name() const override { return "daqp"; }

  void setup(const Hierarchy& shape) override {
    release();
    n_ = shape.n;
    m_ = 0;
    ms_ = !shape.levels.empty() && isBox(shape.levels[0], n_) ? n_ : 0;
    breaks_.clear();
    for (const Level& lv : shape.levels) {
      m_ += static_cast<int>(lv.A.rows());
      breaks_.push_back(m_);
    }
    A_.assign(static_cast<std::size_t>(m_ - ms_) * n_, 0.0);
    upper_.assign(m_, 0.0);
    lower_.assign(m_, 0.0);
    sense_.assign(m_, 0);
    x_.assign(n_, 0.0);
    lam_.assign(m_, 0.0);
    rows_.clear();
    for (const Level& lv : shape.levels) rows_.push_back(static_cast<int>(lv.A.rows()));
    ready_ = false;
  }

  SolveStatus solve(const Hierarchy& h, HierarchySolution& out) override {
    if (!fits(h)) setup(h);
    int row = 0;
    for (std::size_t k = 0; k < h.levels.size(); ++k) {
      const Level& lv = h.levels[k];
      for (int i = 0; i < lv.A.rows(); ++i, ++row) {
        if (row >= ms_)
          for (int j = 0; j < n_; ++j) A_[static_cast<std::size_t>(row - ms_) * n_ + j] = lv.A(i, j);
        upper_[row] = std::isfinite(lv.upper[i]) ? lv.upper[i] : DAQP_INF;
        lower_[row] = std::isfinite(lv.lower[i]) ? lv.lower[i] : -DAQP_INF;
      }
    }
    int flag = 0;
    if (!ready_) {
      qp_ = DAQPProblem{};
      qp_.n = n_;
      qp_.m = m_;
      qp_.ms = ms_;
      qp_.A = A_.data();
      qp_.bupper = upper_.data();
      qp_.blower = lower_.data();
      qp_.sense = sense_.data();
      qp_.break_points = breaks_.data();
      qp_.nh = static_cast<int>(breaks_.size());
      work_ = DAQPWorkspace{};
      c_float setupTime = 0;
      flag = setup_daqp(&qp_, &work_, &setupTime);
      ready_ = flag >= 0;
      if (!ready_) release();
    } else {
      flag = daqp_update_ldp(DAQP_UPDATE_M + DAQP_UPDATE_d, &work_, &qp_);
    }
    out.resize(n_, static_cast<int>(h.levels.size()));
    out.qpSolves = 1;
    SolveStatus status = SolveStatus::NumericalFailure;
    if (flag >= 0) {
      DAQPResult res{};
      res.x = x_.data();
      res.lam = lam_.data();
      daqp_solve(&res, &work_);
      out.iterations = res.iter;
      status = res.exitflag > 0                       ? SolveStatus::Optimal
               : res.exitflag == DAQP_EXIT_INFEASIBLE ? SolveStatus::HardInfeasible
               : res.exitflag == DAQP_EXIT_ITERLIMIT  ? SolveStatus::IterationLimit
                                                      : SolveStatus::NumericalFailure;
    } else if (flag == DAQP_EXIT_INFEASIBLE) {
      status = SolveStatus::HardInfeasible;
    }
    for (int j = 0; j < n_; ++j) out.x[j] = x_[j];
    for (std::size_t k = 0; k < h.levels.size(); ++k) {
      out.levels[k].residual = residual(h.levels[k], out.x);
      out.levels[k].status = status == SolveStatus::Optimal ? LevelStatus::Optimal : LevelStatus::NotSolved;
    }
    out.status = status;
    return status;
  }

 private:
  // A first level I x in [l, u]: DAQP's simple bounds.
  static bool isBox(const Level& lv, int n) { return lv.A.rows() == n && lv.A.cols() == n && lv.A.isIdentity(0.0); }
  bool fits(const Hierarchy& h) const {
    if (h.n != n_ || h.levels.size() != rows_.size()) return false;
    if ((ms_ > 0) != isBox(h.levels[0], n_)) return false;
    for (std::size_t k = 0; k < rows_.size(); ++k)
      if (h.levels[k].A.rows() != rows_[k]) return false;
    return true;
  }
  void release() {
    if (!ready_) return;
    free_daqp_workspace(&work_);
    free_daqp_ldp(&work_);
    ready_ = false;
  }
  int n_ = -1, m_ = 0, ms_ = 0;
  std::vector<int> rows_, breaks_, sense_;
  std::vector<double> A_, upper_, lower_, x_, lam_;
  DAQPProblem qp_{};
  DAQPWorkspace work_{};
  bool ready_ = false;
};

}  // namespace

std::unique_ptr<HierarchicalSolver> makeDaqpHierarchy() { return std::make_unique<DaqpHierarchy>(); }

}  // namespace hqp::bench
