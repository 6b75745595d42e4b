#pragma once
// The hierarchical problem of DESIGN.md §1: an optional hard level 0, then
// soft levels 1..p, each a block of rows  lower <= A x <= upper  (entries may
// be +-infinity; lower == upper is an equality row).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace hqp {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// One priority level: rows A (m x n) with bounds lower, upper (m).
struct Level {
  std::string name;
  Eigen::MatrixXd A;      ///< (m x n)
  Eigen::VectorXd lower;  ///< (m), -inf where unbounded below
  Eigen::VectorXd upper;  ///< (m), +inf where unbounded above
  bool hard = false;      ///< only the first level may be hard
  /// Optional, one per row (what each row is, for diagnostics and dumps);
  /// empty: rows are named "name[i]" (rowName()).
  std::vector<std::string> rowNames;

  Level() = default;
  Level(std::string name_, int rows, int n, bool hard_ = false);

  int rows() const { return static_cast<int>(A.rows()); }
};

/// Row i's name: rowNames[i], or "name[i]" when the level has none.
std::string rowName(const Level& level, int i);

/// How a row's bounds are to be read.
enum class RowKind { Equality, Inequality, Free };
inline RowKind rowKind(double lower, double upper) {  // inline: solvers call it per row and solve
  if (lower == upper) return RowKind::Equality;
  if (std::isinf(lower) && std::isinf(upper)) return RowKind::Free;
  return RowKind::Inequality;
}

/// An ordered list of levels over n variables. Level 0 may be hard.
struct Hierarchy {
  int n = 0;
  std::vector<Level> levels;

  Hierarchy() = default;
  explicit Hierarchy(int n_) : n(n_) {}

  bool hasHardLevel() const { return !levels.empty() && levels.front().hard; }
  int totalRows() const;

  /// Appends a level of `rows` rows (A zero, bounds free) and returns it.
  Level& addLevel(std::string name, int rows, bool hard = false);

  /// Throws std::invalid_argument naming the level and the field when sizes
  /// disagree, an entry is NaN (or A/bounds infinite where not allowed),
  /// lower > upper, a level other than the first is hard, or rowNames is
  /// neither empty nor one per row.
  void validate() const;
};

/// What is wrong with a block of rows, or "" (allocation-free then): A not
/// `rows` x n (rows < 0: any count), bounds of another size, an entry of A
/// not finite, a NaN bound, lower = +inf, upper = -inf, or lower > upper.
/// The message names the field and the entry, e.g. "lower[2] = 3 > upper[2] = 1".
std::string rowsDefect(const Level& level, int n, int rows = -1);

/// How far a row value a lies outside [lower, upper]: max(0, lower - a, a - upper).
inline double rowViolation(double lower, double upper, double a) { return std::max({0.0, lower - a, a - upper}); }

/// Componentwise violation v = max(0, lower - A x, A x - upper) of one level.
void violation(const Level& level, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> v);
/// r = ||v(x)||_2 of one level. Allocation-free.
double residual(const Level& level, const Eigen::Ref<const Eigen::VectorXd>& x);

}  // namespace hqp
