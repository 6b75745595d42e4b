#pragma once
// Why a hard level cannot hold: the rows that conflict, named.
//
// A solver that finds the hard level infeasible (SolveStatus::HardInfeasible)
// continues from a point x of least violation, argmin ½ Σ_i v_i(x)² (DESIGN.md
// §1). There the signed violations y_i (a_i x − u_i above a row's upper
// bound, a_i x − l_i below its lower one, 0 where the row holds) satisfy
// Σ_i y_i a_i = 0, and Σ_{y_i>0} y_i u_i + Σ_{y_i<0} y_i l_i = −‖y‖² < 0: a
// Farkas certificate that no x satisfies the violated rows together. So the
// rows violated at x are a set of constraints that conflict (not always a
// smallest one), and the rest hold at x. This vector is the same at every
// point of least violation, so every solver names the same rows.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "hqp/problem/hierarchy.hpp"

namespace hqp {

struct ConflictRow {
  int row = 0;           ///< index in the hard level
  std::string name;      ///< rowName(): e.g. "torque_limit.panda_joint2", "contact.left_foot.normal_force"
  double value = 0.0;    ///< a_i x
  double lower = 0.0;    ///< l_i
  double upper = 0.0;    ///< u_i
  double violation = 0;  ///< y_i: > 0 above upper, < 0 below lower
};

struct HardConflict {
  std::vector<ConflictRow> rows;  ///< the violated rows, largest |violation| first
  /// ‖Σ y_i a_i‖ / Σ |y_i| ‖a_i‖: 0 at a point of least violation.
  double stationarity = 0.0;
  /// Σ_{y_i>0} y_i u_i + Σ_{y_i<0} y_i l_i (< 0 certifies the conflict).
  double gap = 0.0;
  /// rows is non-empty, stationarity <= 1e-6 and gap < 0: those rows cannot
  /// hold together. False for a point that is not one of least violation
  /// (e.g. an early exit), or when the hard level holds (rows empty).
  bool certified = false;
};

/// The hard level's rows violated at x (beyond 1e-9 of the row's scale,
/// 1 + ‖a_i‖ ‖x‖∞ + |bound|), with the certificate's check. Empty when the
/// hierarchy has no hard level or it holds at x. Allocates (a diagnostic,
/// not for the control loop). Throws std::invalid_argument when x has not
/// n entries.
HardConflict hardConflict(const Hierarchy& h, const Eigen::Ref<const Eigen::VectorXd>& x);

}  // namespace hqp
