#pragma once
// The simulated robot. The ABA plant: Pinocchio's forward dynamics integrated
// at the control rate with a semi-implicit Euler step (v += a dt, then
// q ⊕= v dt); every plant: optional torque saturation at the URDF limits and
// Gaussian torque noise. Allocation-free after construction while no frame is held (with
// held frames, Pinocchio's contact dynamics allocates once a step: the
// plant is not the control step).
//
// Frames can be held rigid to the world (a foot on the ground): while held,
// the step is Pinocchio's contact dynamics (RobotModel::constrainedDynamics)
// with the held point's (3-D) or frame's (6-D) acceleration
// J a + J̇ v = −kd J v − kp e, e its drift from where it was taken (a
// Baumgarte stabilisation). Holds are bilateral: the caller takes and
// releases them (heldForce() says what the world pushes).

#include <random>
#include <string>
#include <vector>

#include "hqp/robot/robot-model.hpp"

namespace hqp {

struct PlantSettings {
  double dt = 5e-4;            ///< s (2 kHz)
  double holdKp = 400.0;       ///< 1/s², the held frames' stabilisation
  double holdKd = 40.0;        ///< 1/s
  bool saturateTorque = true;  ///< clip τ to ± the effort limits before applying it
  double torqueNoise = 0.0;    ///< standard deviation added to τ, N m
  unsigned seed = 1;           ///< of the noise
};

/// A simulated robot: its state (q, v of the controller's RobotModel:
/// Pinocchio's conventions), stepped by the commanded torque τ (nv; zero on
/// a floating base's six coordinates) for one control period. AbaPlant
/// integrates the controller's own model; MujocoPlant (hqp/sim/mujoco-plant.hpp)
/// simulates MuJoCo's model of the same URDF, with a floor and contact.
class Plant {
 public:
  virtual ~Plant() = default;
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;
  /// Applies τ (nv) for one step. Returns false (and does not move) if τ or
  /// the resulting state is not finite.
  virtual bool step(const Eigen::Ref<const Eigen::VectorXd>& tau) = 0;
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& v() const { return v_; }
  /// The acceleration of the last step (nv; v̇ in Pinocchio's convention).
  const Eigen::VectorXd& a() const { return a_; }
  /// The torque actually applied in the last step (after saturation and noise).
  const Eigen::VectorXd& appliedTorque() const { return tau_; }
  double time() const { return t_; }
  const RobotModel& robot() const { return robot_; }
  const PlantSettings& settings() const { return s_; }

  /// Holds `frame` where it is now: its origin (sixD false) or its pose.
  /// Throws std::invalid_argument for an unknown frame or one held already,
  /// and where the plant has no holds (MujocoPlant: its contacts are its floor's).
  virtual void hold(const std::string& frame, bool sixD) = 0;
  /// Lets it go; throws std::invalid_argument when it is not held.
  virtual void release(const std::string& frame) = 0;
  virtual bool held(const std::string& frame) const = 0;
  /// The world's force (3) on a held frame in the last step, world axes (N);
  /// for a 6-D hold the moment about the frame's origin follows (6).
  virtual Eigen::VectorXd heldForce(const std::string& frame) const = 0;

 protected:
  /// Throws std::invalid_argument (naming `who`) for wrong sizes, a
  /// non-finite state, dt <= 0 or negative noise.
  Plant(const char* who, RobotModel robot, const Eigen::VectorXd& q0, const Eigen::VectorXd& v0,
        PlantSettings settings);
  /// τ_ from the command: noise added, saturated at the effort limits (as
  /// the settings say); false for a wrong size or a non-finite τ.
  bool takeTorque(const Eigen::Ref<const Eigen::VectorXd>& tau);
  RobotModel robot_;
  PlantSettings s_;
  Eigen::VectorXd q_, v_, a_, tau_;
  double t_ = 0.0;

 private:
  std::mt19937 rng_;
  std::normal_distribution<double> noise_;
};

/// Pinocchio's forward dynamics (ABA) on the controller's model, integrated
/// with a semi-implicit Euler step (v += a dt, then q ⊕= v dt); no ground,
/// held frames as rigid constraints (above).
class AbaPlant : public Plant {
 public:
  /// Throws std::invalid_argument for wrong sizes, non-finite state, dt <= 0.
  AbaPlant(RobotModel robot, const Eigen::VectorXd& q0, const Eigen::VectorXd& v0, PlantSettings settings = {});
  bool step(const Eigen::Ref<const Eigen::VectorXd>& tau) override;
  void hold(const std::string& frame, bool sixD) override;
  void release(const std::string& frame) override;
  bool held(const std::string& frame) const override;
  Eigen::VectorXd heldForce(const std::string& frame) const override;

 private:
  struct Hold {
    std::string frame;
    int id, rows, offset;
    Eigen::Vector3d position;
    Eigen::Matrix3d rotation;
  };
  int holdIndex(const std::string& frame) const;
  void sizeHolds();
  std::vector<Hold> holds_;
  Eigen::MatrixXd J_, J6_;
  Eigen::VectorXd gamma_, lambda_;
  RobotData data_;
  Eigen::VectorXd qNext_, dq_;
};

}  // namespace hqp
