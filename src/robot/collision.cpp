// The robot's collision geometry (Pinocchio's geometry model from the URDF)
// and distances to obstacles (coal). The second translation unit with
// Pinocchio, kept apart from robot-model.cpp so neither grows too slow.
#include "hqp/robot/collision.hpp"

#include <coal/BVH/BVH_model.h>
#include <coal/collision_data.h>
#include <coal/distance.h>
#include <coal/shape/geometric_shapes.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <pinocchio/geometry.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <stdexcept>

#include "pinocchio-impl.hpp"

namespace hqp {

struct Obstacle::Geometry {
  std::shared_ptr<coal::ShapeBase> shape;
};

Obstacle::Obstacle(std::string name, ObstacleShape shape) : name_(std::move(name)), shape_(shape) {}

namespace {
double positive(double v, const std::string& what, const std::string& name) {
  if (!std::isfinite(v) || !(v > 0))
    throw std::invalid_argument("obstacle '" + name + "': " + what + " must be finite and > 0, got " +
                                std::to_string(v));
  return v;
}
}  // namespace

Obstacle Obstacle::sphere(std::string name, double radius) {
  Obstacle o(std::move(name), ObstacleShape::Sphere);
  o.radius_ = positive(radius, "radius", o.name_);
  o.geometry_ = std::make_shared<Geometry>(Geometry{std::make_shared<coal::Sphere>(radius)});
  return o;
}

Obstacle Obstacle::capsule(std::string name, double radius, double length) {
  Obstacle o(std::move(name), ObstacleShape::Capsule);
  o.radius_ = positive(radius, "radius", o.name_);
  o.length_ = positive(length, "length", o.name_);
  o.geometry_ = std::make_shared<Geometry>(Geometry{std::make_shared<coal::Capsule>(radius, length)});
  return o;
}

Obstacle Obstacle::box(std::string name, const Eigen::Vector3d& size) {
  Obstacle o(std::move(name), ObstacleShape::Box);
  for (int i = 0; i < 3; ++i) positive(size[i], "size[" + std::to_string(i) + "]", o.name_);
  o.size_ = size;
  o.geometry_ = std::make_shared<Geometry>(Geometry{std::make_shared<coal::Box>(size[0], size[1], size[2])});
  return o;
}

void Obstacle::setPose(const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation) {
  if (!position.allFinite() || !rotation.allFinite())
    throw std::invalid_argument("obstacle '" + name_ + "': pose is not finite");
  if (!(rotation.transpose() * rotation).isIdentity(1e-6) || rotation.determinant() < 0)
    throw std::invalid_argument("obstacle '" + name_ + "': rotation is not a rotation matrix");
  p0_ = position;
  R_ = rotation;
}

void Obstacle::setVelocity(const Eigen::Vector3d& velocity) {
  if (!velocity.allFinite()) throw std::invalid_argument("obstacle '" + name_ + "': velocity is not finite");
  v_ = velocity;
}

void Obstacle::setMove(const Eigen::Vector3d& offset, double start, double duration, Profile profile) {
  if (!offset.allFinite() || !std::isfinite(start))
    throw std::invalid_argument("obstacle '" + name_ + "': move offset or start is not finite");
  positive(duration, "move duration", name_);
  moveOffset_ = offset;
  moveStart_ = start;
  moveDuration_ = duration;
  moveProfile_ = profile;
}

Eigen::Vector3d Obstacle::position(double t) const {
  return p0_ + v_ * t + moveOffset_ * hqp::shape(moveProfile_, (t - moveStart_) / moveDuration_);
}

Eigen::Vector3d Obstacle::velocity(double t) const {
  const double s = (t - moveStart_) / moveDuration_;
  const bool moving = s > 0.0 && s < 1.0;
  return v_ + (moving ? Eigen::Vector3d(moveOffset_ * shapeSlope(moveProfile_, s) / moveDuration_)
                      : Eigen::Vector3d::Zero());
}

Eigen::Vector3d Obstacle::acceleration(double t) const {
  const double s = (t - moveStart_) / moveDuration_;
  if (!(s > 0.0 && s < 1.0)) return Eigen::Vector3d::Zero();
  return moveOffset_ * shapeCurvature(moveProfile_, s) / (moveDuration_ * moveDuration_);
}

// ---------------------------------------------------------------- robot geometry
struct CollisionModel::Impl {
  pin::GeometryModel geom;
  std::vector<int> frames;  // per kept geometry: its frame in the model
  std::vector<std::string> linkNames, allLinks;
  const RobotModel::Impl* robot = nullptr;
  std::shared_ptr<const RobotModel::Impl> keep;
};

CollisionModel::CollisionModel(const RobotModel& robot, const std::vector<std::string>& links)
    : impl_(std::make_unique<Impl>()) {
  const pin::Model& model = robot.impl_->model;
  impl_->keep = robot.impl_;
  impl_->robot = robot.impl_.get();
  const std::string& urdf = robot.impl_->collisionUrdf;
  const std::filesystem::path erd = RobotModel::exampleRobotDataDir();
  const std::vector<std::string> packages = {erd.parent_path().parent_path().string(),
                                             std::filesystem::path(urdf).parent_path().string()};
  pin::GeometryModel all;
  try {
    pin::urdf::buildGeom(model, urdf, pin::COLLISION, all, packages);
  } catch (const std::exception& e) {
    throw std::invalid_argument("cannot read the collision geometry of '" + robot.name() + "' from '" + urdf +
                                "': " + e.what());
  }
  for (const auto& g : all.geometryObjects) {
    const std::string& link = model.frames[g.parentFrame].name;
    if (std::find(impl_->allLinks.begin(), impl_->allLinks.end(), link) == impl_->allLinks.end())
      impl_->allLinks.push_back(link);
  }
  if (all.ngeoms == 0)
    throw std::invalid_argument("robot '" + robot.name() + "' has no collision geometry in '" + urdf + "'");
  auto list = [&] {
    std::string s;
    for (const auto& l : impl_->allLinks) s += (s.empty() ? "" : ", ") + l;
    return s;
  };
  for (const auto& l : links)
    if (std::find(impl_->allLinks.begin(), impl_->allLinks.end(), l) == impl_->allLinks.end())
      throw std::invalid_argument("link '" + l + "' of robot '" + robot.name() +
                                  "' has no collision geometry (links with some: " + list() + ")");
  for (pin::GeometryObject g : all.geometryObjects) {
    const std::string& link = model.frames[g.parentFrame].name;
    if (!links.empty() && std::find(links.begin(), links.end(), link) == links.end()) continue;
    // A mesh is watched through its convex hull (it contains the mesh, so
    // distances are never larger): GJK on it is allocation-free and fast,
    // a BVH traversal is neither.
    if (auto* mesh = dynamic_cast<coal::BVHModelBase*>(g.geometry.get())) {
      try {
        mesh->buildConvexHull(false);
      } catch (const std::exception& e) {
        throw std::invalid_argument("the collision mesh of link '" + link + "' of robot '" + robot.name() +
                                    "' has no convex hull: " + e.what());
      }
      if (!mesh->convex)
        throw std::invalid_argument("the collision mesh of link '" + link + "' of robot '" + robot.name() +
                                    "' has no convex hull");
      g.geometry = mesh->convex;
    }
    impl_->geom.addGeometryObject(g);
    impl_->frames.push_back(static_cast<int>(g.parentFrame));
    impl_->linkNames.push_back(link);
  }
}

CollisionModel::CollisionModel(CollisionModel&&) noexcept = default;
CollisionModel::~CollisionModel() = default;

int CollisionModel::size() const { return static_cast<int>(impl_->geom.ngeoms); }
const std::string& CollisionModel::name(int g) const { return impl_->geom.geometryObjects.at(g).name; }
const std::string& CollisionModel::link(int g) const { return impl_->linkNames.at(g); }
int CollisionModel::frame(int g) const { return impl_->frames.at(g); }
std::vector<std::string> CollisionModel::links() const { return impl_->allLinks; }

std::string CollisionModel::kind(int g) const {
  const auto* geom = impl_->geom.geometryObjects.at(g).geometry.get();
  switch (geom->getNodeType()) {
    case coal::GEOM_SPHERE: return "sphere";
    case coal::GEOM_CAPSULE: return "capsule";
    case coal::GEOM_CYLINDER: return "cylinder";
    case coal::GEOM_BOX: return "box";
    default: return geom->getObjectType() == coal::OT_BVH ? "mesh" : "other";
  }
}

double CollisionModel::radius(int g) const {
  const auto* geom = impl_->geom.geometryObjects.at(g).geometry.get();
  if (const auto* s = dynamic_cast<const coal::Sphere*>(geom)) return s->radius;
  if (const auto* c = dynamic_cast<const coal::Capsule*>(geom)) return c->radius;
  if (const auto* c = dynamic_cast<const coal::Cylinder*>(geom)) return c->radius;
  return std::numeric_limits<double>::quiet_NaN();
}

FramePose CollisionModel::placement(const RobotData& d, int g) const {
  const pin::GeometryObject& obj = impl_->geom.geometryObjects.at(g);
  const pin::SE3 oMg = d.impl_->data.oMi[obj.parentJoint] * obj.placement;
  return {oMg.translation(), oMg.rotation()};
}

Proximity CollisionModel::distance(const RobotData& d, int g, const Obstacle& o, double t) const {
  if (g < 0 || g >= size()) throw std::invalid_argument("geometry " + std::to_string(g) + " out of range");
  const coal::ComputeDistance query(impl_->geom.geometryObjects[static_cast<std::size_t>(g)].geometry.get(),
                                    o.geometry_->shape.get());
  return run(d, g, o, t, &query);
}

struct DistanceQuery::Impl {
  coal::ComputeDistance query;
};

DistanceQuery::DistanceQuery(std::shared_ptr<const CollisionModel> model, int geometry,
                             std::shared_ptr<const Obstacle> obstacle)
    : model_(std::move(model)), geometry_(geometry), obstacle_(std::move(obstacle)) {
  if (!obstacle_) throw std::invalid_argument("DistanceQuery: null obstacle");
  if (geometry < 0 || geometry >= model_->size())
    throw std::invalid_argument("geometry " + std::to_string(geometry) + " out of range [0, " +
                                std::to_string(model_->size()) + ")");
  impl_ = std::make_unique<Impl>(
      Impl{coal::ComputeDistance(model_->impl_->geom.geometryObjects[static_cast<std::size_t>(geometry)].geometry.get(),
                                 obstacle_->geometry_->shape.get())});
}

DistanceQuery::DistanceQuery(DistanceQuery&&) noexcept = default;
DistanceQuery& DistanceQuery::operator=(DistanceQuery&&) noexcept = default;
DistanceQuery::~DistanceQuery() = default;

Proximity DistanceQuery::compute(const RobotData& d, double t) const {
  return model_->run(d, geometry_, *obstacle_, t, &impl_->query);
}

DistanceQuery CollisionModel::query(int geometry, std::shared_ptr<const Obstacle> obstacle) const {
  std::shared_ptr<const CollisionModel> self;
  try {
    self = shared_from_this();
  } catch (const std::bad_weak_ptr&) {
    throw std::invalid_argument("CollisionModel::query: the model must be held by a std::shared_ptr");
  }
  return DistanceQuery(std::move(self), geometry, std::move(obstacle));
}

Proximity CollisionModel::run(const RobotData& d, int g, const Obstacle& o, double t,
                              const void* computeDistance) const {
  const pin::GeometryObject& obj = impl_->geom.geometryObjects[static_cast<std::size_t>(g)];
  const pin::SE3 oMg = d.impl_->data.oMi[obj.parentJoint] * obj.placement;
  const coal::Transform3s tfRobot(oMg.rotation(), oMg.translation());
  const coal::Transform3s tfObstacle(o.rotation(), o.position(t));
  coal::DistanceRequest request;
  coal::DistanceResult result;
  (*static_cast<const coal::ComputeDistance*>(computeDistance))(tfRobot, tfObstacle, request, result);
  Proximity p;
  p.distance = result.min_distance;
  p.robotPoint = result.nearest_points[0];
  p.obstaclePoint = result.nearest_points[1];
  p.normal = -result.normal;  // coal's points from the robot (o1) to the obstacle (o2)
  return p;
}

}  // namespace hqp
