#include "hqp/formulations/contacts.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hqp {

namespace {
void need(bool ok, const ContactSettings& c, const std::string& what) {
  if (!ok) throw std::invalid_argument("contact '" + c.name + "': " + what);
}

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
    c.normal.normalize();
    frames_.push_back(robot.frameId(c.frame));
    first_.push_back(3 * points_);
    points_ += pointsOf(static_cast<int>(i));
    coneRows_ += pointsOf(static_cast<int>(i)) * (c.facets + 1);
  }
  gamma_.assign(settings_.size(), 1.0);
  for (int i = 0; i < count(); ++i) cap_.insert(cap_.end(), pointsOf(i), settings_[i].maxNormalForce);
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
  for (int p = 0; p < pointsOf(i); ++p) {
    const double fn = c.normal.dot(f.segment<3>(first_[i] + 3 * p));
    cap_[first_[i] / 3 + p] = std::clamp(fn, c.minNormalForce, c.maxNormalForce);
  }
}

void Contacts::uncap(int i) {
  for (int p = 0; p < pointsOf(i); ++p) cap_[first_[i] / 3 + p] = settings_[i].maxNormalForce;
}

void Contacts::jacobian(const RobotModel& robot, const RobotData& d, Eigen::Ref<Eigen::MatrixXd> Jc) {
  for (int i = 0; i < count(); ++i) {
    const ContactSettings& c = settings_[i];
    robot.frameJacobian(d, frames_[i], J6_);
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

void Contacts::fillCones(Level& level, int row, int col) const {
  const double pi = 3.14159265358979323846;
  for (int i = 0; i < count(); ++i) {
    const ContactSettings& c = settings_[i];
    Eigen::Vector3d t1, t2;
    tangents(c.normal, t1, t2);
    const double mu = c.friction * std::cos(pi / c.facets);  // the faces of the inscribed pyramid
    for (int p = 0; p < pointsOf(i); ++p) {
      const int v = col + first_[i] + 3 * p;
      level.A.block(row, v, 1, 3) = c.normal.transpose();
      level.lower[row] = gamma_[i] * c.minNormalForce;
      level.upper[row] = gamma_[i] * cap_[first_[i] / 3 + p];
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

void Contacts::coneRowNames(std::vector<std::string>& out) const {
  for (int i = 0; i < count(); ++i) {
    const ContactSettings& c = settings_[i];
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
