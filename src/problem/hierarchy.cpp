#include "hqp/problem/hierarchy.hpp"

#include "../multiversion.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace hqp {

Level::Level(std::string name_, int rows, int n, bool hard_)
    : name(std::move(name_)),
      A(Eigen::MatrixXd::Zero(rows, n)),
      lower(Eigen::VectorXd::Constant(rows, -kInf)),
      upper(Eigen::VectorXd::Constant(rows, kInf)),
      hard(hard_) {}

int Hierarchy::totalRows() const {
  int m = 0;
  for (const auto& l : levels) m += l.rows();
  return m;
}

Level& Hierarchy::addLevel(std::string name, int rows, bool hard) {
  levels.emplace_back(std::move(name), rows, n, hard);
  return levels.back();
}

namespace {
[[noreturn]] void fail(std::size_t k, const Level& l, const std::string& what) {
  std::ostringstream os;
  os << "level " << k << " ('" << l.name << "'): " << what;
  throw std::invalid_argument(os.str());
}

// v * 0 is 0 for a finite v and NaN otherwise; eight sums keep it cheap
// (vectorised: two vectors of four with AVX2).
HQP_MULTIVERSION bool allFinite(const double* a, long size) {
  double s[8] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  long k = 0;
  for (; k + 8 <= size; k += 8)
    for (int j = 0; j < 8; ++j) s[j] += a[k + j] * 0.0;
  for (; k < size; ++k) s[0] += a[k] * 0.0;
  return ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7])) == 0.0;
}
}  // namespace

std::string rowsDefect(const Level& l, int n, int rows) {
  // Scanned first; the message (which allocates) is built only for a defect.
  auto say = [](auto... parts) {
    std::ostringstream os;
    (os << ... << parts);
    return os.str();
  };
  if (rows >= 0 && l.A.rows() != rows) return say("A has ", l.A.rows(), " rows, expected ", rows);
  if (l.A.cols() != n) return say("A has ", l.A.cols(), " columns, expected n = ", n);
  if (l.lower.size() != l.A.rows() || l.upper.size() != l.A.rows())
    return say("A has ", l.A.rows(), " rows but lower has ", l.lower.size(), " and upper has ", l.upper.size(),
               " entries");
  // The common case in one plain pass (a controller checks every tick).
  {
    bool ok = allFinite(l.A.data(), static_cast<long>(l.A.size()));
    for (Eigen::Index i = 0; ok && i < l.A.rows(); ++i) {
      const double lo = l.lower[i], up = l.upper[i];
      ok = lo <= up && lo < kInf && up > -kInf;  // false for a NaN too
    }
    if (ok) return {};
  }
  for (Eigen::Index i = 0; i < l.A.rows(); ++i) {
    for (Eigen::Index j = 0; j < l.A.cols(); ++j)
      if (!std::isfinite(l.A(i, j))) return say("A[", i, "][", j, "] is not finite (", l.A(i, j), ")");
    const double lo = l.lower[i], up = l.upper[i];
    if (std::isnan(lo) || std::isnan(up)) return say("bound of row ", i, " is NaN");
    if (lo == kInf) return say("lower[", i, "] is +inf");
    if (up == -kInf) return say("upper[", i, "] is -inf");
    if (lo > up) return say("lower[", i, "] = ", lo, " > upper[", i, "] = ", up);
  }
  return {};
}

void Hierarchy::validate() const {
  if (n < 0) throw std::invalid_argument("hierarchy: n must be >= 0, got " + std::to_string(n));
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const Level& l = levels[k];
    if (l.hard && k != 0) fail(k, l, "only the first level may be hard");
    if (const std::string d = rowsDefect(l, n); !d.empty()) fail(k, l, d);
    if (!l.rowNames.empty() && static_cast<int>(l.rowNames.size()) != l.rows())
      fail(k, l,
           "rowNames has " + std::to_string(l.rowNames.size()) + " names for " + std::to_string(l.rows()) + " rows");
  }
}

std::string rowName(const Level& level, int i) {
  if (i >= 0 && i < static_cast<int>(level.rowNames.size())) return level.rowNames[i];
  return level.name + "[" + std::to_string(i) + "]";
}

void violation(const Level& level, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> v) {
  for (Eigen::Index i = 0; i < level.A.rows(); ++i) {
    v[i] = rowViolation(level.lower[i], level.upper[i], level.A.row(i).dot(x));
  }
}

double residual(const Level& level, const Eigen::Ref<const Eigen::VectorXd>& x) {
  double s = 0.0;
  for (Eigen::Index i = 0; i < level.A.rows(); ++i) {
    const double v = rowViolation(level.lower[i], level.upper[i], level.A.row(i).dot(x));
    s += v * v;
  }
  return std::sqrt(s);
}

}  // namespace hqp
