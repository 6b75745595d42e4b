#include "hqp/formulations/formulation.hpp"

#include <stdexcept>

#include "hqp/solvers/backends.hpp"

namespace hqp {

Formulation::Formulation(RobotModel robot, std::vector<StackLevel> levels, std::unique_ptr<HierarchicalSolver> solver,
                         Order order, int hardRows, const std::string& hardName)
    : robot_(std::move(robot)),
      data_(robot_.createData()),
      levels_(std::move(levels)),
      solver_(solver ? std::move(solver) : makeSolver(defaultSolverName())),
      order_(order),
      problem_(robot_.nv()) {
  problem_.addLevel(hardName, hardRows, true);
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    const StackLevel& sl = levels_[k];
    const std::string where = "stack level " + std::to_string(k + 1) + " ('" + sl.name + "')";
    if (sl.tasks.empty()) throw std::invalid_argument(where + " has no task");
    int rows = 0;
    for (const auto& t : sl.tasks) {
      if (!t) throw std::invalid_argument(where + " holds a null task");
      if (t->rows().J.cols() != robot_.nv())
        throw std::invalid_argument(where + ": task '" + t->name() + "' was made for a robot with " +
                                    std::to_string(t->rows().J.cols()) + " dofs, this one has " +
                                    std::to_string(robot_.nv()));
      rows += t->dim();
    }
    problem_.addLevel(sl.name, rows);
  }
  solver_->setup(problem_);
  solution_.resize(robot_.nv(), static_cast<int>(problem_.levels.size()));
}

SolveStatus Formulation::assembleAndSolve(const Eigen::Ref<const Eigen::VectorXd>& q,
                                          const Eigen::Ref<const Eigen::VectorXd>& v, double t) {
  if (q.size() != robot_.nq() || v.size() != robot_.nv())
    throw std::invalid_argument("step: q has size " + std::to_string(q.size()) + " (expected " +
                                std::to_string(robot_.nq()) + "), v has size " + std::to_string(v.size()) +
                                " (expected " + std::to_string(robot_.nv()) + ")");
  if (!q.allFinite() || !v.allFinite()) throw std::invalid_argument("step: q or v is not finite");
  robot_.update(data_, q, v);
  fillHard(problem_.levels[0]);
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    Level& lv = problem_.levels[k + 1];
    int r = 0;
    for (const auto& task : levels_[k].tasks) {
      task->compute(robot_, data_, t, order_);
      const TaskRows& tr = task->rows();
      const int m = task->dim();
      lv.A.middleRows(r, m) = tr.J;
      if (order_ == Order::Velocity) {
        lv.lower.segment(r, m) = tr.lower;
        lv.upper.segment(r, m) = tr.upper;
      } else {
        lv.lower.segment(r, m) = tr.lower - tr.drift;
        lv.upper.segment(r, m) = tr.upper - tr.drift;
      }
      r += m;
    }
  }
  return solver_->solve(problem_, solution_);
}

}  // namespace hqp
