#pragma once
// The task contract: a task gives its Jacobian, its drift and the interval
// its task-space velocity (IK) or acceleration (ID) should lie in. The
// formulation turns that into rows of the hierarchy; tasks build no QP.

#include <Eigen/Core>
#include <string>

#include "hqp/robot/robot-model.hpp"

namespace hqp {

/// Which derivative the formulation solves for: q̇ (IK) or q̈ (ID).
enum class Derivative { Velocity = 1, Acceleration = 2 };

/// What a task computes each tick (sized once, at construction).
struct TaskRows {
  Eigen::MatrixXd J;      ///< (dim x nv) task Jacobian
  Eigen::VectorXd drift;  ///< (dim) J̇q̇; zero for Derivative::Velocity
  Eigen::VectorXd lower;  ///< (dim) desired task velocity / acceleration, lower bound
  Eigen::VectorXd upper;  ///< (dim) upper bound (== lower for an equality task)

  void resize(int dim, int nv);
};

class Task {
 public:
  Task(std::string name, int dim, int nv);
  virtual ~Task() = default;
  Task(const Task&) = delete;
  Task& operator=(const Task&) = delete;

  const std::string& name() const { return name_; }
  int dim() const { return static_cast<int>(rows_.J.rows()); }
  /// Fills rows() at the state of `d` (after RobotModel::update) and time t (s).
  /// Allocation-free.
  virtual void compute(const RobotModel& robot, const RobotData& d, double t, Derivative derivative) = 0;
  const TaskRows& rows() const { return rows_; }
  /// Whether the task's activation β follows the state (avoidance tasks);
  /// a Formulation then sets it from activation() every tick.
  virtual bool stateDriven() const { return false; }
  /// β ∈ [0, 1] at the state of `d` (state-driven tasks only).
  virtual double activation(const RobotModel& robot, const RobotData& d) const {
    (void)robot;
    (void)d;
    return 1.0;
  }
  /// Task-space error after compute() (reference minus current, dim); zero
  /// for inequality tasks inside their bounds.
  const Eigen::VectorXd& error() const { return error_; }

 protected:
  TaskRows rows_;
  Eigen::VectorXd error_;

 private:
  std::string name_;
};

}  // namespace hqp
