#include "hqp/formulations/formulation.hpp"

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "hqp/io/problem-file.hpp"
#include "hqp/solvers/native-solver.hpp"

namespace hqp {

namespace {
double checkedPeriod(double period) {
  if (!(period > 0.0) || !std::isfinite(period))
    throw std::invalid_argument("the control period must be finite and > 0 s, got " + std::to_string(period));
  return period;
}
}  // namespace

Formulation::Formulation(RobotModel robot, const std::vector<StackLevel>& levels,
                         TransitionStack::SolverFactory factory, Derivative derivative, int hardRows,
                         const std::string& hardName, const JointBoundSettings& bounds, double period,
                         int extraVariables, std::vector<std::string> hardRowNames)
    : robot_(std::move(robot)),
      data_(robot_.createData()),
      derivative_(derivative),
      bounds_(robot_, bounds, derivative),
      period_(checkedPeriod(period)),
      stack_(
          robot_.nv() + extraVariables,
          factory ? std::move(factory) : [] { return std::make_unique<NativeSolver>(); }) {
  stack_.setHardRows(hardRows, hardName, std::move(hardRowNames));
  stack_.setTopRows(bounds_.rows(), "joint_bounds");
  bounds_.setRows(stack_.topRows(), 0);
  std::vector<std::vector<int>> ids;
  for (std::size_t k = 0; k < levels.size(); ++k) {
    if (levels[k].empty()) throw std::invalid_argument("stack level " + std::to_string(k + 1) + " has no task");
    std::vector<int> lv;
    for (const auto& t : levels[k]) {
      if (!t) throw std::invalid_argument("stack level " + std::to_string(k + 1) + " holds a null task");
      addTask(t);
      lv.push_back(idOf(*t));
    }
    ids.push_back(lv);
  }
  stack_.setOrder(ids);
}

HardConflict Formulation::hardConflict() const { return hqp::hardConflict(problem(), solution().x); }

void Formulation::addTask(const std::shared_ptr<Task>& task) {
  if (!task) throw std::invalid_argument("addTask: null task");
  if (isKnown(task)) return;
  if (task->rows().J.cols() != robot_.nv())
    throw std::invalid_argument("task '" + task->name() + "' was made for a robot with " +
                                std::to_string(task->rows().J.cols()) + " dofs, this one has " +
                                std::to_string(robot_.nv()));
  if (stack_.findTask(task->name()) >= 0)
    throw std::invalid_argument("another task is already named '" + task->name() + "'");
  stack_.addTask(task->name(), task->dim());
  tasks_.push_back(task);
}

bool Formulation::isKnown(const std::shared_ptr<Task>& task) const {
  for (const auto& t : tasks_)
    if (t == task) return true;
  return false;
}

template <class Request>
void Formulation::requestWith(const std::shared_ptr<Task>& task, Request&& request) {
  const bool known = isKnown(task);
  addTask(task);
  try {
    request();
  } catch (...) {
    if (!known && stack_.forgetLastTask()) tasks_.pop_back();
    throw;
  }
}

int Formulation::idOf(const Task& task) const {
  for (std::size_t i = 0; i < tasks_.size(); ++i)
    if (tasks_[i].get() == &task) return static_cast<int>(i);
  throw std::invalid_argument("task '" + task.name() + "' is not part of this controller");
}

void Formulation::insert(const std::shared_ptr<Task>& task, int level, bool newLevel, double t, double duration,
                         Profile p) {
  requestWith(task, [&] { stack_.insert(idOf(*task), level, newLevel, t, duration, p); });
}

void Formulation::remove(const Task& task, double t, double duration, Profile p) {
  stack_.remove(idOf(task), t, duration, p);
}

void Formulation::replace(const Task& oldTask, const std::shared_ptr<Task>& newTask, double t, double duration,
                          Profile p) {
  requestWith(newTask, [&] { stack_.replace(idOf(oldTask), idOf(*newTask), t, duration, p); });
}

void Formulation::reorder(const std::vector<StackLevel>& newOrder, double t, double duration, Profile p) {
  std::vector<std::vector<int>> ids;
  for (const auto& lv : newOrder) {
    std::vector<int> l;
    for (const auto& task : lv) {
      if (!task) throw std::invalid_argument("reorder: null task");
      l.push_back(idOf(*task));
    }
    ids.push_back(l);
  }
  stack_.reorder(ids, t, duration, p);
}

void Formulation::insertStateDriven(const std::shared_ptr<Task>& task, int level, bool newLevel) {
  requestWith(task, [&] { stack_.insertStateDriven(idOf(*task), level, newLevel); });
}

void Formulation::setBeta(const Task& task, double beta) { stack_.setBeta(idOf(task), beta); }

std::vector<std::vector<std::string>> Formulation::order() const {
  std::vector<std::vector<std::string>> out;
  for (const auto& lv : stack_.order()) {
    std::vector<std::string> names;
    for (int id : lv) names.push_back(tasks_[id]->name());
    out.push_back(names);
  }
  return out;
}

std::vector<std::string> Formulation::dumpProblems(const std::string& dir) const {
  std::filesystem::create_directories(dir);
  std::vector<std::string> paths;
  for (const auto& p : stack_.problems()) {
    std::string name = p.name;
    for (char& c : name)
      if (c == ':' || c == '/' || c == ' ') c = '-';
    paths.push_back(dir + "/" + name + ".json");
    io::writeProblemFile(*p.hierarchy, paths.back());
  }
  return paths;
}

SolveStatus Formulation::assembleAndSolve(const Eigen::Ref<const Eigen::VectorXd>& q,
                                          const Eigen::Ref<const Eigen::VectorXd>& v, double t) {
  if (q.size() != robot_.nq() || v.size() != robot_.nv())
    throw std::invalid_argument("step: q has size " + std::to_string(q.size()) + " (expected " +
                                std::to_string(robot_.nq()) + "), v has size " + std::to_string(v.size()) +
                                " (expected " + std::to_string(robot_.nv()) + ")");
  if (!q.allFinite() || !v.allFinite()) throw std::invalid_argument("step: q or v is not finite");
  robot_.update(data_, q, v);
  fillHard(stack_.hardRows());
  bounds_.fill(robot_, data_, period_, stack_.topRows(), 0);
  for (std::size_t id = 0; id < tasks_.size(); ++id) {
    if (stack_.phase(static_cast<int>(id)) == TaskPhase::Absent) continue;
    Task& task = *tasks_[id];
    task.compute(robot_, data_, t, derivative_);
    if (task.stateDriven() && stack_.phase(static_cast<int>(id)) == TaskPhase::StateDriven)
      stack_.setBeta(static_cast<int>(id), task.activation(robot_, data_));
    const TaskRows& tr = task.rows();
    Level& rows = stack_.taskRows(static_cast<int>(id));
    rows.A.leftCols(robot_.nv()) = tr.J;  // the extra variables' columns stay 0
    if (derivative_ == Derivative::Velocity) {
      rows.lower = tr.lower;
      rows.upper = tr.upper;
    } else {
      rows.lower = tr.lower - tr.drift;
      rows.upper = tr.upper - tr.drift;
    }
  }
  return stack_.tick(t);
}

}  // namespace hqp
