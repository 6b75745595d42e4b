#pragma once
// MuJoCo as the plant: MuJoCo's model of the controller's URDF (its URDF
// import; collision meshes and primitives from the URDF's <collision>
// elements, package:// paths resolved), joints the controller's model locked
// fixed at the same value, a free joint on the root body of a floating-base
// robot, a motor per actuated joint (gear 1, control range ± the URDF effort
// limit when torques saturate), an optional floor. One control step is
// `substeps` MuJoCo steps with the command held, the obstacles moved to
// where they are at the start of each. The state is handed over in
// Pinocchio's conventions: q with the base quaternion (x, y, z, w) and a
// continuous joint as (cos θ, sin θ), v with the base's linear velocity in
// its own frame (MuJoCo's free joint: world frame), joints matched by name.
// Allocation-free per step after construction (mj_step on a compiled model).

#include <memory>
#include <string>
#include <vector>

#include "hqp/robot/collision.hpp"
#include "hqp/sim/plant.hpp"

struct mjModel_;
struct mjData_;

namespace hqp {

/// A sole: the rectangle a surface contact stands on, centred on a link's
/// frame in its x-y plane (half lengths along x and y, m).
struct MujocoSole {
  std::string link;
  double halfLength = 0.0, halfWidth = 0.0;
};

struct MujocoSettings {
  int substeps = 1;                         ///< MuJoCo steps per control step (timestep dt / substeps)
  std::string integrator = "implicitfast";  ///< euler, rk4, implicit or implicitfast
  bool floor = true;                        ///< a plane at z = 0
  double floorFriction = 1.0;               ///< sliding friction of the floor's contacts
  bool selfCollision = false;               ///< contacts between the robot's own bodies
  std::string cone = "pyramidal";           ///< MuJoCo's friction cone: pyramidal or elliptic
  /// s: the time constant of every contact (solref[0] of every geom, damping ratio 1): how soft
  /// they are; MuJoCo wants at least two of its timesteps.
  double contactTimeConstant = 0.02;
  /// Obstacles as MuJoCo geoms the robot collides with, each on a mocap
  /// body that follows its motion (Obstacle::position(t), its rotation).
  std::vector<std::shared_ptr<const Obstacle>> obstacles;
  /// Soles as thin boxes (their bottom face in the frame's x-y plane) that
  /// alone meet the floor for their foot: the other geoms of the foot's
  /// rigid body (its weld group) do not touch the floor. Box on plane gives
  /// MuJoCo the rectangle's four corners, where a mesh gives a few vertices
  /// that change from step to step.
  std::vector<MujocoSole> soles;
};

/// What is wrong with `s` at a control period dt (s): the setting's scenario
/// key (substeps, integrator, floor_friction, cone, contact_time_constant)
/// and why; an empty key when nothing is.
struct MujocoSettingsDefect {
  std::string key, what;
};
MujocoSettingsDefect mujocoSettingsDefect(const MujocoSettings& s, double dt);

class MujocoPlant : public Plant {
 public:
  /// Throws std::invalid_argument for wrong sizes, a non-finite state, bad
  /// settings, a URDF MuJoCo cannot load (its message), or a joint of the
  /// controller's model that MuJoCo's has not.
  MujocoPlant(RobotModel robot, const Eigen::VectorXd& q0, const Eigen::VectorXd& v0, PlantSettings settings = {},
              MujocoSettings mujoco = {});
  ~MujocoPlant() override;
  bool step(const Eigen::Ref<const Eigen::VectorXd>& tau) override;
  /// Throws std::invalid_argument: MuJoCo's contacts are its floor's, no frame is held.
  void hold(const std::string& frame, bool sixD) override;
  void release(const std::string& frame) override;
  bool held(const std::string&) const override { return false; }
  Eigen::VectorXd heldForce(const std::string& frame) const override;

  const MujocoSettings& mujocoSettings() const { return m_; }
  /// The compiled model and its data, for inspection (read them; changing
  /// them under the plant is the caller's risk).
  const mjModel_* model() const;
  const mjData_* data() const;
  /// The sizes of MuJoCo's qpos and qvel.
  int mujocoNq() const;
  int mujocoNv() const;
  /// Pinocchio's q, v (nq, nv) into MuJoCo's qpos, qvel and back.
  void toMujoco(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v, double* qpos,
                double* qvel) const;
  void fromMujoco(const double* qpos, const double* qvel, Eigen::Ref<Eigen::VectorXd> q,
                  Eigen::Ref<Eigen::VectorXd> v) const;
  /// The model as MJCF (mj_saveXMLString; mesh paths absolute): what a
  /// viewer or renderer loads to show this plant's state (qpos, mocap).
  const std::string& modelXml() const;
  /// MuJoCo's body of a link of the URDF, or −1 (links merged into their parent have none).
  int bodyId(const std::string& link) const;
  /// MuJoCo's version string (mj_versionString()).
  static std::string version();
  /// The floor's force on the rigid body a link of the URDF is part of
  /// (MuJoCo's weld group: the link and what is fixed to it), in the last
  /// step, world axes (N): the sum over its contacts with the floor.
  /// Throws std::invalid_argument for a link MuJoCo's model has no body of.
  Eigen::Vector3d floorForce(const std::string& link) const;
  /// The same by body id (bodyId(link)), allocation-free.
  Eigen::Vector3d floorForce(int body) const;
  /// The deepest penetration (m, >= 0) of a contact between the robot and
  /// an obstacle in the last step (after its last substep), or −1 without any.
  double obstacleContact() const;
  /// Collision meshes of the URDF MuJoCo cannot read (not STL, OBJ or MSH),
  /// left out of its model: those links collide with nothing.
  const std::vector<std::string>& droppedMeshes() const;

 private:
  void placeObstacles(double t);
  struct Impl;
  std::unique_ptr<Impl> impl_;
  MujocoSettings m_;
};

}  // namespace hqp
