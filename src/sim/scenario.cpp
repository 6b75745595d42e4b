#include "hqp/sim/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <type_traits>
#include <vector>

#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/formulations/inverse-kinematics.hpp"
#include "hqp/sim/plant.hpp"
#include "hqp/solvers/backends.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-limit-task.hpp"
#include "hqp/tasks/joint-task.hpp"
#include "hqp/tasks/obstacle-task.hpp"
#include "hqp/tasks/singularity-split.hpp"

namespace hqp {

namespace {

constexpr double kPi = 3.14159265358979323846;
// What a file may ask for: ticks (each a line of log.csv, some hundred
// bytes), the file's size and its bracket nesting (refused before parsing).
constexpr long kMaxTicks = 2'000'000;
constexpr std::uintmax_t kMaxFileBytes = 1 << 20;
constexpr int kMaxNesting = 64;
constexpr double kDeg = kPi / 180.0;

// ------------------------------------------------------------ YAML access with line numbers
struct Doc {
  std::string file;

  [[noreturn]] void fail(const YAML::Node& n, const std::string& field, const std::string& what) const {
    const auto mark = n.Mark();
    throw ScenarioError(file + ":" + std::to_string(mark.line + 1) + ": " + field + ": " + what);
  }
  YAML::Node req(const YAML::Node& parent, const std::string& key, const std::string& where) const {
    if (!parent.IsMap()) fail(parent, where, "expected a mapping");
    const YAML::Node n = parent[key];
    if (!n) fail(parent, where.empty() ? key : where + "." + key, "missing");
    return n;
  }
  template <class T>
  T as(const YAML::Node& n, const std::string& field) const {
    try {
      T v = n.as<T>();
      if constexpr (std::is_same_v<T, std::string>)  // names go into log.csv and summary.json
        if (!validUtf8(v)) fail(n, field, "is not valid UTF-8");
      return v;
    } catch (const YAML::Exception&) {
      fail(n, field, "has the wrong type");
    }
  }
  static bool validUtf8(const std::string& s) {
    for (std::size_t i = 0; i < s.size();) {
      const auto c = static_cast<unsigned char>(s[i]);
      const int len = c < 0x80 ? 1 : c >= 0xC2 && c <= 0xDF ? 2 : (c >> 4) == 0xE ? 3 : c >= 0xF0 && c <= 0xF4 ? 4 : 0;
      if (len == 0 || i + len > s.size()) return false;
      for (int k = 1; k < len; ++k)
        if ((static_cast<unsigned char>(s[i + k]) >> 6) != 0x2) return false;
      const auto c1 = static_cast<unsigned char>(len > 1 ? s[i + 1] : 0);  // no overlong form, surrogate, > U+10FFFF
      if ((c == 0xE0 && c1 < 0xA0) || (c == 0xED && c1 >= 0xA0) || (c == 0xF0 && c1 < 0x90) || (c == 0xF4 && c1 >= 0x90))
        return false;
      i += len;
    }
    return true;
  }
  template <class T>
  T get(const YAML::Node& parent, const std::string& key, const T& def, const std::string& where) const {
    if (!parent.IsMap()) fail(parent, where.empty() ? key : where, "expected a mapping");
    const YAML::Node n = parent[key];
    return n ? as<T>(n, where.empty() ? key : where + "." + key) : def;
  }
  double number(const YAML::Node& n, const std::string& field) const {
    const double v = as<double>(n, field);
    if (!std::isfinite(v)) fail(n, field, "is not finite");
    return v;
  }
  /// An optional finite number.
  double num(const YAML::Node& parent, const std::string& key, double def, const std::string& where) const {
    if (!parent.IsMap()) fail(parent, where.empty() ? key : where, "expected a mapping");
    const YAML::Node n = parent[key];
    return n ? number(n, where.empty() ? key : where + "." + key) : def;
  }
  /// Refuses a key of `node` (a mapping) that is not in `known`, naming the
  /// closest known one.
  void only(const YAML::Node& node, const std::string& where, std::initializer_list<const char*> known) const {
    if (!node.IsMap()) fail(node, where.empty() ? "the scenario" : where, "expected a mapping");
    for (const auto& kv : node) {
      const std::string key = as<std::string>(kv.first, where.empty() ? "key" : where);
      if (std::any_of(known.begin(), known.end(), [&](const char* k) { return key == k; })) continue;
      std::string best, all;
      std::size_t bestD = std::string::npos;
      for (const char* k : known) {
        all += (all.empty() ? "" : ", ") + std::string(k);
        const std::size_t d = editDistance(key, k);
        if (d < bestD) {
          bestD = d;
          best = k;
        }
      }
      const std::string field = where.empty() ? key : where + "." + key;
      fail(kv.first, field,
           "unknown key" + (bestD <= std::max<std::size_t>(2, key.size() / 3) ? " (did you mean '" + best + "'?)" : "") +
               "; known here: " + all);
    }
  }
  static std::size_t editDistance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
      std::size_t diag = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= b.size(); ++j) {
        const std::size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
        diag = up;
      }
    }
    return row[b.size()];
  }
  Eigen::VectorXd vector(const YAML::Node& n, const std::string& field, int size) const {
    if (!n.IsSequence()) fail(n, field, "expected a list of numbers");
    if (size >= 0 && static_cast<int>(n.size()) != size)
      fail(n, field, "expected " + std::to_string(size) + " numbers, got " + std::to_string(n.size()));
    Eigen::VectorXd v(n.size());
    for (std::size_t i = 0; i < n.size(); ++i) v[i] = number(n[i], field + "[" + std::to_string(i) + "]");
    return v;
  }
  Profile profile(const YAML::Node& parent, const std::string& where) const {
    const YAML::Node n = parent["profile"];
    if (!n) return Profile::Cubic;
    try {
      return profileFromName(as<std::string>(n, where + ".profile"));
    } catch (const std::invalid_argument& e) {
      fail(n, where + ".profile", e.what());
    }
  }
};

// A frame task's reference: the start pose plus an offset reached along a
// profile, or an ellipse in the xy plane through the start pose
// (offset(θ) = (a (1 − cos θ), b sin θ, 0), θ from 0 to 2π·cycles along the profile).
struct Motion {
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  double start = 0.0, duration = 1.0;
  Profile profile = Profile::Quintic;
  bool ellipse = false;
  double a = 0.0, b = 0.0, cycles = 1.0;
};

struct TaskEntry {
  std::string name;
  std::shared_ptr<Task> task;              // the task as written (its error is logged)
  std::vector<std::shared_ptr<Task>> parts;  // what the stack holds: the task, or its split parts
  std::shared_ptr<Task> singular;          // the state-driven singular part of a split task
  std::shared_ptr<SingularitySplit> split;
  std::shared_ptr<FrameTask> frame;        // set for frame tasks
  std::optional<Motion> motion;
  FrameReference startPose;
};

// Position, velocity and acceleration offsets of a motion at time t.
void motionAt(const Motion& m, double t, Eigen::Vector3d& p, Eigen::Vector3d& v, Eigen::Vector3d& a) {
  const double s = std::clamp((t - m.start) / m.duration, 0.0, 1.0);
  const bool moving = t > m.start && t < m.start + m.duration;
  const double f = shape(m.profile, s), fd = moving ? shapeSlope(m.profile, s) / m.duration : 0.0,
               fdd = moving ? shapeCurvature(m.profile, s) / (m.duration * m.duration) : 0.0;
  if (!m.ellipse) {
    p = m.offset * f;
    v = m.offset * fd;
    a = m.offset * fdd;
    return;
  }
  const double total = 2.0 * 3.14159265358979323846 * m.cycles;
  const double th = total * f, thd = total * fd, thdd = total * fdd;
  const double c = std::cos(th), sn = std::sin(th);
  p = Eigen::Vector3d(m.a * (1.0 - c), m.b * sn, 0.0);
  v = Eigen::Vector3d(m.a * sn * thd, m.b * c * thd, 0.0);
  a = Eigen::Vector3d(m.a * (c * thd * thd + sn * thdd), m.b * (-sn * thd * thd + c * thdd), 0.0);
}

struct Request {
  double at = 0.0, duration = 1.0;
  Profile profile = Profile::Cubic;
  std::string type;
  std::vector<std::vector<std::string>> order;  // reorder
  std::string task, other;                      // insert/remove/replace
  int level = 0;
  bool newLevel = true;
  long tick = 0;
  int line = 0;           // in the file
  std::string where;      // transitions[i]
};

// The level of a task in a stack of names, -1 when it is not there.
int levelOfName(const std::vector<std::vector<std::string>>& st, const std::string& name) {
  for (std::size_t k = 0; k < st.size(); ++k)
    if (std::find(st[k].begin(), st[k].end(), name) != st[k].end()) return static_cast<int>(k);
  return -1;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))];
}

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

Obstacles loadObstacles(const Doc& doc, const YAML::Node& root, const RobotModel& robot, const RunOptions& opt) {
  Obstacles out;
  const YAML::Node on = root["obstacles"];
  const YAML::Node oa = root["obstacle_avoidance"];
  if (!on) {
    if (oa) doc.fail(oa, "obstacle_avoidance", "given without obstacles");
    return out;
  }
  if (!on.IsSequence()) doc.fail(on, "obstacles", "expected a list");
  for (std::size_t i = 0; i < on.size(); ++i) {
    const YAML::Node o = on[i];
    const std::string where = "obstacles[" + std::to_string(i) + "]";
    const std::string name = doc.get<std::string>(o, "name", "obstacle" + std::to_string(i + 1), where);
    for (const auto& other : out.list)
      if (other->name() == name) doc.fail(o, where + ".name", "obstacle '" + name + "' defined twice");
    const std::string type = doc.as<std::string>(doc.req(o, "shape", where), where + ".shape");
    if (type == "sphere") doc.only(o, where, {"name", "shape", "radius_m", "position_m", "rpy_deg", "velocity_mps", "move"});
    else if (type == "capsule")
      doc.only(o, where, {"name", "shape", "radius_m", "length_m", "position_m", "rpy_deg", "velocity_mps", "move"});
    else if (type == "box") doc.only(o, where, {"name", "shape", "size_m", "position_m", "rpy_deg", "velocity_mps", "move"});
    auto num = [&](const char* key) { return doc.number(doc.req(o, key, where), where + "." + key); };
    try {
      Obstacle ob = type == "sphere"    ? Obstacle::sphere(name, num("radius_m"))
                    : type == "capsule" ? Obstacle::capsule(name, num("radius_m"), num("length_m"))
                    : type == "box"     ? Obstacle::box(name, doc.vector(doc.req(o, "size_m", where), where + ".size_m", 3))
                                        : (doc.fail(o["shape"], where + ".shape",
                                                    "unknown shape '" + type + "' (expected sphere, capsule or box)"),
                                           Obstacle::sphere(name, 1.0));
      Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
      if (const YAML::Node rpy = o["rpy_deg"]) {
        const Eigen::VectorXd a = doc.vector(rpy, where + ".rpy_deg", 3) * kDeg;
        R = (Eigen::AngleAxisd(a[2], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(a[1], Eigen::Vector3d::UnitY()) *
             Eigen::AngleAxisd(a[0], Eigen::Vector3d::UnitX()))
                .toRotationMatrix();
      }
      ob.setPose(doc.vector(doc.req(o, "position_m", where), where + ".position_m", 3), R);
      if (const YAML::Node v = o["velocity_mps"]) ob.setVelocity(doc.vector(v, where + ".velocity_mps", 3));
      if (const YAML::Node mv = o["move"]) {
        const std::string mw = where + ".move";
        doc.only(mv, mw, {"offset_m", "start", "duration", "profile"});
        ob.setMove(doc.vector(doc.req(mv, "offset_m", mw), mw + ".offset_m", 3), doc.num(mv, "start", 0.0, mw),
                   doc.num(mv, "duration", 1.0, mw), mv["profile"] ? doc.profile(mv, mw) : Profile::Quintic);
      }
      out.list.push_back(std::make_shared<Obstacle>(std::move(ob)));
    } catch (const std::invalid_argument& ex) {
      doc.fail(o, where, ex.what());
    }
  }
  std::vector<std::string> links;
  ObstacleSettings& s = out.settings;
  bool enabled = true;
  if (oa) {
    doc.only(oa, "obstacle_avoidance", {"links", "d_ref_m", "buffer_m", "kp", "kv", "profile", "enabled"});
    if (const YAML::Node l = oa["links"]) {
      if (!l.IsSequence()) doc.fail(l, "obstacle_avoidance.links", "expected a list of link names");
      for (std::size_t k = 0; k < l.size(); ++k) links.push_back(doc.as<std::string>(l[k], "obstacle_avoidance.links"));
    }
    s.dRef = doc.num(oa, "d_ref_m", s.dRef, "obstacle_avoidance");
    s.buffer = doc.num(oa, "buffer_m", s.buffer, "obstacle_avoidance");
    s.kp = doc.num(oa, "kp", s.kp, "obstacle_avoidance");
    s.kv = doc.num(oa, "kv", s.kv, "obstacle_avoidance");
    s.profile = doc.profile(oa, "obstacle_avoidance");
    enabled = doc.get<bool>(oa, "enabled", true, "obstacle_avoidance");
  }
  s.abrupt = opt.noTransition;
  try {
    out.collision = std::make_shared<CollisionModel>(robot, links);
  } catch (const std::invalid_argument& ex) {
    doc.fail(oa && oa["links"] ? oa["links"] : on, "obstacle_avoidance.links", ex.what());
  }
  for (const auto& o : out.list)
    for (int g = 0; g < out.collision->size(); ++g) out.watch.push_back(out.collision->query(g, o));
  if (!enabled || opt.noAvoidance) return out;
  for (const auto& o : out.list)
    for (int g = 0; g < out.collision->size(); ++g) {
      try {
        out.tasks.push_back(std::make_shared<ObstacleTask>("avoid_" + out.collision->name(g) + "_" + o->name(), robot,
                                                           out.collision, g, o, s));
      } catch (const std::invalid_argument& ex) {
        doc.fail(oa ? oa : on, "obstacle_avoidance", ex.what());
      }
    }
  return out;
}

}  // namespace

namespace {
std::string readScenario(const std::string& path);
RunSummary runChecked(const std::string& path, const std::string& text, const RunOptions& opt);
}  // namespace

// Every field is checked where it is read; a YAML error that still escapes
// (a key asked of a scalar deep in the file, found by make fuzz) becomes a
// ScenarioError with its line too.
RunSummary runScenario(const std::string& path, const RunOptions& opt) {
  const std::string text = readScenario(path);
  return runScenarioText(text, path, opt);
}

RunSummary runScenarioText(const std::string& text, const std::string& label, const RunOptions& opt) {
  try {
    return runChecked(label, text, opt);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(label + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

namespace {
// The file's text, refused at once when it is too big or too deeply nested.
std::string readScenario(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ScenarioError(path + ": is a directory, not a scenario file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path + ": cannot open file");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxFileBytes)
    throw ScenarioError(path + ": " + std::to_string(size) + " bytes; scenario files are limited to " +
                        std::to_string(kMaxFileBytes) + " bytes");
  std::ostringstream all;
  all << in.rdbuf();
  return all.str();
}

RunSummary runChecked(const std::string& path, const std::string& text, const RunOptions& opt) {
  Doc doc{path};
  YAML::Node root;
  {
    if (text.size() > kMaxFileBytes)
      throw ScenarioError(path + ": " + std::to_string(text.size()) + " bytes; scenario files are limited to " +
                          std::to_string(kMaxFileBytes) + " bytes");
    int depth = 0, line = 1;
    char quote = 0;
    for (const char c : text) {
      if (c == '\n') ++line;
      if (quote) {
        if (c == quote) quote = 0;
        continue;
      }
      if (c == '"' || c == '\'') quote = c;
      else if (c == '[' || c == '{') {
        if (++depth > kMaxNesting)
          throw ScenarioError(path + ":" + std::to_string(line) + ": nested deeper than " + std::to_string(kMaxNesting) +
                              " levels of brackets");
      } else if ((c == ']' || c == '}') && depth > 0) {
        --depth;
      }
    }
  }
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(path + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) throw ScenarioError(path + ": expected a mapping at the top level");
  doc.only(root, "", {"name", "robot", "rate_hz", "duration", "initial_q_deg", "solver", "damping", "formulation",
                      "tasks", "stack", "joint_limits", "joint_bounds", "obstacles", "obstacle_avoidance",
                      "transitions"});

  const std::string scenarioName = doc.get<std::string>(root, "name", std::filesystem::path(path).stem().string(), "");
  const std::string robotName = doc.as<std::string>(doc.req(root, "robot", ""), "robot");
  RobotModel robot = [&] {
    try {
      return RobotModel::load(robotName);
    } catch (const std::invalid_argument& e) {
      doc.fail(root["robot"], "robot", e.what());
    }
  }();
  const int nv = robot.nv();
  const double rate = doc.num(root, "rate_hz", 2000.0, "");
  if (!(rate > 0) || !std::isfinite(rate)) doc.fail(root["rate_hz"], "rate_hz", "must be finite and > 0");
  const double dt = 1.0 / rate;
  const double duration = doc.number(doc.req(root, "duration", ""), "duration");
  if (!(duration > 0)) doc.fail(root["duration"], "duration", "must be > 0");
  // Joint angles in degrees, one per 1-dof joint (a continuous joint's too:
  // q holds its (cos, sin)); q0 from them.
  const std::vector<JointInfo> jointInfo = robot.joints();
  for (const JointInfo& j : jointInfo)
    if (j.nv != 1)
      doc.fail(root["robot"], "robot", "joint '" + j.name + "' has " + std::to_string(j.nv) +
                                           " degrees of freedom; `hqp run` takes robots with 1-dof joints only");
  Eigen::VectorXd angles0 = Eigen::VectorXd::Zero(nv), q0 = robot.neutral();
  if (root["initial_q_deg"]) {
    angles0 = doc.vector(root["initial_q_deg"], "initial_q_deg (degrees, one per joint)", nv) * kDeg;
    robot.fromAngles(angles0, q0);
  }
  if (duration * rate > static_cast<double>(kMaxTicks))
    doc.fail(root["duration"], "duration", "duration x rate_hz = " + std::to_string(std::llround(duration * rate)) +
                                               " ticks; `hqp run` runs at most " + std::to_string(kMaxTicks) +
                                               " (its log would not fit)");
  const std::string solver = doc.get<std::string>(root, "solver", defaultSolverName(), "");
  const double damping = doc.num(root, "damping", 0.0, "");
  if (!(damping >= 0.0) || !std::isfinite(damping)) doc.fail(root["damping"], "damping", "must be finite and >= 0");
  TransitionStack::SolverFactory factory;
  try {
    SolverSettings settings;
    settings.setDamping(damping);
    factory = solverFactory(solver, settings);
  } catch (const std::invalid_argument& e) {
    doc.fail(root["solver"], "solver", e.what());
  }
  const std::string formulation = doc.get<std::string>(root, "formulation", "inverse_dynamics", "");
  if (formulation != "inverse_dynamics")
    doc.fail(root["formulation"], "formulation", "only inverse_dynamics is supported by `hqp run` so far");

  // ---------------------------------------------------------------- tasks
  std::vector<TaskEntry> tasks;
  auto findTask = [&](const std::string& name, const YAML::Node& where, const std::string& field) -> TaskEntry& {
    for (auto& t : tasks)
      if (t.name == name) return t;
    doc.fail(where, field, "unknown task '" + name + "'");
  };
  const YAML::Node tnode = doc.req(root, "tasks", "");
  if (!tnode.IsSequence()) doc.fail(tnode, "tasks", "expected a list");
  for (std::size_t i = 0; i < tnode.size(); ++i) {
    const YAML::Node t = tnode[i];
    const std::string where = "tasks[" + std::to_string(i) + "]";
    TaskEntry e;
    e.name = doc.as<std::string>(doc.req(t, "name", where), where + ".name");
    for (const auto& other : tasks)
      if (other.name == e.name) doc.fail(t["name"], where + ".name", "task '" + e.name + "' defined twice");
    const std::string type = doc.as<std::string>(doc.req(t, "type", where), where + ".type");
    if (type == "frame") doc.only(t, where, {"name", "type", "frame", "mode", "kp", "kd", "motion", "singularity"});
    else if (type == "joints") doc.only(t, where, {"name", "type", "joints", "kp", "kd", "offset_deg", "singularity"});
    const double kp = doc.num(t, "kp", 100.0, where), kd = doc.num(t, "kd", 20.0, where);
    try {
      if (type == "frame") {
        const std::string mode = doc.get<std::string>(t, "mode", "full", where);
        const FrameTaskMode m = mode == "full" ? FrameTaskMode::Full
                                : mode == "position" ? FrameTaskMode::Position
                                : mode == "orientation" ? FrameTaskMode::Orientation
                                : (doc.fail(t["mode"], where + ".mode", "expected full, position or orientation"),
                                   FrameTaskMode::Full);
        e.frame = std::make_shared<FrameTask>(e.name, robot, doc.as<std::string>(doc.req(t, "frame", where), where + ".frame"), m);
        e.frame->setGains(kp, kd);
        e.task = e.frame;
        if (const YAML::Node mv = t["motion"]) {
          Motion mo;
          const std::string mw = where + ".motion";
          doc.only(mv, mw, {"offset_m", "ellipse_m", "cycles", "start", "duration", "profile"});
          if (const YAML::Node el = mv["ellipse_m"]) {
            const Eigen::VectorXd ab = doc.vector(el, mw + ".ellipse_m", 2);
            mo.ellipse = true;
            mo.a = ab[0];
            mo.b = ab[1];
            mo.cycles = doc.num(mv, "cycles", 1.0, mw);
            if (!(mo.cycles > 0)) doc.fail(mv, mw + ".cycles", "must be > 0");
            if (mv["offset_m"]) doc.fail(mv, mw, "give either offset_m or ellipse_m, not both");
          } else {
            mo.offset = doc.vector(doc.req(mv, "offset_m", mw), mw + ".offset_m", 3);
          }
          mo.start = doc.num(mv, "start", 0.0, where + ".motion");
          mo.duration = doc.num(mv, "duration", 1.0, where + ".motion");
          if (!(mo.duration > 0)) doc.fail(mv, where + ".motion.duration", "must be > 0");
          mo.profile = mv["profile"] ? doc.profile(mv, where + ".motion") : Profile::Quintic;
          e.motion = mo;
        }
      } else if (type == "joints") {
        std::vector<std::string> joints;
        if (const YAML::Node j = t["joints"]) {
          if (!j.IsSequence()) doc.fail(j, where + ".joints", "expected a list of joint names");
          for (std::size_t k = 0; k < j.size(); ++k) joints.push_back(doc.as<std::string>(j[k], where + ".joints"));
        }
        auto jt = std::make_shared<JointTask>(e.name, robot, joints);
        jt->setGains(kp, kd);
        Eigen::VectorXd ref(jt->dim());
        for (int k = 0; k < jt->dim(); ++k) ref[k] = angles0[jt->indicesV()[k]];
        if (const YAML::Node off = t["offset_deg"]) ref += doc.vector(off, where + ".offset_deg", jt->dim()) * kDeg;
        jt->setReference(ref);
        e.task = jt;
      } else {
        doc.fail(t["type"], where + ".type", "unknown task type '" + type + "' (expected frame or joints)");
      }
      e.parts = {e.task};
      if (const YAML::Node sg = t["singularity"]) {
        // Paper eq. 20-22: the task's singular direction, removed as the manipulability falls.
        doc.only(sg, where + ".singularity", {"w_off", "w_on", "profile"});
        SingularitySettings ss;
        ss.wOff = doc.num(sg, "w_off", ss.wOff, where + ".singularity");
        ss.wOn = doc.num(sg, "w_on", ss.wOn, where + ".singularity");
        ss.profile = doc.profile(sg, where + ".singularity");
        ss.abrupt = opt.noTransition;
        e.split = std::make_shared<SingularitySplit>(e.task, ss);
        e.parts = {std::make_shared<SingularityPartTask>(e.name + "_ns", robot, e.split, false)};
        e.singular = std::make_shared<SingularityPartTask>(e.name + "_s", robot, e.split, true);
        e.parts.push_back(e.singular);
      }
    } catch (const std::invalid_argument& ex) {
      doc.fail(t, where, ex.what());
    }
    tasks.push_back(std::move(e));
  }

  // ---------------------------------------------------------------- the stack
  std::vector<StackLevel> levels;
  std::vector<std::pair<std::shared_ptr<Task>, int>> singularParts;  // and their level
  std::vector<std::vector<std::string>> planStack;  // the stack by task name, for the request plan
  const YAML::Node snode = doc.req(root, "stack", "");
  if (!snode.IsSequence()) doc.fail(snode, "stack", "expected a list of levels (lists of task names)");
  for (std::size_t k = 0; k < snode.size(); ++k) {
    StackLevel lv;
    const YAML::Node l = snode[k];
    const std::string where = "stack[" + std::to_string(k) + "]";
    if (!l.IsSequence()) doc.fail(l, where, "expected a list of task names");
    if (l.size() == 0) doc.fail(l, where, "a level needs at least one task");
    for (std::size_t j = 0; j < l.size(); ++j) {
      const std::string name = doc.as<std::string>(l[j], where);
      if (levelOfName(planStack, name) >= 0) doc.fail(l[j], where, "task '" + name + "' appears twice in the stack");
      if (j == 0) planStack.emplace_back();
      planStack.back().push_back(name);
      const TaskEntry& e = findTask(name, l[j], where);
      lv.push_back(e.parts.front());
      if (e.singular) singularParts.emplace_back(e.singular, static_cast<int>(k));
    }
    levels.push_back(lv);
  }
  // The URDF's joint position and velocity limits as the level below the
  // torque limits (JointBounds), unless the scenario turns them off.
  IdSettings ids;
  ids.period = dt;
  if (const YAML::Node jb = root["joint_bounds"]) {
    doc.only(jb, "joint_bounds", {"enabled", "position", "velocity", "braking_share", "min_braking",
                                  "velocity_horizon", "position_horizon", "position_margin_deg", "return_speed"});
    JointBoundSettings& b = ids.jointBounds;
    const bool enabled = doc.get<bool>(jb, "enabled", true, "joint_bounds");
    b.position = enabled && doc.get<bool>(jb, "position", true, "joint_bounds");
    b.velocity = enabled && doc.get<bool>(jb, "velocity", true, "joint_bounds");
    b.brakingShare = doc.num(jb, "braking_share", b.brakingShare, "joint_bounds");
    b.minBraking = doc.num(jb, "min_braking", b.minBraking, "joint_bounds");
    b.velocityHorizon = doc.num(jb, "velocity_horizon", b.velocityHorizon, "joint_bounds");
    b.positionHorizon = doc.num(jb, "position_horizon", b.positionHorizon, "joint_bounds");
    b.positionMargin = doc.num(jb, "position_margin_deg", b.positionMargin / kDeg, "joint_bounds") * kDeg;
    b.returnSpeed = doc.num(jb, "return_speed", b.returnSpeed, "joint_bounds");
    try {
      JointBounds(robot, b, Order::Acceleration);
    } catch (const std::invalid_argument& e) {
      doc.fail(jb, "joint_bounds", e.what());
    }
  }
  if (opt.noJointBounds) ids.jointBounds.position = ids.jointBounds.velocity = false;
  InverseDynamics id(robot, levels, factory, ids);
  for (const auto& [part, level] : singularParts) id.insertStateDriven(part, level, false);
  // The avoidance tasks (joint limits, obstacles) share one level at the top.
  std::vector<std::shared_ptr<Task>> top;
  auto addTop = [&](const std::shared_ptr<Task>& task) {
    id.insertStateDriven(task, 0, top.empty());
    top.push_back(task);
  };

  // Joint-limit avoidance: a state-driven task per joint, on one level at the
  // top; joints without position limits (continuous ones) are skipped.
  std::vector<std::shared_ptr<JointLimitTask>> limits;
  std::vector<std::string> limitsSkipped;
  if (const YAML::Node jl = root["joint_limits"]) {
    doc.only(jl, "joint_limits", {"buffer_deg", "kp", "kv", "limits_deg"});
    JointLimitSettings s;
    s.buffer = doc.num(jl, "buffer_deg", 5.0, "joint_limits") * kDeg;
    s.kp = doc.num(jl, "kp", s.kp, "joint_limits");
    s.kv = doc.num(jl, "kv", s.kv, "joint_limits");
    s.abrupt = opt.noTransition;
    const YAML::Node ov = jl["limits_deg"];
    if (ov && !ov.IsMap()) doc.fail(ov, "joint_limits.limits_deg", "expected a mapping of joint names to [lower, upper]");
    const std::vector<JointInfo> joints = robot.joints();
    if (ov)
      for (const auto& kv : ov) {
        const std::string name = doc.as<std::string>(kv.first, "joint_limits.limits_deg");
        const auto it = std::find_if(joints.begin(), joints.end(), [&](const JointInfo& j) { return j.name == name; });
        if (it == joints.end()) {
          std::string all;
          for (const auto& j : joints) all += (all.empty() ? "" : ", ") + j.name;
          doc.fail(kv.first, "joint_limits.limits_deg", "unknown joint '" + name + "' (joints: " + all + ")");
        }
      }
    for (const JointInfo& j : joints) {
      double lo = JointLimitTask::kInfinity, up = JointLimitTask::kInfinity;
      const bool given = ov && ov[j.name];
      if (given) {
        const Eigen::VectorXd b = doc.vector(ov[j.name], "joint_limits.limits_deg." + j.name, 2);
        lo = b[0] * kDeg;
        up = b[1] * kDeg;
      }
      if (j.nv != 1 || (!given && (j.continuous() || !std::isfinite(robot.positionLower()[j.idxQ]) ||
                                    !std::isfinite(robot.positionUpper()[j.idxQ])))) {
        limitsSkipped.push_back(j.name);
        continue;
      }
      try {
        limits.push_back(std::make_shared<JointLimitTask>("limit_" + j.name, robot, j.name, s, lo, up));
      } catch (const std::invalid_argument& ex) {
        doc.fail(given ? ov[j.name] : jl, given ? "joint_limits.limits_deg." + j.name : "joint_limits", ex.what());
      }
      addTop(limits.back());
    }
  }

  // Obstacles, and one avoidance task per (link geometry, obstacle) pair.
  Obstacles obstacles = loadObstacles(doc, root, robot, opt);
  for (const auto& task : obstacles.tasks) addTop(task);

  // ---------------------------------------------------------------- timed requests
  // Each request checked where it stands, then the plan replayed in order
  // (queued requests start in order): the stack each one will see.
  std::vector<Request> requests;
  std::vector<YAML::Node> requestNodes;
  if (const YAML::Node rn = root["transitions"]) {
    if (!rn.IsSequence()) doc.fail(rn, "transitions", "expected a list of requests");
    for (std::size_t i = 0; i < rn.size(); ++i) {
      const YAML::Node r = rn[i];
      const std::string where = "transitions[" + std::to_string(i) + "]";
      Request q;
      q.line = r.Mark().line + 1;
      q.where = where;
      q.type = doc.as<std::string>(doc.req(r, "type", where), where + ".type");
      if (q.type == "reorder") doc.only(r, where, {"at", "type", "duration", "profile", "order"});
      else if (q.type == "insert") doc.only(r, where, {"at", "type", "duration", "profile", "task", "level", "new_level"});
      else if (q.type == "remove") doc.only(r, where, {"at", "type", "duration", "profile", "task"});
      else if (q.type == "replace") doc.only(r, where, {"at", "type", "duration", "profile", "task", "with"});
      else doc.fail(r["type"], where + ".type", "unknown request '" + q.type + "' (insert, remove, replace, reorder)");
      q.at = doc.number(doc.req(r, "at", where), where + ".at");
      if (q.at < 0.0 || q.at >= duration)
        doc.fail(r["at"], where + ".at", "must be within [0, " + std::to_string(duration) + ") s, the run's duration");
      const double d = doc.num(r, "duration", 1.0, where);
      if (d < 0.0) doc.fail(r["duration"], where + ".duration", "must be >= 0");
      q.duration = opt.noTransition ? 0.0 : d;
      q.profile = doc.profile(r, where);
      q.tick = std::lround(q.at * rate);
      if (q.type == "reorder") {
        const YAML::Node o = doc.req(r, "order", where);
        if (!o.IsSequence()) doc.fail(o, where + ".order", "expected a list of levels (lists of task names)");
        for (std::size_t k = 0; k < o.size(); ++k) {
          if (!o[k].IsSequence() || o[k].size() == 0)
            doc.fail(o[k], where + ".order[" + std::to_string(k) + "]", "expected a non-empty list of task names");
          std::vector<std::string> lv;
          for (std::size_t j = 0; j < o[k].size(); ++j) {
            const std::string name = doc.as<std::string>(o[k][j], where + ".order");
            findTask(name, o[k][j], where + ".order");
            lv.push_back(name);
          }
          q.order.push_back(lv);
        }
      } else {
        q.task = doc.as<std::string>(doc.req(r, "task", where), where + ".task");
        if (findTask(q.task, r["task"], where + ".task").singular)
          doc.fail(r["task"], where + ".task", "a split task (singularity) can be reordered, not " + q.type + "d");
        q.level = doc.get<int>(r, "level", 0, where);
        q.newLevel = doc.get<bool>(r, "new_level", true, where);
        if (q.type == "replace") {
          q.other = doc.as<std::string>(doc.req(r, "with", where), where + ".with");
          if (findTask(q.other, r["with"], where + ".with").singular)
            doc.fail(r["with"], where + ".with", "a split task (singularity) cannot replace another");
        }
      }
      requests.push_back(q);
      requestNodes.push_back(r);
    }
  }
  std::vector<std::size_t> planOrder(requests.size());
  for (std::size_t i = 0; i < planOrder.size(); ++i) planOrder[i] = i;
  std::stable_sort(planOrder.begin(), planOrder.end(),
                   [&](std::size_t a, std::size_t b) { return requests[a].tick < requests[b].tick; });
  {
    auto holds = [&](const std::string& name) { return levelOfName(planStack, name) >= 0; };
    auto shown = [&] {
      std::string out = "[";
      for (std::size_t k = 0; k < planStack.size(); ++k) {
        out += k ? ", [" : "[";
        for (std::size_t j = 0; j < planStack[k].size(); ++j) out += (j ? ", " : "") + planStack[k][j];
        out += "]";
      }
      return out + "]";
    };
    for (std::size_t i : planOrder) {
      const Request& q = requests[i];
      const YAML::Node& r = requestNodes[i];
      const std::string where = "transitions[" + std::to_string(i) + "]";
      const std::string then = "; the stack then holds " + shown();
      if (q.type == "insert") {
        if (holds(q.task)) doc.fail(r["task"], where + ".task", "task '" + q.task + "' is already in the stack" + then);
        const int top = static_cast<int>(planStack.size()) - (q.newLevel ? 0 : 1);
        if (q.level < 0 || q.level > top)
          doc.fail(r["level"] ? r["level"] : r, where + ".level",
                   "level " + std::to_string(q.level) + " out of range [0, " + std::to_string(top) + "]" + then);
        if (q.newLevel) planStack.insert(planStack.begin() + q.level, std::vector<std::string>{q.task});
        else planStack[q.level].push_back(q.task);
      } else if (q.type == "remove" || q.type == "replace") {
        if (!holds(q.task)) doc.fail(r["task"], where + ".task", "task '" + q.task + "' is not in the stack" + then);
        if (q.type == "replace" && holds(q.other))
          doc.fail(r["with"], where + ".with", "task '" + q.other + "' is already in the stack" + then);
        for (auto it = planStack.begin(); it != planStack.end(); ++it) {
          auto pos = std::find(it->begin(), it->end(), q.task);
          if (pos == it->end()) continue;
          if (q.type == "replace") {
            *pos = q.other;
          } else {
            it->erase(pos);
            if (it->empty()) planStack.erase(it);
          }
          break;
        }
        if (planStack.empty()) doc.fail(r, where, "removes the last task of the stack");
      } else {
        std::vector<std::string> have, want;
        for (const auto& lv : planStack) have.insert(have.end(), lv.begin(), lv.end());
        for (const auto& lv : q.order) want.insert(want.end(), lv.begin(), lv.end());
        std::sort(have.begin(), have.end());
        std::sort(want.begin(), want.end());
        if (have != want)
          doc.fail(r["order"], where + ".order", "must hold exactly the tasks of the stack, once each" + then);
        // A split task's singular part is state-driven: it cannot rise with
        // the reorder, so a split task keeps its rank.
        for (const std::string& a : have) {
          if (!findTask(a, r, where).singular) continue;
          for (const std::string& b : have) {
            if (a == b) continue;
            const int before = levelOfName(planStack, a) - levelOfName(planStack, b),
                      after = levelOfName(q.order, a) - levelOfName(q.order, b);
            if ((before > 0) != (after > 0) || (before == 0) != (after == 0))
              doc.fail(r["order"], where + ".order",
                       "task '" + a + "' is split against singularities and keeps its rank in a reorder; here it "
                       "would move against '" + b + "'" + then);
          }
        }
        planStack = q.order;
      }
    }
  }
  std::vector<Request> sorted;
  for (std::size_t i : planOrder) sorted.push_back(requests[i]);
  requests = sorted;

  // ---------------------------------------------------------------- run
  Plant plant(robot, q0, Eigen::VectorXd::Zero(nv), PlantSettings{dt});
  {
    RobotData d = robot.createData();
    robot.update(d, q0, Eigen::VectorXd::Zero(nv));
    for (auto& t : tasks)
      if (t.frame) {
        t.startPose = t.frame->currentAsReference(robot, d);
        t.frame->setReference(t.startPose);
      }
  }
  std::filesystem::create_directories(opt.outDir);
  std::ofstream csv(opt.outDir + "/log.csv");
  if (!csv) throw ScenarioError(opt.outDir + "/log.csv: cannot write");
  const TransitionStack& stack = id.transitions();
  csv << "time";
  for (int j = 0; j < nv; ++j) csv << ",q" << j + 1;
  for (int j = 0; j < nv; ++j) csv << ",dq" << j + 1;
  for (int j = 0; j < nv; ++j) csv << ",tau" << j + 1;
  for (int i = 0; i < stack.taskCount(); ++i) csv << ",beta_" << stack.taskName(i);
  for (const auto& t : tasks) csv << ",err_" << t.name;
  for (const auto& t : tasks)
    if (t.split) csv << ",manipulability_" << t.name;
  for (const auto& t : tasks)
    if (t.frame) csv << ",x_" << t.name << ",y_" << t.name << ",z_" << t.name << ",xd_" << t.name << ",yd_" << t.name
                     << ",zd_" << t.name;
  if (!obstacles.list.empty()) csv << ",obstacle_distance";
  csv << ",solve_us,qp_solves,status\n";

  const long ticks = std::lround((opt.duration > 0 ? std::min(opt.duration, duration) : duration) * rate);
  std::vector<long> dumpTicks;  // sorted; the problems of these ticks are written
  for (double at : opt.dumpAt) {
    if (!std::isfinite(at) || at < 0.0 || std::lround(at * rate) >= ticks)
      throw ScenarioError(path + ": --dump-at " + std::to_string(at) + " s is outside the run [0, " +
                          std::to_string(static_cast<double>(ticks) / rate) + ") s");
    dumpTicks.push_back(std::lround(at * rate));
  }
  std::sort(dumpTicks.begin(), dumpTicks.end());
  std::size_t nextDump = 0;
  std::vector<double> times, solves;
  times.reserve(ticks);
  solves.reserve(ticks);
  std::vector<double> errSq(tasks.size(), 0.0);
  Eigen::VectorXd peak = Eigen::VectorXd::Zero(nv), prevTau = Eigen::VectorXd::Zero(nv), angles = angles0, raw(nv);
  RunSummary sum;
  sum.scenario = scenarioName;
  std::size_t allocs = 0, next = 0;
  std::size_t requestAllocs = 0;  // in ticks that started a queued request (requests allocate)
  long waited = 0;                // requests that had to wait
  std::deque<double> queuedAt;    // when each waiting request was queued (they start in order)
  std::vector<double> waits;      // s, how long each request that waited did
  double minDistance = std::numeric_limits<double>::infinity();
  for (long k = 0; k < ticks; ++k) {
    const double t = k * dt;
    for (auto& e : tasks)
      if (e.motion) {
        Eigen::Vector3d dp, dv, da;
        motionAt(*e.motion, t, dp, dv, da);
        FrameReference ref = e.startPose;
        ref.position += dp;
        ref.velocity.head<3>() = dv;
        ref.acceleration.head<3>() = da;
        e.frame->setReference(ref);
      }
    while (next < requests.size() && requests[next].tick == k) {
      const Request& r = requests[next++];
      const int queuedBefore = stack.queuedRequests();
      try {
        if (r.type == "reorder") {
          std::vector<StackLevel> order;
          for (const auto& lv : r.order) {
            StackLevel l;
            for (const auto& name : lv) {
              const auto& parts = findTask(name, root, "transitions").parts;
              l.insert(l.end(), parts.begin(), parts.end());
            }
            order.push_back(l);
          }
          if (!top.empty()) order.insert(order.begin(), StackLevel(top.begin(), top.end()));
          id.reorder(order, t, r.duration, r.profile);
        } else if (r.type == "insert") {
          id.insert(findTask(r.task, root, "transitions").task, r.level + (top.empty() ? 0 : 1), r.newLevel, t,
                    r.duration, r.profile);
        } else if (r.type == "remove") {
          id.remove(*findTask(r.task, root, "transitions").task, t, r.duration, r.profile);
        } else {
          id.replace(*findTask(r.task, root, "transitions").task, findTask(r.other, root, "transitions").task, t,
                     r.duration, r.profile);
        }
      } catch (const std::exception& ex) {
        throw ScenarioError(path + ":" + std::to_string(r.line) + ": " + r.where + " (" + r.type + " at " +
                            std::to_string(r.at) + " s): " + ex.what());
      }
      if (stack.queuedRequests() > queuedBefore) {
        ++waited;
        queuedAt.push_back(t);
        if (opt.progress)
          std::printf("  %s t = %5.2f s  %s waits (%d queued)\n", scenarioName.c_str(), t, r.type.c_str(),
                      stack.queuedRequests());
      }
    }
    if (opt.allocations) opt.allocations->start();
    const auto t0 = std::chrono::steady_clock::now();
    SolveStatus st;
    try {
      st = id.step(plant.q(), plant.v(), t);
    } catch (const std::invalid_argument& ex) {  // rows the state made non-finite
      if (opt.allocations) opt.allocations->stop();
      throw RunError(path + ": the control step at t = " + std::to_string(t) + " s failed: " + ex.what());
    }
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    if (opt.allocations) (stack.tookUpQueue() ? requestAllocs : allocs) += opt.allocations->stop();
    while (static_cast<int>(queuedAt.size()) > stack.queuedRequests()) {  // started (or dropped) this tick
      waits.push_back(t - queuedAt.front());
      queuedAt.pop_front();
    }
    for (; nextDump < dumpTicks.size() && dumpTicks[nextDump] == k; ++nextDump) {
      std::ostringstream dir;
      dir << opt.outDir << "/problems/t=" << t;
      id.dumpProblems(dir.str());
    }
    times.push_back(us);
    solves.push_back(stack.qpSolves());
    if (st != SolveStatus::Optimal) ++sum.nonOptimalTicks;
    const Eigen::VectorXd& tau = id.torque();
    if (k > 0) sum.maxTorqueStep = std::max(sum.maxTorqueStep, (tau - prevTau).cwiseAbs().maxCoeff());
    prevTau = tau;
    sum.maxAbsTorque = std::max(sum.maxAbsTorque, tau.cwiseAbs().maxCoeff());
    robot.anglesOf(plant.q(), raw);  // continuous joints: unwrapped from the start angle, no 360° jumps
    for (int j = 0; j < nv; ++j)
      angles[j] = jointInfo[j].continuous() ? angles[j] + std::remainder(raw[j] - angles[j], 2.0 * kPi) : raw[j];
    peak = peak.cwiseMax(angles.cwiseAbs() / kDeg);
    csv << t;
    for (int j = 0; j < nv; ++j) csv << ',' << angles[j];
    for (int j = 0; j < nv; ++j) csv << ',' << plant.v()[j];
    for (int j = 0; j < nv; ++j) csv << ',' << tau[j];
    for (int i = 0; i < stack.taskCount(); ++i) csv << ',' << stack.beta(i);
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      const double e = tasks[i].task->error().norm();
      errSq[i] += e * e;
      csv << ',' << e;
    }
    for (const auto& e : tasks)
      if (e.split) csv << ',' << e.split->manipulability();
    for (const auto& e : tasks)
      if (e.frame) {
        const Eigen::Vector3d x = robot.framePose(id.data(), e.frame->frame()).translation,
                              xd = e.frame->reference().position;
        csv << ',' << x[0] << ',' << x[1] << ',' << x[2] << ',' << xd[0] << ',' << xd[1] << ',' << xd[2];
      }
    if (!obstacles.list.empty()) {
      const double dist = obstacles.minDistance(id.data(), t);  // the state step() just updated
      minDistance = std::min(minDistance, dist);
      csv << ',' << dist;
    }
    csv << ',' << us << ',' << stack.qpSolves() << ',' << toString(st) << '\n';
    if (!plant.step(tau)) throw RunError(path + ": the simulation diverged at t = " + std::to_string(t) + " s");
    if (opt.progress && k % static_cast<long>(rate) == 0)
      std::printf("  %s t = %5.2f s  max|tau| %7.2f N m  solve %6.1f us\n", scenarioName.c_str(), t,
                  tau.cwiseAbs().maxCoeff(), us);
  }
  sum.ticks = ticks;
  sum.solveMedianUs = percentile(times, 0.5);
  sum.solveP99Us = percentile(times, 0.99);
  sum.solveMaxUs = percentile(times, 1.0);
  sum.heapAllocationsPerTick = static_cast<double>(allocs) / static_cast<double>(ticks);
  sum.minObstacleDistance = minDistance;

  nlohmann::json js;
  js["scenario"] = scenarioName;
  js["robot"] = robot.name();
  js["rate_hz"] = rate;
  js["ticks"] = ticks;
  js["transition"] = !opt.noTransition;
  js["solver"] = solver;
  js["max_torque_step"] = sum.maxTorqueStep;
  js["max_abs_torque"] = sum.maxAbsTorque;
  js["peak_joint_deg"] = std::vector<double>(peak.data(), peak.data() + nv);
  {
    std::vector<std::string> names;  // the log's q1..qn, dq1.., tau1.. are these joints, in this order
    for (const JointInfo& j : jointInfo) names.push_back(j.name);
    js["joint_names"] = names;
  }
  {
    // The limits the run kept: the joint-limit tasks' (narrowed) ones, else the URDF's.
    nlohmann::json lim = nlohmann::json::array();
    for (const JointInfo& j : jointInfo)
      lim.push_back(j.continuous() ? nlohmann::json(nullptr)
                                   : nlohmann::json({robot.positionLower()[j.idxQ] / kDeg,
                                                     robot.positionUpper()[j.idxQ] / kDeg}));
    for (const auto& l : limits) lim[l->jointIndex()] = {l->lowerLimit() / kDeg, l->upperLimit() / kDeg};
    js["joint_limits_deg"] = lim;
    js["joint_limit_tasks"] = !limits.empty();
    js["joint_limit_tasks_skipped"] = limitsSkipped;  // joints without position limits
    js["joint_bounds"] = {{"position", ids.jointBounds.position},
                          {"velocity", ids.jointBounds.velocity},
                          {"joints_without_position_bound", id.jointBounds().withoutPositionBound()},
                          {"joints_without_velocity_bound", id.jointBounds().withoutVelocityBound()}};
  }
  if (obstacles.list.empty()) {
    js["min_obstacle_distance_m"] = nullptr;
  } else {
    js["min_obstacle_distance_m"] = minDistance;
    js["obstacle_d_ref_m"] = obstacles.settings.dRef;
    js["obstacle_avoidance"] = !obstacles.tasks.empty();
    js["collision"] = minDistance < 0.0;
  }
  nlohmann::json rms;
  for (std::size_t i = 0; i < tasks.size(); ++i) rms[tasks[i].name] = std::sqrt(errSq[i] / static_cast<double>(ticks));
  js["task_error_rms"] = rms;
  js["solve_time_us"] = {{"median", sum.solveMedianUs}, {"p99", sum.solveP99Us}, {"max", sum.solveMaxUs}};
  js["solves_per_tick"] = {{"median", percentile(solves, 0.5)}, {"max", percentile(solves, 1.0)}};
  js["heap_allocations_per_tick"] = opt.allocations ? nlohmann::json(sum.heapAllocationsPerTick) : nlohmann::json(nullptr);
  js["non_optimal_ticks"] = sum.nonOptimalTicks;
  js["requests_waited"] = waited;  // queued: a request that could not start at once starts later, in order
  js["requests_dropped"] = stack.droppedRequests();
  js["request_waits_s"] = waits;  // of those that waited, until they started
  js["requests_queued_at_end"] = stack.queuedRequests();
  js["transitions_running_at_end"] = stack.busy();
  js["request_start_allocations"] = opt.allocations ? nlohmann::json(requestAllocs) : nlohmann::json(nullptr);
  // (a name from the file name may not be UTF-8: replaced, not thrown)
  std::ofstream(opt.outDir + "/summary.json") << js.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  return sum;
}

}  // namespace

}  // namespace hqp
