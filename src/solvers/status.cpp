#include "hqp/solvers/status.hpp"

namespace hqp {

const char* toString(QpStatus s) {
  switch (s) {
    case QpStatus::Optimal: return "optimal";
    case QpStatus::Infeasible: return "infeasible";
    case QpStatus::IterationLimit: return "iteration_limit";
    case QpStatus::NumericalFailure: return "numerical_failure";
  }
  return "unknown";
}

const char* toString(SolveStatus s) {
  switch (s) {
    case SolveStatus::Optimal: return "optimal";
    case SolveStatus::HardInfeasible: return "hard_infeasible";
    case SolveStatus::IterationLimit: return "iteration_limit";
    case SolveStatus::NumericalFailure: return "numerical_failure";
    case SolveStatus::TimeLimit: return "time_limit";
  }
  return "unknown";
}

const char* toString(LevelStatus s) {
  switch (s) {
    case LevelStatus::Optimal: return "optimal";
    case LevelStatus::Empty: return "empty";
    case LevelStatus::IterationLimit: return "iteration_limit";
    case LevelStatus::NumericalFailure: return "numerical_failure";
    case LevelStatus::NotSolved: return "not_solved";
    case LevelStatus::TimeLimit: return "time_limit";
  }
  return "unknown";
}

}  // namespace hqp
