#pragma once
// Inverse dynamics: x = q̈, τ = M(q) q̈ + h(q, q̇). A task row reads
// J q̈ ∈ [lower - J̇q̇, upper - J̇q̇]. The hard level holds the torque limits
// τ_min - h <= M q̈ <= τ_max - h and, when given, joint acceleration bounds;
// the level below it the joint position and velocity bounds (JointBounds,
// viable under the torque limits), above every task.
//
// With contacts (IdSettings::contacts, see contacts.hpp) the variables are
// x = (q̈, f), f the contact points' forces, and τ = M q̈ + h − J_cᵀ f; the
// hard level holds the friction cones and normal-force bounds as well.
// With a floating base (RobotModel::floatingBase()) the base is not driven:
// the hard level holds its six rows of M q̈ + h = Sᵀ τ + J_cᵀ f as
// equalities (τ's first six entries are 0), the torque limits apply to the
// actuated joints; without contacts that is the robot in free fall.
// Keeping a contact point still (J_c q̈ + J̇_c q̇ = 0) is a task of the stack
// (a FrameTask on the contact frame, at the top).

#include "hqp/formulations/contacts.hpp"
#include "hqp/formulations/formulation.hpp"
#include "hqp/transitions/activation.hpp"

#include <optional>

namespace hqp {

struct IdSettings {
  bool torqueLimits = true;               ///< |τ| <= the URDF effort limits
  Eigen::VectorXd accelerationLimit;      ///< (nv) rad/s^2, |q̈| <= it; empty = none
  JointBoundSettings jointBounds;         ///< the URDF position and velocity limits (both on by default)
  double period = 1e-3;                   ///< s: the control period, over which the bounds hold
  std::vector<ContactSettings> contacts;  ///< where the world may push (active, γ = 1, at the start)
  /// With contacts: a level below every task minimising ‖f‖², so the forces
  /// the tasks leave free (internal forces between contacts) are the
  /// smallest, not whatever the least-norm step over (q̈, f) picks.
  bool forceRegularization = true;
};

class InverseDynamics final : public Formulation {
 public:
  InverseDynamics(RobotModel robot, const std::vector<StackLevel>& levels, TransitionStack::SolverFactory solver = {},
                  IdSettings settings = {});
  /// Computes q̈ and τ at (q, v, t).
  SolveStatus step(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v, double t);
  const Eigen::VectorXd& acceleration() const { return qdd_; }  ///< (nv) rad/s^2
  /// (nv) N m; with a floating base the first six (the base) are 0.
  const Eigen::VectorXd& torque() const { return tau_; }
  /// The contacts and their activations γ (setActivation: 0 no force .. 1).
  const Contacts& contacts() const { return contacts_; }
  Contacts& contacts() { return contacts_; }
  /// (contacts().variables()) N: every contact point's force, world axes.
  const Eigen::VectorXd& contactForces() const { return forces_; }
  /// The total force of the contact named so (world axes, N).
  Eigen::Vector3d contactForce(const std::string& contact) const;
  /// γ of the contact named so, in [0, 1]: its force bounds' share (blend it
  /// with a profile to take or shed the load continuously).
  /// Setting γ stops a ramp of that contact (engageContact, releaseContact).
  void setContactActivation(const std::string& contact, double gamma);
  double contactActivation(const std::string& contact) const;
  /// γ of the contact goes from its value to 1 (engage) or 0 (release) along
  /// the profile over [t, t + duration], moved by every step(); duration 0
  /// switches at t. A release caps each point's normal force at its value
  /// in the last step, so the load comes off in proportion to γ (shift it
  /// to the contacts that stay first: a centre-of-mass task); an
  /// engagement opens the bounds up to maxNormalForce. The task keeping the
  /// contact point still is the caller's (insert it with an engagement,
  /// remove it after a release).
  void engageContact(const std::string& contact, double t, double duration, Profile p = Profile::Cubic);
  void releaseContact(const std::string& contact, double t, double duration, Profile p = Profile::Cubic);
  /// A ramp of that contact's γ has not reached its end.
  bool contactChanging(const std::string& contact) const;

 private:
  InverseDynamics(const RobotModel& robot, const std::vector<StackLevel>& levels, TransitionStack::SolverFactory solver,
                  IdSettings settings, Contacts contacts);
  void fillHard(Level& hard) override;
  IdSettings settings_;
  Contacts contacts_;
  Eigen::MatrixXd Jc_;  // contact points' Jacobians (variables x nv)
  Eigen::VectorXd tau_, qdd_, forces_;
  std::vector<std::optional<TimedActivation>> ramps_;  // per contact: γ moving with time
  void rampContact(const std::string& contact, double t, double duration, Profile p, double to);
};

}  // namespace hqp
