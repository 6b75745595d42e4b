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
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "hqp/sim/plant.hpp"
#include "scenario-setup.hpp"

namespace hqp {

namespace {

using namespace scenario;

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))];
}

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

// The ticks: requests made at their time, the controller stepped, the plant
// moved; log.csv row by row, summary.json at the end.
RunSummary run(Scenario& sc, const std::string& path, const RunOptions& opt) {
  RobotModel& robot = sc.robot;
  const int nv = robot.nv();
  const double rate = sc.rate, dt = sc.dt, duration = sc.duration;
  const Eigen::VectorXd& q0 = sc.q0;
  const Eigen::VectorXd& angles0 = sc.angles0;
  const std::vector<JointInfo>& jointInfo = sc.joints;
  std::vector<TaskEntry>& tasks = sc.tasks;
  const std::vector<std::shared_ptr<Task>>& top = sc.top;
  const Obstacles& obstacles = sc.obstacles;
  const std::vector<Request>& requests = sc.requests;
  const IdSettings& ids = sc.settings;
  const std::string& scenarioName = sc.name;
  const std::string& solver = sc.solver;
  InverseDynamics& id = *sc.controller;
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
              const auto& parts = sc.task(name).parts;
              l.insert(l.end(), parts.begin(), parts.end());
            }
            order.push_back(l);
          }
          if (!top.empty()) order.insert(order.begin(), StackLevel(top.begin(), top.end()));
          id.reorder(order, t, r.duration, r.profile);
        } else if (r.type == "insert") {
          id.insert(sc.task(r.task).task, r.level + (top.empty() ? 0 : 1), r.newLevel, t,
                    r.duration, r.profile);
        } else if (r.type == "remove") {
          id.remove(*sc.task(r.task).task, t, r.duration, r.profile);
        } else {
          id.replace(*sc.task(r.task).task, sc.task(r.other).task, t,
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
    for (const auto& l : sc.limits) lim[l->jointIndex()] = {l->lowerLimit() / kDeg, l->upperLimit() / kDeg};
    js["joint_limits_deg"] = lim;
    js["joint_limit_tasks"] = !sc.limits.empty();
    js["joint_limit_tasks_skipped"] = sc.limitsSkipped;  // joints without position limits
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

// Every field is checked where it is read; a YAML error that still escapes
// (a key asked of a scalar deep in the file, found by make fuzz) becomes a
// ScenarioError with its line too.
RunSummary runScenario(const std::string& path, const RunOptions& opt) {
  const std::string text = readScenario(path);
  return runScenarioText(text, path, opt);
}

RunSummary runScenarioText(const std::string& text, const std::string& label, const RunOptions& opt) {
  std::optional<Scenario> sc;
  try {
    sc.emplace(load(label, text, opt));
  } catch (const YAML::Exception& e) {
    throw ScenarioError(label + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  return run(*sc, label, opt);
}

}  // namespace hqp
