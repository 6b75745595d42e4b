// Avoidance tasks, collision geometry and the scenario runner for the _hqp
// module (the rest is in hqp-module.cpp).
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "bindings.hpp"
#include "hqp/robot/collision.hpp"
#include "hqp/sim/scenario.hpp"
#include "hqp/tasks/obstacle-task.hpp"
#include "hqp/tasks/singularity-split.hpp"

namespace hqp::python {

using namespace nb::literals;

namespace {
Eigen::Vector3d vec3(const char* name, const VecIn& v) {
  checkVec(name, v, 3);
  return v;
}
}  // namespace

void bindAvoidance(nb::module_& m) {
  // ------------------------------------------------------------ obstacles and distances
  nb::enum_<ObstacleShape>(m, "ObstacleShape", "An obstacle's shape: Sphere, Capsule or Box.")
      .value("Sphere", ObstacleShape::Sphere)
      .value("Capsule", ObstacleShape::Capsule)
      .value("Box", ObstacleShape::Box);
  nb::class_<Obstacle>(m, "Obstacle",
                       "A sphere, capsule (axis z) or box at a pose, optionally moving: "
                       "p(t) = p0 + v t + offset * shape((t - start) / duration). Metres, seconds.")
      .def_static("sphere", &Obstacle::sphere, "name"_a, "radius"_a, "A sphere of radius r (m).")
      .def_static("capsule", &Obstacle::capsule, "name"_a, "radius"_a, "length"_a,
                  "A capsule of radius r and length l (m) along its frame's z axis, hemispherical ends.")
      .def_static(
          "box", [](std::string name, const VecIn& size) { return Obstacle::box(std::move(name), vec3("size", size)); },
          "name"_a, "size"_a, "Full edge lengths (3), m.")
      .def(
          "setPose",
          [](Obstacle& o, const VecIn& p, const Mat& R) {
            checkMat("rotation", R, 3, 3);
            o.setPose(vec3("position", p), R);
          },
          "position"_a, "rotation"_a = Mat(Mat::Identity(3, 3)), "Pose at t = 0: position (3) in W, R_WO (3 x 3).")
      .def(
          "setVelocity", [](Obstacle& o, const VecIn& v) { o.setVelocity(vec3("velocity", v)); }, "velocity"_a,
          "Constant velocity (3) in W, m/s.")
      .def(
          "setMove",
          [](Obstacle& o, const VecIn& offset, double start, double duration, Profile p) {
            o.setMove(vec3("offset", offset), start, duration, p);
          },
          "offset"_a, "start"_a, "duration"_a, "profile"_a = Profile::Quintic,
          "Moves the obstacle by offset (m) from start over duration (s) along a profile.")
      .def_prop_ro("name", &Obstacle::name)
      .def_prop_ro("shape", &Obstacle::shape)
      .def(
          "position", [](const Obstacle& o, double t) { return Vec(o.position(t)); }, "t"_a,
          "Its position at time t (m).")
      .def(
          "velocity", [](const Obstacle& o, double t) { return Vec(o.velocity(t)); }, "t"_a,
          "Its velocity at time t (m/s).")
      .def(
          "acceleration", [](const Obstacle& o, double t) { return Vec(o.acceleration(t)); }, "t"_a,
          "Its acceleration at time t (m/s^2).");
  nb::class_<Proximity>(m, "Proximity", "Closest points between a robot geometry and an obstacle (W, m).")
      .def_ro("distance", &Proximity::distance, "surface to surface; < 0 when penetrating")
      .def_prop_ro("robotPoint", [](const Proximity& p) { return Vec(p.robotPoint); })
      .def_prop_ro("obstaclePoint", [](const Proximity& p) { return Vec(p.obstaclePoint); })
      .def_prop_ro(
          "normal", [](const Proximity& p) { return Vec(p.normal); }, "unit, from the obstacle toward the robot");
  nb::class_<CollisionModel>(m, "CollisionModel",
                             "The robot's collision geometry from its URDF (the Panda: spheres and cylinders), "
                             "optionally only some links'.")
      .def(
          "__init__",
          [](CollisionModel* c, const RobotModel& robot, const std::vector<std::string>& links) {
            new (c) CollisionModel(robot, links);
          },
          "robot"_a, "links"_a = std::vector<std::string>{})
      .def_prop_ro("size", &CollisionModel::size, "number of link geometries")
      .def("name", &CollisionModel::name, "geometry"_a, "The name of geometry i (link and index).")
      .def("link", &CollisionModel::link, "geometry"_a, "The link geometry i belongs to.")
      .def("kind", &CollisionModel::kind, "geometry"_a,
           "The shape of geometry i: sphere, capsule, cylinder, box, mesh (watched through its convex hull) or other.")
      .def("radius", &CollisionModel::radius, "geometry"_a,
           "The radius of geometry i (m; sphere, capsule, cylinder; NaN otherwise).")
      .def("links", &CollisionModel::links, "The links whose geometry is watched.")
      .def("placement", &CollisionModel::placement, "data"_a, "geometry"_a,
           "Geometry i's placement in the world at the data's state.")
      .def(
          "distance",
          [](const CollisionModel& c, const RobotData& d, int g, const Obstacle& o, double t) {
            if (g < 0 || g >= c.size())
              throw nb::index_error(("geometry " + std::to_string(g) + " out of range").c_str());
            return c.distance(d, g, o, t);
          },
          "data"_a, "geometry"_a, "obstacle"_a, "t"_a = 0.0, "After RobotModel.update(data, q, v).");

  // ------------------------------------------------------------ avoidance tasks
  nb::class_<ObstacleSettings>(m, "ObstacleSettings", "Paper eq. 23-24: dRef, buffer (m), kp, kv, profile, abrupt.")
      .def(nb::init<>())
      .def_rw("dRef", &ObstacleSettings::dRef)
      .def_rw("buffer", &ObstacleSettings::buffer)
      .def_rw("kp", &ObstacleSettings::kp)
      .def_rw("kv", &ObstacleSettings::kv)
      .def_rw("profile", &ObstacleSettings::profile)
      .def_rw("abrupt", &ObstacleSettings::abrupt);
  nb::class_<ObstacleTask, Task>(m, "ObstacleTask",
                                 "One 1-row distance inequality for (robot geometry, obstacle), state-driven.")
      .def(nb::init<std::string, const RobotModel&, std::shared_ptr<const CollisionModel>, int,
                    std::shared_ptr<const Obstacle>, ObstacleSettings>(),
           "name"_a, "robot"_a, "collision"_a, "geometry"_a, "obstacle"_a, "settings"_a = ObstacleSettings{})
      .def("activation", &ObstacleTask::activation, "robot"_a, "data"_a,
           "beta at the last compute(): 0 at d_ref + buffer, 1 at d_ref.")
      .def("proximity", &ObstacleTask::proximity, "The last compute()'s closest points, normal and distance (m).");
  nb::class_<SingularitySettings>(m, "SingularitySettings",
                                  "Paper eq. 20-22: the singular part is off below wOff, on above wOn.")
      .def(nb::init<>())
      .def_rw("wOff", &SingularitySettings::wOff)
      .def_rw("wOn", &SingularitySettings::wOn)
      .def_rw("profile", &SingularitySettings::profile)
      .def_rw("abrupt", &SingularitySettings::abrupt);
  nb::class_<SingularitySplit>(m, "SingularitySplit", "Splits an equality task by the eigenvectors of J J^T.")
      .def(nb::init<std::shared_ptr<Task>, SingularitySettings>(), "base"_a, "settings"_a = SingularitySettings{})
      .def("manipulability", &SingularitySplit::manipulability, "sqrt(det(J J^T)) at the last update.")
      .def("activation", &SingularitySplit::activation, "beta of the singular part: 0 at w_off, 1 at w_on.")
      .def(
          "basis", [](const SingularitySplit& s) { return Mat(s.basis()); }, "(m x m), strongest direction first");
  nb::class_<SingularityPartTask, Task>(m, "SingularityPartTask",
                                        "The non-singular rows (m - 1) or the singular row (state-driven) of a split.")
      .def(nb::init<std::string, const RobotModel&, std::shared_ptr<SingularitySplit>, bool>(), "name"_a, "robot"_a,
           "split"_a, "singular"_a)
      .def("activation", &SingularityPartTask::activation, "robot"_a, "data"_a,
           "beta of the split's singular part (from the manipulability).");

  // ------------------------------------------------------------ scenarios
  nb::exception<ScenarioError>(m, "ScenarioError", PyExc_ValueError);
  m.attr("ScenarioError").attr("__doc__") =
      "A scenario that cannot be used: the message names the file, the line and the field (a ValueError).";
  nb::exception<RunError>(m, "RunError", PyExc_RuntimeError);
  m.attr("RunError").attr("__doc__") =
      "A scenario run that failed on the way (the simulation diverged, a control step failed): names the file and the "
      "time (a RuntimeError).";
  nb::class_<RunOptions>(m, "RunOptions",
                         "Options of a scenario run (run_scenario wraps them): output directory, abrupt changes, "
                         "avoidance, joint bounds, duration, dumps.")
      .def(nb::init<>())
      .def_rw("outDir", &RunOptions::outDir)
      .def_rw("noTransition", &RunOptions::noTransition)
      .def_rw("noAvoidance", &RunOptions::noAvoidance)
      .def_rw("noJointBounds", &RunOptions::noJointBounds)
      .def_rw("solver", &RunOptions::solver, "a solver name instead of the file's (empty: the file's)")
      .def_rw("plant", &RunOptions::plant, "'aba' or 'mujoco' instead of the file's plant (empty: the file's)")
      .def_rw("videoFps", &RunOptions::videoFps,
              "> 0: frames per simulated second for a video (outDir/mujoco.xml, outDir/frames.csv; hqp.video)")
      .def_rw("progress", &RunOptions::progress)
      .def_rw("duration", &RunOptions::duration, "> 0: simulate only this long (s)")
      .def_rw("dumpAt", &RunOptions::dumpAt, "times (s) whose tick's problems go to outDir/problems/t=TIME/");
  nb::class_<RunSummary>(m, "RunSummary",
                         "What a scenario run measured: ticks, torque steps, solve times, allocations, obstacle "
                         "distance, non-optimal ticks.")
      .def_ro("scenario", &RunSummary::scenario)
      .def_ro("ticks", &RunSummary::ticks)
      .def_ro("maxTorqueStep", &RunSummary::maxTorqueStep)
      .def_ro("maxAbsTorque", &RunSummary::maxAbsTorque)
      .def_ro("solveMedianUs", &RunSummary::solveMedianUs)
      .def_ro("solveP99Us", &RunSummary::solveP99Us)
      .def_ro("minObstacleDistance", &RunSummary::minObstacleDistance)
      .def_ro("nonOptimalTicks", &RunSummary::nonOptimalTicks);
  m.def("runScenario", &runScenario, "path"_a, "options"_a, nb::call_guard<nb::gil_scoped_release>(),
        "Runs a scenario file; writes log.csv and summary.json into options.outDir (no plots: see "
        "hqp.run_scenario). Heap allocations are not counted from Python (summary says null).");
  m.def("runScenarioText", &runScenarioText, "text"_a, "label"_a, "options"_a, nb::call_guard<nb::gil_scoped_release>(),
        "The same for a scenario given as text (YAML or JSON); label names it in messages.");
}

}  // namespace hqp::python
