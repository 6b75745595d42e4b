#include "hqp/problem/conflicts.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hqp {

HardConflict hardConflict(const Hierarchy& h, const Eigen::Ref<const Eigen::VectorXd>& x) {
  if (x.size() != h.n)
    throw std::invalid_argument("hardConflict: x has " + std::to_string(x.size()) +
                                " entries, the problem n = " + std::to_string(h.n));
  HardConflict c;
  if (!h.hasHardLevel()) return c;
  const Level& L = h.levels.front();
  const double xMax = x.size() ? x.cwiseAbs().maxCoeff() : 0.0;
  Eigen::VectorXd combination = Eigen::VectorXd::Zero(h.n);
  double weight = 0.0;
  for (int i = 0; i < L.rows(); ++i) {
    const double a = L.A.row(i).dot(x), lo = L.lower[i], up = L.upper[i];
    const double y = a > up ? a - up : a < lo ? a - lo : 0.0;
    const double bound = y > 0 ? up : lo;
    if (!(std::abs(y) > 1e-9 * (1.0 + L.A.row(i).norm() * xMax + std::abs(bound)))) continue;
    c.rows.push_back({i, rowName(L, i), a, lo, up, y});
    combination += y * L.A.row(i).transpose();
    weight += std::abs(y) * L.A.row(i).norm();
    c.gap += y * bound;
  }
  std::sort(c.rows.begin(), c.rows.end(),
            [](const ConflictRow& p, const ConflictRow& q) { return std::abs(p.violation) > std::abs(q.violation); });
  c.stationarity = weight > 0.0 ? combination.norm() / weight : 0.0;
  c.certified = !c.rows.empty() && c.stationarity <= 1e-6 && c.gap < 0.0;
  return c;
}

}  // namespace hqp
