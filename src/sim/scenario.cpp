#include "hqp/sim/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/formulations/inverse-kinematics.hpp"
#include "hqp/sim/plant.hpp"
#include "hqp/solvers/backends.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-limit-task.hpp"
#include "hqp/tasks/joint-task.hpp"

namespace hqp {

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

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
      return n.as<T>();
    } catch (const YAML::Exception&) {
      fail(n, field, "has the wrong type");
    }
  }
  template <class T>
  T get(const YAML::Node& parent, const std::string& key, const T& def, const std::string& where) const {
    const YAML::Node n = parent[key];
    return n ? as<T>(n, where.empty() ? key : where + "." + key) : def;
  }
  double number(const YAML::Node& n, const std::string& field) const {
    const double v = as<double>(n, field);
    if (!std::isfinite(v)) fail(n, field, "is not finite");
    return v;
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

// A frame task's reference: the start pose plus an offset reached along a profile.
struct Motion {
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  double start = 0.0, duration = 1.0;
  Profile profile = Profile::Quintic;
};

struct TaskEntry {
  std::string name;
  std::shared_ptr<Task> task;
  std::shared_ptr<FrameTask> frame;  // set for frame tasks
  std::optional<Motion> motion;
  FrameReference startPose;
};

struct Request {
  double at = 0.0, duration = 1.0;
  Profile profile = Profile::Cubic;
  std::string type;
  std::vector<std::vector<std::string>> order;  // reorder
  std::string task, other;                      // insert/remove/replace
  int level = 0;
  bool newLevel = true;
  long tick = 0;
};

double curvature(Profile p, double s) {
  const double h = 1e-5;
  return (shapeSlope(p, std::min(1.0, s + h)) - shapeSlope(p, std::max(0.0, s - h))) /
         (std::min(1.0, s + h) - std::max(0.0, s - h));
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))];
}

}  // namespace

RunSummary runScenario(const std::string& path, const RunOptions& opt) {
  Doc doc{path};
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ScenarioError(path + ": cannot open file");
  } catch (const YAML::Exception& e) {
    throw ScenarioError(path + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) throw ScenarioError(path + ": expected a mapping at the top level");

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
  const double rate = doc.get<double>(root, "rate_hz", 2000.0, "");
  if (!(rate > 0)) doc.fail(root["rate_hz"], "rate_hz", "must be > 0");
  const double dt = 1.0 / rate;
  const double duration = doc.number(doc.req(root, "duration", ""), "duration");
  if (!(duration > 0)) doc.fail(root["duration"], "duration", "must be > 0");
  const Eigen::VectorXd q0 = root["initial_q_deg"] ? Eigen::VectorXd(doc.vector(root["initial_q_deg"], "initial_q_deg", robot.nq()) * kDeg)
                                                   : robot.neutral();
  const std::string solver = doc.get<std::string>(root, "solver", defaultSolverName(), "");
  TransitionStack::SolverFactory factory;
  try {
    factory = solverFactory(solver);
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
    const double kp = doc.get<double>(t, "kp", 100.0, where), kd = doc.get<double>(t, "kd", 20.0, where);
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
          mo.offset = doc.vector(doc.req(mv, "offset_m", where + ".motion"), where + ".motion.offset_m", 3);
          mo.start = doc.get<double>(mv, "start", 0.0, where + ".motion");
          mo.duration = doc.get<double>(mv, "duration", 1.0, where + ".motion");
          if (!(mo.duration > 0)) doc.fail(mv, where + ".motion.duration", "must be > 0");
          mo.profile = mv["profile"] ? doc.profile(mv, where + ".motion") : Profile::Quintic;
          e.motion = mo;
        }
      } else if (type == "joints") {
        std::vector<std::string> joints;
        if (const YAML::Node j = t["joints"])
          for (std::size_t k = 0; k < j.size(); ++k) joints.push_back(doc.as<std::string>(j[k], where + ".joints"));
        auto jt = std::make_shared<JointTask>(e.name, robot, joints);
        jt->setGains(kp, kd);
        Eigen::VectorXd ref(jt->dim());
        for (int k = 0; k < jt->dim(); ++k) ref[k] = q0[jt->indicesQ()[k]];
        if (const YAML::Node off = t["offset_deg"]) ref += doc.vector(off, where + ".offset_deg", jt->dim()) * kDeg;
        jt->setReference(ref);
        e.task = jt;
      } else {
        doc.fail(t["type"], where + ".type", "unknown task type '" + type + "' (expected frame or joints)");
      }
    } catch (const std::invalid_argument& ex) {
      doc.fail(t, where, ex.what());
    }
    tasks.push_back(std::move(e));
  }

  // ---------------------------------------------------------------- the stack
  std::vector<StackLevel> levels;
  const YAML::Node snode = doc.req(root, "stack", "");
  if (!snode.IsSequence()) doc.fail(snode, "stack", "expected a list of levels (lists of task names)");
  for (std::size_t k = 0; k < snode.size(); ++k) {
    StackLevel lv;
    const YAML::Node l = snode[k];
    const std::string where = "stack[" + std::to_string(k) + "]";
    if (!l.IsSequence()) doc.fail(l, where, "expected a list of task names");
    for (std::size_t j = 0; j < l.size(); ++j)
      lv.push_back(findTask(doc.as<std::string>(l[j], where), l[j], where).task);
    levels.push_back(lv);
  }
  InverseDynamics id(robot, levels, factory);

  // Joint-limit avoidance: a state-driven task per joint, on one level at the top.
  std::vector<std::shared_ptr<JointLimitTask>> limits;
  if (const YAML::Node jl = root["joint_limits"]) {
    JointLimitSettings s;
    s.buffer = doc.get<double>(jl, "buffer_deg", 5.0, "joint_limits") * kDeg;
    s.kp = doc.get<double>(jl, "kp", s.kp, "joint_limits");
    s.kv = doc.get<double>(jl, "kv", s.kv, "joint_limits");
    s.abrupt = opt.noTransition;
    const auto names = robot.jointNames();
    for (std::size_t j = 0; j < names.size(); ++j) {
      double lo = JointLimitTask::kInfinity, up = JointLimitTask::kInfinity;
      if (const YAML::Node ov = jl["limits_deg"]; ov && ov[names[j]]) {
        const Eigen::VectorXd b = doc.vector(ov[names[j]], "joint_limits.limits_deg." + names[j], 2);
        lo = b[0] * kDeg;
        up = b[1] * kDeg;
      }
      try {
        limits.push_back(std::make_shared<JointLimitTask>("limit_" + names[j], robot, names[j], s, lo, up));
      } catch (const std::invalid_argument& ex) {
        doc.fail(jl, "joint_limits", ex.what());
      }
      id.insertStateDriven(limits.back(), 0, j == 0);
    }
  }

  // ---------------------------------------------------------------- timed requests
  std::vector<Request> requests;
  if (const YAML::Node rn = root["transitions"]) {
    for (std::size_t i = 0; i < rn.size(); ++i) {
      const YAML::Node r = rn[i];
      const std::string where = "transitions[" + std::to_string(i) + "]";
      Request q;
      q.at = doc.number(doc.req(r, "at", where), where + ".at");
      q.duration = opt.noTransition ? 0.0 : doc.get<double>(r, "duration", 1.0, where);
      q.profile = doc.profile(r, where);
      q.type = doc.as<std::string>(doc.req(r, "type", where), where + ".type");
      q.tick = std::lround(q.at * rate);
      if (q.type == "reorder") {
        const YAML::Node o = doc.req(r, "order", where);
        for (std::size_t k = 0; k < o.size(); ++k) {
          std::vector<std::string> lv;
          for (std::size_t j = 0; j < o[k].size(); ++j) {
            const std::string name = doc.as<std::string>(o[k][j], where + ".order");
            findTask(name, o[k][j], where + ".order");
            lv.push_back(name);
          }
          q.order.push_back(lv);
        }
      } else if (q.type == "insert" || q.type == "remove" || q.type == "replace") {
        q.task = doc.as<std::string>(doc.req(r, "task", where), where + ".task");
        findTask(q.task, r["task"], where + ".task");
        q.level = doc.get<int>(r, "level", 0, where);
        q.newLevel = doc.get<bool>(r, "new_level", true, where);
        if (q.type == "replace") {
          q.other = doc.as<std::string>(doc.req(r, "with", where), where + ".with");
          findTask(q.other, r["with"], where + ".with");
        }
      } else {
        doc.fail(r["type"], where + ".type", "unknown request '" + q.type + "' (insert, remove, replace, reorder)");
      }
      requests.push_back(q);
    }
  }
  std::sort(requests.begin(), requests.end(), [](const Request& a, const Request& b) { return a.tick < b.tick; });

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
  csv << ",solve_us,qp_solves,status\n";

  const long ticks = std::lround((opt.duration > 0 ? std::min(opt.duration, duration) : duration) * rate);
  std::vector<double> times, solves;
  times.reserve(ticks);
  solves.reserve(ticks);
  std::vector<double> errSq(tasks.size(), 0.0);
  Eigen::VectorXd peak = Eigen::VectorXd::Zero(nv), prevTau = Eigen::VectorXd::Zero(nv);
  RunSummary sum;
  sum.scenario = scenarioName;
  std::size_t allocs = 0, next = 0;
  for (long k = 0; k < ticks; ++k) {
    const double t = k * dt;
    for (auto& e : tasks)
      if (e.motion) {
        const Motion& m = *e.motion;
        const double s = std::clamp((t - m.start) / m.duration, 0.0, 1.0);
        const bool moving = t > m.start && t < m.start + m.duration;
        FrameReference ref = e.startPose;
        ref.position += m.offset * shape(m.profile, s);
        ref.velocity.head<3>() = moving ? Eigen::Vector3d(m.offset * shapeSlope(m.profile, s) / m.duration)
                                        : Eigen::Vector3d::Zero();
        ref.acceleration.head<3>() = moving ? Eigen::Vector3d(m.offset * curvature(m.profile, s) / (m.duration * m.duration))
                                            : Eigen::Vector3d::Zero();
        e.frame->setReference(ref);
      }
    while (next < requests.size() && requests[next].tick == k) {
      const Request& r = requests[next++];
      try {
        if (r.type == "reorder") {
          std::vector<StackLevel> order;
          for (const auto& lv : r.order) {
            StackLevel l;
            for (const auto& name : lv) l.push_back(findTask(name, root, "transitions").task);
            order.push_back(l);
          }
          if (!limits.empty()) order.insert(order.begin(), StackLevel(limits.begin(), limits.end()));
          id.reorder(order, t, r.duration, r.profile);
        } else if (r.type == "insert") {
          id.insert(findTask(r.task, root, "transitions").task, r.level + (limits.empty() ? 0 : 1), r.newLevel, t,
                    r.duration, r.profile);
        } else if (r.type == "remove") {
          id.remove(*findTask(r.task, root, "transitions").task, t, r.duration, r.profile);
        } else {
          id.replace(*findTask(r.task, root, "transitions").task, findTask(r.other, root, "transitions").task, t,
                     r.duration, r.profile);
        }
      } catch (const std::exception& ex) {
        throw ScenarioError(path + ": transition at " + std::to_string(r.at) + " s (" + r.type + "): " + ex.what());
      }
    }
    if (opt.allocations) opt.allocations->start();
    const auto t0 = std::chrono::steady_clock::now();
    const SolveStatus st = id.step(plant.q(), plant.v(), t);
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    if (opt.allocations) allocs += opt.allocations->stop();
    times.push_back(us);
    solves.push_back(stack.qpSolves());
    if (st != SolveStatus::Optimal) ++sum.nonOptimalTicks;
    const Eigen::VectorXd& tau = id.torque();
    if (k > 0) sum.maxTorqueStep = std::max(sum.maxTorqueStep, (tau - prevTau).cwiseAbs().maxCoeff());
    prevTau = tau;
    sum.maxAbsTorque = std::max(sum.maxAbsTorque, tau.cwiseAbs().maxCoeff());
    peak = peak.cwiseMax(plant.q().head(nv).cwiseAbs() / kDeg);
    csv << t;
    for (int j = 0; j < nv; ++j) csv << ',' << plant.q()[j];
    for (int j = 0; j < nv; ++j) csv << ',' << plant.v()[j];
    for (int j = 0; j < nv; ++j) csv << ',' << tau[j];
    for (int i = 0; i < stack.taskCount(); ++i) csv << ',' << stack.beta(i);
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      const double e = tasks[i].task->error().norm();
      errSq[i] += e * e;
      csv << ',' << e;
    }
    csv << ',' << us << ',' << stack.qpSolves() << ',' << toString(st) << '\n';
    if (!plant.step(tau)) throw ScenarioError(path + ": the simulation diverged at t = " + std::to_string(t) + " s");
    if (opt.progress && k % static_cast<long>(rate) == 0)
      std::printf("  %s t = %5.2f s  max|tau| %7.2f N m  solve %6.1f us\n", scenarioName.c_str(), t,
                  tau.cwiseAbs().maxCoeff(), us);
  }
  sum.ticks = ticks;
  sum.solveMedianUs = percentile(times, 0.5);
  sum.solveP99Us = percentile(times, 0.99);
  sum.solveMaxUs = percentile(times, 1.0);
  sum.heapAllocationsPerTick = static_cast<double>(allocs) / static_cast<double>(ticks);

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
  js["min_obstacle_distance_m"] = nullptr;  // no obstacle task in hqp run yet
  nlohmann::json rms;
  for (std::size_t i = 0; i < tasks.size(); ++i) rms[tasks[i].name] = std::sqrt(errSq[i] / static_cast<double>(ticks));
  js["task_error_rms"] = rms;
  js["solve_time_us"] = {{"median", sum.solveMedianUs}, {"p99", sum.solveP99Us}, {"max", sum.solveMaxUs}};
  js["solves_per_tick"] = {{"median", percentile(solves, 0.5)}, {"max", percentile(solves, 1.0)}};
  js["heap_allocations_per_tick"] = opt.allocations ? nlohmann::json(sum.heapAllocationsPerTick) : nlohmann::json(nullptr);
  js["non_optimal_ticks"] = sum.nonOptimalTicks;
  std::ofstream(opt.outDir + "/summary.json") << js.dump(2) << "\n";
  return sum;
}

}  // namespace hqp
