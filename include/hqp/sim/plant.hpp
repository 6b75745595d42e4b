#pragma once
// The simulated robot: Pinocchio's forward dynamics (ABA) integrated at the
// control rate with a semi-implicit Euler step (v += a dt, then q ⊕= v dt),
// with optional torque saturation at the URDF limits and Gaussian torque
// noise. Allocation-free after construction while no frame is held (with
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

class Plant {
 public:
  /// Throws std::invalid_argument for wrong sizes, non-finite state, dt <= 0.
  Plant(RobotModel robot, const Eigen::VectorXd& q0, const Eigen::VectorXd& v0, PlantSettings settings = {});
  /// Applies τ (nv) for one step. Returns false (and does not move) if τ or
  /// the resulting state is not finite.
  bool step(const Eigen::Ref<const Eigen::VectorXd>& tau);
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& v() const { return v_; }
  const Eigen::VectorXd& a() const { return a_; }
  /// The torque actually applied in the last step (after saturation and noise).
  const Eigen::VectorXd& appliedTorque() const { return tau_; }
  double time() const { return t_; }
  const RobotModel& robot() const { return robot_; }

  /// Holds `frame` where it is now: its origin (sixD false) or its pose.
  /// Throws std::invalid_argument for an unknown frame or one held already.
  void hold(const std::string& frame, bool sixD);
  /// Lets it go; throws std::invalid_argument when it is not held.
  void release(const std::string& frame);
  bool held(const std::string& frame) const;
  /// The world's force (3) on a held frame in the last step, world axes (N);
  /// for a 6-D hold the moment about the frame's origin follows (6).
  Eigen::VectorXd heldForce(const std::string& frame) const;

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
  RobotModel robot_;
  RobotData data_;
  PlantSettings s_;
  Eigen::VectorXd q_, v_, a_, tau_, qNext_, dq_;
  std::mt19937 rng_;
  std::normal_distribution<double> noise_;
  double t_ = 0.0;
};

}  // namespace hqp
