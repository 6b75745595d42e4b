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
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <vector>

#include "hqp/diagnostics/percentile.hpp"
#include "hqp/sim/mujoco-plant.hpp"
#include "hqp/sim/plant.hpp"
#include "scenario-setup.hpp"

namespace hqp {

namespace {

using namespace scenario;
using diagnostics::percentile;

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

// s: how long a floating base on MuJoCo takes to settle into its soft floor
// (the first ticks' torque steps are that, not the controller's changes).
constexpr double kSettle = 0.1;

// What the ticks add up, for the summary.
struct Totals {
  RunSummary sum;
  Eigen::VectorXd peak;               // deg, the largest |angle| per joint
  std::vector<double> times, solves;  // per tick: solve time (us), problems solved
  std::vector<double> errSq;          // per task: the sum of squared error norms
  long waited = 0;                    // requests that had to wait
  std::vector<double> waits;          // s, how long each request that waited did
  std::size_t allocs = 0;             // in the control steps
  std::size_t requestAllocs = 0;      // in ticks that started a queued request (requests allocate)
  // Contacts: per contact the smallest friction margin μ f_n − |f_t| of any
  // of its points (a wrench: of its force; N, < 0 outside the cone) and the
  // largest total normal force; over all those forces the largest change in a tick.
  std::vector<double> coneMargin, peakNormal;
  double maxForceStep = 0.0;
  double placementOffset = 0.0;  // m: how far a placed contact was from where it was lifted
  int placements = 0;
  // MuJoCo with contacts: per contact, the floor's force on its foot (largest
  // normal force, smallest friction margin at the contact's μ while it
  // carries load) and the largest horizontal speed of its frame then (slip).
  std::vector<double> mjPeakNormal, mjConeMargin, mjSlip;
  double baseLow = std::numeric_limits<double>::infinity(), baseHigh = -baseLow;  // a floating base's height (m)
  double maxTorqueStepSettled = 0.0;  // N m: the largest torque step from kSettle on
  long obstacleContactTicks = 0;      // MuJoCo: ticks with a contact between the robot and an obstacle
  double obstaclePenetration = 0.0;   // m: their deepest penetration
};

// Every frame task starts at the pose of q0, a centre-of-mass task at q0's
// centre of mass.
void setStartPoses(Scenario& sc) {
  RobotData d = sc.robot.createData();
  sc.robot.update(d, sc.q0, Eigen::VectorXd::Zero(sc.robot.nv()));
  for (auto& t : sc.tasks)
    if (t.frame) {
      t.startPose = t.frame->currentAsReference(sc.robot, d);
      t.frame->setReference(t.startPose);
    } else if (t.com) {
      t.startCom = t.com->currentAsReference(sc.robot, d);
      t.com->setReference(t.startCom);
    }
}

// The references of the tasks with a motion at time t: the start pose plus
// the motion's offset, written until the motion's end (after it the
// reference stays where the motion left it, unless a contact change moves
// a centre of mass's).
void setReferences(Scenario& sc, double t) {
  for (auto& e : sc.tasks) {
    if (e.motion.empty() || t > e.motionEnd() + sc.dt) continue;  // (one tick at or past the end: at rest)
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = p, a = p;
    for (const Motion& m : e.motion) {
      Eigen::Vector3d dp, dv, da;
      motionAt(m, t, dp, dv, da);
      p += dp;
      v += dv;
      a += da;
    }
    if (e.frame) {
      FrameReference ref = e.startPose;
      ref.position += p;
      ref.velocity.head<3>() = v;
      ref.acceleration.head<3>() = a;
      e.frame->setReference(ref);
    } else {
      CenterOfMassReference ref = e.startCom;
      ref.position += p;
      ref.velocity = v;
      ref.acceleration = a;
      e.com->setReference(ref);
    }
  }
}

// A request of the file made to the controller at t (it may queue there).
void makeRequest(Scenario& sc, const Request& r, double t, const std::string& path) {
  InverseDynamics& id = *sc.controller;
  const std::vector<std::shared_ptr<Task>>& top = sc.top;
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
      id.insert(sc.task(r.task).task, r.level + (top.empty() ? 0 : 1), r.newLevel, t, r.duration, r.profile);
    } else if (r.type == "lift" || r.type == "place") {
      ContactChange how;
      if (!r.com.empty()) how.com = sc.task(r.com).com;
      how.shiftDuration = r.shiftDuration;
      how.duration = r.duration;
      how.taskDuration = r.taskDuration;
      how.profile = r.profile;
      if (r.type == "lift")
        id.liftContact(r.contact, *sc.task(r.task).task, sc.task(r.other).task, t, how);
      else
        id.placeContact(r.contact, *sc.task(r.other).task, sc.task(r.task).task, t, how);
    } else if (r.type == "remove") {
      id.remove(*sc.task(r.task).task, t, r.duration, r.profile);
    } else {
      id.replace(*sc.task(r.task).task, sc.task(r.other).task, t, r.duration, r.profile);
    }
  } catch (const std::exception& ex) {
    throw ScenarioError(path + ":" + std::to_string(r.line) + ": " + r.where + " (" + r.type + " at " +
                        std::to_string(r.at) + " s): " + ex.what());
  }
}

// The first entry of v that is a joint's (6 with a floating base).
int firstJoint(const Scenario& sc) { return sc.robot.floatingBase() ? 6 : 0; }

// Roll, pitch and yaw (rad, z-y-x) of a floating base's quaternion (x, y, z, w) in q.
Eigen::Vector3d baseRpy(const Eigen::VectorXd& q) {
  const double x = q[3], y = q[4], z = q[5], w = q[6];
  return {std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
          std::asin(std::clamp(2.0 * (w * y - z * x), -1.0, 1.0)),
          std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))};
}

// A task whose position log.csv shows beside its reference (x_, xd_): a
// frame task that controls its frame's position, a centre-of-mass task.
bool tracksPosition(const TaskEntry& e) { return e.com || (e.frame && e.frame->mode() != FrameTaskMode::Orientation); }

void writeHeader(std::ostream& csv, const Scenario& sc) {
  const int joints = static_cast<int>(sc.joints.size());
  const TransitionStack& stack = sc.controller->transitions();
  csv << "time";
  for (int j = 0; j < joints; ++j) csv << ",q" << j + 1;
  for (int j = 0; j < joints; ++j) csv << ",dq" << j + 1;
  for (int j = 0; j < joints; ++j) csv << ",tau" << j + 1;
  if (sc.robot.floatingBase()) csv << ",base_x,base_y,base_z,base_roll,base_pitch,base_yaw";
  for (const ContactSettings& c : sc.settings.contacts)
    csv << ",gamma_" << c.name << ",fx_" << c.name << ",fy_" << c.name << ",fz_" << c.name;
  if (sc.plant == "mujoco")  // the floor's force on each foot in MuJoCo, and the foot's horizontal speed
    for (const ContactSettings& c : sc.settings.contacts)
      csv << ",mjfx_" << c.name << ",mjfy_" << c.name << ",mjfz_" << c.name << ",slip_" << c.name;
  for (int i = 0; i < stack.taskCount(); ++i) csv << ",beta_" << stack.taskName(i);
  for (const auto& t : sc.tasks) csv << ",err_" << t.name;
  for (const auto& t : sc.tasks)
    if (t.split) csv << ",manipulability_" << t.name;
  for (const auto& t : sc.tasks)
    if (tracksPosition(t))
      csv << ",x_" << t.name << ",y_" << t.name << ",z_" << t.name << ",xd_" << t.name << ",yd_" << t.name << ",zd_"
          << t.name;
  if (!sc.obstacles.list.empty()) csv << ",obstacle_distance";
  csv << ",solve_us,problems,status\n";
}

// The ticks of --dump-at, sorted; a time outside the run is refused.
std::vector<long> dumpTicks(const std::vector<double>& at, double rate, long ticks, const std::string& path) {
  std::vector<long> out;
  for (double a : at) {
    if (!std::isfinite(a) || a < 0.0 || std::lround(a * rate) >= ticks)
      throw ScenarioError(path + ": --dump-at " + std::to_string(a) + " s is outside the run [0, " +
                          std::to_string(static_cast<double>(ticks) / rate) + ") s");
    out.push_back(std::lround(a * rate));
  }
  std::sort(out.begin(), out.end());
  return out;
}

void writeSummary(const Scenario& sc, const RunOptions& opt, const Totals& tot) {
  const RunSummary& sum = tot.sum;
  nlohmann::json js;
  js["scenario"] = sc.name;
  js["robot"] = sc.robot.name();
  js["rate_hz"] = sc.rate;
  js["ticks"] = sum.ticks;
  js["transition"] = !opt.noTransition;
  js["solver"] = sc.solver;
  js["plant"] = sc.plant;
  if (sc.plant == "mujoco") {
    js["mujoco_version"] = MujocoPlant::version();
    if (sc.robot.floatingBase())
      js["max_torque_step_settled"] = {{"after_s", kSettle}, {"n_m", tot.maxTorqueStepSettled}};
    if (!sc.obstacles.list.empty())
      js["mujoco_obstacle_contact"] = {{"ticks", tot.obstacleContactTicks},
                                       {"max_penetration_m", tot.obstaclePenetration}};
  }
  js["max_torque_step"] = sum.maxTorqueStep;
  js["max_abs_torque"] = sum.maxAbsTorque;
  js["peak_joint_deg"] = std::vector<double>(tot.peak.data(), tot.peak.data() + tot.peak.size());
  {
    std::vector<std::string> names;  // the log's q1..qn, dq1.., tau1.. are these joints, in this order
    for (const JointInfo& j : sc.joints) names.push_back(j.name);
    js["joint_names"] = names;
  }
  {
    // The limits the run kept: the joint-limit tasks' (narrowed) ones, else the URDF's.
    nlohmann::json lim = nlohmann::json::array();
    for (const JointInfo& j : sc.joints)
      lim.push_back(j.continuous() ? nlohmann::json(nullptr)
                                   : nlohmann::json({sc.robot.positionLower()[j.idxQ] / kDeg,
                                                     sc.robot.positionUpper()[j.idxQ] / kDeg}));
    for (const auto& l : sc.limits)
      lim[l->jointIndex() - firstJoint(sc)] = {l->lowerLimit() / kDeg, l->upperLimit() / kDeg};
    js["joint_limits_deg"] = lim;
    js["joint_limit_tasks"] = !sc.limits.empty();
    js["joint_limit_tasks_skipped"] = sc.limitsSkipped;  // joints without position limits
    js["joint_bounds"] = {{"position", sc.settings.jointBounds.position},
                          {"velocity", sc.settings.jointBounds.velocity},
                          {"joints_without_position_bound", sc.controller->jointBounds().withoutPositionBound()},
                          {"joints_without_velocity_bound", sc.controller->jointBounds().withoutVelocityBound()}};
  }
  if (sc.obstacles.list.empty()) {
    js["min_obstacle_distance_m"] = nullptr;
  } else {
    js["min_obstacle_distance_m"] = sum.minObstacleDistance;
    js["obstacle_d_ref_m"] = sc.obstacles.settings.dRef;
    js["obstacle_avoidance"] = !sc.obstacles.tasks.empty();
    js["collision"] = sum.minObstacleDistance < 0.0;
  }
  js["floating_base"] = sc.robot.floatingBase();
  if (sc.robot.floatingBase()) js["base_height_m"] = {{"min", tot.baseLow}, {"max", tot.baseHigh}};
  if (!sc.settings.contacts.empty()) {
    // Forces are the controller's (world axes); the plant holds the contacts that are on.
    nlohmann::json cs = nlohmann::json::array();
    const Contacts& c = sc.controller->contacts();
    for (int i = 0; i < c.count(); ++i) {
      cs.push_back({{"name", c.settings(i).name},
                    {"frame", c.settings(i).frame},
                    {"surface", c.settings(i).surface},
                    {"wrench", c.settings(i).wrench},
                    {"friction", c.settings(i).friction},
                    {"min_cone_margin_n", tot.coneMargin[i]},
                    {"peak_normal_force_n", tot.peakNormal[i]},
                    {"activation_at_end", c.activation(i)}});
      if (sc.plant == "mujoco")  // what MuJoCo's floor did: its force on the foot, the foot's slip while loaded
        cs.back()["mujoco"] = {
            {"peak_normal_force_n", tot.mjPeakNormal[i]},
            {"min_cone_margin_n", std::isfinite(tot.mjConeMargin[i]) ? nlohmann::json(tot.mjConeMargin[i]) : nullptr},
            {"max_slip_mps", tot.mjSlip[i]}};
    }
    js["contacts"] = cs;
    js["max_contact_force_step_n"] = tot.maxForceStep;
    js["contact_placements"] = tot.placements;
    js["max_placement_offset_m"] = tot.placementOffset;  // where a placed contact was held again vs where it was lifted
    js["contact_changes_dropped"] = sc.controller->droppedContactChanges();
  }
  nlohmann::json rms;
  for (std::size_t i = 0; i < sc.tasks.size(); ++i)
    rms[sc.tasks[i].name] = std::sqrt(tot.errSq[i] / static_cast<double>(sum.ticks));
  js["task_error_rms"] = rms;
  js["solve_time_us"] = {{"median", sum.solveMedianUs}, {"p99", sum.solveP99Us}, {"max", sum.solveMaxUs}};
  js["solves_per_tick"] = {{"median", percentile(tot.solves, 0.5)}, {"max", percentile(tot.solves, 1.0)}};
  js["heap_allocations_per_tick"] =
      opt.allocations ? nlohmann::json(sum.heapAllocationsPerTick) : nlohmann::json(nullptr);
  js["non_optimal_ticks"] = sum.nonOptimalTicks;
  js["requests_waited"] = tot.waited;  // queued: a request that could not start at once starts later, in order
  js["requests_dropped"] = sc.controller->transitions().droppedRequests();
  js["request_waits_s"] = tot.waits;  // of those that waited, until they started
  js["requests_queued_at_end"] = sc.controller->transitions().queuedRequests();
  js["transitions_running_at_end"] = sc.controller->transitions().busy();
  js["request_start_allocations"] = opt.allocations ? nlohmann::json(tot.requestAllocs) : nlohmann::json(nullptr);
  // (a name from the file name may not be UTF-8: replaced, not thrown)
  std::ofstream(opt.outDir + "/summary.json")
      << js.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
}

// What a video of the run is rendered from (RunOptions::videoFps): MuJoCo's
// model (the plant's, or one built to show the ABA plant's state) in
// mujoco.xml, and per frame the time, qpos and the obstacles' poses in
// frames.csv. Without a model MuJoCo can build, no frames (a warning).
class VideoFrames {
 public:
  // mujoco: the plant when it is MuJoCo's, else null.
  VideoFrames(const Scenario& sc, const Plant& plant, const MujocoPlant* mujoco, const RunOptions& opt, double dt,
              const std::string& path)
      : obstacles_(sc.obstacles.list) {
    if (!(opt.videoFps > 0)) return;
    viewer_ = mujoco;
    if (!viewer_) {
      MujocoSettings ms;
      ms.obstacles.assign(obstacles_.begin(), obstacles_.end());
      try {
        own_ = std::make_unique<MujocoPlant>(sc.robot, plant.q(), plant.v(), PlantSettings{dt}, ms);
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "%s: no video: %s\n", path.c_str(), e.what());
        return;
      }
      viewer_ = own_.get();
    }
    std::ofstream(opt.outDir + "/mujoco.xml") << viewer_->modelXml();
    out_.open(opt.outDir + "/frames.csv");
    if (!out_) throw ScenarioError(opt.outDir + "/frames.csv: cannot write");
    every_ = std::max(1L, std::lround(1.0 / (opt.videoFps * dt)));
    qpos_.resize(viewer_->mujocoNq());
    qvel_.resize(viewer_->mujocoNv());
    out_ << "time";
    for (std::size_t i = 0; i < qpos_.size(); ++i) out_ << ",qpos" << i;
    for (const auto& o : obstacles_)
      for (const char* c : {"x", "y", "z", "qw", "qx", "qy", "qz"}) out_ << ',' << o->name() << '_' << c;
    for (const ContactSettings& c : sc.settings.contacts)  // where each contact is and the controller's force there
      for (const char* v : {"px", "py", "pz", "fx", "fy", "fz"}) out_ << ",contact_" << c.name << '_' << v;
    out_ << '\n';
    out_.precision(9);
  }
  // The state of tick k (before the plant steps), the controller's contact forces of that tick.
  void frame(long k, double t, const Plant& plant, const InverseDynamics& id) {
    if (!viewer_ || k % every_ != 0) return;
    viewer_->toMujoco(plant.q(), plant.v(), qpos_.data(), qvel_.data());
    out_ << t;
    for (double v : qpos_) out_ << ',' << v;
    for (const auto& o : obstacles_) {
      const Eigen::Vector3d p = o->position(t);
      const Eigen::Quaterniond Q(o->rotation());
      out_ << ',' << p.x() << ',' << p.y() << ',' << p.z() << ',' << Q.w() << ',' << Q.x() << ',' << Q.y() << ','
           << Q.z();
    }
    const Contacts& cs = id.contacts();
    for (int c = 0; c < cs.count(); ++c) {
      const Eigen::Vector3d p = id.robot().framePose(id.data(), cs.frame(c)).translation;
      const Eigen::Vector3d f = cs.force(c, id.contactForces());
      out_ << ',' << p.x() << ',' << p.y() << ',' << p.z() << ',' << f.x() << ',' << f.y() << ',' << f.z();
    }
    out_ << '\n';
  }

 private:
  std::vector<std::shared_ptr<Obstacle>> obstacles_;
  std::unique_ptr<MujocoPlant> own_;
  const MujocoPlant* viewer_ = nullptr;
  std::ofstream out_;
  long every_ = 1;
  std::vector<double> qpos_, qvel_;
};

// The ticks: requests made at their time, the controller stepped, the plant
// moved; log.csv row by row, summary.json at the end.
RunSummary run(Scenario& sc, const std::string& path, const RunOptions& opt) {
  const RobotModel& robot = sc.robot;
  const int nv = robot.nv(), off = firstJoint(sc), joints = nv - off;
  const double rate = sc.rate, dt = sc.dt;
  InverseDynamics& id = *sc.controller;
  const TransitionStack& stack = id.transitions();
  // The ABA plant has no ground: the world holds every contact from the
  // start, lets go of one once the controller has shed its load (γ = 0) and
  // holds it again, where it is, when a placement gives it load (γ > 0).
  // MuJoCo's robot stands on its floor and meets the obstacles.
  std::unique_ptr<Plant> plantOwner;
  const MujocoPlant* mujoco = nullptr;  // the plant, on MuJoCo
  if (sc.plant == "aba") {
    plantOwner = std::make_unique<AbaPlant>(robot, sc.q0, Eigen::VectorXd::Zero(nv), PlantSettings{dt});
  } else {
    MujocoSettings ms = sc.mujoco;
    ms.obstacles.assign(sc.obstacles.list.begin(), sc.obstacles.list.end());
    if (sc.mujocoSoles)
      for (const ContactSettings& c : sc.settings.contacts)
        if (c.surface) ms.soles.push_back({c.frame, c.halfLength, c.halfWidth});
    try {
      auto p = std::make_unique<MujocoPlant>(robot, sc.q0, Eigen::VectorXd::Zero(nv), PlantSettings{dt}, ms);
      mujoco = p.get();
      plantOwner = std::move(p);
    } catch (const std::invalid_argument& e) {
      throw RunError(path + ": plant mujoco: " + e.what());
    }
    for (const std::string& f : mujoco->droppedMeshes())
      std::fprintf(stderr, "%s: MuJoCo cannot read the collision mesh '%s': left out of its model\n", path.c_str(),
                   f.c_str());
  }
  Plant& plant = *plantOwner;
  const bool holds = !mujoco;
  const std::vector<ContactSettings>& contacts = sc.settings.contacts;
  if (holds)
    for (const ContactSettings& c : contacts) plant.hold(c.frame, c.surface);
  std::vector<Eigen::Vector3d> releasedAt(contacts.size(), Eigen::Vector3d::Zero());
  Eigen::MatrixXd Jcom(3, nv);
  setStartPoses(sc);
  std::filesystem::create_directories(opt.outDir);
  std::ofstream csv(opt.outDir + "/log.csv");
  if (!csv) throw ScenarioError(opt.outDir + "/log.csv: cannot write");
  writeHeader(csv, sc);

  const long ticks = std::lround((opt.duration > 0 ? std::min(opt.duration, sc.duration) : sc.duration) * rate);
  const std::vector<long> dumps = dumpTicks(opt.dumpAt, rate, ticks, path);
  std::size_t nextDump = 0, next = 0;
  Totals tot;
  RunSummary& sum = tot.sum;
  sum.scenario = sc.name;
  tot.times.reserve(ticks);
  tot.solves.reserve(ticks);
  tot.errSq.assign(sc.tasks.size(), 0.0);
  tot.peak = Eigen::VectorXd::Zero(joints);
  tot.coneMargin.assign(contacts.size(), std::numeric_limits<double>::infinity());
  tot.peakNormal.assign(contacts.size(), 0.0);
  tot.mjPeakNormal.assign(contacts.size(), 0.0);
  tot.mjConeMargin.assign(contacts.size(), std::numeric_limits<double>::infinity());
  tot.mjSlip.assign(contacts.size(), 0.0);
  // MuJoCo: each contact's foot body; a foot carries load above 5 % of its share of the weight.
  std::vector<int> mjFoot(contacts.size(), -1);
  const double loadedForce = 0.05 * robot.mass() * 9.81 / std::max<std::size_t>(1, contacts.size());
  if (mujoco)
    for (std::size_t c = 0; c < contacts.size(); ++c) {
      mjFoot[c] = mujoco->bodyId(contacts[c].frame);
      if (mjFoot[c] < 0)
        throw RunError(path + ": contact '" + contacts[c].name + "': frame '" + contacts[c].frame +
                       "' is no body of MuJoCo's model");
    }
  Eigen::VectorXd prevTau = Eigen::VectorXd::Zero(nv), angles = sc.angles0.tail(joints), raw(nv), prevF;
  // When each waiting request was queued, per queue (the stack's, then each
  // contact's changes): a queue's requests start in order.
  std::vector<std::deque<double>> queuedAt(1 + contacts.size());
  auto queued = [&](std::size_t queue) {
    return queue == 0 ? stack.queuedRequests() : id.queuedContactChanges(contacts[queue - 1].name);
  };
  double minDistance = std::numeric_limits<double>::infinity();
  VideoFrames video(sc, plant, mujoco, opt, dt, path);
  for (long k = 0; k < ticks; ++k) {
    const double t = k * dt;
    setReferences(sc, t);
    while (next < sc.requests.size() && sc.requests[next].tick == k) {
      const Request& r = sc.requests[next++];
      const std::size_t queue = r.contact.empty() ? 0 : 1 + id.contacts().find(r.contact);
      const int queuedBefore = queued(queue);
      makeRequest(sc, r, t, path);
      if (queued(queue) > queuedBefore) {
        ++tot.waited;
        queuedAt[queue].push_back(t);
        if (opt.progress)
          std::printf("  %s t = %5.2f s  %s waits (%d queued)\n", sc.name.c_str(), t, r.type.c_str(), queued(queue));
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
    if (opt.allocations)
      (stack.tookUpQueue() || id.tookUpContactRequest() ? tot.requestAllocs : tot.allocs) += opt.allocations->stop();
    for (std::size_t queue = 0; queue < queuedAt.size(); ++queue)
      while (static_cast<int>(queuedAt[queue].size()) > queued(queue)) {  // started (or dropped) this tick
        tot.waits.push_back(t - queuedAt[queue].front());
        queuedAt[queue].pop_front();
      }
    for (; nextDump < dumps.size() && dumps[nextDump] == k; ++nextDump) {
      std::ostringstream dir;
      dir << opt.outDir << "/problems/t=" << t;
      id.dumpProblems(dir.str());
    }
    tot.times.push_back(us);
    tot.solves.push_back(stack.hqpSolves());  // problems solved: the same count for every solver
    if (st != SolveStatus::Optimal) ++sum.nonOptimalTicks;
    const Eigen::VectorXd& tau = id.torque();
    if (k > 0) {
      const double step = (tau - prevTau).cwiseAbs().maxCoeff();
      sum.maxTorqueStep = std::max(sum.maxTorqueStep, step);
      if (t >= kSettle) tot.maxTorqueStepSettled = std::max(tot.maxTorqueStepSettled, step);
    }
    prevTau = tau;
    sum.maxAbsTorque = std::max(sum.maxAbsTorque, tau.cwiseAbs().maxCoeff());
    robot.anglesOf(plant.q(), raw);  // continuous joints: unwrapped from the start angle, no 360° jumps
    for (int j = 0; j < joints; ++j)
      angles[j] =
          sc.joints[j].continuous() ? angles[j] + std::remainder(raw[off + j] - angles[j], 2.0 * kPi) : raw[off + j];
    tot.peak = tot.peak.cwiseMax(angles.cwiseAbs() / kDeg);
    csv << t;
    for (int j = 0; j < joints; ++j) csv << ',' << angles[j];
    for (int j = 0; j < joints; ++j) csv << ',' << plant.v()[off + j];
    for (int j = 0; j < joints; ++j) csv << ',' << tau[off + j];
    if (robot.floatingBase()) {
      tot.baseLow = std::min(tot.baseLow, plant.q()[2]);
      tot.baseHigh = std::max(tot.baseHigh, plant.q()[2]);
      const Eigen::Vector3d rpy = baseRpy(plant.q());
      csv << ',' << plant.q()[0] << ',' << plant.q()[1] << ',' << plant.q()[2] << ',' << rpy[0] << ',' << rpy[1] << ','
          << rpy[2];
    }
    if (!contacts.empty()) {
      const Contacts& cs = id.contacts();
      const Eigen::VectorXd& f = id.contactForces();
      for (int c = 0; c < cs.count(); ++c) {
        const ContactSettings& s = cs.settings(c);
        const Eigen::Vector3d n = cs.normal(c);
        for (int p = 0; p < cs.pointsOf(c); ++p) {  // the point forces (not a wrench's moment)
          const Eigen::Vector3d fp = f.segment<3>(cs.offset(c) + 3 * p);
          const double fn = fp.dot(n);
          tot.coneMargin[c] = std::min(tot.coneMargin[c], s.friction * fn - (fp - fn * n).norm());
          if (k > 0)
            tot.maxForceStep =
                std::max(tot.maxForceStep, (fp - prevF.segment<3>(cs.offset(c) + 3 * p)).cwiseAbs().maxCoeff());
        }
        const Eigen::Vector3d total = cs.force(c, f);
        tot.peakNormal[c] = std::max(tot.peakNormal[c], total.dot(n));
        csv << ',' << cs.activation(c) << ',' << total[0] << ',' << total[1] << ',' << total[2];
      }
      prevF = f;
      if (mujoco) {
        for (int c = 0; c < cs.count(); ++c) {
          const Eigen::Vector3d F = mujoco->floorForce(mjFoot[c]);
          const double slip = robot.frameVelocity(id.data(), cs.frame(c)).head<2>().norm();
          if (F.z() > loadedForce) {
            tot.mjConeMargin[c] = std::min(tot.mjConeMargin[c], cs.settings(c).friction * F.z() - F.head<2>().norm());
            tot.mjSlip[c] = std::max(tot.mjSlip[c], slip);
          }
          tot.mjPeakNormal[c] = std::max(tot.mjPeakNormal[c], F.z());
          csv << ',' << F[0] << ',' << F[1] << ',' << F[2] << ',' << slip;
        }
      }
    }
    for (int i = 0; i < stack.taskCount(); ++i) csv << ',' << stack.beta(i);
    for (std::size_t i = 0; i < sc.tasks.size(); ++i) {
      const double e = sc.tasks[i].task->error().norm();
      tot.errSq[i] += e * e;
      csv << ',' << e;
    }
    for (const auto& e : sc.tasks)
      if (e.split) csv << ',' << e.split->manipulability();
    for (const auto& e : sc.tasks)
      if (tracksPosition(e)) {
        const Eigen::Vector3d x = e.frame ? robot.framePose(id.data(), e.frame->frame()).translation
                                          : robot.centerOfMass(id.data(), Jcom).position,
                              xd = e.frame ? e.frame->reference().position : e.com->reference().position;
        csv << ',' << x[0] << ',' << x[1] << ',' << x[2] << ',' << xd[0] << ',' << xd[1] << ',' << xd[2];
      }
    if (!sc.obstacles.list.empty()) {
      const double dist = sc.obstacles.minDistance(id.data(), t);  // the state step() just updated
      minDistance = std::min(minDistance, dist);
      csv << ',' << dist;
    }
    csv << ',' << us << ',' << stack.hqpSolves() << ',' << toString(st) << '\n';
    video.frame(k, t, plant, id);
    for (std::size_t c = 0; c < contacts.size() && holds; ++c) {  // the world lets go, or takes hold again
      const bool loaded = id.contacts().activation(static_cast<int>(c)) > 0.0;
      const Eigen::Vector3d at = robot.framePose(id.data(), id.contacts().frame(static_cast<int>(c))).translation;
      if (plant.held(contacts[c].frame) && !loaded) {
        plant.release(contacts[c].frame);
        releasedAt[c] = at;
      } else if (!plant.held(contacts[c].frame) && loaded) {
        plant.hold(contacts[c].frame, contacts[c].surface);
        tot.placementOffset = std::max(tot.placementOffset, (at - releasedAt[c]).norm());
        ++tot.placements;
      }
    }
    if (!plant.step(tau)) throw RunError(path + ": the simulation diverged at t = " + std::to_string(t) + " s");
    if (mujoco && !sc.obstacles.list.empty()) {
      const double pen = mujoco->obstacleContact();
      if (pen >= 0.0) {
        ++tot.obstacleContactTicks;
        tot.obstaclePenetration = std::max(tot.obstaclePenetration, pen);
      }
    }
    if (opt.progress && k % static_cast<long>(rate) == 0)
      std::printf("  %s t = %5.2f s  max|tau| %7.2f N m  solve %6.1f us\n", sc.name.c_str(), t,
                  tau.cwiseAbs().maxCoeff(), us);
  }
  sum.ticks = ticks;
  sum.solveMedianUs = percentile(tot.times, 0.5);
  sum.solveP99Us = percentile(tot.times, 0.99);
  sum.solveMaxUs = percentile(tot.times, 1.0);
  sum.heapAllocationsPerTick = static_cast<double>(tot.allocs) / static_cast<double>(ticks);
  sum.minObstacleDistance = minDistance;
  writeSummary(sc, opt, tot);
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
