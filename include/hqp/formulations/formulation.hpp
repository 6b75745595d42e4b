#pragma once
// Tasks at priority levels, turned into rows every tick and solved as a
// hierarchy through a TransitionStack, so the stack can change while it runs
// (insert, remove, replace, reorder, state-driven activations) without a
// jump in the command. InverseKinematics (x = q̇) and InverseDynamics
// (x = q̈) differ only in the hard level and in how a task's rows become
// bounds (DESIGN.md §2).
//
// Lifecycle: construct (allocates: robot data, problems, solver
// workspaces), then step() every tick, which allocates nothing. Requests
// (insert(), remove(), ...) rebuild problem shapes and may allocate.

#include <memory>
#include <string>
#include <vector>

#include "hqp/formulations/joint-bounds.hpp"
#include "hqp/problem/conflicts.hpp"
#include "hqp/robot/robot-model.hpp"
#include "hqp/tasks/task.hpp"
#include "hqp/transitions/transition-stack.hpp"

namespace hqp {

/// Tasks sharing one priority level (their rows are stacked).
using StackLevel = std::vector<std::shared_ptr<Task>>;

class Formulation {
 public:
  virtual ~Formulation() = default;
  Formulation(const Formulation&) = delete;
  Formulation& operator=(const Formulation&) = delete;

  const RobotModel& robot() const { return robot_; }
  const RobotData& data() const { return data_; }
  /// The main problem of the last step (level 0 is the hard level).
  const Hierarchy& problem() const { return stack_.mainProblem(); }
  const HierarchySolution& solution() const { return stack_.solution(); }
  /// After a step whose status is HardInfeasible: the hard rows that
  /// conflict, named (hqp/problem/conflicts.hpp), at the step's solution;
  /// empty rows when the hard level held. Allocates.
  HardConflict hardConflict() const;
  /// The transition machinery: β, phases, problems of the last step, counts.
  const TransitionStack& transitions() const { return stack_; }
  /// The joint position and velocity bounds (the level right below the hard
  /// level; rows() == 0 when both are off).
  const JointBounds& jointBounds() const { return bounds_; }
  /// Forgets the limits relaxed for a state beyond them (a new start).
  void resetJointBounds() { bounds_.reset(); }
  /// The control period the bounds hold over (s).
  double period() const { return period_; }

  // ---- changes while running (allocate) -----------------------------------
  /// Makes a task known without putting it in the stack (done implicitly by
  /// the requests below; a request that throws leaves a task it registered
  /// unknown again, its name free). Throws for a task made for another robot or a name
  /// already used by another task.
  void addTask(const std::shared_ptr<Task>& task);
  void insert(const std::shared_ptr<Task>& task, int level, bool newLevel, double t, double duration,
              Profile p = Profile::Cubic);
  void remove(const Task& task, double t, double duration, Profile p = Profile::Cubic);
  void replace(const Task& oldTask, const std::shared_ptr<Task>& newTask, double t, double duration,
               Profile p = Profile::Cubic);
  /// The same tasks in a new order (levels of tasks, highest first).
  void reorder(const std::vector<StackLevel>& newOrder, double t, double duration, Profile p = Profile::Cubic);
  /// A task whose β follows the state: set every tick from the task's
  /// activation() when it is stateDriven() (avoidance tasks), else by the
  /// caller with setBeta().
  void insertStateDriven(const std::shared_ptr<Task>& task, int level, bool newLevel);
  void setBeta(const Task& task, double beta);
  /// The current order, as task names per level.
  std::vector<std::vector<std::string>> order() const;
  /// Writes the last step's problems as hqp-problem/1 files into `dir`
  /// (created): main.json, then one file per auxiliary problem, named after
  /// it (e.g. without-elbow.json), for replay with `hqp solve`. Returns the paths.
  std::vector<std::string> dumpProblems(const std::string& dir) const;

 protected:
  /// Throws std::invalid_argument for a period that is not finite and > 0.
  /// The variables are nv joint ones (what tasks and joint bounds act on)
  /// and then extraVariables more (e.g. contact forces), which only the hard
  /// level reads.
  Formulation(RobotModel robot, const std::vector<StackLevel>& levels, TransitionStack::SolverFactory factory,
              Derivative derivative, int hardRows, const std::string& hardName, const JointBoundSettings& bounds,
              double period, int extraVariables = 0, std::vector<std::string> hardRowNames = {});
  /// Updates the robot, fills every task's rows, solves. Allocation-free.
  SolveStatus assembleAndSolve(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v,
                               double t);
  /// Writes the hard level's rows (robot data updated).
  virtual void fillHard(Level& hard) = 0;
  int idOf(const Task& task) const;

  RobotModel robot_;
  RobotData data_;
  Derivative derivative_;
  JointBounds bounds_;
  double period_;
  TransitionStack stack_;
  std::vector<std::shared_ptr<Task>> tasks_;  // by stack id

 private:
  bool isKnown(const std::shared_ptr<Task>& task) const;
  // Registers task, then makes the stack request; a request that throws
  // leaves the task unknown again if it registered it.
  template <class Request>
  void requestWith(const std::shared_ptr<Task>& task, Request&& request);
};

}  // namespace hqp
