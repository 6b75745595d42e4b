// The hqp Python module (nanobind). Names mirror the C++ ones one to one;
// C++ out-parameters become return values. Objects C++ keeps (tasks in a
// controller) are shared with Python through std::shared_ptr, so a task
// dropped in Python stays alive while a controller holds it.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/unique_ptr.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <sstream>

#include "hqp/formulations/contacts.hpp"
#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/formulations/inverse-kinematics.hpp"
#include "hqp/io/problem-file.hpp"
#include "hqp/sim/mujoco-plant.hpp"
#include "hqp/sim/plant.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/tasks/center-of-mass-task.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-limit-task.hpp"
#include "hqp/tasks/joint-task.hpp"
#include "hqp/tasks/momentum-task.hpp"
#include "hqp/transitions/transition-stack.hpp"

#include "bindings.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace hqp;
using namespace hqp::python;

namespace {

// IK and ID: the same constructor (a solver by name) and step().
template <class F, class Settings>
nb::class_<F, Formulation> bindFormulation(nb::module_& m, const char* name, const char* doc) {
  return nb::class_<F, Formulation>(m, name, doc)
      .def(
          "__init__",
          [](F* f, const RobotModel& robot, const std::vector<StackLevel>& levels, const std::string& solver,
             const Settings& settings, double damping) {
            if (!(damping >= 0.0) || !std::isfinite(damping)) throw nb::value_error("damping must be finite and >= 0");
            SolverSettings ss;
            ss.setDamping(damping);
            new (f) F(robot, levels, solverFactory(solver, ss), settings);
          },
          "robot"_a, "levels"_a, "solver"_a = std::string(defaultSolverName()), "settings"_a = Settings{},
          "damping"_a = 0.0,
          "levels: lists of tasks, highest priority first; solver: a makeSolver name; damping > 0: damped levels "
          "(as makeSolver's damping).")
      .def(
          "step",
          [](F& f, const VecIn& q, const VecIn& v, double t) {
            checkVec("q", q, f.robot().nq());
            checkVec("v", v, f.robot().nv());
            return f.step(q, v, t);
          },
          "q"_a, "v"_a, "t"_a, "One control tick at the measured state (q, v) and time t (s).");
}

}  // namespace

NB_MODULE(_hqp, m) {
  m.doc() = "hqp: hierarchical quadratic programming for robot whole-body control, with continuous task transitions";

  nb::exception<io::ProblemFileError>(m, "ProblemFileError", PyExc_ValueError);
  m.attr("ProblemFileError").attr("__doc__") =
      "A problem file that cannot be read: the message names the file and the field (a ValueError).";

  bindProblem(m);
  bindTransitions(m);

  // ------------------------------------------------------------ robot
  nb::class_<RobotData>(m, "RobotData", "Workspace of a RobotModel (create with RobotModel.createData()).")
      .def_prop_ro(
          "M", [](const RobotData& d) { return d.M; }, "(nv x nv) joint-space inertia")
      .def_prop_ro(
          "h", [](const RobotData& d) { return d.h; }, "(nv) nonlinear effects, N m")
      .def_prop_ro("q", [](const RobotData& d) { return d.q; })
      .def_prop_ro("v", [](const RobotData& d) { return d.v; });
  nb::class_<FramePose>(m, "FramePose", "A frame's placement: translation (3) in m, rotation (3 x 3), world axes.")
      .def_prop_ro(
          "translation", [](const FramePose& p) { return Vec(p.translation); }, "(3) origin in W, m")
      .def_prop_ro(
          "rotation", [](const FramePose& p) { return Mat(p.rotation); }, "(3 x 3) R_WF");
  nb::class_<RobotModel>(m, "RobotModel",
                         "A robot from URDF through Pinocchio. Jacobians LOCAL_WORLD_ALIGNED, linear rows first.")
      .def_static("load", &RobotModel::load, "name_or_path"_a,
                  "A robot by name (knownRobots(): arms, and floating-base humanoids and quadrupeds) or a URDF path")
      .def_static(
          "fromUrdf",
          [](const std::string& path, const std::vector<std::string>& locked, const std::string& name,
             const std::string& collision, bool floating, const std::string& srdf, const std::string& configuration) {
            return RobotModel::fromUrdf(path, UrdfOptions{locked, name, collision, floating, srdf, configuration});
          },
          "path"_a, "locked_joints"_a = std::vector<std::string>{}, "name"_a = "", "collision_urdf"_a = "",
          "floating_base"_a = false, "srdf"_a = "", "default_configuration"_a = "",
          "A URDF file: joints to lock, a name, another URDF to read the collision geometry from, a free-flyer "
          "root joint (q: position and quaternion x y z w first; v: the base velocity in its frame first), an "
          "SRDF whose group states become named configurations, and which of them defaultConfiguration() is")
      .def_static("knownRobots", &RobotModel::knownRobots, "The robots load() knows by name.")
      .def_prop_ro("name", &RobotModel::name)
      .def_prop_ro("nq", &RobotModel::nq)
      .def_prop_ro("nv", &RobotModel::nv)
      .def_prop_ro("positionLower", [](const RobotModel& r) { return Vec(r.positionLower()); })
      .def_prop_ro("positionUpper", [](const RobotModel& r) { return Vec(r.positionUpper()); })
      .def_prop_ro("velocityLimit", [](const RobotModel& r) { return Vec(r.velocityLimit()); })
      .def_prop_ro("effortLimit", [](const RobotModel& r) { return Vec(r.effortLimit()); })
      .def_prop_ro("floatingBase", &RobotModel::floatingBase, "A free-flyer root joint comes first in q and v.")
      .def_prop_ro("actuatedDofs", &RobotModel::actuatedDofs,
                   "Joints driven by torques (nv - 6 with a floating base): the last entries of v.")
      .def_prop_ro("mass", &RobotModel::mass, "Total mass (kg).")
      .def_prop_ro("frameCount", &RobotModel::frameCount, "Frames of the model (ids 0 .. frameCount - 1).")
      .def("neutral", &RobotModel::neutral, "The neutral configuration q (nq).")
      .def("configurationNames", &RobotModel::configurationNames,
           "The named configurations: the SRDF's group states and 'neutral'.")
      .def("configuration", &RobotModel::configuration, "name"_a,
           "A named configuration q (nq); raises ValueError naming the known ones.")
      .def("defaultConfiguration", &RobotModel::defaultConfiguration,
           "Where a run starts unless told (nq): the SRDF's standing configuration, or neutral with a floating "
           "base raised so its lowest frame is at z = 0.")
      .def("hasFrame", &RobotModel::hasFrame, "frame"_a, "Whether the model has a frame of that name.")
      .def("frameId", &RobotModel::frameId, "frame"_a, "The index of a frame; raises ValueError for an unknown name.")
      .def("frameName", &RobotModel::frameName, "id"_a, "The name of frame id.")
      .def("jointNames", &RobotModel::jointNames, "The joint names, in the order of v.")
      .def("createData", &RobotModel::createData, "Workspace for this model (one per thread).")
      .def(
          "update",
          [](const RobotModel& r, RobotData& d, const Vec& q, const Vec& v) {
            checkVec("q", q, r.nq());
            checkVec("v", v, r.nv());
            r.update(d, q, v);
          },
          "data"_a, "q"_a, "v"_a, "Kinematics, Jacobians, drifts, M and h at (q, v).")
      .def(
          "frameJacobian",
          [](const RobotModel& r, const RobotData& d, int frame) {
            Mat J(6, r.nv());
            r.frameJacobian(d, frame, J);
            return J;
          },
          "data"_a, "frame"_a, "(6 x nv), after update()")
      .def(
          "frameDrift", [](const RobotModel& r, const RobotData& d, int f) { return Vec(r.frameDrift(d, f)); },
          "data"_a, "frame"_a, "J̇q̇ (6), after update()")
      .def(
          "frameVelocity", [](const RobotModel& r, const RobotData& d, int f) { return Vec(r.frameVelocity(d, f)); },
          "data"_a, "frame"_a, "A frame's spatial velocity (6: linear, angular; world axes) at the data's state.")
      .def("framePose", &RobotModel::framePose, "data"_a, "frame"_a, "A frame's placement at the data's state.")
      .def(
          "forwardDynamics",
          [](const RobotModel& r, RobotData& d, const Vec& q, const Vec& v, const Vec& tau) {
            checkVec("q", q, r.nq());
            checkVec("v", v, r.nv());
            checkVec("tau", tau, r.nv());
            Vec a(r.nv());
            r.forwardDynamics(d, q, v, tau, a);
            return a;
          },
          "data"_a, "q"_a, "v"_a, "tau"_a, "ABA: joint accelerations (nv).");

  // ------------------------------------------------------------ tasks
  nb::class_<Task>(m, "Task", "A task: Jacobian, drift and the interval of its task velocity/acceleration.")
      .def_prop_ro("name", &Task::name)
      .def_prop_ro("dim", &Task::dim)
      .def_prop_ro(
          "error", [](const Task& t) { return Vec(t.error()); }, "(dim) reference minus current")
      .def_prop_ro("J", [](const Task& t) { return Mat(t.rows().J); })
      .def_prop_ro("drift", [](const Task& t) { return Vec(t.rows().drift); })
      .def_prop_ro("lower", [](const Task& t) { return Vec(t.rows().lower); })
      .def_prop_ro("upper", [](const Task& t) { return Vec(t.rows().upper); })
      .def("compute", &Task::compute, "robot"_a, "data"_a, "t"_a, "order"_a,
           "Fills the task's rows for the data's state at time t (derivative: what the formulation solves for).");
  nb::class_<FrameReference>(
      m, "FrameReference",
      "A frame task's target: pose, velocity (6: linear, angular) and acceleration (6), world axes at the frame.")
      .def(nb::init<>())
      .def_prop_rw(
          "position", [](const FrameReference& r) { return Vec(r.position); },
          [](FrameReference& r, const Vec& v) {
            checkVec("position", v, 3);
            r.position = v;
          })
      .def_prop_rw(
          "rotation", [](const FrameReference& r) { return Mat(r.rotation); },
          [](FrameReference& r, const Mat& R) {
            checkMat("rotation", R, 3, 3);
            r.rotation = R;
          })
      .def_prop_rw(
          "velocity", [](const FrameReference& r) { return Vec(r.velocity); },
          [](FrameReference& r, const Vec& v) {
            checkVec("velocity", v, 6);
            r.velocity = v;
          })
      .def_prop_rw(
          "acceleration", [](const FrameReference& r) { return Vec(r.acceleration); },
          [](FrameReference& r, const Vec& v) {
            checkVec("acceleration", v, 6);
            r.acceleration = v;
          });
  nb::class_<FrameTask, Task>(m, "FrameTask", "Frame placement (6-D), position or orientation, with PD gains.")
      .def(nb::init<std::string, const RobotModel&, const std::string&, FrameTaskMode>(), "name"_a, "robot"_a,
           "frame"_a, "mode"_a = FrameTaskMode::Full)
      .def("setGains", nb::overload_cast<double, double>(&FrameTask::setGains), "kp"_a, "kd"_a,
           "kp (1/s^2) and kd (1/s) of the task's PD law (ID; IK uses kp as 1/s).")
      .def("setReference", &FrameTask::setReference, "reference"_a,
           "The target pose, velocity and acceleration (a FrameReference).")
      .def("reference", &FrameTask::reference, "The current target.")
      .def("currentAsReference", &FrameTask::currentAsReference, "robot"_a, "data"_a,
           "The frame's pose at the data's state as a target (zero velocity and acceleration).");
  nb::class_<CenterOfMassReference>(m, "CenterOfMassReference",
                                    "A centre-of-mass target: position (3, world, m), velocity, acceleration.")
      .def(nb::init<>())
      .def_rw("position", &CenterOfMassReference::position, "(3) world, m")
      .def_rw("velocity", &CenterOfMassReference::velocity, "(3) m/s")
      .def_rw("acceleration", &CenterOfMassReference::acceleration, "(3) m/s^2");
  nb::class_<CenterOfMassTask, Task>(m, "CenterOfMassTask", "The centre of mass (3 rows, world axes), PD gains.")
      .def(nb::init<std::string, const RobotModel&>(), "name"_a, "robot"_a)
      .def("setGains", nb::overload_cast<double, double>(&CenterOfMassTask::setGains), "kp"_a, "kd"_a,
           "kp (1/s^2) and kd (1/s) of the task's PD law (ID; IK uses kp as 1/s).")
      .def("setReference", &CenterOfMassTask::setReference, "reference"_a, "The target (a CenterOfMassReference).")
      .def("reference", &CenterOfMassTask::reference, "The current target.")
      .def("currentAsReference", &CenterOfMassTask::currentAsReference, "robot"_a, "data"_a,
           "The centre of mass at the data's state as a target (at rest).");
  nb::enum_<MomentumTaskMode>(m, "MomentumTaskMode", "Which rows a momentum task has: Angular (3) or Full (6).")
      .value("Angular", MomentumTaskMode::Angular)
      .value("Full", MomentumTaskMode::Full);
  nb::class_<MomentumReference>(m, "MomentumReference",
                                "A momentum task's target: momentum h_ref and rate (6 each: linear, angular).")
      .def(nb::init<>())
      .def_rw("momentum", &MomentumReference::momentum, "(6) kg m/s, kg m^2/s; only the task's rows are read")
      .def_rw("rate", &MomentumReference::rate, "(6) its rate of change");
  nb::class_<MomentumTask, Task>(
      m, "MomentumTask",
      "The centroidal momentum A_g dq (about the centre of mass, world axes): its angular part or all of it. ID: "
      "A_g ddq = rate_ref + kd (h_ref - h); IK: A_g dq = h_ref. Default target 0: the task damps the momentum.")
      .def(nb::init<std::string, const RobotModel&, MomentumTaskMode>(), "name"_a, "robot"_a,
           "mode"_a = MomentumTaskMode::Angular)
      .def("setGain", &MomentumTask::setGain, "kd"_a, "kd (1/s) of the ID law.")
      .def("setReference", &MomentumTask::setReference, "reference"_a, "The target (a MomentumReference).")
      .def("reference", &MomentumTask::reference, "The current target.")
      .def_prop_ro("mode", &MomentumTask::mode, "Angular or Full.");
  nb::class_<JointTask, Task>(m, "JointTask", "Selected 1-dof joints (all: a posture task), PD gains.")
      .def(nb::init<std::string, const RobotModel&, const std::vector<std::string>&>(), "name"_a, "robot"_a,
           "joints"_a = std::vector<std::string>{})
      .def("setGains", &JointTask::setGains, "kp"_a, "kd"_a, "kp (1/s^2) and kd (1/s) of the task's PD law.")
      .def("setReference", &JointTask::setReference, "q"_a, "v"_a = Vec(), "a"_a = Vec(),
           "The target joint angles (dim), rad.");

  nb::class_<JointLimitSettings>(m, "JointLimitSettings", "Paper eq. 19: buffer (rad), kp, kv, profile, abrupt.")
      .def(nb::init<>())
      .def_rw("buffer", &JointLimitSettings::buffer)
      .def_rw("kp", &JointLimitSettings::kp)
      .def_rw("kv", &JointLimitSettings::kv)
      .def_rw("profile", &JointLimitSettings::profile)
      .def_rw("abrupt", &JointLimitSettings::abrupt);
  nb::class_<JointLimitTask, Task>(m, "JointLimitTask",
                                   "Joint-limit avoidance for one joint (paper eq. 19), state-driven.")
      .def(nb::init<std::string, const RobotModel&, const std::string&, JointLimitSettings, double, double>(), "name"_a,
           "robot"_a, "joint"_a, "settings"_a = JointLimitSettings{}, "lower"_a = JointLimitTask::kInfinity,
           "upper"_a = JointLimitTask::kInfinity, "lower/upper (rad) narrow the URDF limits; infinity keeps them.")
      .def("activation", &JointLimitTask::activation, "robot"_a, "data"_a,
           "beta at the data's state: 0 at the buffer's edge, 1 at the limit.")
      .def("lowerLimit", &JointLimitTask::lowerLimit, "The lower limit the task keeps (rad).")
      .def("upperLimit", &JointLimitTask::upperLimit, "The upper limit the task keeps (rad).");

  bindAvoidance(m);

  // ------------------------------------------------------------ plant
  nb::class_<PlantSettings>(
      m, "PlantSettings",
      "The plant: dt (s), torque saturation at the URDF limits, Gaussian torque noise (N m) and its seed.")
      .def(nb::init<>())
      .def_rw("dt", &PlantSettings::dt)
      .def_rw("saturateTorque", &PlantSettings::saturateTorque)
      .def_rw("torqueNoise", &PlantSettings::torqueNoise)
      .def_rw("seed", &PlantSettings::seed)
      .def_rw("holdKp", &PlantSettings::holdKp, "1/s^2, the held frames' stabilisation")
      .def_rw("holdKd", &PlantSettings::holdKd, "1/s");
  nb::class_<MujocoSole>(m, "MujocoSole", "A sole: a contact's rectangle in a link's x-y plane (MujocoSettings.soles).")
      .def(nb::init<>())
      .def(
          "__init__",
          [](MujocoSole* s, std::string link, double halfLength, double halfWidth) {
            new (s) MujocoSole{std::move(link), halfLength, halfWidth};
          },
          "link"_a, "half_length"_a, "half_width"_a)
      .def_rw("link", &MujocoSole::link)
      .def_rw("halfLength", &MujocoSole::halfLength, "m, along the link's x")
      .def_rw("halfWidth", &MujocoSole::halfWidth, "m, along the link's y");
  nb::class_<MujocoSettings>(m, "MujocoSettings", "How MujocoPlant builds and steps MuJoCo's model.")
      .def(nb::init<>())
      .def_rw("substeps", &MujocoSettings::substeps, "MuJoCo steps per control step")
      .def_rw("integrator", &MujocoSettings::integrator, "euler, rk4, implicit or implicitfast")
      .def_rw("floor", &MujocoSettings::floor, "a plane at z = 0")
      .def_rw("floorFriction", &MujocoSettings::floorFriction)
      .def_rw("selfCollision", &MujocoSettings::selfCollision)
      .def_rw("cone", &MujocoSettings::cone, "pyramidal or elliptic")
      .def_rw("contactTimeConstant", &MujocoSettings::contactTimeConstant,
              "s, every contact's softness (at least two MuJoCo timesteps)")
      .def_rw("soles", &MujocoSettings::soles, "soles as boxes that alone meet the floor for their foot");
  nb::class_<Plant>(m, "Plant",
                    "A simulated robot stepped by the commanded torque; the state in Pinocchio's conventions. "
                    "Plant(robot, q0, v0, settings) makes the ABA plant (AbaPlant); MujocoPlant simulates MuJoCo.")
      .def(nb::new_([](RobotModel robot, const Vec& q0, const Vec& v0, PlantSettings settings) {
             return std::unique_ptr<Plant>(new AbaPlant(std::move(robot), q0, v0, settings));
           }),
           "robot"_a, "q0"_a, "v0"_a, "settings"_a = PlantSettings{})
      .def(
          "step",
          [](Plant& p, const VecIn& tau) {
            checkVec("tau", tau, p.robot().nv());
            return p.step(tau);
          },
          "tau"_a, "Applies tau for one step; False if it or the state is not finite.")
      .def_prop_ro("q", [](const Plant& p) { return Vec(p.q()); })
      .def_prop_ro("v", [](const Plant& p) { return Vec(p.v()); })
      .def_prop_ro("a", [](const Plant& p) { return Vec(p.a()); })
      .def_prop_ro("appliedTorque", [](const Plant& p) { return Vec(p.appliedTorque()); })
      .def("time", &Plant::time, "The simulated time (s).")
      .def("hold", &Plant::hold, "frame"_a, "six_d"_a,
           "Holds the frame rigid to the world where it is now: its origin (six_d False) or its pose.")
      .def("release", &Plant::release, "frame"_a, "Lets a held frame go.")
      .def("held", &Plant::held, "frame"_a, "Whether the frame is held.")
      .def(
          "heldForce", [](const Plant& p, const std::string& f) { return Vec(p.heldForce(f)); }, "frame"_a,
          "The world's force (3, N; with the moment after it for a 6-D hold) on a held frame in the last step.");
  nb::class_<AbaPlant, Plant>(m, "AbaPlant",
                              "ABA forward dynamics, semi-implicit Euler at the control rate; with held frames, "
                              "Pinocchio's contact dynamics.")
      .def(nb::init<RobotModel, const Vec&, const Vec&, PlantSettings>(), "robot"_a, "q0"_a, "v0"_a,
           "settings"_a = PlantSettings{});
  nb::class_<MujocoPlant, Plant>(m, "MujocoPlant",
                                 "MuJoCo's model of the robot's URDF (floor, motors at the effort limits, a free "
                                 "joint for a floating base), stepped with the commanded torque.")
      .def(nb::init<RobotModel, const Vec&, const Vec&, PlantSettings, MujocoSettings>(), "robot"_a, "q0"_a, "v0"_a,
           "settings"_a = PlantSettings{}, "mujoco"_a = MujocoSettings{})
      .def_static("version", &MujocoPlant::version, "MuJoCo's version.")
      .def("modelXml", &MujocoPlant::modelXml,
           "The model as MJCF (mesh paths absolute): mujoco.MjModel.from_xml_string(...) shows this plant's state.")
      .def(
          "toMujoco",
          [](const MujocoPlant& p, const VecIn& q, const VecIn& v) {
            checkVec("q", q, p.robot().nq());
            checkVec("v", v, p.robot().nv());
            Eigen::VectorXd qpos(p.mujocoNq()), qvel(p.mujocoNv());
            p.toMujoco(q, v, qpos.data(), qvel.data());
            return nb::make_tuple(Vec(qpos), Vec(qvel));
          },
          "q"_a, "v"_a, "(qpos, qvel): Pinocchio's q (nq), v (nv) in MuJoCo's conventions and joint order.")
      .def(
          "fromMujoco",
          [](const MujocoPlant& p, const VecIn& qpos, const VecIn& qvel) {
            checkVec("qpos", qpos, p.mujocoNq());
            checkVec("qvel", qvel, p.mujocoNv());
            Eigen::VectorXd q(p.robot().nq()), v(p.robot().nv());
            p.fromMujoco(qpos.data(), qvel.data(), q, v);
            return nb::make_tuple(Vec(q), Vec(v));
          },
          "qpos"_a, "qvel"_a, "(q, v): MuJoCo's qpos, qvel in Pinocchio's conventions.")
      .def(
          "floorForce", [](const MujocoPlant& p, const std::string& link) { return Vec(p.floorForce(link)); }, "link"_a,
          "The floor's force (3, N, world axes) on the rigid body the URDF link is part of, in the last step.")
      .def("obstacleContact", &MujocoPlant::obstacleContact,
           "The deepest penetration (m) of a contact between the robot and an obstacle in the last step; -1: none.")
      .def("droppedMeshes", &MujocoPlant::droppedMeshes,
           "Collision meshes of the URDF MuJoCo cannot read (left out of its model).");

  // ------------------------------------------------------------ formulations
  nb::class_<JointBoundSettings>(m, "JointBoundSettings",
                                 "The URDF position and velocity limits as the level below the hard level.")
      .def(nb::init<>())
      .def_rw("position", &JointBoundSettings::position)
      .def_rw("velocity", &JointBoundSettings::velocity)
      .def_rw("brakingShare", &JointBoundSettings::brakingShare)
      .def_rw("minBraking", &JointBoundSettings::minBraking)
      .def_rw("velocityHorizon", &JointBoundSettings::velocityHorizon)
      .def_rw("positionHorizon", &JointBoundSettings::positionHorizon)
      .def_rw("positionMargin", &JointBoundSettings::positionMargin)
      .def_rw("returnSpeed", &JointBoundSettings::returnSpeed);
  nb::class_<JointBounds>(m, "JointBounds",
                          "The URDF's joint position and velocity limits as the level below the hard one (viable under "
                          "the torque limits in ID).")
      .def_prop_ro("rows", &JointBounds::rows)
      .def("withoutPositionBound", &JointBounds::withoutPositionBound,
           "The joints without a position bound (no URDF position limits, or continuous).")
      .def("withoutVelocityBound", &JointBounds::withoutVelocityBound,
           "The joints without a velocity bound (no URDF velocity limit).");
  nb::class_<IkSettings>(m, "IkSettings", "Inverse-kinematics settings: the joint bounds level and the control period.")
      .def(nb::init<>())
      .def_rw("jointBounds", &IkSettings::jointBounds)
      .def_rw("period", &IkSettings::period);
  nb::class_<ContactSettings>(m, "ContactSettings",
                              "A contact with the world: a point (the frame's origin) or a surface (its four corners "
                              "in the frame's xy plane), each point's force in a friction pyramid; or a surface's "
                              "wrench (force and moment at the frame) in the rectangle's contact wrench cone.")
      .def(nb::init<>())
      .def_rw("name", &ContactSettings::name)
      .def_rw("frame", &ContactSettings::frame, "the contact frame (a sole or a foot tip)")
      .def_rw("surface", &ContactSettings::surface, "four corner points instead of one")
      .def_rw("wrench", &ContactSettings::wrench,
              "a surface's wrench (6 variables) in its wrench cone instead of four corner forces")
      .def_rw("halfLength", &ContactSettings::halfLength, "m, along the frame's x")
      .def_rw("halfWidth", &ContactSettings::halfWidth, "m, along the frame's y")
      .def_rw("friction", &ContactSettings::friction, "the friction coefficient mu")
      .def_rw("facets", &ContactSettings::facets, "faces of the friction pyramid (>= 3)")
      .def_rw("normal", &ContactSettings::normal, "(3) world axes")
      .def_rw("minNormalForce", &ContactSettings::minNormalForce, "N per point (>= 0; a wrench: four points')")
      .def_rw("maxNormalForce", &ContactSettings::maxNormalForce, "N per point (a wrench: four points')")
      .def("__repr__", [](const ContactSettings& c) {
        return "ContactSettings(" + c.name + " at " + c.frame +
               (c.wrench    ? ", wrench"
                : c.surface ? ", surface"
                            : ", point") +
               ")";
      });
  nb::class_<IdSettings>(m, "IdSettings",
                         "Inverse-dynamics settings: torque limits, acceleration limits, the joint bounds level, the "
                         "control period, the contacts.")
      .def(nb::init<>())
      .def_rw("torqueLimits", &IdSettings::torqueLimits)
      .def_rw("accelerationLimit", &IdSettings::accelerationLimit)
      .def_rw("jointBounds", &IdSettings::jointBounds)
      .def_rw("period", &IdSettings::period)
      .def_rw("contacts", &IdSettings::contacts, "a list of ContactSettings (assign the whole list)")
      .def_rw("forceRegularization", &IdSettings::forceRegularization,
              "with contacts, a level below every task minimising |f|^2")
      .def_rw("eliminateForces", &IdSettings::eliminateForces,
              "floating base with contacts: the base rows solved for forces (faster), else hard equalities");
  nb::enum_<ContactPhase>(m, "ContactPhase", "Where a contact change (liftContact, placeContact) is.")
      .value("Idle", ContactPhase::Idle)
      .value("Shifting", ContactPhase::Shifting)
      .value("Releasing", ContactPhase::Releasing)
      .value("Freeing", ContactPhase::Freeing)
      .value("Engaging", ContactPhase::Engaging);
  nb::class_<ContactChange>(m, "ContactChange", "How liftContact / placeContact change a contact.")
      .def(nb::init<>())
      .def_rw("com", &ContactChange::com, "the CenterOfMassTask whose reference shifts (None: no shift)")
      .def_rw("shiftDuration", &ContactChange::shiftDuration, "s, the centre of mass's move (a quintic)")
      .def_rw("duration", &ContactChange::duration, "s, gamma's ramp")
      .def_rw("taskDuration", &ContactChange::taskDuration, "s, the hold / free task replace")
      .def_rw("profile", &ContactChange::profile, "gamma's and the tasks' profile");
  nb::class_<Formulation>(m, "Formulation",
                          "The common part of InverseKinematics and InverseDynamics: the robot, the tasks, the "
                          "transition stack and its requests.")
      .def("robot", &Formulation::robot, nb::rv_policy::reference_internal,
           "The robot model the controller was made with.")
      .def("problem", &Formulation::problem, nb::rv_policy::reference_internal,
           "The main problem of the last step (a Hierarchy).")
      .def("solution", &Formulation::solution, nb::rv_policy::reference_internal,
           "The main problem's solution of the last step.")
      .def("hardConflict", &Formulation::hardConflict,
           "After a step with status HardInfeasible: the hard rows that conflict, named (HardConflict).")
      .def("transitions", &Formulation::transitions, nb::rv_policy::reference_internal,
           "The TransitionStack behind the controller (its progress, queue, counts).")
      .def("jointBounds", &Formulation::jointBounds, nb::rv_policy::reference_internal,
           "The joint bounds level (JointBounds).")
      .def("resetJointBounds", &Formulation::resetJointBounds,
           "Forgets the limits the joint bounds relaxed for a state beyond them (a new start).")
      .def_prop_ro("period", &Formulation::period)
      .def("addTask", &Formulation::addTask, "task"_a,
           "Makes a task known without putting it in the stack (the requests below do this too).")
      .def("insert", &Formulation::insert, "task"_a, "level"_a, "new_level"_a, "t"_a, "duration"_a,
           "profile"_a = Profile::Cubic,
           "Inserts a task at level (a new level, or into that one) over duration s from t; waits in the queue if it "
           "cannot start yet.")
      .def("remove", &Formulation::remove, "task"_a, "t"_a, "duration"_a, "profile"_a = Profile::Cubic,
           "Removes a task over duration s from t.")
      .def("replace", &Formulation::replace, "old_task"_a, "new_task"_a, "t"_a, "duration"_a,
           "profile"_a = Profile::Cubic, "Replaces old_task by new_task in its place over duration s from t.")
      .def("reorder", &Formulation::reorder, "new_order"_a, "t"_a, "duration"_a, "profile"_a = Profile::Cubic,
           "Moves to a new order (levels of tasks, every task of the stack once) over duration s from t.")
      .def("insertStateDriven", &Formulation::insertStateDriven, "task"_a, "level"_a, "new_level"_a,
           "Inserts a task whose beta follows the state (its activation(), or setBeta).")
      .def("setBeta", &Formulation::setBeta, "task"_a, "beta"_a,
           "Sets the beta of a state-driven task for the next step.")
      .def("order", &Formulation::order, "The current order, as task names per level.")
      .def("dumpProblems", &Formulation::dumpProblems, "dir"_a,
           "Writes the last step's problems as hqp-problem/1 files into dir; returns the paths.");
  bindFormulation<InverseKinematics, IkSettings>(m, "InverseKinematics", "x = dq; first level: joint bounds.")
      .def_prop_ro(
          "velocity", [](const InverseKinematics& f) { return Vec(f.velocity()); }, "(nv) rad/s (a copy)");
  bindFormulation<InverseDynamics, IdSettings>(
      m, "InverseDynamics", "x = ddq, tau = M ddq + h; hard level: torque limits; then joint bounds.")
      .def_prop_ro(
          "acceleration", [](const InverseDynamics& f) { return Vec(f.acceleration()); }, "(nv) rad/s^2 (a copy)")
      .def_prop_ro(
          "torque", [](const InverseDynamics& f) { return Vec(f.torque()); }, "(nv) N m (a copy)")
      .def_prop_ro(
          "contactForces", [](const InverseDynamics& f) { return Vec(f.contactForces()); },
          "every contact point's force (3 per point, world axes, N; a copy)")
      .def(
          "contactForce", [](const InverseDynamics& f, const std::string& c) { return Vec(f.contactForce(c)); },
          "contact"_a, "The total force of a contact (3, world axes, N).")
      .def("setContactActivation", &InverseDynamics::setContactActivation, "contact"_a, "gamma"_a,
           "The share gamma in [0, 1] of a contact's force bounds (0: no force).")
      .def("contactActivation", &InverseDynamics::contactActivation, "contact"_a, "The contact's gamma.")
      .def("engageContact", &InverseDynamics::engageContact, "contact"_a, "t"_a, "duration"_a,
           "profile"_a = Profile::Cubic, "The contact's gamma to 1 over duration s from t (its bounds open).")
      .def("releaseContact", &InverseDynamics::releaseContact, "contact"_a, "t"_a, "duration"_a,
           "profile"_a = Profile::Cubic,
           "The contact's gamma to 0 over duration s from t, its points' normal forces capped at the last step's.")
      .def("contactChanging", &InverseDynamics::contactChanging, "contact"_a,
           "Whether a ramp of the contact's gamma is running.")
      .def("liftContact", &InverseDynamics::liftContact, "contact"_a, "hold"_a, "free"_a, "t"_a,
           "how"_a = ContactChange{},
           "Takes a contact off as one request: the centre of mass over the contacts that stay (how.com), the load "
           "off (gamma to 0), then the hold task replaced by the free one. Each step() moves it on.")
      .def("placeContact", &InverseDynamics::placeContact, "contact"_a, "free"_a, "hold"_a, "t"_a,
           "how"_a = ContactChange{},
           "Puts a contact on as one request: the free task replaced by the hold task and gamma to 1 together, "
           "then the centre of mass over every contact (how.com).")
      .def("contactPhase", &InverseDynamics::contactPhase, "contact"_a,
           "Where a liftContact / placeContact of the contact is (ContactPhase).")
      .def("queuedContactChanges", &InverseDynamics::queuedContactChanges, "contact"_a,
           "Changes of the contact waiting for the one running to end.")
      .def("droppedContactChanges", &InverseDynamics::droppedContactChanges,
           "Queued changes no longer valid at their turn, with the reason.")
      .def("tookUpContactRequest", &InverseDynamics::tookUpContactRequest,
           "The last step started a queued contact change or a lift's task swap (a stack request: it allocates).");
}
