#include "hqp/problem/hierarchy.hpp"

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
}  // namespace

void Hierarchy::validate() const {
  if (n < 0) throw std::invalid_argument("hierarchy: n must be >= 0, got " + std::to_string(n));
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const Level& l = levels[k];
    if (l.hard && k != 0) fail(k, l, "only the first level may be hard");
    if (l.A.cols() != n) {
      std::ostringstream os;
      os << "A has " << l.A.cols() << " columns, expected n = " << n;
      fail(k, l, os.str());
    }
    if (l.lower.size() != l.A.rows() || l.upper.size() != l.A.rows()) {
      std::ostringstream os;
      os << "A has " << l.A.rows() << " rows but lower has " << l.lower.size()
         << " and upper has " << l.upper.size() << " entries";
      fail(k, l, os.str());
    }
    for (Eigen::Index i = 0; i < l.A.rows(); ++i) {
      for (Eigen::Index j = 0; j < l.A.cols(); ++j)
        if (!std::isfinite(l.A(i, j))) {
          std::ostringstream os;
          os << "A[" << i << "][" << j << "] is not finite (" << l.A(i, j) << ")";
          fail(k, l, os.str());
        }
      const double lo = l.lower[i], up = l.upper[i];
      if (std::isnan(lo) || std::isnan(up)) fail(k, l, "bound of row " + std::to_string(i) + " is NaN");
      if (lo == kInf) fail(k, l, "lower[" + std::to_string(i) + "] is +inf");
      if (up == -kInf) fail(k, l, "upper[" + std::to_string(i) + "] is -inf");
      if (lo > up) {
        std::ostringstream os;
        os << "lower[" << i << "] = " << lo << " > upper[" << i << "] = " << up;
        fail(k, l, os.str());
      }
    }
  }
}

void violation(const Level& level, const Eigen::Ref<const Eigen::VectorXd>& x,
               Eigen::Ref<Eigen::VectorXd> v) {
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
