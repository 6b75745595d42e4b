#pragma once
// A stack of tasks at priority levels, turned into a Hierarchy each tick and
// solved. InverseKinematics (x = q̇) and InverseDynamics (x = q̈) differ only
// in the hard level and in how a task's rows become bounds (DESIGN.md §2).
//
// Lifecycle: construct (allocates everything: hierarchy, solver workspace,
// robot data), then call step() every tick; step() allocates nothing.

#include <memory>
#include <string>
#include <vector>

#include "hqp/problem/hierarchy.hpp"
#include "hqp/robot/robot-model.hpp"
#include "hqp/solvers/hierarchical-solver.hpp"
#include "hqp/tasks/task.hpp"

namespace hqp {

/// Tasks sharing one priority level (their rows are stacked).
struct StackLevel {
  std::string name;
  std::vector<std::shared_ptr<Task>> tasks;
};

class Formulation {
 public:
  virtual ~Formulation() = default;
  Formulation(const Formulation&) = delete;
  Formulation& operator=(const Formulation&) = delete;

  const RobotModel& robot() const { return robot_; }
  const RobotData& data() const { return data_; }
  /// The problem of the last step (level 0 is the hard level).
  const Hierarchy& problem() const { return problem_; }
  const HierarchySolution& solution() const { return solution_; }
  const std::vector<StackLevel>& levels() const { return levels_; }
  const HierarchicalSolver& solver() const { return *solver_; }

 protected:
  Formulation(RobotModel robot, std::vector<StackLevel> levels, std::unique_ptr<HierarchicalSolver> solver,
              Order order, int hardRows, const std::string& hardName);
  /// Updates the robot, fills every task level, solves. Allocation-free.
  SolveStatus assembleAndSolve(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v,
                               double t);
  /// Writes the hard level's rows into problem_.levels[0] (robot data updated).
  virtual void fillHard(Level& hard) = 0;

  RobotModel robot_;
  RobotData data_;
  std::vector<StackLevel> levels_;
  std::unique_ptr<HierarchicalSolver> solver_;
  Order order_;
  Hierarchy problem_;
  HierarchySolution solution_;
};

}  // namespace hqp
