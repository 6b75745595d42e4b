#pragma once
// The set-up of a scenario run, between the file and the ticks: a scenario
// loaded (every field checked, the request plan replayed) into the
// controller, its tasks, the plant's start and the requests in start order.
#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/robot/collision.hpp"
#include "hqp/sim/mujoco-plant.hpp"
#include "hqp/sim/scenario.hpp"
#include "hqp/tasks/center-of-mass-task.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-limit-task.hpp"
#include "hqp/tasks/obstacle-task.hpp"
#include "hqp/tasks/singularity-split.hpp"

namespace YAML {
class Node;
}

namespace hqp::scenario {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
// What a file may ask for: ticks (each a line of log.csv, some hundred
// bytes), the file's size and its bracket nesting (refused before parsing).
constexpr long kMaxTicks = 2'000'000;
constexpr std::uintmax_t kMaxFileBytes = 1 << 20;
constexpr int kMaxNesting = 64;

// One piece of a reference's motion: an offset (from where the pieces before
// it left the reference) reached along a profile over [start, start +
// duration], or an ellipse in the xy plane through that point
// (offset(θ) = (a (1 − cos θ), b sin θ, 0), θ from 0 to 2π·cycles along the profile).
// A task's motion is a list of pieces in time order; its offset is their sum.
struct Motion {
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  double start = 0.0, duration = 1.0;
  Profile profile = Profile::Quintic;
  bool ellipse = false;
  double a = 0.0, b = 0.0, cycles = 1.0;
};

struct TaskEntry {
  std::string name;
  std::shared_ptr<Task> task;                // the task as written (its error is logged)
  std::vector<std::shared_ptr<Task>> parts;  // what the stack holds: the task, or its split parts
  std::shared_ptr<Task> singular;            // the state-driven singular part of a split task
  std::shared_ptr<SingularitySplit> split;
  std::shared_ptr<FrameTask> frame;       // set for frame tasks
  std::shared_ptr<CenterOfMassTask> com;  // set for centre-of-mass tasks
  std::vector<Motion> motion;             // a frame's or the centre of mass's (empty: it stays)
  FrameReference startPose;
  CenterOfMassReference startCom;
  double motionEnd() const { return motion.empty() ? 0.0 : motion.back().start + motion.back().duration; }
};

// Position, velocity and acceleration offsets of a piece of motion at time t.
void motionAt(const Motion& m, double t, Eigen::Vector3d& p, Eigen::Vector3d& v, Eigen::Vector3d& a);
// The offset a piece has added at its end.
Eigen::Vector3d motionEndOffset(const Motion& m);

/// A timed request of the file, checked against the plan.
struct Request {
  double at = 0.0, duration = 1.0;
  Profile profile = Profile::Cubic;
  std::string type;
  std::vector<std::vector<std::string>> order;     // reorder
  std::string task, other;                         // insert/remove/replace; lift/place: hold, free
  std::string contact, com;                        // lift/place: the contact, the centre-of-mass task ("" none)
  double shiftDuration = 1.0, taskDuration = 0.2;  // lift/place (duration: γ's ramp)
  int level = 0;
  bool newLevel = true;
  long tick = 0;
  int line = 0;       // in the file
  std::string where;  // transitions[i]
};

// The obstacles of a scenario, the robot geometry they are watched from, and
// the avoidance tasks (none when avoidance is off: then they are only watched).
struct Obstacles {
  std::vector<std::shared_ptr<Obstacle>> list;
  std::shared_ptr<CollisionModel> collision;
  std::vector<DistanceQuery> watch;  // every (geometry, obstacle) pair
  std::vector<std::shared_ptr<Task>> tasks;
  ObstacleSettings settings;

  // The smallest distance between the watched links and any obstacle (m).
  double minDistance(const RobotData& d, double t) const {
    double m = std::numeric_limits<double>::infinity();
    for (const auto& q : watch) m = std::min(m, q.compute(d, t).distance);
    return m;
  }
};

// The level of a task in a stack of names, -1 when it is not there.
inline int levelOfName(const std::vector<std::vector<std::string>>& st, const std::string& name) {
  for (std::size_t k = 0; k < st.size(); ++k)
    if (std::find(st[k].begin(), st[k].end(), name) != st[k].end()) return static_cast<int>(k);
  return -1;
}

/// A scenario ready to run.
struct Scenario {
  explicit Scenario(RobotModel r) : robot(std::move(r)) {}
  std::string name, solver;
  RobotModel robot;
  std::vector<JointInfo> joints;
  double rate = 0.0, dt = 0.0, duration = 0.0;
  Eigen::VectorXd angles0, q0;  // the start: joint coordinates (RobotModel::anglesOf, rad) and q
  IdSettings settings;          // settings.contacts: where the world pushes (held by the ABA plant from the start)
  std::string plant = "aba";    // "aba" or "mujoco"
  MujocoSettings mujoco;        // plant "mujoco": its settings (obstacles added by the runner)
  bool mujocoSoles = true;      // plant "mujoco": surface contacts' soles as boxes (MujocoSettings::soles)
  std::unique_ptr<InverseDynamics> controller;
  std::vector<TaskEntry> tasks;            // as the file lists them
  std::vector<std::shared_ptr<Task>> top;  // the avoidance tasks' level (joint limits, obstacles)
  std::vector<std::shared_ptr<JointLimitTask>> limits;
  std::vector<std::string> limitsSkipped;  // joints without position limits
  Obstacles obstacles;
  std::vector<Request> requests;  // in the order they start

  /// A task of the file by name; nullptr for an unknown name.
  TaskEntry* find(const std::string& name);
  /// The same for a name known to be there (every name in `requests`).
  TaskEntry& task(const std::string& name);
};

struct Doc;
/// The file's `transitions`: each request checked where it stands, then the
/// plan replayed in start order (queued requests start in order) from the
/// stack `planStack` (by task name), so that each is checked against the
/// stack it will see. Returns them in start order.
std::vector<Request> loadRequests(const Doc& doc, const YAML::Node& root, Scenario& sc,
                                  std::vector<std::vector<std::string>> planStack, const RunOptions& opt);

/// Parses and checks the text (`label` stands for the file in messages) and
/// builds the controller; throws ScenarioError naming line and field.
Scenario load(const std::string& label, const std::string& text, const RunOptions& opt);

}  // namespace hqp::scenario
