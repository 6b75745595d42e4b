// Random scenarios through `hqp run`'s runner: a random robot (Panda, UR5,
// Kinova), a start inside and near the joint limits, end-effector targets
// some out of reach, joint-limit avoidance or not, obstacles (on the Panda,
// whose collision model is primitive shapes) some moving at up to 1 m/s, and
// 2-6 requests of every kind at random times, overlapping, valid as a plan.
// Each scenario runs at two rates (R and 2R). Checked per scenario: the run
// ends (no error), every log.csv row has the header's columns, every request
// done (none queued, none running, none dropped), every tick optimal, no
// allocation per tick, no joint past a URDF limit by more than 0.5° (of
// those that start inside), no joint faster than 1.05 x its URDF limit. Reported: the distribution of the worst torque
// step at 2R / at R, limit excess, speed ratio, requests queued and their waits.
//
//   hqp-scenario-stress [--scenarios N] [--seed S] [--keep DIR] [--quiet] [--damping L] [--soft-hold K]
// (--damping: every scenario with damping L, the strict hierarchy otherwise;
// --soft-hold: with it, the damped mode's soft hold K instead of the default)
// exit 0 when every check holds.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "hqp/diagnostics/alloc-counter.hpp"
#include "hqp/diagnostics/percentile.hpp"
#include "hqp/robot/robot-model.hpp"
#include "hqp/sim/scenario.hpp"

namespace {

using hqp::diagnostics::percentile;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct Probe final : hqp::AllocationProbe {
  void start() override { hqp::diagnostics::startCountingAllocations(); }
  std::size_t stop() override { return hqp::diagnostics::stopCountingAllocations(); }
};

struct RobotInfo {
  std::string name, tip, tip2;
  std::vector<std::string> wrist;  // joints for a second joint task
  bool obstacles;
};

const std::vector<RobotInfo>& robots() {
  static const std::vector<RobotInfo> r = {
      {"panda", "panda_hand_tcp", "panda_link4", {"panda_joint6", "panda_joint7"}, true},
      {"ur5", "tool0", "forearm_link", {"wrist_2_joint", "wrist_3_joint"}, false},
      {"kinova", "j2s6s200_end_effector", "j2s6s200_link_4", {"j2s6s200_joint_5", "j2s6s200_joint_6"}, false},
  };
  return r;
}

std::string list(const std::vector<double>& v, int digits = 3) {
  std::ostringstream s;
  s.precision(digits);
  s << std::fixed << "[";
  for (std::size_t i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v[i];
  s << "]";
  return s.str();
}

std::string levels(const std::vector<std::vector<std::string>>& st) {
  std::string s = "[";
  for (std::size_t k = 0; k < st.size(); ++k) {
    s += (k ? ", [" : "[");
    for (std::size_t j = 0; j < st[k].size(); ++j) s += (j ? ", " : "") + st[k][j];
    s += "]";
  }
  return s + "]";
}

// A random scenario and the number of requests in it.
std::string drawScenario(std::mt19937& rng, int index, double rate, double damping, double softHold, int& requests) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const RobotInfo& info = robots()[index % 3];
  const hqp::RobotModel& robot = [&]() -> const hqp::RobotModel& {
    static std::map<std::string, hqp::RobotModel> cache;
    auto it = cache.find(info.name);
    if (it == cache.end()) it = cache.emplace(info.name, hqp::RobotModel::load(info.name)).first;
    return it->second;
  }();
  std::ostringstream y;
  y << "name: stress" << index << "\nrobot: " << info.name << "\nrate_hz: " << rate << "\n";
  if (damping > 0.0) y << "damping: " << damping << "\n";
  if (damping > 0.0 && softHold >= 0.0) y << "soft_hold: " << softHold << "\n";
  std::vector<double> q0;
  for (const hqp::JointInfo& j : robot.joints()) {
    if (j.continuous()) {
      q0.push_back(360.0 * u(rng) - 180.0);
      continue;
    }
    const double lo = robot.positionLower()[j.idxQ] / kDeg, up = robot.positionUpper()[j.idxQ] / kDeg;
    const double lo2 = std::max(lo, -170.0), up2 = std::min(up, 170.0);
    const double r = u(rng);
    q0.push_back(r < 0.15 ? lo + 3.0 * u(rng) : r < 0.3 ? up - 3.0 * u(rng) : lo2 + (up2 - lo2) * (0.2 + 0.6 * u(rng)));
  }
  y << "initial_q_deg: " << list(q0) << "\n";
  // Tasks: ee (a reach, some out of it), posture, and two that start outside
  // the stack (a wrist joint task, a second frame task).
  const double reach = u(rng) < 0.3 ? 1.5 + u(rng) : 0.05 + 0.3 * u(rng);
  std::vector<double> off = {2.0 * u(rng) - 1.0, 2.0 * u(rng) - 1.0, 2.0 * u(rng) - 1.0};
  const double norm = std::sqrt(off[0] * off[0] + off[1] * off[1] + off[2] * off[2]) + 1e-9;
  for (double& o : off) o *= reach / norm;
  // Some end-effector tasks split against singularities (then only reordered).
  const bool split = u(rng) < 0.3;
  y << "tasks:\n"
    << "  - {name: ee, type: frame, frame: " << info.tip << ", mode: " << (u(rng) < 0.5 ? "full" : "position")
    << ", kp: 400, kd: 40, motion: {offset_m: " << list(off) << ", start: " << 0.2 + 0.5 * u(rng)
    << ", duration: " << 0.5 + 1.5 * u(rng) << "}" << (split ? ", singularity: {w_off: 0.005, w_on: 0.02}" : "")
    << "}\n"
    << "  - {name: posture, type: joints, kp: 25, kd: 10}\n"
    << "  - {name: wrist, type: joints, joints: [" << info.wrist[0] << ", " << info.wrist[1]
    << "], kp: 100, kd: 20, offset_deg: " << list({60.0 * u(rng) - 30.0, 60.0 * u(rng) - 30.0}) << "}\n"
    << "  - {name: elbow, type: frame, frame: " << info.tip2 << ", mode: position, kp: 100, kd: 20}\n";
  std::vector<std::vector<std::string>> stack = u(rng) < 0.5
                                                    ? std::vector<std::vector<std::string>>{{"ee"}, {"posture"}}
                                                    : std::vector<std::vector<std::string>>{{"ee", "posture"}};
  if (u(rng) < 0.3) std::swap(stack.front(), stack.back());
  std::vector<std::string> out = {"wrist", "elbow"};
  y << "stack: " << levels(stack) << "\n";
  if (u(rng) < 0.6) y << "joint_limits: {buffer_deg: 5}\n";
  if (info.obstacles && u(rng) < 0.6) {
    y << "obstacles:\n";
    const int n = 1 + (u(rng) < 0.3);
    for (int k = 0; k < n; ++k) {
      const bool moving = u(rng) < 0.5;
      y << "  - {name: ball" << k << ", shape: sphere, radius_m: " << 0.03 + 0.05 * u(rng)
        << ", position_m: " << list({0.2 + 0.5 * u(rng), 0.8 * u(rng) - 0.4, 0.2 + 0.6 * u(rng)});
      if (moving) y << ", velocity_mps: " << list({0.0, u(rng) < 0.5 ? -1.0 * u(rng) : u(rng), 0.0});
      y << "}\n";
    }
    y << "obstacle_avoidance: {links: [panda_link3, panda_link4, panda_link5]}\n";
  }
  // Requests, valid as a plan: each sees the stack the earlier ones leave.
  requests = 2 + static_cast<int>(u(rng) * 5);
  std::ostringstream tr;
  tr << "transitions:\n";
  std::vector<double> times;
  for (int k = 0; k < requests; ++k) times.push_back(0.3 + 1.7 * u(rng));
  std::sort(times.begin(), times.end());
  // Long enough for every request to finish even if each waits for all the
  // earlier ones (the finish bound of transition-stack.hpp, 0.25 s rebases).
  double duration = times.back() + 0.5;
  auto inCount = [&] {
    std::size_t c = 0;
    for (const auto& lv : stack) c += lv.size();
    return c;
  };
  for (int k = 0; k < requests; ++k) {
    const double d = 0.2 + 0.8 * u(rng);
    duration += 2.0 * d + 0.5;
    tr << "  - {at: " << times[k] << ", duration: " << d << ", ";
    int kind = static_cast<int>(u(rng) * 4);
    if (kind == 0 && out.empty()) kind = 3;
    if (kind == 1 && inCount() <= 1) kind = 3;
    if (kind == 2 && out.empty()) kind = 3;
    if (kind == 0) {  // insert one from outside, as a new level or into one
      const std::string x = out[static_cast<std::size_t>(u(rng) * out.size()) % out.size()];
      out.erase(std::find(out.begin(), out.end(), x));
      const bool newLevel = u(rng) < 0.6;
      const int level = static_cast<int>(u(rng) * (stack.size() + (newLevel ? 1 : 0))) %
                        static_cast<int>(stack.size() + (newLevel ? 1 : 0));
      if (newLevel)
        stack.insert(stack.begin() + level, std::vector<std::string>{x});
      else
        stack[level].push_back(x);
      tr << "type: insert, task: " << x << ", level: " << level << ", new_level: " << (newLevel ? "true" : "false")
         << "}\n";
    } else if (kind == 1 || kind == 2) {  // remove, or replace by one from outside
      std::vector<std::pair<int, int>> where;
      for (std::size_t l = 0; l < stack.size(); ++l)
        for (std::size_t j = 0; j < stack[l].size(); ++j)
          if (!(split && stack[l][j] == "ee")) where.emplace_back(static_cast<int>(l), static_cast<int>(j));
      if (where.empty()) {  // only the split task: reorder instead
        tr << "type: reorder, order: " << levels(stack) << "}\n";
        continue;
      }
      const auto [l, j] = where[static_cast<std::size_t>(u(rng) * where.size()) % where.size()];
      const std::string x = stack[l][j];
      if (kind == 1) {
        stack[l].erase(stack[l].begin() + j);
        if (stack[l].empty()) stack.erase(stack.begin() + l);
        out.push_back(x);
        tr << "type: remove, task: " << x << "}\n";
      } else {
        const std::string w = out[static_cast<std::size_t>(u(rng) * out.size()) % out.size()];
        out.erase(std::find(out.begin(), out.end(), w));
        stack[l][j] = w;
        out.push_back(x);
        tr << "type: replace, task: " << x << ", with: " << w << "}\n";
      }
    } else {  // reorder: the levels shuffled, sometimes regrouped
      std::vector<std::string> all;
      for (const auto& lv : stack) all.insert(all.end(), lv.begin(), lv.end());
      std::shuffle(all.begin(), all.end(), rng);
      std::vector<std::vector<std::string>> next = {{all[0]}};
      for (std::size_t i = 1; i < all.size(); ++i) {
        if (u(rng) < 0.6) next.push_back({});
        next.back().push_back(all[i]);
      }
      // A split task keeps its rank in a reorder (refused at load otherwise).
      auto level = [](const std::vector<std::vector<std::string>>& st, const std::string& n) {
        for (std::size_t k = 0; k < st.size(); ++k)
          if (std::find(st[k].begin(), st[k].end(), n) != st[k].end()) return static_cast<int>(k);
        return -1;
      };
      bool keeps = true;
      if (split && level(stack, "ee") >= 0)
        for (const std::string& b : all) {
          const int d0 = level(stack, "ee") - level(stack, b), d1 = level(next, "ee") - level(next, b);
          keeps = keeps && (d0 > 0) == (d1 > 0) && (d0 == 0) == (d1 == 0);
        }
      if (keeps) stack = next;
      tr << "type: reorder, order: " << levels(stack) << "}\n";
    }
  }
  y << "duration: " << duration << "\n" << tr.str();
  return y.str();
}

struct Metrics {
  bool ok = true;
  std::string failure;
  double torqueStep = 0.0, excess = 0.0, speed = 0.0;
  long queued = 0;
  std::vector<double> waits;
};

Metrics runOne(const std::string& yaml, const std::string& dir, bool counted) {
  Metrics m;
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/scenario.yaml";
  std::ofstream(path) << yaml;
  hqp::RunOptions opt;
  opt.outDir = dir;
  opt.progress = false;
  Probe probe;
  if (counted) opt.allocations = &probe;
  auto fail = [&](const std::string& why) {
    if (m.ok) m.failure = why;
    m.ok = false;
  };
  try {
    hqp::runScenario(path, opt);
  } catch (const std::exception& e) {
    fail(std::string("the run failed: ") + e.what());
    return m;
  }
  nlohmann::json s;
  try {
    std::ifstream(dir + "/summary.json") >> s;
  } catch (const std::exception& e) {
    fail(std::string("summary.json: ") + e.what());
    return m;
  }
  m.torqueStep = s["max_torque_step"];
  m.queued = s["requests_waited"];
  for (double w : s["request_waits_s"]) m.waits.push_back(w);
  if (s["transitions_running_at_end"].get<bool>()) fail("a transition still running at the end");
  if (s["requests_queued_at_end"].get<int>() != 0) fail("requests still queued at the end");
  if (!s["requests_dropped"].empty()) fail("requests dropped: " + s["requests_dropped"].dump());
  if (s["non_optimal_ticks"].get<long>() != 0)
    fail(std::to_string(s["non_optimal_ticks"].get<long>()) + " ticks not optimal");
  if (counted && !(s["heap_allocations_per_tick"].get<double>() == 0.0))
    fail("heap allocations per tick: " + std::to_string(s["heap_allocations_per_tick"].get<double>()));
  // Limits and speeds from the log, against the URDF.
  const hqp::RobotModel robot = hqp::RobotModel::load(s["robot"].get<std::string>());
  const auto joints = robot.joints();
  const int nv = robot.nv();
  std::ifstream csv(dir + "/log.csv");
  std::string line;
  std::getline(csv, line);
  const auto columns = std::count(line.begin(), line.end(), ',');
  std::vector<double> start(nv, 0.0);
  bool first = true;
  while (std::getline(csv, line)) {
    if (std::count(line.begin(), line.end(), ',') != columns) fail("a log.csv row without the header's columns");
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    for (int k = 0; k < 1 + 2 * nv && std::getline(ss, cell, ','); ++k) v.push_back(std::strtod(cell.c_str(), nullptr));
    for (double x : v)
      if (!std::isfinite(x)) fail("a value in the log is not finite");
    for (int j = 0; j < nv; ++j) {
      m.speed = std::max(m.speed, std::abs(v[1 + nv + j]) / robot.velocityLimit()[j]);
      if (joints[j].continuous()) continue;
      const double lo = robot.positionLower()[joints[j].idxQ], up = robot.positionUpper()[joints[j].idxQ];
      const double e = std::max(lo - v[1 + j], v[1 + j] - up) / kDeg;
      if (first) start[j] = e;
      if (start[j] <= 0.0) m.excess = std::max(m.excess, e);
    }
    first = false;
  }
  if (m.excess > 0.5) fail("a joint " + std::to_string(m.excess) + " deg past its URDF limit");
  if (m.speed > 1.05) fail("a joint at " + std::to_string(m.speed) + " x its URDF velocity limit");
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  int count = 200;
  unsigned seed = 1;
  std::string keep;
  bool quiet = false;
  double damping = 0.0, softHold = -1.0;  // < 0: the default
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--scenarios" && i + 1 < argc)
      count = std::atoi(argv[++i]);
    else if (a == "--seed" && i + 1 < argc)
      seed = static_cast<unsigned>(std::atoi(argv[++i]));
    else if (a == "--keep" && i + 1 < argc)
      keep = argv[++i];
    else if (a == "--quiet")
      quiet = true;
    else if (a == "--damping" && i + 1 < argc)
      damping = std::atof(argv[++i]);
    else if (a == "--soft-hold" && i + 1 < argc)
      softHold = std::atof(argv[++i]);
    else {
      std::fprintf(stderr,
                   "usage: %s [--scenarios N] [--seed S] [--keep DIR] [--quiet] [--damping L] [--soft-hold K]\n",
                   argv[0]);
      return 2;
    }
  }
  const std::string root =
      keep.empty()
          ? (std::filesystem::temp_directory_path() / ("hqp-scenario-stress-" + std::to_string(::getpid()))).string()
          : keep;
  std::mt19937 rng(seed);
  int failures = 0;
  long requests = 0, queued = 0;
  std::vector<double> ratios, steps, excess, speed, waits;
  for (int i = 0; i < count; ++i) {
    const double rate = 1000.0;
    int n = 0;
    std::mt19937 draw(rng());
    std::mt19937 again = draw;
    const std::string coarse = drawScenario(draw, i, rate, damping, softHold, n);
    int n2 = 0;
    const std::string fine = drawScenario(again, i, 2 * rate, damping, softHold, n2);
    const std::string dir = root + "/" + std::to_string(i);
    const Metrics a = runOne(coarse, dir + "/1000", true), b = runOne(fine, dir + "/2000", true);
    requests += n;
    queued += b.queued;
    const double ratio = a.torqueStep > 1e-9 ? b.torqueStep / a.torqueStep : 0.0;
    ratios.push_back(ratio);
    steps.push_back(b.torqueStep);
    excess.push_back(b.excess);
    speed.push_back(std::max(a.speed, b.speed));
    waits.insert(waits.end(), b.waits.begin(), b.waits.end());
    for (const Metrics* m : {&a, &b})
      if (!m->ok) {
        ++failures;
        std::printf("FAIL scenario %d (%s): %s\n", i, (m == &a ? dir + "/1000" : dir + "/2000").c_str(),
                    m->failure.c_str());
      }
    if (!quiet)
      std::printf(
          "scenario %3d %-6s: %d requests, %ld waited, torque step %.3f N m (1 kHz %.3f, ratio %.2f), "
          "excess %.3f deg, speed %.3f\n",
          i, robots()[i % 3].name.c_str(), n, b.queued, b.torqueStep, a.torqueStep, ratio, b.excess,
          std::max(a.speed, b.speed));
  }
  auto dist = [](const char* what, const std::vector<double>& v, const char* unit) {
    std::printf("  %-34s median %8.3f  p90 %8.3f  max %8.3f %s\n", what, percentile(v, 0.5), percentile(v, 0.9),
                percentile(v, 1.0), unit);
  };
  std::printf("%d scenarios (seed %u), %ld requests, %ld queued, %d failed checks\n", count, seed, requests, queued,
              failures);
  dist("largest torque step at 2 kHz", steps, "N m");
  dist("its ratio to the 1 kHz run", ratios, "");
  dist("worst limit excess", excess, "deg");
  dist("worst speed / URDF limit", speed, "");
  dist("wait of a queued request", waits, "s");
  if (keep.empty()) std::filesystem::remove_all(root);
  return failures == 0 ? 0 : 1;
}
