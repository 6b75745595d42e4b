#pragma once
// Obstacles and the robot's collision geometry, and the distance between
// them (through Pinocchio's geometry module and coal).
//
// The robot's geometry is the collision model of its URDF (for the Panda the
// spheres and cylinders of panda_collision.urdf, see RobotModel::load). One
// geometry object is one <collision> element, attached to its link. Distances
// are between surfaces (m): positive apart, negative when penetrating.
//
// Obstacles are spheres, capsules (axis z of their frame) or boxes, at a
// pose, optionally moving: p(t) = p0 + v t + offset · shape((t − start) / duration),
// a constant velocity plus a move along an activation profile.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "hqp/robot/robot-model.hpp"
#include "hqp/transitions/activation.hpp"

namespace hqp {

enum class ObstacleShape { Sphere, Capsule, Box };

class Obstacle {
 public:
  /// Throws std::invalid_argument for a non-positive or non-finite size.
  static Obstacle sphere(std::string name, double radius);
  /// A capsule along z: a cylinder of `length` (m) with hemispherical ends.
  static Obstacle capsule(std::string name, double radius, double length);
  /// A box of full edge lengths `size` (m).
  static Obstacle box(std::string name, const Eigen::Vector3d& size);

  /// Pose at t = 0 (position in W, rotation R_WO). Throws for non-finite
  /// values or a rotation that is not orthonormal.
  void setPose(const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity());
  /// Constant linear velocity in W (m/s).
  void setVelocity(const Eigen::Vector3d& velocity);
  /// A move by `offset` (m, in W) over [start, start + duration] (s) along a profile.
  void setMove(const Eigen::Vector3d& offset, double start, double duration, Profile profile = Profile::Quintic);

  const std::string& name() const { return name_; }
  ObstacleShape shape() const { return shape_; }
  /// Radius (sphere, capsule), length (capsule), edge lengths (box).
  double radius() const { return radius_; }
  double length() const { return length_; }
  const Eigen::Vector3d& size() const { return size_; }
  /// Position, velocity and acceleration of the obstacle's frame at time t (s), in W.
  Eigen::Vector3d position(double t) const;
  Eigen::Vector3d velocity(double t) const;
  Eigen::Vector3d acceleration(double t) const;
  const Eigen::Matrix3d& rotation() const { return R_; }

  struct Geometry;  // coal's shape, hidden

 private:
  friend class CollisionModel;
  friend class DistanceQuery;
  Obstacle(std::string name, ObstacleShape shape);
  std::string name_;
  ObstacleShape shape_;
  double radius_ = 0.0, length_ = 0.0;
  Eigen::Vector3d size_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d p0_ = Eigen::Vector3d::Zero(), v_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d moveOffset_ = Eigen::Vector3d::Zero();
  double moveStart_ = 0.0, moveDuration_ = 1.0;
  Profile moveProfile_ = Profile::Quintic;
  std::shared_ptr<const Geometry> geometry_;
};

/// The closest points between one robot geometry and one obstacle.
struct Proximity {
  double distance = 0.0;          ///< m, surface to surface; < 0 when penetrating
  Eigen::Vector3d robotPoint;     ///< on the robot's geometry, in W
  Eigen::Vector3d obstaclePoint;  ///< on the obstacle, in W
  Eigen::Vector3d normal;         ///< unit, from the obstacle toward the robot (the direction d grows)
};

class CollisionModel;

/// One (robot geometry, obstacle) pair, set up once (coal's pair dispatch and
/// GJK workspace) so that compute() allocates nothing. Keeps the model and
/// the obstacle alive.
class DistanceQuery {
 public:
  DistanceQuery(DistanceQuery&&) noexcept;
  DistanceQuery& operator=(DistanceQuery&&) noexcept;
  ~DistanceQuery();
  /// Closest points at time t with the robot at the state of `d` (after
  /// RobotModel::update). Allocation-free.
  Proximity compute(const RobotData& d, double t) const;
  int geometry() const { return geometry_; }
  const Obstacle& obstacle() const { return *obstacle_; }

 private:
  friend class CollisionModel;
  struct Impl;
  DistanceQuery(std::shared_ptr<const CollisionModel> model, int geometry, std::shared_ptr<const Obstacle> obstacle);
  std::shared_ptr<const CollisionModel> model_;
  int geometry_;
  std::shared_ptr<const Obstacle> obstacle_;
  std::unique_ptr<Impl> impl_;
};

class CollisionModel : public std::enable_shared_from_this<CollisionModel> {
 public:
  /// The robot's collision geometry; `links` restricts it to the geometry of
  /// those links (empty: every link that has some). Throws
  /// std::invalid_argument for an unknown link or a link without geometry
  /// (naming the links that have some), or when the URDF has no geometry.
  explicit CollisionModel(const RobotModel& robot, const std::vector<std::string>& links = {});
  CollisionModel(CollisionModel&&) noexcept;
  ~CollisionModel();

  int size() const;                             ///< geometry objects kept
  const std::string& name(int geometry) const;  ///< e.g. panda_link3_0
  const std::string& link(int geometry) const;  ///< the link (frame) it is attached to
  int frame(int geometry) const;                ///< that frame's id in the RobotModel
  /// The geometry's shape: "sphere", "capsule", "cylinder", "box", "mesh" or "other".
  std::string kind(int geometry) const;
  /// Its radius (sphere, capsule, cylinder; NaN for other shapes), m.
  double radius(int geometry) const;
  /// Its pose in W at the state of `d` (after RobotModel::update).
  FramePose placement(const RobotData& d, int geometry) const;
  /// Links that have collision geometry, in URDF order.
  std::vector<std::string> links() const;

  /// Closest points between a geometry and an obstacle at time t, with the
  /// robot at the state of `d` (after RobotModel::update). Sets up coal's
  /// query each call (allocates): in a control loop use query().
  Proximity distance(const RobotData& d, int geometry, const Obstacle& obstacle, double t) const;
  /// A reusable, allocation-free query for one pair. The model must be held
  /// by a shared_ptr. Throws std::invalid_argument for a geometry out of range.
  DistanceQuery query(int geometry, std::shared_ptr<const Obstacle> obstacle) const;

 private:
  friend class DistanceQuery;
  Proximity run(const RobotData& d, int geometry, const Obstacle& obstacle, double t,
                const void* computeDistance) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hqp
