#pragma once
// Outcomes as enums: nothing on the control path throws.

namespace hqp {

/// Outcome of one QP solve by a backend.
enum class QpStatus { Optimal, Infeasible, IterationLimit, NumericalFailure };

/// Outcome of a whole hierarchical solve.
enum class SolveStatus {
  Optimal,           ///< every level solved to tolerance
  HardInfeasible,    ///< the hard level cannot hold; x minimises its residual first (DESIGN §1)
  IterationLimit,    ///< a level hit the iteration limit; higher levels kept, lower ones dropped
  NumericalFailure,  ///< a level failed numerically; higher levels kept, lower ones dropped
  TimeLimit,         ///< the time budget ran out (native); levels with status Optimal are solved
};

/// Outcome for one level of a hierarchical solve.
enum class LevelStatus {
  Optimal,           ///< solved (its residual is the least possible given higher levels)
  Empty,             ///< no rows, nothing to solve
  IterationLimit,    ///< its QP hit the iteration limit; the level was dropped
  NumericalFailure,  ///< its QP failed; the level was dropped
  NotSolved,         ///< a higher level failed, so this one was not attempted
  TimeLimit,         ///< the time budget ran out before the level was proven optimal (native)
};

const char* toString(QpStatus s);
const char* toString(SolveStatus s);
const char* toString(LevelStatus s);

}  // namespace hqp
