#pragma once
// A robot model loaded from URDF through Pinocchio, and its workspace.
//
// Frames and units: positions in metres, angles in radians, the world frame
// W is the URDF root. Frame Jacobians and velocities are LOCAL_WORLD_ALIGNED:
// taken at the frame's origin, expressed in W's axes, linear rows (0-2) first,
// angular rows (3-5) after. The drift J̇q̇ is the classical acceleration of
// the frame at zero joint acceleration, in the same convention.
//
// Pinocchio is hidden behind this header (one translation unit includes it).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

namespace hqp {

using Vector6d = Eigen::Matrix<double, 6, 1>;

struct FramePose {
  Eigen::Vector3d translation;  ///< origin in W (m)
  Eigen::Matrix3d rotation;     ///< R_WF
};

class RobotModel;

/// A joint that moves: its name and where its coordinates sit in q and v.
struct JointInfo {
  std::string name;
  int idxQ = 0, nq = 1, idxV = 0, nv = 1;
  /// A revolute joint without limits (URDF "continuous"): q holds (cos θ, sin θ).
  bool continuous() const { return nq == 2 && nv == 1; }
};

/// Mutable workspace of a RobotModel (Pinocchio data, M, h). Create with
/// RobotModel::createData(); every call on it after that is allocation-free.
class RobotData {
 public:
  RobotData(RobotData&&) noexcept;
  RobotData& operator=(RobotData&&) noexcept;
  ~RobotData();

  Eigen::MatrixXd M;  ///< (nv x nv) joint-space inertia, both triangles filled
  Eigen::VectorXd h;  ///< (nv) nonlinear effects: Coriolis, centrifugal, gravity (N m)
  Eigen::VectorXd q;  ///< (nq) configuration of the last update()
  Eigen::VectorXd v;  ///< (nv) velocity of the last update()

 private:
  friend class RobotModel;
  friend class CollisionModel;
  struct Impl;
  explicit RobotData(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// How a URDF becomes a model (RobotModel::fromUrdf).
struct UrdfOptions {
  /// Joints removed (held at 0, or at their lower limit when 0 is outside it).
  std::vector<std::string> lockedJoints;
  std::string name;           ///< empty: the URDF's robot name
  std::string collisionUrdf;  ///< where the collision geometry is; empty: the URDF itself
  /// A free-flyer root joint "root_joint" (nq 7: position, quaternion x y z
  /// w; nv 6: the base's linear and angular velocity in its own frame, as
  /// Pinocchio's JointModelFreeFlyer) first in q and v.
  bool floatingBase = false;
  std::string srdf;  ///< named configurations from its group_state entries; empty: none
  /// The configuration defaultConfiguration() returns (a name of the SRDF);
  /// empty: neutral, with a floating base raised so its lowest frame is at z = 0.
  std::string defaultConfiguration;
};

class RobotModel {
 public:
  /// A URDF file as the options say. Throws std::invalid_argument (missing
  /// file, parse failure, unknown joint to lock, an SRDF that cannot be read
  /// or lacks the default configuration).
  static RobotModel fromUrdf(const std::string& path, const UrdfOptions& options);
  /// A URDF file; fixed base. `lockedJoints` are removed (held at 0, or at
  /// their lower limit when 0 is outside it). Throws std::invalid_argument
  /// (missing file, parse failure, unknown joint to lock).
  static RobotModel fromUrdf(const std::string& path, const std::vector<std::string>& lockedJoints = {},
                             const std::string& name = "");
  /// The same, with the collision geometry (CollisionModel) read from
  /// another URDF of the same robot (e.g. one with primitive shapes).
  static RobotModel fromUrdf(const std::string& path, const std::vector<std::string>& lockedJoints,
                             const std::string& name, const std::string& collisionUrdf);
  /// A robot by example-robot-data name, or else a path to a URDF file (fixed
  /// base). Arms, fixed base: "panda" (the 7-DoF arm, fingers locked,
  /// collision geometry from panda_collision.urdf's spheres and cylinders),
  /// "ur5", "kinova". Floating base, with the SRDF's standing configuration
  /// as default where there is one: "talos" (talos_reduced.urdf,
  /// half_sitting), "talos_full" (talos_full_v2.urdf, half_sitting), "g1"
  /// (Unitree G1, 29 DoF, neutral), "go2" (Unitree Go2, standing), "solo12"
  /// (straight_standing), "anymal" (ANYmal B, standing).
  static RobotModel load(const std::string& nameOrPath);
  /// Names load() knows.
  static std::vector<std::string> knownRobots();
  /// Where example-robot-data's robots are (HQP_ROBOT_DATA_DIR overrides).
  static std::string exampleRobotDataDir();

  const std::string& name() const;
  const std::string& urdfPath() const;
  const std::string& collisionUrdfPath() const;
  int nq() const;
  int nv() const;
  /// A free-flyer root joint comes first in q (7) and v (6).
  bool floatingBase() const;
  /// Joints driven by torques: nv() − 6 with a floating base, else nv(); their
  /// velocities are the last actuatedDofs() entries of v.
  int actuatedDofs() const;
  /// Total mass (kg).
  double mass() const;
  /// The named configurations: the SRDF's group states and "neutral".
  std::vector<std::string> configurationNames() const;
  /// (nq) a named configuration; throws std::invalid_argument naming the
  /// known ones.
  Eigen::VectorXd configuration(const std::string& name) const;
  /// (nq) where a run starts unless told: UrdfOptions::defaultConfiguration.
  Eigen::VectorXd defaultConfiguration() const;
  const Eigen::VectorXd& positionLower() const;  ///< (nq) rad or m
  const Eigen::VectorXd& positionUpper() const;  ///< (nq)
  const Eigen::VectorXd& velocityLimit() const;  ///< (nv) rad/s or m/s
  const Eigen::VectorXd& effortLimit() const;    ///< (nv) N m or N
  Eigen::VectorXd neutral() const;               ///< (nq)
  /// The joint coordinates of q (nv): for a 1-dof joint its angle (rad) or
  /// position (m), a continuous one's in (−π, π]; q ⊖ neutral() in general.
  void anglesOf(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> out) const;
  /// The inverse: neutral() ⊕ angles (nq), e.g. (cos θ, sin θ) for a continuous joint.
  void fromAngles(const Eigen::Ref<const Eigen::VectorXd>& angles, Eigen::Ref<Eigen::VectorXd> q) const;

  bool hasFrame(const std::string& frame) const;
  /// Throws std::invalid_argument naming the frame and listing some that exist.
  int frameId(const std::string& frame) const;
  const std::string& frameName(int id) const;
  /// Frames of the model (ids 0 .. frameCount() − 1; 0 is the world).
  int frameCount() const;
  /// Names of the joints that move (one entry per joint with nv > 0).
  std::vector<std::string> jointNames() const;
  /// The joints that move, in the order of v.
  std::vector<JointInfo> joints() const;
  /// Index in q / v of a 1-dof joint (in q, of cos θ for a continuous one).
  /// Throws std::invalid_argument for an unknown joint or one with more than
  /// one degree of freedom.
  int jointIndexQ(const std::string& joint) const;
  int jointIndexV(const std::string& joint) const;

  RobotData createData() const;

  /// Kinematics, Jacobians, drift accelerations, M and h at (q, v).
  void update(RobotData& d, const Eigen::Ref<const Eigen::VectorXd>& q,
              const Eigen::Ref<const Eigen::VectorXd>& v) const;
  /// (6 x nv) LOCAL_WORLD_ALIGNED Jacobian of a frame, after update().
  void frameJacobian(const RobotData& d, int frame, Eigen::Ref<Eigen::MatrixXd> J) const;
  /// J̇q̇ (6), after update().
  Vector6d frameDrift(const RobotData& d, int frame) const;
  /// Frame velocity (6: linear, angular), LOCAL_WORLD_ALIGNED, after update().
  Vector6d frameVelocity(const RobotData& d, int frame) const;
  FramePose framePose(const RobotData& d, int frame) const;
  /// The centre of mass after update(): its position (world, m), velocity,
  /// Jacobian (3 x nv, world axes) and drift J̇ q̇ (its acceleration at
  /// q̈ = 0). Computed on call from update()'s kinematics; allocation-free.
  struct CenterOfMass {
    Eigen::Vector3d position, velocity, drift;
  };
  CenterOfMass centerOfMass(const RobotData& d, Eigen::Ref<Eigen::MatrixXd> J) const;
  /// The centroidal momentum after update(): h_G = A_g v (6: linear, then
  /// angular about the centre of mass, world axes; kg m/s, kg m²/s), the
  /// centroidal momentum matrix A_g (6 x nv) and the drift Ȧ_g v (ḣ_G at
  /// q̈ = 0). Computed on call on data of its own (update()'s caches are left
  /// as they are); allocation-free.
  struct CentroidalMomentum {
    Vector6d momentum, drift;
  };
  CentroidalMomentum centroidalMomentum(const RobotData& d, Eigen::Ref<Eigen::MatrixXd> A) const;

  /// Forward dynamics (ABA): a = M^-1 (tau - h). Allocation-free.
  void forwardDynamics(RobotData& d, const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::Ref<const Eigen::VectorXd>& tau,
                       Eigen::Ref<Eigen::VectorXd> a) const;
  /// Forward dynamics under rigid constraints J q̈ + γ = 0 (Pinocchio's
  /// contact dynamics, a KKT system): a and the constraint forces λ with
  /// M a + h = τ + Jᵀ λ. J (m x nv) stacks the constrained rows (e.g. contact
  /// Jacobians), γ (m) their drift plus any stabilisation. `damping` > 0
  /// regularises redundant constraints. May allocate when m changes.
  void constrainedDynamics(RobotData& d, const Eigen::Ref<const Eigen::VectorXd>& q,
                           const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::Ref<const Eigen::VectorXd>& tau,
                           const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Ref<const Eigen::VectorXd>& gamma,
                           Eigen::Ref<Eigen::VectorXd> a, Eigen::Ref<Eigen::VectorXd> lambda,
                           double damping = 0.0) const;
  /// q ⊕ dq (nq), for configuration spaces that are not vector spaces.
  void integrate(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& dq,
                 Eigen::Ref<Eigen::VectorXd> out) const;
  /// q1 ⊖ q0 (nv).
  void difference(const Eigen::Ref<const Eigen::VectorXd>& q0, const Eigen::Ref<const Eigen::VectorXd>& q1,
                  Eigen::Ref<Eigen::VectorXd> out) const;

  struct Impl;

 private:
  friend class CollisionModel;
  explicit RobotModel(std::shared_ptr<const Impl> impl);
  std::shared_ptr<const Impl> impl_;
};

}  // namespace hqp
