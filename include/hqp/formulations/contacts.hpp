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
// The generalised force of the contacts is J_cᵀ f, J_c the contact points'
// translation Jacobians (LOCAL_WORLD_ALIGNED) stacked. Contacts state
// where forces may act; keeping the contact points still is a task of the
// stack (a FrameTask on the contact frame at the top).

#include <string>
#include <vector>

#include "hqp/problem/hierarchy.hpp"
#include "hqp/robot/robot-model.hpp"

namespace hqp {

struct ContactSettings {
  std::string name;
  std::string frame;                                  ///< the contact frame (a foot's sole or tip)
  bool surface = false;                               ///< four corner points instead of one point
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
  /// frame, μ <= 0, facets < 3, a zero normal, bad force bounds, a name twice).
  Contacts(const RobotModel& robot, const std::vector<ContactSettings>& contacts);

  int count() const { return static_cast<int>(settings_.size()); }
  /// Force variables: three per contact point.
  int variables() const { return 3 * points_; }
  /// Rows of the friction cones and normal bounds: facets + 1 per point.
  int coneRows() const { return coneRows_; }
  const ContactSettings& settings(int i) const { return settings_[i]; }
  /// The contact named so, or −1.
  int find(const std::string& name) const;
  /// Its force variables: [offset(i), offset(i) + 3 pointsOf(i)).
  int offset(int i) const { return first_[i]; }
  int pointsOf(int i) const { return settings_[i].surface ? 4 : 1; }
  /// The robot frame id of contact i.
  int frame(int i) const { return frames_[i]; }

  /// γ of contact i, in [0, 1] (throws otherwise).
  void setActivation(int i, double gamma);
  double activation(int i) const { return gamma_[i]; }
  /// Caps each point's normal force of contact i at its value in f (the last
  /// step's forces) instead of maxNormalForce, so that γ → 0 takes the load
  /// off in proportion (a release); uncap() restores maxNormalForce.
  void capAtForces(int i, const Eigen::Ref<const Eigen::VectorXd>& f);
  void uncap(int i);

  /// J_c (variables() x nv) at the robot data's state. Allocation-free.
  void jacobian(const RobotModel& robot, const RobotData& d, Eigen::Ref<Eigen::MatrixXd> Jc);
  /// The cone rows on the force variables: columns [col, col + variables())
  /// of rows [row, row + coneRows()) of `level`; the other columns of those
  /// rows are left as they are (zero).
  void fillCones(Level& level, int row, int col) const;
  /// Appends the names of the cone rows, in fillCones' order:
  /// "contact.NAME.normal_force", "contact.NAME.friction[k]" for a point
  /// contact, "contact.NAME.cornerP.…" for each corner P of a surface.
  void coneRowNames(std::vector<std::string>& out) const;
  /// The total force (world axes) of contact i from the force variables f.
  Eigen::Vector3d force(int i, const Eigen::Ref<const Eigen::VectorXd>& f) const;

 private:
  std::vector<ContactSettings> settings_;
  std::vector<int> frames_, first_;
  std::vector<double> gamma_;
  std::vector<double> cap_;  // per point: the normal force's cap (maxNormalForce unless capped)
  int points_ = 0, coneRows_ = 0;
  Eigen::MatrixXd J6_;  // 6 x nv workspace
};

}  // namespace hqp
