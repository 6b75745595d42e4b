#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "hqp/solvers/make-solver.hpp"
#include "hqp/tasks/joint-task.hpp"
#include "hqp/tasks/momentum-task.hpp"
#include "scenario-setup.hpp"
#include "yaml-doc.hpp"

namespace hqp::scenario {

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

Eigen::Vector3d motionEndOffset(const Motion& m) {
  Eigen::Vector3d p, v, a;
  motionAt(m, m.start + m.duration, p, v, a);
  return p;
}

TaskEntry* Scenario::find(const std::string& name) {
  for (auto& t : tasks)
    if (t.name == name) return &t;
  return nullptr;
}

TaskEntry& Scenario::task(const std::string& name) {
  if (TaskEntry* e = find(name)) return *e;
  throw std::logic_error("scenario: no task '" + name + "'");
}

namespace {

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
    if (type == "sphere")
      doc.only(o, where, {"name", "shape", "radius_m", "position_m", "rpy_deg", "velocity_mps", "move"});
    else if (type == "capsule")
      doc.only(o, where, {"name", "shape", "radius_m", "length_m", "position_m", "rpy_deg", "velocity_mps", "move"});
    else if (type == "box")
      doc.only(o, where, {"name", "shape", "size_m", "position_m", "rpy_deg", "velocity_mps", "move"});
    auto num = [&](const char* key) { return doc.number(doc.req(o, key, where), where + "." + key); };
    try {
      Obstacle ob = type == "sphere"    ? Obstacle::sphere(name, num("radius_m"))
                    : type == "capsule" ? Obstacle::capsule(name, num("radius_m"), num("length_m"))
                    : type == "box" ? Obstacle::box(name, doc.vector(doc.req(o, "size_m", where), where + ".size_m", 3))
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

// A motion: one piece (a mapping) or a list of them in time order, each
// offset_m counted from the start pose (an ellipse from where it begins).
std::vector<Motion> loadMotion(const Doc& doc, const YAML::Node& mv, const std::string& where) {
  std::vector<Motion> out;
  Eigen::Vector3d reached = Eigen::Vector3d::Zero();  // the offset the pieces so far end at
  auto piece = [&](const YAML::Node& n, const std::string& mw) {
    Motion mo;
    doc.only(n, mw, {"offset_m", "ellipse_m", "cycles", "start", "duration", "profile"});
    if (const YAML::Node el = n["ellipse_m"]) {
      const Eigen::VectorXd ab = doc.vector(el, mw + ".ellipse_m", 2);
      mo.ellipse = true;
      mo.a = ab[0];
      mo.b = ab[1];
      mo.cycles = doc.num(n, "cycles", 1.0, mw);
      if (!(mo.cycles > 0)) doc.fail(n, mw + ".cycles", "must be > 0");
      if (n["offset_m"]) doc.fail(n, mw, "give either offset_m or ellipse_m, not both");
    } else {
      mo.offset = doc.vector(doc.req(n, "offset_m", mw), mw + ".offset_m", 3) - reached;
    }
    mo.start = doc.num(n, "start", 0.0, mw);
    mo.duration = doc.num(n, "duration", 1.0, mw);
    if (!(mo.duration > 0)) doc.fail(n, mw + ".duration", "must be > 0");
    mo.profile = n["profile"] ? doc.profile(n, mw) : Profile::Quintic;
    if (!out.empty() && mo.start < out.back().start + out.back().duration)
      doc.fail(n, mw + ".start",
               "starts before the piece before it ends (at " + std::to_string(out.back().start + out.back().duration) +
                   " s); list the pieces in time order");
    reached += motionEndOffset(mo);
    out.push_back(mo);
  };
  if (mv.IsSequence()) {
    if (mv.size() == 0) doc.fail(mv, where, "an empty list; give one piece or more");
    for (std::size_t i = 0; i < mv.size(); ++i) piece(mv[i], where + "[" + std::to_string(i) + "]");
  } else {
    piece(mv, where);
  }
  return out;
}

// A task of the file (tasks[i] at `where`): a frame or joint task with its
// gains and motion, split against singularities when asked.
TaskEntry loadTask(const Doc& doc, const YAML::Node& t, const std::string& where, std::string name,
                   const RobotModel& robot, const Eigen::VectorXd& angles0, const RunOptions& opt) {
  TaskEntry e;
  e.name = std::move(name);
  const std::string type = doc.as<std::string>(doc.req(t, "type", where), where + ".type");
  if (type == "frame")
    doc.only(t, where, {"name", "type", "frame", "mode", "kp", "kd", "motion", "singularity"});
  else if (type == "joints")
    doc.only(t, where, {"name", "type", "joints", "kp", "kd", "offset_deg", "singularity"});
  else if (type == "com")
    doc.only(t, where, {"name", "type", "kp", "kd", "motion"});
  else if (type == "momentum")
    doc.only(t, where, {"name", "type", "mode", "kd"});
  const double kp = doc.num(t, "kp", 100.0, where), kd = doc.num(t, "kd", 20.0, where);
  try {
    if (type == "frame") {
      const std::string mode = doc.get<std::string>(t, "mode", "full", where);
      const FrameTaskMode m =
          mode == "full"       ? FrameTaskMode::Full
          : mode == "position" ? FrameTaskMode::Position
          : mode == "orientation"
              ? FrameTaskMode::Orientation
              : (doc.fail(t["mode"], where + ".mode", "expected full, position or orientation"), FrameTaskMode::Full);
      e.frame = std::make_shared<FrameTask>(e.name, robot,
                                            doc.as<std::string>(doc.req(t, "frame", where), where + ".frame"), m);
      e.frame->setGains(kp, kd);
      e.task = e.frame;
      if (const YAML::Node mv = t["motion"]) e.motion = loadMotion(doc, mv, where + ".motion");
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
    } else if (type == "com" || type == "momentum") {
      if (!robot.floatingBase())
        doc.fail(t["type"], where + ".type",
                 "a '" + type + "' task needs a floating-base robot; '" + robot.name() + "' is fixed to the world");
      if (type == "com") {
        e.com = std::make_shared<CenterOfMassTask>(e.name, robot);
        e.com->setGains(kp, kd);
        e.task = e.com;
        if (const YAML::Node mv = t["motion"]) e.motion = loadMotion(doc, mv, where + ".motion");
      } else {
        const std::string mode = doc.get<std::string>(t, "mode", "angular", where);
        if (mode != "angular" && mode != "full") doc.fail(t["mode"], where + ".mode", "expected angular or full");
        auto mt = std::make_shared<MomentumTask>(e.name, robot,
                                                 mode == "full" ? MomentumTaskMode::Full : MomentumTaskMode::Angular);
        mt->setGain(doc.num(t, "kd", 10.0, where));
        e.task = mt;
      }
    } else {
      doc.fail(t["type"], where + ".type",
               "unknown task type '" + type + "' (expected frame, joints, com or momentum)");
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
  return e;
}

// The file's joint_bounds (the URDF's position and velocity limits as the
// level below the torque limits) into b.
void loadJointBounds(const Doc& doc, const YAML::Node& jb, const RobotModel& robot, JointBoundSettings& b) {
  doc.only(jb, "joint_bounds",
           {"enabled", "position", "velocity", "braking_share", "min_braking", "velocity_horizon", "position_horizon",
            "position_margin_deg", "return_speed"});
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
    JointBounds(robot, b, Derivative::Acceleration);
  } catch (const std::invalid_argument& e) {
    doc.fail(jb, "joint_bounds", e.what());
  }
}

// The file's joint_limits: a joint-limit avoidance task per joint with
// position limits (the others listed in `skipped`).
std::vector<std::shared_ptr<JointLimitTask>> loadJointLimits(const Doc& doc, const YAML::Node& jl,
                                                             const RobotModel& robot, const RunOptions& opt,
                                                             std::vector<std::string>& skipped) {
  std::vector<std::shared_ptr<JointLimitTask>> limits;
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
    if (robot.floatingBase() && j.idxV == 0) continue;  // the free flyer: not a joint of the log
    double lo = JointLimitTask::kInfinity, up = JointLimitTask::kInfinity;
    const bool given = ov && ov[j.name];
    if (given) {
      const Eigen::VectorXd b = doc.vector(ov[j.name], "joint_limits.limits_deg." + j.name, 2);
      lo = b[0] * kDeg;
      up = b[1] * kDeg;
    }
    if (j.nv != 1 || (!given && (j.continuous() || !std::isfinite(robot.positionLower()[j.idxQ]) ||
                                 !std::isfinite(robot.positionUpper()[j.idxQ])))) {
      skipped.push_back(j.name);
      continue;
    }
    try {
      limits.push_back(std::make_shared<JointLimitTask>("limit_" + j.name, robot, j.name, s, lo, up));
    } catch (const std::invalid_argument& ex) {
      doc.fail(given ? ov[j.name] : jl, given ? "joint_limits.limits_deg." + j.name : "joint_limits", ex.what());
    }
  }
  return limits;
}

// The file's stack: the levels (a split task by its non-singular part), the
// split tasks' singular parts with their level, and the stack by task name.
std::vector<std::vector<std::string>> loadStack(const Doc& doc, const YAML::Node& root, Scenario& sc,
                                                std::vector<StackLevel>& levels,
                                                std::vector<std::pair<std::shared_ptr<Task>, int>>& singularParts) {
  std::vector<std::vector<std::string>> planStack;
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
      const TaskEntry* e = sc.find(name);
      if (!e) doc.fail(l[j], where, "unknown task '" + name + "'");
      lv.push_back(e->parts.front());
      if (e->singular) singularParts.emplace_back(e->singular, static_cast<int>(k));
    }
    levels.push_back(lv);
  }
  return planStack;
}

// The file's contacts (a floating base's feet): each a point, a surface
// (four corners) or a surface's wrench, with its friction pyramid (or wrench
// cone) and normal-force bounds.
std::vector<ContactSettings> loadContacts(const Doc& doc, const YAML::Node& cn, const RobotModel& robot) {
  std::vector<ContactSettings> out;
  if (!cn.IsSequence() || cn.size() == 0) doc.fail(cn, "contacts", "expected a non-empty list of contacts");
  for (std::size_t i = 0; i < cn.size(); ++i) {
    const YAML::Node c = cn[i];
    const std::string where = "contacts[" + std::to_string(i) + "]";
    doc.only(c, where,
             {"name", "frame", "type", "half_length_m", "half_width_m", "friction", "facets", "normal",
              "min_normal_force_n", "max_normal_force_n"});
    ContactSettings s;
    s.frame = doc.as<std::string>(doc.req(c, "frame", where), where + ".frame");
    s.name = doc.get<std::string>(c, "name", s.frame, where);
    const std::string type = doc.get<std::string>(c, "type", "point", where);
    if (type != "point" && type != "surface" && type != "wrench")
      doc.fail(c["type"], where + ".type", "expected point, surface or wrench");
    s.surface = type != "point";
    s.wrench = type == "wrench";
    if (!s.surface && (c["half_length_m"] || c["half_width_m"]))
      doc.fail(c, where, "half_length_m and half_width_m are for a surface or wrench contact");
    s.halfLength = doc.num(c, "half_length_m", s.halfLength, where);
    s.halfWidth = doc.num(c, "half_width_m", s.halfWidth, where);
    s.friction = doc.num(c, "friction", s.friction, where);
    s.facets = doc.get<int>(c, "facets", s.facets, where);
    if (const YAML::Node n = c["normal"]) s.normal = doc.vector(n, where + ".normal", 3);
    // Any point may carry the whole weight unless told: the cap a placement opens up to.
    s.minNormalForce = doc.num(c, "min_normal_force_n", s.minNormalForce, where);
    s.maxNormalForce = doc.num(c, "max_normal_force_n", robot.mass() * 9.81, where);
    if (!(s.halfLength > 0) || !(s.halfWidth > 0)) doc.fail(c, where, "half_length_m and half_width_m must be > 0");
    for (const auto& other : out)
      if (other.name == s.name)
        doc.fail(c, where + ".name", "contact '" + s.name + "' defined twice");
      else if (other.frame == s.frame)
        doc.fail(c, where + ".frame", "frame '" + s.frame + "' already has a contact ('" + other.name + "')");
    out.push_back(s);
    try {
      Contacts(robot, {s});
    } catch (const std::invalid_argument& e) {
      doc.fail(c, where, e.what());
    }
  }
  return out;
}

// Refuses, before parsing, a text over the size limit or nested too deep.
void checkLimits(const std::string& path, const std::string& text) {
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
    if (c == '"' || c == '\'')
      quote = c;
    else if (c == '[' || c == '{') {
      if (++depth > kMaxNesting)
        throw ScenarioError(path + ":" + std::to_string(line) + ": nested deeper than " + std::to_string(kMaxNesting) +
                            " levels of brackets");
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
}

}  // namespace

Scenario load(const std::string& path, const std::string& text, const RunOptions& opt) {
  Doc doc{path};
  YAML::Node root;
  checkLimits(path, text);
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(path + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) throw ScenarioError(path + ": expected a mapping at the top level");
  doc.only(root, "",
           {"name",
            "robot",
            "rate_hz",
            "duration",
            "initial_q_deg",
            "solver",
            "damping",
            "soft_hold",
            "formulation",
            "tasks",
            "stack",
            "joint_limits",
            "joint_bounds",
            "obstacles",
            "obstacle_avoidance",
            "contacts",
            "force_regularization",
            "eliminate_forces",
            "transitions",
            "plant",
            "mujoco"});

  const std::string scenarioName = doc.get<std::string>(root, "name", std::filesystem::path(path).stem().string(), "");
  const std::string robotName = doc.as<std::string>(doc.req(root, "robot", ""), "robot");
  Scenario sc([&] {
    try {
      return RobotModel::load(robotName);
    } catch (const std::invalid_argument& e) {
      doc.fail(root["robot"], "robot", e.what());
    }
  }());
  sc.name = scenarioName;
  RobotModel& robot = sc.robot;
  const bool floating = robot.floatingBase();
  if (floating && !root["contacts"])
    doc.fail(
        root["robot"], "robot",
        "'" + robotName + "' has a floating base: give its `contacts` (where the world holds it), or it would fall");
  if (!floating && root["contacts"])
    doc.fail(root["contacts"], "contacts", "'" + robotName + "' is fixed to the world; contacts need a floating base");
  const int nv = robot.nv();
  const double rate = doc.num(root, "rate_hz", 2000.0, "");
  if (!(rate > 0) || !std::isfinite(rate)) doc.fail(root["rate_hz"], "rate_hz", "must be finite and > 0");
  const double dt = 1.0 / rate;
  sc.rate = rate;
  sc.dt = dt;
  const double duration = doc.number(doc.req(root, "duration", ""), "duration");
  if (!(duration > 0)) doc.fail(root["duration"], "duration", "must be > 0");
  sc.duration = duration;
  // Joint angles in degrees, one per 1-dof joint (a continuous joint's too:
  // q holds its (cos, sin)); q0 from them. A floating base starts at the
  // robot's default configuration (the SRDF's standing pose), its joints
  // there unless initial_q_deg gives them.
  sc.joints = robot.joints();
  if (floating) sc.joints.erase(sc.joints.begin());  // the free flyer: logged as base_*, not as a joint
  for (const JointInfo& j : sc.joints)
    if (j.nv != 1)
      doc.fail(root["robot"], "robot",
               "joint '" + j.name + "' has " + std::to_string(j.nv) +
                   " degrees of freedom; `hqp run` takes robots with 1-dof joints only");
  Eigen::VectorXd& angles0 = sc.angles0;
  Eigen::VectorXd& q0 = sc.q0;
  q0 = floating ? robot.defaultConfiguration() : robot.neutral();
  angles0 = Eigen::VectorXd::Zero(nv);
  robot.anglesOf(q0, angles0);
  const int joints = floating ? robot.actuatedDofs() : nv;
  if (root["initial_q_deg"]) {
    angles0.tail(joints) = doc.vector(root["initial_q_deg"], "initial_q_deg (degrees, one per joint)", joints) * kDeg;
    robot.fromAngles(angles0, q0);
  }
  if (duration * rate > static_cast<double>(kMaxTicks))
    doc.fail(root["duration"], "duration",
             "duration x rate_hz = " + std::to_string(std::llround(duration * rate)) +
                 " ticks; `hqp run` runs at most " + std::to_string(kMaxTicks) + " (its log would not fit)");
  const std::string solver =
      opt.solver.empty() ? doc.get<std::string>(root, "solver", defaultSolverName(), "") : opt.solver;
  sc.solver = solver;
  const double damping = doc.num(root, "damping", 0.0, "");
  if (!(damping >= 0.0) || !std::isfinite(damping)) doc.fail(root["damping"], "damping", "must be finite and >= 0");
  const double softHold = doc.num(root, "soft_hold", NativeSettings{}.softHold, "");
  if (root["soft_hold"]) {
    if (!(softHold >= 0.0) || !std::isfinite(softHold))
      doc.fail(root["soft_hold"], "soft_hold", "must be finite and >= 0");
    if (damping == 0.0) doc.fail(root["soft_hold"], "soft_hold", "applies to the damped mode only: set damping > 0");
  }
  TransitionStack::SolverFactory factory;
  try {
    SolverSettings settings;
    settings.setDamping(damping);
    settings.setSoftHold(softHold);
    factory = solverFactory(solver, settings);
  } catch (const std::invalid_argument& e) {
    if (!opt.solver.empty()) throw ScenarioError(path + ": --solver " + opt.solver + ": " + e.what());
    doc.fail(root["solver"], "solver", e.what());
  }
  sc.plant = opt.plant.empty() ? doc.get<std::string>(root, "plant", "aba", "") : opt.plant;
  if (sc.plant != "aba" && sc.plant != "mujoco") {
    if (!opt.plant.empty()) throw ScenarioError(path + ": --plant " + opt.plant + ": expected aba or mujoco");
    doc.fail(root["plant"], "plant", "'" + sc.plant + "': expected aba or mujoco");
  }
  if (const YAML::Node mj = root["mujoco"]) {
    doc.only(mj, "mujoco",
             {"substeps", "integrator", "floor", "floor_friction", "self_collision", "cone", "contact_time_constant",
              "soles"});
    MujocoSettings& ms = sc.mujoco;
    const double substeps = doc.num(mj, "substeps", ms.substeps, "mujoco");
    if (!(substeps >= 1 && substeps <= 1000) || substeps != std::floor(substeps))
      doc.fail(mj["substeps"], "mujoco.substeps", "must be a whole number in [1, 1000]");
    ms.substeps = static_cast<int>(substeps);
    ms.integrator = doc.get<std::string>(mj, "integrator", ms.integrator, "mujoco");
    ms.floor = doc.get<bool>(mj, "floor", ms.floor, "mujoco");
    ms.floorFriction = doc.num(mj, "floor_friction", ms.floorFriction, "mujoco");
    ms.selfCollision = doc.get<bool>(mj, "self_collision", ms.selfCollision, "mujoco");
    sc.mujocoSoles = doc.get<bool>(mj, "soles", sc.mujocoSoles, "mujoco");
    ms.cone = doc.get<std::string>(mj, "cone", ms.cone, "mujoco");
    ms.contactTimeConstant = doc.num(mj, "contact_time_constant", ms.contactTimeConstant, "mujoco");
    if (const MujocoSettingsDefect d = mujocoSettingsDefect(ms, dt); !d.key.empty())
      doc.fail(mj[d.key], "mujoco." + d.key, d.what);
    // The file's own plant (an option may choose another for this run).
    if (doc.get<std::string>(root, "plant", "aba", "") != "mujoco")
      doc.fail(mj, "mujoco", "applies to `plant: mujoco` only");
  }
  const std::string formulation = doc.get<std::string>(root, "formulation", "inverse_dynamics", "");
  if (formulation != "inverse_dynamics")
    doc.fail(root["formulation"], "formulation", "only inverse_dynamics is supported by `hqp run` so far");

  // ---------------------------------------------------------------- tasks
  std::vector<TaskEntry>& tasks = sc.tasks;
  const YAML::Node tnode = doc.req(root, "tasks", "");
  if (!tnode.IsSequence()) doc.fail(tnode, "tasks", "expected a list");
  for (std::size_t i = 0; i < tnode.size(); ++i) {
    const YAML::Node t = tnode[i];
    const std::string where = "tasks[" + std::to_string(i) + "]";
    const std::string name = doc.as<std::string>(doc.req(t, "name", where), where + ".name");
    if (sc.find(name)) doc.fail(t["name"], where + ".name", "task '" + name + "' defined twice");
    tasks.push_back(loadTask(doc, t, where, name, robot, angles0, opt));
  }

  // ---------------------------------------------------------------- the stack
  std::vector<StackLevel> levels;
  std::vector<std::pair<std::shared_ptr<Task>, int>> singularParts;  // and their level
  const std::vector<std::vector<std::string>> planStack = loadStack(doc, root, sc, levels, singularParts);
  // The URDF's joint position and velocity limits as the level below the
  // torque limits (JointBounds), unless the scenario turns them off.
  IdSettings& ids = sc.settings;
  ids.period = dt;
  if (const YAML::Node jb = root["joint_bounds"]) loadJointBounds(doc, jb, robot, ids.jointBounds);
  if (opt.noJointBounds) ids.jointBounds.position = ids.jointBounds.velocity = false;
  if (const YAML::Node cn = root["contacts"]) ids.contacts = loadContacts(doc, cn, robot);
  ids.forceRegularization = doc.get<bool>(root, "force_regularization", ids.forceRegularization, "");
  if (root["force_regularization"] && !floating)
    doc.fail(root["force_regularization"], "force_regularization", "applies to contacts: a floating base only");
  ids.eliminateForces = doc.get<bool>(root, "eliminate_forces", ids.eliminateForces, "");
  if (root["eliminate_forces"] && !floating)
    doc.fail(root["eliminate_forces"], "eliminate_forces", "applies to contacts: a floating base only");
  sc.controller = std::make_unique<InverseDynamics>(robot, levels, factory, ids);
  InverseDynamics& id = *sc.controller;
  for (const auto& [part, level] : singularParts) id.insertStateDriven(part, level, false);
  // The avoidance tasks (joint limits, obstacles) share one level at the top.
  std::vector<std::shared_ptr<Task>>& top = sc.top;
  auto addTop = [&](const std::shared_ptr<Task>& task) {
    id.insertStateDriven(task, 0, top.empty());
    top.push_back(task);
  };

  // Joint-limit avoidance: a state-driven task per joint, on one level at the
  // top; joints without position limits (continuous ones) are skipped.
  if (const YAML::Node jl = root["joint_limits"]) sc.limits = loadJointLimits(doc, jl, robot, opt, sc.limitsSkipped);
  for (const auto& limit : sc.limits) addTop(limit);

  // Obstacles, and one avoidance task per (link geometry, obstacle) pair.
  sc.obstacles = loadObstacles(doc, root, robot, opt);
  for (const auto& task : sc.obstacles.tasks) addTop(task);

  sc.requests = loadRequests(doc, root, sc, planStack, opt);
  // Every task of the file known from the start (those the requests bring in
  // later too), so that log.csv has a β column for each from its first row.
  for (const TaskEntry& e : sc.tasks)
    for (const auto& part : e.parts) id.addTask(part);
  return sc;
}

}  // namespace hqp::scenario
