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
// pose, optionally moving at a constant velocity: p(t) = p0 + v t.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "hqp/robot/robot-model.hpp"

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

  const std::string& name() const { return name_; }
  ObstacleShape shape() const { return shape_; }
  /// Radius (sphere, capsule), length (capsule), edge lengths (box).
  double radius() const { return radius_; }
  double length() const { return length_; }
  const Eigen::Vector3d& size() const { return size_; }
  Eigen::Vector3d position(double t) const { return p0_ + v_ * t; }
  const Eigen::Matrix3d& rotation() const { return R_; }
  const Eigen::Vector3d& velocity() const { return v_; }

  struct Geometry;  // coal's shape, hidden

 private:
  friend class CollisionModel;
  Obstacle(std::string name, ObstacleShape shape);
  std::string name_;
  ObstacleShape shape_;
  double radius_ = 0.0, length_ = 0.0;
  Eigen::Vector3d size_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d p0_ = Eigen::Vector3d::Zero(), v_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_ = Eigen::Matrix3d::Identity();
  std::shared_ptr<const Geometry> geometry_;
};

/// The closest points between one robot geometry and one obstacle.
struct Proximity {
  double distance = 0.0;             ///< m, surface to surface; < 0 when penetrating
  Eigen::Vector3d robotPoint;        ///< on the robot's geometry, in W
  Eigen::Vector3d obstaclePoint;     ///< on the obstacle, in W
  Eigen::Vector3d normal;            ///< unit, from the obstacle toward the robot (the direction d grows)
};

class CollisionModel {
 public:
  /// The robot's collision geometry; `links` restricts it to the geometry of
  /// those links (empty: every link that has some). Throws
  /// std::invalid_argument for an unknown link or a link without geometry
  /// (naming the links that have some), or when the URDF has no geometry.
  explicit CollisionModel(const RobotModel& robot, const std::vector<std::string>& links = {});
  CollisionModel(CollisionModel&&) noexcept;
  ~CollisionModel();

  int size() const;                              ///< geometry objects kept
  const std::string& name(int geometry) const;   ///< e.g. panda_link3_0
  const std::string& link(int geometry) const;   ///< the link (frame) it is attached to
  int frame(int geometry) const;                 ///< that frame's id in the RobotModel
  /// The geometry's shape: "sphere", "capsule", "cylinder", "box", "mesh" or "other".
  std::string kind(int geometry) const;
  /// Its radius (sphere, capsule, cylinder; NaN for other shapes), m.
  double radius(int geometry) const;
  /// Its pose in W at the state of `d` (after RobotModel::update).
  FramePose placement(const RobotData& d, int geometry) const;
  /// Links that have collision geometry, in URDF order.
  std::vector<std::string> links() const;

  /// Closest points between a geometry and an obstacle at time t, with the
  /// robot at the state of `d` (after RobotModel::update). Allocation-free.
  Proximity distance(const RobotData& d, int geometry, const Obstacle& obstacle, double t) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hqp
