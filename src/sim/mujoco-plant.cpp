#include "hqp/sim/mujoco-plant.hpp"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace hqp {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument("MujocoPlant: " + what); }

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot read URDF '" + path + "'");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// package://NAME/rest: NAME is a folder named so among the URDF's
// ancestors, or a folder NAME inside one of them, or inside an entry of
// ROS_PACKAGE_PATH.
std::string resolvePackage(const std::string& name, const fs::path& urdfDir) {
  std::vector<fs::path> roots;
  for (fs::path p = urdfDir; !p.empty(); p = p.parent_path()) {
    roots.push_back(p);
    if (p == p.parent_path()) break;
  }
  if (const char* rpp = std::getenv("ROS_PACKAGE_PATH")) {
    std::stringstream ss(rpp);
    for (std::string item; std::getline(ss, item, ':');)
      if (!item.empty()) roots.emplace_back(item);
  }
  std::error_code ec;
  for (const fs::path& r : roots) {
    if (r.filename() == name && fs::is_directory(r, ec)) return r.string();
    if (fs::is_directory(r / name, ec)) return (r / name).string();
  }
  fail("cannot find package '" + name + "' (package:// in the URDF) above '" + urdfDir.string() +
       "' nor in ROS_PACKAGE_PATH");
}

bool meshMujocoReads(const std::string& file) {
  std::string ext = fs::path(file).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".stl" || ext == ".obj" || ext == ".msh";
}

// The URDF as MuJoCo is to read it: without <visual> elements, with mesh
// paths absolute, without collision meshes MuJoCo cannot decode (their
// files listed in `dropped`), and MuJoCo's compiler options for it.
std::string prepareUrdf(const std::string& path, std::vector<std::string>& dropped) {
  std::string s = readFile(path);
  const fs::path dir = fs::absolute(fs::path(path)).parent_path();
  auto eraseElements = [&s](const std::string& tag, auto&& keep) {
    for (std::size_t at = 0; (at = s.find("<" + tag, at)) != std::string::npos;) {
      const char next = at + tag.size() + 1 < s.size() ? s[at + tag.size() + 1] : '\0';
      if (next != ' ' && next != '>' && next != '/' && next != '\n' && next != '\t' && next != '\r') {
        at += tag.size() + 1;
        continue;
      }
      const std::size_t open = s.find('>', at);
      if (open == std::string::npos) fail("malformed URDF: <" + tag + " is not closed");
      std::size_t end = open + 1;
      if (s[open - 1] != '/') {
        const std::size_t close = s.find("</" + tag + ">", open);
        if (close == std::string::npos) fail("malformed URDF: <" + tag + "> without </" + tag + ">");
        end = close + tag.size() + 3;
      }
      if (keep(s.substr(at, end - at))) {
        at = end;
      } else {
        s.erase(at, end - at);
      }
    }
  };
  eraseElements("visual", [](const std::string&) { return false; });
  // Mesh paths: package:// and file:// resolved, relative ones from the URDF's folder.
  for (std::size_t at = 0; (at = s.find("filename=", at)) != std::string::npos;) {
    const std::size_t q0 = at + 9;
    if (q0 >= s.size() || (s[q0] != '"' && s[q0] != '\'')) {
      at = q0;
      continue;
    }
    const std::size_t q1 = s.find(s[q0], q0 + 1);
    if (q1 == std::string::npos) fail("malformed URDF: unterminated filename attribute");
    std::string f = s.substr(q0 + 1, q1 - q0 - 1);
    if (f.rfind("package://", 0) == 0) {
      const std::string rest = f.substr(10);
      const std::size_t slash = rest.find('/');
      const std::string pkg = rest.substr(0, slash);
      f = resolvePackage(pkg, dir) + (slash == std::string::npos ? "" : rest.substr(slash));
    } else if (f.rfind("file://", 0) == 0) {
      f = f.substr(7);
    } else if (!fs::path(f).is_absolute()) {
      f = (dir / f).string();
    }
    s.replace(q0 + 1, q1 - q0 - 1, f);
    at = q0 + 1 + f.size();
  }
  eraseElements("collision", [&dropped](const std::string& e) {
    const std::size_t at = e.find("filename=");
    if (at == std::string::npos) return true;
    const char quote = e[at + 9];
    const std::string f = e.substr(at + 10, e.find(quote, at + 10) - at - 10);
    if (meshMujocoReads(f)) return true;
    dropped.push_back(f);
    return false;
  });
  const std::size_t robot = s.find("<robot");
  if (robot == std::string::npos) fail("'" + path + "' has no <robot> element");
  const std::size_t open = s.find('>', robot);
  if (open == std::string::npos) fail("malformed URDF: <robot is not closed");
  s.insert(open + 1,
           "<mujoco><compiler strippath=\"false\" fusestatic=\"false\" discardvisual=\"true\" "
           "inertiafromgeom=\"false\" angle=\"radian\"/></mujoco>");
  return s;
}

struct Integrator {
  const char* name;
  int code;
};
constexpr Integrator kIntegrators[] = {
    {"euler", mjINT_EULER}, {"rk4", mjINT_RK4}, {"implicit", mjINT_IMPLICIT}, {"implicitfast", mjINT_IMPLICITFAST}};

Eigen::Quaterniond quatOf(const double* wxyz) { return Eigen::Quaterniond(wxyz[0], wxyz[1], wxyz[2], wxyz[3]); }

}  // namespace

struct MujocoPlant::Impl {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  bool floating = false;
  int rootQ = 0, rootV = 0;  // the free joint's qpos / qvel addresses
  // 1-dof joints: Pinocchio's idx q (cos for a continuous one), idx v; MuJoCo's qpos, dof.
  struct Joint {
    int q, v, mq, mv;
    bool continuous;
  };
  std::vector<Joint> joints;
  std::vector<int> actuatorDof;  // per actuator: its index in v
  std::vector<std::string> dropped;
  std::vector<int> mocap;          // per obstacle: its mocap index
  std::vector<char> obstacleGeom;  // per geom: whether it is an obstacle's
  std::string xml;                 // the compiled spec as MJCF
  int floorGeom = -1;
  // The state before a step, restored when it diverges.
  std::vector<double> qpos0, qvel0, act0, warm0;
  double time0 = 0.0;
  ~Impl() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
};

MujocoSettingsDefect mujocoSettingsDefect(const MujocoSettings& s, double dt) {
  if (s.substeps < 1) return {"substeps", "must be >= 1, got " + std::to_string(s.substeps)};
  if (std::none_of(std::begin(kIntegrators), std::end(kIntegrators),
                   [&](const Integrator& i) { return s.integrator == i.name; }))
    return {"integrator", "'" + s.integrator + "': expected euler, rk4, implicit or implicitfast"};
  if (!(s.floorFriction > 0) || !std::isfinite(s.floorFriction))
    return {"floor_friction", "must be finite and > 0, got " + std::to_string(s.floorFriction)};
  if (s.cone != "pyramidal" && s.cone != "elliptic")
    return {"cone", "'" + s.cone + "': expected pyramidal or elliptic"};
  const double least = 2 * dt / s.substeps;
  if (!(s.contactTimeConstant >= least) || !std::isfinite(s.contactTimeConstant))
    return {"contact_time_constant", "must be finite and at least two MuJoCo timesteps (" + std::to_string(least) +
                                         " s), got " + std::to_string(s.contactTimeConstant)};
  return {};
}

std::string MujocoPlant::version() { return mj_versionString(); }

MujocoPlant::MujocoPlant(RobotModel robot, const Eigen::VectorXd& q0, const Eigen::VectorXd& v0, PlantSettings settings,
                         MujocoSettings mujoco)
    : Plant("MujocoPlant", std::move(robot), q0, v0, settings), impl_(std::make_unique<Impl>()), m_(std::move(mujoco)) {
  if (const MujocoSettingsDefect d = mujocoSettingsDefect(m_, s_.dt); !d.key.empty()) fail(d.key + ": " + d.what);
  int integrator = 0;
  for (std::size_t i = 0; i < std::size(kIntegrators); ++i)
    if (m_.integrator == kIntegrators[i].name) integrator = kIntegrators[i].code;

  Impl& I = *impl_;
  const std::string xml = prepareUrdf(robot_.urdfPath(), I.dropped);
  char err[1024] = "";
  mjSpec* spec = mj_parseXMLString(xml.c_str(), nullptr, err, sizeof err);
  if (!spec) fail("MuJoCo cannot read '" + robot_.urdfPath() + "': " + err);
  struct SpecGuard {
    mjSpec* s;
    ~SpecGuard() { mj_deleteSpec(s); }
  } guard{spec};

  // Joints the controller's model has not: locked where it locks them (0,
  // or the limit nearest to it), their body moved there, the joint deleted.
  const std::vector<JointInfo> pinJoints = robot_.joints();
  auto known = [&](const std::string& n) {
    return std::any_of(pinJoints.begin(), pinJoints.end(), [&](const JointInfo& j) { return j.name == n; });
  };
  std::vector<mjsElement*> lock;
  std::vector<std::string> lockedNames;
  for (mjsElement* e = mjs_firstElement(spec, mjOBJ_JOINT); e; e = mjs_nextElement(spec, e)) {
    const std::string n = mjs_getString(mjs_getName(e));
    if (!known(n)) {
      lock.push_back(e);
      lockedNames.push_back(n);
    }
  }
  // Equality constraints (URDF mimic joints) on a locked joint go with it.
  std::vector<mjsElement*> dropEq;
  for (mjsElement* e = mjs_firstElement(spec, mjOBJ_EQUALITY); e; e = mjs_nextElement(spec, e)) {
    mjsEquality* q = mjs_asEquality(e);
    const std::string a = mjs_getString(q->name1), b = mjs_getString(q->name2);
    if (std::find(lockedNames.begin(), lockedNames.end(), a) != lockedNames.end() ||
        std::find(lockedNames.begin(), lockedNames.end(), b) != lockedNames.end())
      dropEq.push_back(e);
  }
  for (mjsElement* e : dropEq) mjs_delete(spec, e);
  for (mjsElement* e : lock) {
    mjsJoint* j = mjs_asJoint(e);
    if (j->type != mjJNT_HINGE && j->type != mjJNT_SLIDE)
      fail("joint '" + std::string(mjs_getString(mjs_getName(e))) + "' of the URDF is not in the robot's model");
    double value = 0.0;
    if (j->limited != mjLIMITED_FALSE && j->range[0] <= j->range[1]) value = std::clamp(0.0, j->range[0], j->range[1]);
    if (value != 0.0) {
      mjsBody* b = mjs_getParent(e);
      const Eigen::Quaterniond R = quatOf(b->quat).normalized();
      const Eigen::Vector3d axis = Eigen::Vector3d(j->axis[0], j->axis[1], j->axis[2]).normalized();
      const Eigen::Vector3d p(j->pos[0], j->pos[1], j->pos[2]);
      Eigen::Vector3d pos(b->pos[0], b->pos[1], b->pos[2]);
      Eigen::Quaterniond Q = R;
      if (j->type == mjJNT_SLIDE) {
        pos += R * (value * axis);
      } else {
        const Eigen::AngleAxisd turn(value, axis);
        pos += R * (p - turn * p);
        Q = R * Eigen::Quaterniond(turn);
      }
      for (int k = 0; k < 3; ++k) b->pos[k] = pos[k];
      b->quat[0] = Q.w();
      b->quat[1] = Q.x();
      b->quat[2] = Q.y();
      b->quat[3] = Q.z();
    }
    mjs_delete(spec, e);
  }
  mjsBody* world = mjs_findBody(spec, "world");
  if (robot_.floatingBase()) {
    mjsElement* first = mjs_firstChild(world, mjOBJ_BODY, 0);
    if (!first) fail("the URDF has no root link to float");
    mjsJoint* free = mjs_addFreeJoint(mjs_asBody(first));
    free->align = mjALIGNFREE_FALSE;
    mjs_setName(free->element, "root_joint");
  }
  // Contacts: the robot's geoms with the world's (floor, obstacles) only, unless selfCollision.
  for (mjsElement* e = mjs_firstElement(spec, mjOBJ_GEOM); e; e = mjs_nextElement(spec, e)) {
    mjsGeom* g = mjs_asGeom(e);
    if (g->contype == 0 && g->conaffinity == 0) continue;
    g->contype = m_.selfCollision ? 3 : 2;
    g->conaffinity = m_.selfCollision ? 3 : 1;
  }
  if (m_.floor) {
    mjsGeom* floor = mjs_addGeom(world, nullptr);
    mjs_setName(floor->element, "floor");
    floor->type = mjGEOM_PLANE;
    floor->size[0] = floor->size[1] = 0.0;  // infinite
    floor->size[2] = 0.05;
    floor->friction[0] = m_.floorFriction;
    floor->contype = 1;
    floor->conaffinity = 2;
  }
  for (const MujocoSole& sole : m_.soles) {
    if (!(sole.halfLength > 0) || !(sole.halfWidth > 0) || !std::isfinite(sole.halfLength) ||
        !std::isfinite(sole.halfWidth))
      fail("sole of '" + sole.link + "': half length and width must be finite and > 0");
    mjsBody* b = mjs_findBody(spec, sole.link.c_str());
    if (!b) fail("sole of '" + sole.link + "': no such link in MuJoCo's model of the URDF");
    mjsGeom* g = mjs_addGeom(b, nullptr);
    mjs_setName(g->element, ("sole_" + sole.link).c_str());
    g->type = mjGEOM_BOX;
    const double half = 0.005;  // m: half the box's thickness, inside the foot
    g->size[0] = sole.halfLength;
    g->size[1] = sole.halfWidth;
    g->size[2] = half;
    g->pos[0] = g->pos[1] = 0.0;
    g->pos[2] = half;
  }
  for (const auto& o : m_.obstacles) {
    if (!o) fail("an obstacle is null");
    mjsBody* b = mjs_addBody(world, nullptr);
    mjs_setName(b->element, ("obstacle_" + o->name()).c_str());
    b->mocap = 1;
    mjsGeom* g = mjs_addGeom(b, nullptr);
    mjs_setName(g->element, o->name().c_str());
    switch (o->shape()) {
      case ObstacleShape::Sphere:
        g->type = mjGEOM_SPHERE;
        g->size[0] = o->radius();
        break;
      case ObstacleShape::Capsule:
        g->type = mjGEOM_CAPSULE;
        g->size[0] = o->radius();
        g->size[1] = 0.5 * o->length();
        break;
      case ObstacleShape::Box:
        g->type = mjGEOM_BOX;
        for (int k = 0; k < 3; ++k) g->size[k] = 0.5 * o->size()[k];
        break;
    }
    g->contype = 1;
    g->conaffinity = 2;
    g->rgba[0] = 0.8f;
    g->rgba[1] = 0.3f;
    g->rgba[2] = 0.2f;
    g->rgba[3] = 1.0f;
  }
  // Motors on the actuated joints, in the order of v.
  for (const JointInfo& j : pinJoints) {
    if (j.nv != 1) continue;
    mjsActuator* a = mjs_addActuator(spec, nullptr);
    mjs_setName(a->element, ("motor_" + j.name).c_str());
    a->trntype = mjTRN_JOINT;
    mjs_setString(a->target, j.name.c_str());
    a->gear[0] = 1.0;
    const double limit = robot_.effortLimit()[j.idxV];
    if (s_.saturateTorque && std::isfinite(limit) && limit > 0) {
      a->ctrllimited = mjLIMITED_TRUE;
      a->ctrlrange[0] = -limit;
      a->ctrlrange[1] = limit;
    } else {
      a->ctrllimited = mjLIMITED_FALSE;
    }
    I.actuatorDof.push_back(j.idxV);
  }
  I.m = mj_compile(spec, nullptr);
  if (!I.m) fail("MuJoCo cannot compile '" + robot_.urdfPath() + "': " + mjs_getError(spec));
  {
    std::vector<char> buf(1 << 16);
    int need = mj_saveXMLString(spec, buf.data(), static_cast<int>(buf.size()), err, sizeof err);
    if (need > 0) {
      buf.resize(static_cast<std::size_t>(need) + 1);
      need = mj_saveXMLString(spec, buf.data(), static_cast<int>(buf.size()), err, sizeof err);
    }
    if (need != 0) fail(std::string("MuJoCo cannot write its model as MJCF: ") + err);
    I.xml = buf.data();
  }
  I.m->opt.timestep = s_.dt / m_.substeps;
  I.m->opt.integrator = integrator;
  I.m->opt.cone = m_.cone == "elliptic" ? mjCONE_ELLIPTIC : mjCONE_PYRAMIDAL;
  for (int g = 0; g < I.m->ngeom; ++g) {
    I.m->geom_solref[mjNREF * g] = m_.contactTimeConstant;
    I.m->geom_solref[mjNREF * g + 1] = 1.0;
  }
  I.d = mj_makeData(I.m);
  if (!I.d) fail("MuJoCo cannot allocate its data");

  // Joints matched by name.
  for (const JointInfo& j : pinJoints) {
    const int id = mj_name2id(I.m, mjOBJ_JOINT, j.name.c_str());
    if (id < 0) fail("joint '" + j.name + "' of the robot's model is not in MuJoCo's model of its URDF");
    const int type = I.m->jnt_type[id];
    if (j.nv == 6 && type == mjJNT_FREE) {
      I.floating = true;
      I.rootQ = I.m->jnt_qposadr[id];
      I.rootV = I.m->jnt_dofadr[id];
    } else if (j.nv == 1 && (type == mjJNT_HINGE || type == mjJNT_SLIDE)) {
      I.joints.push_back({j.idxQ, j.idxV, I.m->jnt_qposadr[id], I.m->jnt_dofadr[id], j.continuous()});
    } else {
      fail("joint '" + j.name + "': its kind in MuJoCo's model (type " + std::to_string(type) +
           ") does not match the robot's (" + std::to_string(j.nv) + " dof)");
    }
  }
  if (I.m->nv != robot_.nv())
    fail("MuJoCo's model has " + std::to_string(I.m->nv) + " degrees of freedom, the robot's " +
         std::to_string(robot_.nv()));
  for (const auto& o : m_.obstacles) {
    const int b = mj_name2id(I.m, mjOBJ_BODY, ("obstacle_" + o->name()).c_str());
    if (b < 0 || I.m->body_mocapid[b] < 0) fail("obstacle '" + o->name() + "' is not a mocap body (a name twice?)");
    I.mocap.push_back(I.m->body_mocapid[b]);
  }
  I.floorGeom = m_.floor ? mj_name2id(I.m, mjOBJ_GEOM, "floor") : -1;
  for (const MujocoSole& sole : m_.soles) {  // the sole alone meets the floor for its foot
    const int box = mj_name2id(I.m, mjOBJ_GEOM, ("sole_" + sole.link).c_str());
    const int weld = I.m->body_weldid[I.m->geom_bodyid[box]];
    for (int g = 0; g < I.m->ngeom; ++g)
      if (g != box && I.m->body_weldid[I.m->geom_bodyid[g]] == weld)
        I.m->geom_contype[g] = I.m->geom_conaffinity[g] = 0;
  }
  I.obstacleGeom.assign(I.m->ngeom, 0);
  for (const auto& o : m_.obstacles)
    I.obstacleGeom[I.m->body_geomadr[mj_name2id(I.m, mjOBJ_BODY, ("obstacle_" + o->name()).c_str())]] = 1;
  I.qpos0.resize(I.m->nq);
  I.qvel0.resize(I.m->nv);
  I.act0.resize(I.m->na);
  I.warm0.resize(I.m->nv);
  toMujoco(q_, v_, I.d->qpos, I.d->qvel);
  placeObstacles(0.0);
  mj_forward(I.m, I.d);
}

void MujocoPlant::placeObstacles(double t) {
  Impl& I = *impl_;
  for (std::size_t i = 0; i < I.mocap.size(); ++i) {
    const Obstacle& o = *m_.obstacles[i];
    const Eigen::Vector3d p = o.position(t);
    const Eigen::Quaterniond Q(o.rotation());
    double* pos = I.d->mocap_pos + 3 * I.mocap[i];
    double* quat = I.d->mocap_quat + 4 * I.mocap[i];
    for (int k = 0; k < 3; ++k) pos[k] = p[k];
    quat[0] = Q.w();
    quat[1] = Q.x();
    quat[2] = Q.y();
    quat[3] = Q.z();
  }
}

MujocoPlant::~MujocoPlant() = default;

const mjModel_* MujocoPlant::model() const { return impl_->m; }
const mjData_* MujocoPlant::data() const { return impl_->d; }

Eigen::Vector3d MujocoPlant::floorForce(const std::string& link) const {
  const int b = bodyId(link);
  if (b < 0) fail("no body '" + link + "' in MuJoCo's model (a link merged into its parent?)");
  return floorForce(b);
}

Eigen::Vector3d MujocoPlant::floorForce(int body) const {
  const Impl& I = *impl_;
  const mjModel* m = I.m;
  Eigen::Vector3d F = Eigen::Vector3d::Zero();
  if (body < 0 || body >= m->nbody) return F;
  const int weld = m->body_weldid[body], floor = I.floorGeom;
  if (floor < 0) return F;
  for (int i = 0; i < I.d->ncon; ++i) {
    const mjContact& c = I.d->contact[i];
    const int g0 = c.geom[0], g1 = c.geom[1];
    int sign = 0;  // the force on geom[1] is +frameᵀ f (the normal points from geom[0] to geom[1])
    if (g0 == floor && g1 >= 0 && m->body_weldid[m->geom_bodyid[g1]] == weld) sign = 1;
    if (g1 == floor && g0 >= 0 && m->body_weldid[m->geom_bodyid[g0]] == weld) sign = -1;
    if (sign == 0) continue;
    mjtNum f[6];
    mj_contactForce(m, I.d, i, f);
    for (int k = 0; k < 3; ++k) F[k] += sign * (c.frame[k] * f[0] + c.frame[3 + k] * f[1] + c.frame[6 + k] * f[2]);
  }
  return F;
}

double MujocoPlant::obstacleContact() const {
  const Impl& I = *impl_;
  double deepest = -1.0;
  for (int i = 0; i < I.d->ncon; ++i) {
    const mjContact& c = I.d->contact[i];
    if (I.obstacleGeom[c.geom[0]] || I.obstacleGeom[c.geom[1]]) deepest = std::max(deepest, std::max(0.0, -c.dist));
  }
  return deepest;
}

int MujocoPlant::mujocoNq() const { return impl_->m->nq; }
int MujocoPlant::mujocoNv() const { return impl_->m->nv; }

const std::string& MujocoPlant::modelXml() const { return impl_->xml; }

const std::vector<std::string>& MujocoPlant::droppedMeshes() const { return impl_->dropped; }

int MujocoPlant::bodyId(const std::string& link) const { return mj_name2id(impl_->m, mjOBJ_BODY, link.c_str()); }

void MujocoPlant::toMujoco(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v,
                           double* qpos, double* qvel) const {
  const Impl& I = *impl_;
  if (I.floating) {
    // Pinocchio: (p, x, y, z, w), v = (R_WBᵀ ṗ, ω_B); MuJoCo: (p, w, x, y, z), (ṗ, ω_B).
    Eigen::Quaterniond Q(q[6], q[3], q[4], q[5]);
    Q.normalize();
    for (int k = 0; k < 3; ++k) qpos[I.rootQ + k] = q[k];
    qpos[I.rootQ + 3] = Q.w();
    qpos[I.rootQ + 4] = Q.x();
    qpos[I.rootQ + 5] = Q.y();
    qpos[I.rootQ + 6] = Q.z();
    const Eigen::Vector3d lin = Q * Eigen::Vector3d(v.head<3>());
    for (int k = 0; k < 3; ++k) {
      qvel[I.rootV + k] = lin[k];
      qvel[I.rootV + 3 + k] = v[3 + k];
    }
  }
  for (const Impl::Joint& j : I.joints) {
    qpos[j.mq] = j.continuous ? std::atan2(q[j.q + 1], q[j.q]) : q[j.q];
    qvel[j.mv] = v[j.v];
  }
}

void MujocoPlant::fromMujoco(const double* qpos, const double* qvel, Eigen::Ref<Eigen::VectorXd> q,
                             Eigen::Ref<Eigen::VectorXd> v) const {
  const Impl& I = *impl_;
  if (I.floating) {
    Eigen::Quaterniond Q = quatOf(qpos + I.rootQ + 3);
    Q.normalize();
    for (int k = 0; k < 3; ++k) q[k] = qpos[I.rootQ + k];
    q[3] = Q.x();
    q[4] = Q.y();
    q[5] = Q.z();
    q[6] = Q.w();
    const Eigen::Vector3d lin = Q.conjugate() * Eigen::Vector3d(qvel[I.rootV], qvel[I.rootV + 1], qvel[I.rootV + 2]);
    for (int k = 0; k < 3; ++k) {
      v[k] = lin[k];
      v[3 + k] = qvel[I.rootV + 3 + k];
    }
  }
  for (const Impl::Joint& j : I.joints) {
    if (j.continuous) {
      q[j.q] = std::cos(qpos[j.mq]);
      q[j.q + 1] = std::sin(qpos[j.mq]);
    } else {
      q[j.q] = qpos[j.mq];
    }
    v[j.v] = qvel[j.mv];
  }
}

bool MujocoPlant::step(const Eigen::Ref<const Eigen::VectorXd>& tau) {
  if (!takeTorque(tau)) return false;
  Impl& I = *impl_;
  mjModel* m = I.m;
  mjData* d = I.d;
  std::copy(d->qpos, d->qpos + m->nq, I.qpos0.begin());
  std::copy(d->qvel, d->qvel + m->nv, I.qvel0.begin());
  std::copy(d->act, d->act + m->na, I.act0.begin());
  std::copy(d->qacc_warmstart, d->qacc_warmstart + m->nv, I.warm0.begin());
  I.time0 = d->time;
  for (std::size_t i = 0; i < I.actuatorDof.size(); ++i) d->ctrl[i] = tau_[I.actuatorDof[i]];
  for (int k = 0; k < m_.substeps; ++k) {
    placeObstacles(t_ + k * m->opt.timestep);
    mj_step(m, d);
  }
  bool finite = true;
  for (int i = 0; i < m->nq && finite; ++i) finite = std::isfinite(d->qpos[i]);
  for (int i = 0; i < m->nv && finite; ++i) finite = std::isfinite(d->qvel[i]) && std::isfinite(d->qacc[i]);
  if (!finite) {
    std::copy(I.qpos0.begin(), I.qpos0.end(), d->qpos);
    std::copy(I.qvel0.begin(), I.qvel0.end(), d->qvel);
    std::copy(I.act0.begin(), I.act0.end(), d->act);
    std::copy(I.warm0.begin(), I.warm0.end(), d->qacc_warmstart);
    d->time = I.time0;
    mj_forward(m, d);
    return false;
  }
  // v̇ in Pinocchio's convention at the state the step started from (where
  // MuJoCo took qacc): the base's linear part is d/dt (R_WBᵀ ṗ) = R_WBᵀ p̈ − ω_B × (R_WBᵀ ṗ).
  for (const Impl::Joint& j : I.joints) a_[j.v] = d->qacc[j.mv];
  if (I.floating) {
    const Eigen::Quaterniond Q = quatOf(I.qpos0.data() + I.rootQ + 3).normalized();
    const Eigen::Vector3d pdd(d->qacc[I.rootV], d->qacc[I.rootV + 1], d->qacc[I.rootV + 2]);
    const Eigen::Vector3d pd(I.qvel0[I.rootV], I.qvel0[I.rootV + 1], I.qvel0[I.rootV + 2]);
    const Eigen::Vector3d w(I.qvel0[I.rootV + 3], I.qvel0[I.rootV + 4], I.qvel0[I.rootV + 5]);
    a_.head<3>() = Q.conjugate() * pdd - w.cross(Q.conjugate() * pd);
    for (int k = 0; k < 3; ++k) a_[3 + k] = d->qacc[I.rootV + 3 + k];
  }
  fromMujoco(d->qpos, d->qvel, q_, v_);
  t_ += s_.dt;
  return true;
}

void MujocoPlant::hold(const std::string& frame, bool) {
  fail("cannot hold '" + frame + "': the MuJoCo plant's contacts are with its floor, it holds no frame");
}

void MujocoPlant::release(const std::string& frame) { fail("frame '" + frame + "' is not held"); }

Eigen::VectorXd MujocoPlant::heldForce(const std::string& frame) const { fail("frame '" + frame + "' is not held"); }

}  // namespace hqp
