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
//
// With IdSettings::eliminateForces (the default) the base rows are not
// constraints of the problem but solved for forces: with B = J_c's base
// columns, transposed (6 x variables), ρ = rank of B over the contacts
// with γ > 0, and f_d ρ force variables of the points of the contacts
// with the largest γ (docs/legged.md), kept until the contacts on change
// or their block grows ill-conditioned, M_b q̈ + h_b = B f gives
// f_d = D x + d. The problem keeps x = (q̈, f) with f_d's columns 0 in
// every row (the solver returns f_d = 0 there; contactForces() holds
// D x + d), the rows on f_d (torque limits, cones, force regularisation)
// rewritten on the other variables, the base rows 0..ρ−1 free (0 x in
// (−∞, ∞)) and rows ρ..5 the base dynamics' combinations no force can
// change (equalities on q̈; none with ρ = 6). The hierarchy's optimal set
// is the same; the joint tasks' rows stay clear of the force columns,
// which the native solver's reflections then skip. Where the levels leave
// freedom at the bottom, the least-norm choice is taken over x with
// f_d = 0 instead of over (q̈, f), and a conflict of the hard level
// (hardConflict()) names the rows the base dynamics make conflict, not the
// base rows. A cold start (the first step, or after one that was not
// optimal) keeps the six equalities (docs/legged.md).

#include "hqp/formulations/contacts.hpp"
#include "hqp/formulations/formulation.hpp"
#include "hqp/tasks/center-of-mass-task.hpp"
#include "hqp/transitions/activation.hpp"

#include <Eigen/QR>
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
  /// With a floating base and contacts: the base's six rows are solved for
  /// as many contact-force variables as they determine (the base dynamics
  /// hold by construction; those variables' columns are 0 in the problem and
  /// every row on them is rewritten, see InverseDynamics). False: the six
  /// rows stay hard equalities on (q̈, f).
  bool eliminateForces = true;
};

/// How liftContact() and placeContact() take a contact off or put it on.
struct ContactChange {
  /// The centre-of-mass task whose reference moves (its x and y, world) over
  /// the centroid of the contacts that stay before a lift sheds the load,
  /// and over the centroid of every contact after a placement takes it; its
  /// velocity and acceleration fed forward. Null: no shift (the caller's).
  std::shared_ptr<CenterOfMassTask> com;
  double shiftDuration = 1.0;        ///< s >= 0: the centre of mass's move (a quintic)
  double duration = 0.5;             ///< s >= 0: γ's ramp (releaseContact, engageContact)
  double taskDuration = 0.2;         ///< s >= 0: the replace of the hold task by the free one, or back
  Profile profile = Profile::Cubic;  ///< γ's and the tasks' profile
};

/// Where a contact change is (InverseDynamics::contactPhase).
enum class ContactPhase {
  Idle,       ///< no change running
  Shifting,   ///< the centre of mass moves over the support that stays (lift) or over all (after a placement)
  Releasing,  ///< γ falls to 0 (the load comes off)
  Freeing,    ///< γ = 0: the hold task is being replaced by the free one
  Engaging,   ///< the free task is being replaced by the hold task and γ rises to 1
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

  /// Takes a contact off as one request, moved by every step() from t:
  /// the centre of mass over the contacts that stay (how.com, over
  /// how.shiftDuration), then releaseContact over how.duration, then, at
  /// γ = 0, replace(hold, free) over how.taskDuration (`hold` keeps the
  /// contact point still and is in the stack; `free` moves it, e.g. a foot's
  /// swing task). Each phase starts where the one before ended, so the
  /// command stays continuous as each of them does. A world that holds the
  /// contact (a plant) lets go once contactActivation() is 0.
  /// A change requested while another change of the same contact runs or
  /// waits is queued and starts, in order, in the first step() at or after
  /// its t once the contact is free; one that is no longer valid then (a
  /// lift of a contact that is off, a task that left the stack) is dropped
  /// and listed by droppedContactChanges(). Throws std::invalid_argument
  /// (nothing changed) for an unknown contact, a null `free` or the same
  /// task twice, bad durations or t, and, when it would start at once, for
  /// a contact that is off (γ = 0), no other contact on (γ > 0) to stay,
  /// `hold` or how.com not in the stack, a shift before any step().
  void liftContact(const std::string& contact, const Task& hold, std::shared_ptr<Task> free, double t,
                   const ContactChange& how = {});
  /// Puts a contact on as one request, from t: replace(free, hold) over
  /// how.taskDuration and engageContact over how.duration together (the
  /// world holds the contact from t), then the centre of mass over the
  /// centroid of every contact (how.com, over how.shiftDuration). Throws
  /// and queues as liftContact (for a contact that is on, γ > 0, `free`
  /// not in the stack, a null `hold`).
  void placeContact(const std::string& contact, const Task& free, std::shared_ptr<Task> hold, double t,
                    const ContactChange& how = {});
  ContactPhase contactPhase(const std::string& contact) const;
  /// Changes of the contact waiting for the one running to end.
  int queuedContactChanges(const std::string& contact) const;
  /// Queued changes that were no longer valid at their turn, and lifts whose
  /// task swap could not be made (the hold task left the stack), with the reason.
  const std::vector<std::string>& droppedContactChanges() const { return droppedChanges_; }
  /// The last step() started a queued contact change or a lift's task swap:
  /// a stack request, which allocates (the problems' shapes are rebuilt), as
  /// TransitionStack::tookUpQueue() says of the stack's own queue.
  bool tookUpContactRequest() const { return tookUpContactRequest_; }

 private:
  InverseDynamics(const RobotModel& robot, const std::vector<StackLevel>& levels, TransitionStack::SolverFactory solver,
                  IdSettings settings, Contacts contacts);
  void fillHard(Level& hard) override;
  void eliminateForces(Level& hard);
  void substituteForces(Level& level, int firstRow);  // rows on f_d rewritten with f_d = D x + d
  IdSettings settings_;
  Contacts contacts_;
  Eigen::MatrixXd Jc_;  // contact points' Jacobians (variables x nv)
  Eigen::VectorXd tau_, qdd_, forces_;
  struct Elimination {          // IdSettings::eliminateForces: f_d = D x + d
    bool on = false;            // IdSettings::eliminateForces, with a floating base and contacts
    bool now = false;           // in this step (not on a cold start)
    int rank = -1;              // ρ; −1: not picked yet
    std::vector<int> dep;       // f_d: indices into f, ρ of them
    std::vector<char> active;   // per contact: γ > 0 in the last step (a change repicks)
    std::vector<char> visited;  // the pick's contacts taken so far
    Eigen::MatrixXd B;          // 6 x variables: B weighted by γ, for the pick
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> pick;
    Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 6> Bd;  // B's f_d columns
    Eigen::HouseholderQR<Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 6>> qr;
    Eigen::MatrixXd G;                                            // 6 x n: Qᵀ times the base rows (ρ < 6)
    Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor> D;  // 6 x n (rows past ρ 0)
    Eigen::Matrix<double, 6, 1> d;
    Eigen::MatrixXd C;         // substituteForces: the touched rows' f_d coefficients
    Eigen::VectorXd u;         // and one row's c D
    std::vector<int> touched;  // and those rows
    std::vector<char> mark;    // per row: on f_d
  } elim_;
  std::vector<std::optional<TimedActivation>> ramps_;  // per contact: γ moving with time
  struct Change {                                      // per contact: a liftContact / placeContact running
    ContactPhase phase = ContactPhase::Idle;
    bool lift = true;
    ContactChange how;
    double phaseStart = 0.0;
    Eigen::Vector2d from = Eigen::Vector2d::Zero(), to = Eigen::Vector2d::Zero();  // the CoM's x, y
    const Task* leaving = nullptr;                                                 // replaced at the task phase
    std::shared_ptr<Task> coming;
  };
  std::vector<Change> changes_;
  struct PendingChange {  // a change waiting for its contact to be free
    bool lift = true;
    const Task* inStack = nullptr;
    std::shared_ptr<Task> other;
    ContactChange how;
    double t = 0.0;
  };
  std::vector<std::vector<PendingChange>> pending_;  // per contact, in request order
  std::vector<std::string> droppedChanges_;
  bool tookUpContactRequest_ = false;
  bool stepped_ = false;
  bool lastOptimal_ = false;                        // the last step's status was Optimal
  int contactIndex(const std::string& name) const;  // throws for an unknown contact
  void rampContact(const std::string& contact, double t, double duration, Profile p, double to);
  // Throw for what can never be valid (checkRequest) and what is not valid now (checkStart).
  void checkRequest(int i, const Task& inStack, const std::shared_ptr<Task>& other, const ContactChange& how, double t,
                    bool lift) const;
  void checkStart(int i, const Task& inStack, const ContactChange& how, bool lift) const;
  void requestChange(int i, bool lift, const Task& inStack, std::shared_ptr<Task> other, double t,
                     const ContactChange& how);
  void startChange(int i, const PendingChange& p, double t);
  Eigen::Vector2d supportCentroid(int without) const;  // of the contacts on (γ > 0), but `without`
  void startShift(Change& c, int without, double t);
  void advanceChanges(double t);  // before a step's solve
  void moveCom(Change& c, double t);
};

}  // namespace hqp
