#include "hqp/formulations/contacts.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hqp {

namespace {
void need(bool ok, const ContactSettings& c, const std::string& what) {
  if (!ok) throw std::invalid_argument("contact '" + c.name + "': " + what);
}

// The rows of a wrench's cone: its normal force, 4 friction faces, 4 of the
// centre of pressure, 8 of the yaw moment.
constexpr int kWrenchConeRows = 17;

// A point's normal-force bounds, or a wrench's: four points'.
double pointsPerBound(const ContactSettings& c) { return c.wrench ? 4.0 : 1.0; }
double capOf(const ContactSettings& c) { return pointsPerBound(c) * c.maxNormalForce; }

// An orthonormal pair spanning the plane normal to n.
void tangents(const Eigen::Vector3d& n, Eigen::Vector3d& t1, Eigen::Vector3d& t2) {
  const Eigen::Vector3d seed = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  t1 = (seed - seed.dot(n) * n).normalized();
  t2 = n.cross(t1);
}
}  // namespace

Contacts::Contacts(const RobotModel& robot, const std::vector<ContactSettings>& contacts) : settings_(contacts) {
  for (std::size_t i = 0; i < settings_.size(); ++i) {
    ContactSettings& c = settings_[i];
    need(!c.name.empty(), c, "needs a name");
    for (std::size_t j = 0; j < i; ++j) need(settings_[j].name != c.name, c, "the name is used twice");
    need(robot.hasFrame(c.frame), c, "unknown frame '" + c.frame + "'");
    need(std::isfinite(c.friction) && c.friction > 0.0, c, "friction must be finite and > 0");
    need(c.facets >= 3, c, "the friction pyramid needs at least 3 facets");
    need(c.normal.allFinite() && c.normal.norm() > 1e-9, c, "the normal must be a finite non-zero vector");
    need(std::isfinite(c.minNormalForce) && c.minNormalForce >= 0.0, c, "minNormalForce must be finite and >= 0");
    need(!std::isnan(c.maxNormalForce) && c.maxNormalForce >= c.minNormalForce, c,
         "maxNormalForce must be >= minNormalForce");
    need(!c.surface ||
             (std::isfinite(c.halfLength) && std::isfinite(c.halfWidth) && c.halfLength > 0.0 && c.halfWidth > 0.0),
         c, "a surface needs halfLength and halfWidth finite and > 0");
    need(!c.wrench || c.surface, c, "a wrench needs a surface (halfLength, halfWidth)");
    need(!c.wrench || c.facets == 4, c, "a wrench's cone has 4 friction faces (facets = 4)");
    need(!c.wrench || (c.normal - Eigen::Vector3d::UnitZ()).norm() < 1e-12, c,
         "a wrench's normal is its frame's z axis: leave the normal as it is");
    c.normal.normalize();
    const int k = static_cast<int>(i);
    frames_.push_back(robot.frameId(c.frame));
    first_.push_back(variables_);
    capFirst_.push_back(static_cast<int>(cap_.size()));
    variables_ += variablesOf(k);
    coneRows_ += c.wrench ? kWrenchConeRows : pointsOf(k) * (c.facets + 1);
    cap_.insert(cap_.end(), pointsOf(k), capOf(c));
  }
  gamma_.assign(settings_.size(), 1.0);
  rotation_.assign(settings_.size(), Eigen::Matrix3d::Identity());
  J6_.setZero(6, robot.nv());
}

int Contacts::find(const std::string& name) const {
  for (int i = 0; i < count(); ++i)
    if (settings_[i].name == name) return i;
  return -1;
}

void Contacts::setActivation(int i, double gamma) {
  if (i < 0 || i >= count()) throw std::invalid_argument("setActivation: no contact " + std::to_string(i));
  if (!(gamma >= 0.0 && gamma <= 1.0))
    throw std::invalid_argument("contact '" + settings_[i].name + "': activation must be in [0, 1], got " +
                                std::to_string(gamma));
  gamma_[i] = gamma;
}

void Contacts::capAtForces(int i, const Eigen::Ref<const Eigen::VectorXd>& f) {
  const ContactSettings& c = settings_[i];
  const Eigen::Vector3d n = normal(i);
  const double k = pointsPerBound(c);
  for (int p = 0; p < pointsOf(i); ++p) {
    const double fn = n.dot(f.segment<3>(first_[i] + 3 * p));
    cap_[capFirst_[i] + p] = std::clamp(fn, k * c.minNormalForce, k * c.maxNormalForce);
  }
}

void Contacts::uncap(int i) {
  for (int p = 0; p < pointsOf(i); ++p) cap_[capFirst_[i] + p] = capOf(settings_[i]);
}

void Contacts::jacobian(const RobotModel& robot, const RobotData& d, Eigen::Ref<Eigen::MatrixXd> Jc) {
  for (int i = 0; i < count(); ++i) {
    const ContactSettings& c = settings_[i];
    robot.frameJacobian(d, frames_[i], J6_);
    if (c.wrench) {
      Jc.middleRows(first_[i], 6) = J6_;
      rotation_[i] = robot.framePose(d, frames_[i]).rotation;
      continue;
    }
    if (!c.surface) {
      Jc.middleRows(first_[i], 3) = J6_.topRows(3);
      continue;
    }
    // A corner at r (world axes, from the frame's origin) moves at v + ω × r:
    // its Jacobian is J_lin − [r]× J_ang.
    const Eigen::Matrix3d R = robot.framePose(d, frames_[i]).rotation;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d local((k & 1) ? -c.halfLength : c.halfLength, (k & 2) ? -c.halfWidth : c.halfWidth, 0.0);
      const Eigen::Vector3d r = R * local;
      auto J = Jc.middleRows(first_[i] + 3 * k, 3);
      J = J6_.topRows(3);
      J.row(0) += r.z() * J6_.row(4) - r.y() * J6_.row(5);
      J.row(1) += r.x() * J6_.row(5) - r.z() * J6_.row(3);
      J.row(2) += r.y() * J6_.row(3) - r.x() * J6_.row(4);
    }
  }
}

void Contacts::fillWrenchCone(int i, Level& level, int row, int col) const {
  // Rows on (f, τ) from rows on the frame's (f_l, τ_l) = (Rᵀ f, Rᵀ τ).
  const ContactSettings& c = settings_[i];
  const Eigen::Matrix3d& R = rotation_[i];
  const double mu = c.friction * std::cos(3.14159265358979323846 / 4.0);
  const double X = c.halfLength, Y = c.halfWidth;
  const int v = col + first_[i];
  auto put = [&](const Eigen::Vector3d& fl, const Eigen::Vector3d& tl, double lo, double up) {
    level.A.block(row, v, 1, 3) = (R * fl).transpose();
    level.A.block(row, v + 3, 1, 3) = (R * tl).transpose();
    level.lower[row] = lo;
    level.upper[row] = up;
    ++row;
  };
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero(), ez = Eigen::Vector3d::UnitZ();
  put(ez, zero, gamma_[i] * pointsPerBound(c) * c.minNormalForce, gamma_[i] * cap_[capFirst_[i]]);
  for (const double s : {1.0, -1.0}) {  // friction: ±f_x, ±f_y <= μ' f_z
    put(Eigen::Vector3d(s, 0.0, -mu), zero, -kInf, 0.0);
    put(Eigen::Vector3d(0.0, s, -mu), zero, -kInf, 0.0);
  }
  for (const double s : {1.0, -1.0}) {  // centre of pressure: ±τ_x <= Y f_z, ±τ_y <= X f_z
    put(Eigen::Vector3d(0.0, 0.0, -Y), Eigen::Vector3d(s, 0.0, 0.0), -kInf, 0.0);
    put(Eigen::Vector3d(0.0, 0.0, -X), Eigen::Vector3d(0.0, s, 0.0), -kInf, 0.0);
  }
  // Yaw: −τ_z − μ'(X + Y) f_z + s1 (Y f_x − μ' τ_x) + s2 (X f_y − μ' τ_y) <= 0
  // and τ_z − μ'(X + Y) f_z + s1 (Y f_x + μ' τ_x) + s2 (X f_y + μ' τ_y) <= 0.
  for (const double side : {-1.0, 1.0})
    for (const double s1 : {1.0, -1.0})
      for (const double s2 : {1.0, -1.0})
        put(Eigen::Vector3d(s1 * Y, s2 * X, -mu * (X + Y)), Eigen::Vector3d(side * s1 * mu, side * s2 * mu, side),
            -kInf, 0.0);
}

void Contacts::fillCones(Level& level, int row, int col) const {
  const double pi = 3.14159265358979323846;
  for (int i = 0; i < count(); ++i) {
    const ContactSettings& c = settings_[i];
    if (c.wrench) {
      fillWrenchCone(i, level, row, col);
      row += kWrenchConeRows;
      continue;
    }
    Eigen::Vector3d t1, t2;
    tangents(c.normal, t1, t2);
    const double mu = c.friction * std::cos(pi / c.facets);  // the faces of the inscribed pyramid
    for (int p = 0; p < pointsOf(i); ++p) {
      const int v = col + first_[i] + 3 * p;
      level.A.block(row, v, 1, 3) = c.normal.transpose();
      level.lower[row] = gamma_[i] * c.minNormalForce;
      level.upper[row] = gamma_[i] * cap_[capFirst_[i] + p];
      ++row;
      for (int f = 0; f < c.facets; ++f) {
        const double a = 2.0 * pi * f / c.facets;
        const Eigen::Vector3d dir = std::cos(a) * t1 + std::sin(a) * t2;
        level.A.block(row, v, 1, 3) = (dir - mu * c.normal).transpose();
        level.lower[row] = -kInf;
        level.upper[row] = 0.0;
        ++row;
      }
    }
  }
}

bool Contacts::hasWrench() const {
  return std::any_of(settings_.begin(), settings_.end(), [](const ContactSettings& c) { return c.wrench; });
}

void Contacts::fillRegularization(Level& level, int col) const {
  for (int i = 0; i < count(); ++i) {
    const ContactSettings& c = settings_[i];
    const int v = first_[i], m = variablesOf(i);
    level.A.block(v, col + v, m, m).setIdentity();
    if (!c.wrench) continue;
    const double X = c.halfLength, Y = c.halfWidth;
    const Eigen::Vector3d w(0.5 / Y, 0.5 / X, 0.5 / std::sqrt(X * X + Y * Y));
    level.A.block(v, col + v, 3, 3) *= 0.5;
    level.A.block(v + 3, col + v + 3, 3, 3) = w.asDiagonal() * rotation_[i].transpose();
  }
}

void Contacts::coneRowNames(std::vector<std::string>& out) const {
  for (int i = 0; i < count(); ++i) {
    const ContactSettings& c = settings_[i];
    if (c.wrench) {
      const std::string w = "contact." + c.name;
      out.push_back(w + ".normal_force");
      for (int k = 0; k < 4; ++k) out.push_back(w + ".friction[" + std::to_string(k) + "]");
      for (int k = 0; k < 4; ++k) out.push_back(w + ".cop[" + std::to_string(k) + "]");
      for (int k = 0; k < 8; ++k) out.push_back(w + ".yaw[" + std::to_string(k) + "]");
      continue;
    }
    for (int p = 0; p < pointsOf(i); ++p) {
      const std::string point = "contact." + c.name + (c.surface ? ".corner" + std::to_string(p) : std::string());
      out.push_back(point + ".normal_force");
      for (int f = 0; f < c.facets; ++f) out.push_back(point + ".friction[" + std::to_string(f) + "]");
    }
  }
}

Eigen::Vector3d Contacts::force(int i, const Eigen::Ref<const Eigen::VectorXd>& f) const {
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  for (int p = 0; p < pointsOf(i); ++p) total += f.segment<3>(first_[i] + 3 * p);
  return total;
}

}  // namespace hqp
