#pragma once
// Contacts of an inverse-dynamics controller with the world: their forces
// are variables of the problem, x = (q̈, f), f the forces (world axes, N) at
// the contact points, three per point, in the order of the contacts.
//
// A point contact has one point, the frame's origin; a surface contact
// (a foot sole) four, the corners (±halfLength, ±halfWidth, 0) in the
// frame, which together carry any wrench whose centre of pressure lies in
// that rectangle. Each point's force lies in the linearised friction cone
// of the contact's normal n (world axes): the pyramid of `facets` faces
// inscribed in the cone of coefficient μ (its faces at μ cos(π/facets)),
// and its normal part n·f in [γ minNormalForce, γ cap], with γ in [0, 1]
// the contact's activation (0: no force at all; blending γ is how a contact
// takes or sheds its load continuously) and cap maxNormalForce, or the
// point's force when a release began (capAtForces).
//
// A surface may instead have its wrench as variables (ContactSettings::
// wrench): the force f and the moment τ at the frame's origin (world axes,
// six variables instead of twelve), in the contact wrench cone of the
// rectangle (Caron, Pham, Nakamura, ICRA 2015: the wrenches the four
// corners' 4-face pyramids of coefficient μ' = μ cos(π/4) can carry, the
// pyramids' faces along the frame's x and y, the frame's z the normal):
// in the frame, |f_x|, |f_y| <= μ' f_z, |τ_x| <= Y f_z, |τ_y| <= X f_z and
// τ_z between −μ'(X + Y) f_z + |Y f_x − μ' τ_x| + |X f_y − μ' τ_y| and
// μ'(X + Y) f_z − |Y f_x + μ' τ_x| − |X f_y + μ' τ_y| (X = halfLength,
// Y = halfWidth): 16 rows, and f_z in four times the bounds of a point.
//
// The generalised force of the contacts is J_cᵀ f, J_c the contact points'
// translation Jacobians (LOCAL_WORLD_ALIGNED) stacked, a wrench's the
// frame's Jacobian (linear and angular, LOCAL_WORLD_ALIGNED). Contacts state
// where forces may act; keeping the contact points still is a task of the
// stack (a FrameTask on the contact frame at the top).

#include <string>
#include <vector>

#include "hqp/problem/hierarchy.hpp"
#include "hqp/robot/robot-model.hpp"

namespace hqp {

struct ContactSettings {
  std::string name;
  std::string frame;     ///< the contact frame (a foot's sole or tip)
  bool surface = false;  ///< four corner points instead of one point
  bool wrench = false;   ///< a surface's wrench (6 variables) in its wrench cone, not four corner forces
  double halfLength = 0.1, halfWidth = 0.05;          ///< m, the surface's rectangle in the frame's x and y
  double friction = 0.7;                              ///< μ
  int facets = 4;                                     ///< faces of the friction pyramid (>= 3)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< world axes, normalised on use
  double minNormalForce = 0.0;                        ///< N per point (>= 0: unilateral)
  double maxNormalForce = 1e4;                        ///< N per point
};

class Contacts {
 public:
  /// Throws std::invalid_argument naming the contact and the field (unknown
  /// frame, μ <= 0, facets < 3, a zero normal, bad force bounds, a name
  /// twice, a wrench that is no surface, or with facets != 4 or a normal
  /// other than its frame's z).
  Contacts(const RobotModel& robot, const std::vector<ContactSettings>& contacts);

  int count() const { return static_cast<int>(settings_.size()); }
  /// Force variables: three per contact point, six per wrench.
  int variables() const { return variables_; }
  /// Rows of the friction cones and normal bounds: facets + 1 per point, 17 per wrench.
  int coneRows() const { return coneRows_; }
  const ContactSettings& settings(int i) const { return settings_[i]; }
  /// The contact named so, or −1.
  int find(const std::string& name) const;
  /// Its variables: [offset(i), offset(i) + variablesOf(i)): pointsOf(i)
  /// forces of three, then a wrench's moment.
  int offset(int i) const { return first_[i]; }
  int variablesOf(int i) const { return settings_[i].wrench ? 6 : 3 * pointsOf(i); }
  /// The forces among its variables: four corners, one point, or a wrench's force at the frame's origin.
  int pointsOf(int i) const { return settings_[i].surface && !settings_[i].wrench ? 4 : 1; }
  /// The robot frame id of contact i.
  int frame(int i) const { return frames_[i]; }
  /// Its frame's orientation at the last jacobian() of a wrench (identity before, and for the others).
  const Eigen::Matrix3d& frameRotation(int i) const { return rotation_[i]; }
  /// Its normal, world axes: the settings' (normalised), a wrench's its frame's z.
  Eigen::Vector3d normal(int i) const {
    return settings_[i].wrench ? Eigen::Vector3d(rotation_[i].col(2)) : settings_[i].normal;
  }

  /// γ of contact i, in [0, 1] (throws otherwise).
  void setActivation(int i, double gamma);
  double activation(int i) const { return gamma_[i]; }
  /// Caps each point's normal force of contact i at its value in f (the last
  /// step's forces) instead of maxNormalForce, so that γ → 0 takes the load
  /// off in proportion (a release); uncap() restores maxNormalForce.
  void capAtForces(int i, const Eigen::Ref<const Eigen::VectorXd>& f);
  void uncap(int i);

  /// J_c (variables() x nv) at the robot data's state (and the frames'
  /// orientations, for a wrench's cone in fillCones). Allocation-free.
  void jacobian(const RobotModel& robot, const RobotData& d, Eigen::Ref<Eigen::MatrixXd> Jc);
  /// The cone rows on the force variables: columns [col, col + variables())
  /// of rows [row, row + coneRows()) of `level`; the other columns of those
  /// rows are left as they are (zero).
  void fillCones(Level& level, int row, int col) const;
  /// Whether some contact is a wrench.
  bool hasWrench() const;
  /// The force regularisation's rows (variables() rows, columns [col, col +
  /// variables())): the identity on point forces; on a wrench the norm of
  /// the least-norm corner forces that carry it (in the frame: ‖f‖²/4 +
  /// τ_x²/4Y² + τ_y²/4X² + τ_z²/4(X² + Y²)), so that both models of a
  /// surface regularise alike.
  void fillRegularization(Level& level, int col) const;
  /// Appends the names of the cone rows, in fillCones' order:
  /// "contact.NAME.normal_force", "contact.NAME.friction[k]" for a point
  /// contact, "contact.NAME.cornerP.…" for each corner P of a surface, and
  /// for a wrench "….normal_force", "….friction[k]", "….cop[k]" (k < 4)
  /// and "….yaw[k]" (k < 8).
  void coneRowNames(std::vector<std::string>& out) const;
  /// The total force (world axes) of contact i from the force variables f.
  Eigen::Vector3d force(int i, const Eigen::Ref<const Eigen::VectorXd>& f) const;

 private:
  void fillWrenchCone(int i, Level& level, int row, int col) const;

  std::vector<ContactSettings> settings_;
  std::vector<int> frames_, first_, capFirst_;
  std::vector<double> gamma_;
  std::vector<double> cap_;  // per point (a wrench: one): the normal force's cap (maxNormalForce unless capped)
  std::vector<Eigen::Matrix3d> rotation_;  // per contact: the frame's orientation at the last jacobian()
  int variables_ = 0, coneRows_ = 0;
  Eigen::MatrixXd J6_;  // 6 x nv workspace
};

}  // namespace hqp
