#pragma once
// Scenario files (YAML) and the runner behind `hqp run` (DESIGN.md §5-6):
// a robot, a stack of tasks with gains and trajectories, joint-limit
// avoidance tasks, timed stack changes, a rate and a duration; simulated by
// the Plant, logged to DIR/log.csv and summarised in DIR/summary.json.
// The format is documented in the README ("Scenario files").

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace hqp {

/// A scenario file that cannot be used; what() names the line and field.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A run that could not go on (the simulation diverged, a control step
/// failed); what() names the file, the simulated time and the cause.
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Counts heap allocations around each control step (the hqp tool passes
/// one backed by hqp::alloc_counter); without one the summary says null.
struct AllocationProbe {
  virtual ~AllocationProbe() = default;
  virtual void start() = 0;
  virtual std::size_t stop() = 0;
};

struct RunOptions {
  std::string outDir = "out/run";
  /// The same changes, abruptly: timed requests with duration 0, avoidance
  /// tasks switched on at their buffer's edge.
  bool noTransition = false;
  /// Obstacles are only watched (their distance logged), no avoidance task.
  bool noAvoidance = false;
  /// The URDF's joint position and velocity bounds off (joint_bounds in the
  /// scenario: on by default); summary.json says which bounds held.
  bool noJointBounds = false;
  /// A solver name instead of the file's `solver` (empty: the file's).
  std::string solver;
  /// A plant instead of the file's `plant`: "aba" or "mujoco" (empty: the file's).
  std::string plant;
  /// > 0: what a video of the run is rendered from (python -m hqp.video),
  /// at this many frames per simulated second: MuJoCo's model of the robot
  /// and the obstacles (outDir/mujoco.xml; the plant's own on MuJoCo) and
  /// its qpos and the obstacles' poses (outDir/frames.csv).
  double videoFps = 0.0;
  bool progress = true;   ///< a line on stdout every simulated second
  double duration = 0.0;  ///< > 0: simulate only this long (s), e.g. short test runs
  /// Simulated times (s) whose tick's problems are written, as hqp-problem/1
  /// files for `hqp solve`, to outDir/problems/t=<time>/ (the tick nearest
  /// each time; a time outside the run is an error before the first tick).
  std::vector<double> dumpAt;
  AllocationProbe* allocations = nullptr;
};

struct RunSummary {
  std::string scenario;
  long ticks = 0;
  double maxTorqueStep = 0.0;
  double maxAbsTorque = 0.0;
  double solveMedianUs = 0.0, solveP99Us = 0.0, solveMaxUs = 0.0;
  double heapAllocationsPerTick = 0.0;
  double minObstacleDistance = 0.0;  ///< m; +inf without obstacles
  int nonOptimalTicks = 0;
};

/// Loads, runs and writes log.csv and summary.json into options.outDir.
/// Throws ScenarioError for a bad file (line and field named), before the
/// first tick; RunError for a run that fails on the way.
RunSummary runScenario(const std::string& path, const RunOptions& options);
/// The same for a scenario given as text (YAML, or JSON), checked the same
/// way; `label` stands for the file in messages and names the scenario
/// when the text does not.
RunSummary runScenarioText(const std::string& text, const std::string& label, const RunOptions& options);

}  // namespace hqp
