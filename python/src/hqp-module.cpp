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

#include <sstream>

#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/formulations/inverse-kinematics.hpp"
#include "hqp/io/problem-file.hpp"
#include "hqp/sim/plant.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-limit-task.hpp"
#include "hqp/tasks/joint-task.hpp"
#include "hqp/transitions/transition-stack.hpp"

#include "bindings.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace hqp;
using namespace hqp::python;

namespace {

// Level A/lower/upper setters keep the shape the level was made with.
template <class F>
auto levelSetter(const char* name, F get) {
  return [name, get](Level& l, const Mat& value) {
    Mat& target = get(l);
    checkMat(name, value, target.rows(), target.cols());
    target = value;
  };
}

// IK and ID: the same constructor (a solver by name) and step().
template <class F, class Settings>
nb::class_<F, Formulation> bindFormulation(nb::module_& m, const char* name, const char* doc) {
  return nb::class_<F, Formulation>(m, name, doc)
      .def(
          "__init__",
          [](F* f, const RobotModel& robot, const std::vector<StackLevel>& levels, const std::string& solver,
             const Settings& settings) { new (f) F(robot, levels, solverFactory(solver), settings); },
          "robot"_a, "levels"_a, "solver"_a = std::string(defaultSolverName()), "settings"_a = Settings{})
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

  // ------------------------------------------------------------ enums
  nb::enum_<SolveStatus>(m, "SolveStatus", "Outcome of a hierarchical solve.")
      .value("Optimal", SolveStatus::Optimal)
      .value("HardInfeasible", SolveStatus::HardInfeasible)
      .value("IterationLimit", SolveStatus::IterationLimit)
      .value("NumericalFailure", SolveStatus::NumericalFailure)
      .value("TimeLimit", SolveStatus::TimeLimit)
      .def(
          "__str__", [](SolveStatus v) { return std::string(toString(v)); }, "the name the CLI and summary.json use");
  nb::enum_<LevelStatus>(m, "LevelStatus", "Outcome for one level.")
      .value("Optimal", LevelStatus::Optimal)
      .value("Empty", LevelStatus::Empty)
      .value("IterationLimit", LevelStatus::IterationLimit)
      .value("NumericalFailure", LevelStatus::NumericalFailure)
      .value("NotSolved", LevelStatus::NotSolved)
      .value("TimeLimit", LevelStatus::TimeLimit)
      .def(
          "__str__", [](LevelStatus v) { return std::string(toString(v)); }, "the name the CLI and summary.json use");
  nb::enum_<Profile>(m, "Profile", "Activation profile s -> [0, 1].")
      .value("Linear", Profile::Linear)
      .value("Cubic", Profile::Cubic)
      .value("Quintic", Profile::Quintic)
      .value("Sigmoid", Profile::Sigmoid)
      .def(
          "__str__", [](Profile v) { return std::string(toString(v)); }, "the name the CLI and summary.json use");
  nb::enum_<TaskPhase>(m, "TaskPhase",
                       "Where a task is in its transitions: Absent, Settled, Inserting, Removing, ReplacedOut, "
                       "ReplacedIn, Falling, Rising, StateDriven.")
      .value("Absent", TaskPhase::Absent)
      .value("Settled", TaskPhase::Settled)
      .value("Inserting", TaskPhase::Inserting)
      .value("Removing", TaskPhase::Removing)
      .value("ReplacedOut", TaskPhase::ReplacedOut)
      .value("ReplacedIn", TaskPhase::ReplacedIn)
      .value("Falling", TaskPhase::Falling)
      .value("Rising", TaskPhase::Rising)
      .value("StateDriven", TaskPhase::StateDriven)
      .def(
          "__str__", [](TaskPhase v) { return std::string(toString(v)); }, "the name the CLI and summary.json use");
  nb::enum_<FrameTaskMode>(m, "FrameTaskMode",
                           "Which rows a frame task has: Full (6), Position (3) or Orientation (3).")
      .value("Full", FrameTaskMode::Full)
      .value("Position", FrameTaskMode::Position)
      .value("Orientation", FrameTaskMode::Orientation);
  nb::enum_<Derivative>(m, "Derivative", "Velocity: IK (x = dq); Acceleration: ID (x = ddq).")
      .value("Velocity", Derivative::Velocity)
      .value("Acceleration", Derivative::Acceleration);

  // ------------------------------------------------------------ problem
  nb::class_<Level>(m, "Level", "One priority level: lower <= A x <= upper (rows m, variables n).")
      .def(nb::init<std::string, int, int, bool>(), "name"_a, "rows"_a, "n"_a, "hard"_a = false,
           "A zero (rows x n), bounds free (-inf, +inf).")
      .def_rw("name", &Level::name)
      .def_rw("hard", &Level::hard)
      .def_prop_ro("rows", &Level::rows)
      .def_prop_rw(
          "A", [](Level& l) { return Eigen::Ref<Mat>(l.A); },
          levelSetter("Level.A", [](Level& l) -> Mat& { return l.A; }), nb::rv_policy::reference_internal,
          "(m x n) rows: a view (A[i, j] = v writes the level); assigning A checks the shape")
      .def_prop_rw(
          "lower", [](Level& l) { return Eigen::Ref<Vec>(l.lower); },
          [](Level& l, const Vec& v) {
            checkVec("Level.lower", v, l.A.rows());
            l.lower = v;
          },
          nb::rv_policy::reference_internal, "(m) lower bounds, -inf where unbounded (a view, as A)")
      .def_prop_rw(
          "upper", [](Level& l) { return Eigen::Ref<Vec>(l.upper); },
          [](Level& l, const Vec& v) {
            checkVec("Level.upper", v, l.A.rows());
            l.upper = v;
          },
          nb::rv_policy::reference_internal, "(m) upper bounds, +inf where unbounded (a view, as A)");

  nb::class_<Hierarchy>(m, "Hierarchy", "Ordered levels over n variables; level 0 may be hard.")
      .def(nb::init<int>(), "n"_a)
      .def_rw("n", &Hierarchy::n)
      .def(
          "levelCount", [](const Hierarchy& h) { return h.levels.size(); }, "The number of levels.")
      .def(
          "level",
          [](Hierarchy& h, std::size_t k) -> Level& {
            if (k >= h.levels.size()) throw nb::index_error(("level " + std::to_string(k) + " out of range").c_str());
            return h.levels[k];
          },
          "k"_a, nb::rv_policy::reference_internal, "Level k (a view: changing it changes the problem).")
      .def(
          "addLevel",
          [](Hierarchy& h, const std::string& name, const Mat& A, const Vec& lower, const Vec& upper, bool hard) {
            if (A.cols() != h.n) checkMat("A", A, A.rows(), h.n);
            checkVec("lower", lower, A.rows());
            checkVec("upper", upper, A.rows());
            Level& l = h.addLevel(name, static_cast<int>(A.rows()), hard);
            l.A = A;
            l.lower = lower;
            l.upper = upper;
            return &l;
          },
          "name"_a, "A"_a, "lower"_a, "upper"_a, "hard"_a = false, nb::rv_policy::reference_internal,
          "Appends a level (A: m x n; lower, upper: m, use -inf/+inf for no bound).")
      .def("validate", &Hierarchy::validate, "Raises ValueError naming the level and field that is wrong.")
      .def("totalRows", &Hierarchy::totalRows, "The number of rows over every level.");
  m.def(
      "residual",
      [](const Level& l, const Vec& x) {
        checkVec("x", x, l.A.cols());
        return residual(l, x);
      },
      "level"_a, "x"_a, "||max(0, lower - A x, A x - upper)||_2");

  nb::class_<LevelResult>(
      m, "LevelResult",
      "One level of a solve: residual ||max(0, l - Ax, Ax - u)||, the rank its active rows add, its status.")
      .def_ro("residual", &LevelResult::residual)
      .def_ro("rank", &LevelResult::rank)
      .def_ro("status", &LevelResult::status)
      .def("__repr__", [](const LevelResult& l) {
        return "LevelResult(residual=" + std::to_string(l.residual) + ", rank=" + std::to_string(l.rank) +
               ", status=" + toString(l.status) + ")";
      });
  nb::class_<HierarchySolution>(m, "HierarchySolution",
                                "A solve's result: status, x (n), per-level residual, rank and status, counts.")
      .def_ro("status", &HierarchySolution::status)
      .def_prop_ro(
          "x", [](const HierarchySolution& s) { return s.x; }, "(n) the least-norm solution")
      .def_ro("levels", &HierarchySolution::levels)
      .def_ro("qpSolves", &HierarchySolution::qpSolves)
      .def_ro("levelSolves", &HierarchySolution::levelSolves)
      .def_ro("iterations", &HierarchySolution::iterations)
      .def("solvedLevels", &HierarchySolution::solvedLevels,
           "How many leading levels were solved fully (all after an Optimal solve).")
      .def("__repr__", [](const HierarchySolution& s) {
        return std::string("HierarchySolution(status=") + toString(s.status) + ", n=" + std::to_string(s.x.size()) +
               ", levels=" + std::to_string(s.levels.size()) + ", iterations=" + std::to_string(s.iterations) + ")";
      });

  nb::class_<HierarchicalSolver>(
      m, "HierarchicalSolver",
      "A solver of hierarchical problems (makeSolver): setup(shape) once, then solve(problem) per tick.")
      .def_prop_ro("name", &HierarchicalSolver::name)
      .def("setup", &HierarchicalSolver::setup, "shape"_a,
           "Sizes the solver for problems of this shape (allocates; solve() then does not).")
      .def(
          "solve",
          [](HierarchicalSolver& s, const Hierarchy& h) {
            h.validate();
            HierarchySolution sol;
            s.solve(h, sol);
            return sol;
          },
          "problem"_a, "Validates and solves; returns a HierarchySolution.");
  m.def(
      "makeSolver",
      [](const std::string& name, int maxIterations, double timeBudget, double damping) {
        if (!(timeBudget >= 0.0)) throw nb::value_error("time_budget must be >= 0 (seconds)");
        if (!(damping >= 0.0)) throw nb::value_error("damping must be >= 0");
        SolverSettings settings = SolverSettings::withMaxIterations(maxIterations);
        settings.native.timeBudget = timeBudget;
        settings.setDamping(damping);
        return makeSolver(name, settings);
      },
      "name"_a, "max_iterations"_a = 0, "time_budget"_a = 0.0, "damping"_a = 0.0,
      "'native' (hqp's hierarchical solver, the default) | 'eiquadprog' | 'proxqp' | 'qpoases' (the cascade on "
      "that QP backend). max_iterations > 0 bounds working-set changes (native) or backend iterations per level "
      "(cascade); 0 keeps the solver's default. time_budget > 0 (native only): seconds a solve may take; when it "
      "runs out the status is TimeLimit and the levels with status Optimal are solved (solvedLevels()). damping > 0: "
      "every soft level minimises ||w||^2 + damping^2 ||x||^2 (damped least squares).");
  m.def("solverNames", &solverNames, "The names makeSolver accepts.");
  m.def(
      "defaultSolverName", [] { return std::string(defaultSolverName()); },
      "The solver used when none is named (the fastest that is correct).");

  m.def(
      "parseProblem", [](const std::string& text) { return io::parseProblem(text); }, "text"_a,
      "An hqp-problem/1 JSON text as a Hierarchy; raises ProblemFileError naming the field.");
  m.def("readProblemFile", &io::readProblemFile, "path"_a,
        "An hqp-problem/1 file as a Hierarchy; raises ProblemFileError naming the file and field.");
  m.def("writeProblem", &io::writeProblem, "problem"_a, "A Hierarchy as hqp-problem/1 JSON text.");
  m.def("writeProblemFile", &io::writeProblemFile, "problem"_a, "path"_a,
        "Writes a Hierarchy as an hqp-problem/1 file (for hqp solve).");

  // ------------------------------------------------------------ activations
  m.def("shape", &shape, "profile"_a, "s"_a, "The profile's value at s in [0, 1].");
  nb::class_<TimedActivation>(m, "TimedActivation", "beta from `from` to `to` over [start, start + duration] s.")
      .def(nb::init<>())
      .def(
          "__init__",
          [](TimedActivation* a, double start, double duration, double from, double to, Profile p) {
            new (a) TimedActivation{start, duration, from, to, p};
          },
          "start"_a, "duration"_a, "from_"_a = 0.0, "to"_a = 1.0, "profile"_a = Profile::Cubic)
      .def_rw("start", &TimedActivation::start)
      .def_rw("duration", &TimedActivation::duration)
      .def_rw("profile", &TimedActivation::profile)
      .def("at", &TimedActivation::at, "t"_a, "beta at time t (s).")
      .def("finished", &TimedActivation::finished, "t"_a, "Whether the transition has reached its end at t.")
      .def("remaining", &TimedActivation::remaining, "t"_a, "Time left at t (s), 0 once finished.");
  nb::class_<BufferActivation>(m, "BufferActivation", "State-driven beta: 0 at `off`, 1 at `on`.")
      .def(
          "__init__",
          [](BufferActivation* a, double off, double on, Profile p) {
            new (a) BufferActivation{off, on, p};
          },
          "off"_a, "on"_a, "profile"_a = Profile::Cubic)
      .def_rw("off", &BufferActivation::off)
      .def_rw("on", &BufferActivation::on)
      .def_rw("profile", &BufferActivation::profile)
      .def_rw("switchAt", &BufferActivation::switchAt,
              "None (continuous), or the signal value where beta switches between 0 and 1")
      .def("at", &BufferActivation::at, "signal"_a, "beta for a signal value.");

  // ------------------------------------------------------------ transition stack (rows only)
  nb::class_<TaskProgress>(m, "TaskProgress",
                           "A task's place in the stack: name, level, beta, phase, time left of its transition (s), "
                           "requests waiting for it.")
      .def_ro("name", &TaskProgress::name)
      .def_ro("level", &TaskProgress::level)
      .def_ro("beta", &TaskProgress::beta)
      .def_ro("phase", &TaskProgress::phase)
      .def_ro("remaining", &TaskProgress::remaining)
      .def_ro("queued", &TaskProgress::queued, "queued requests that name the task")
      .def("__repr__", [](const TaskProgress& p) {
        return "TaskProgress(name='" + p.name + "', level=" + std::to_string(p.level) +
               ", beta=" + std::to_string(p.beta) + ", phase=" + toString(p.phase) +
               ", remaining=" + std::to_string(p.remaining) + ", queued=" + std::to_string(p.queued) + ")";
      });
  nb::enum_<ReorderRule>(m, "ReorderRule", "How a reorder blends (see TransitionStack).")
      .value("RiseFromOld", ReorderRule::RiseFromOld,
             "the new order at once; the tasks that gain rise from the old order's solution (exact for any reorder)")
      .value("Paper", ReorderRule::Paper, "the paper's eq. 17-18: one task per level only");
  nb::class_<TransitionSettings>(
      m, "TransitionSettings",
      "How transitions run: the reorder rule, shared levels, idle references skipped, the rebase duration.")
      .def(nb::init<>())
      .def_rw("reorderRule", &TransitionSettings::reorderRule)
      .def_rw("paperScaledAuxiliary", &TransitionSettings::paperScaledAuxiliary)
      .def_rw("shareLevels", &TransitionSettings::shareLevels)
      .def_rw("skipIdleReferences", &TransitionSettings::skipIdleReferences,
              "skip an auxiliary problem whose references cannot move x this tick (the rows above fix it)")
      .def_rw("rebaseDuration", &TransitionSettings::rebaseDuration,
              "s: how long a state-driven task's rebase takes (a timed transition's takes its own duration)");
  nb::class_<TransitionStack>(m, "TransitionStack",
                              "Tasks as rows whose stack changes while it runs, continuously (DESIGN.md §3).")
      .def(
          "__init__",
          [](TransitionStack* s, int n, const std::string& solver, const TransitionSettings& settings) {
            new (s) TransitionStack(n, solverFactory(solver), settings);
          },
          "n"_a, "solver"_a = std::string(defaultSolverName()), "settings"_a = TransitionSettings{})
      .def("addTask", &TransitionStack::addTask, "name"_a, "rows"_a,
           "Registers a task of that many rows (not in the stack yet); returns its id.")
      .def_prop_ro("taskCount", &TransitionStack::taskCount)
      .def("findTask", &TransitionStack::findTask, "name"_a, "The id of a task by name, -1 when unknown.")
      .def("taskRows", &TransitionStack::taskRows, "id"_a, nb::rv_policy::reference_internal,
           "The task's rows (a Level the caller writes every tick).")
      .def("setHardRows", &TransitionStack::setHardRows, "rows"_a, "name"_a = "hard",
           "The number of hard rows (level 0) and their name.")
      .def("hardRows", &TransitionStack::hardRows, nb::rv_policy::reference_internal,
           "The hard level (written by the caller).")
      .def("setOrder", &TransitionStack::setOrder, "levels"_a,
           "Sets the order at once (levels of task ids), no transition.")
      .def("order", &TransitionStack::order, "The current order (levels of task ids).")
      .def("insert", &TransitionStack::insert, "id"_a, "level"_a, "new_level"_a, "t"_a, "duration"_a,
           "profile"_a = Profile::Cubic, "Inserts task id at level (a new level or into it) over duration s from t.")
      .def("remove", &TransitionStack::remove, "id"_a, "t"_a, "duration"_a, "profile"_a = Profile::Cubic,
           "Removes task id over duration s from t.")
      .def("replace", &TransitionStack::replace, "old_id"_a, "new_id"_a, "t"_a, "duration"_a,
           "profile"_a = Profile::Cubic, "Replaces old_id by new_id in its place over duration s from t.")
      .def("reorder", &TransitionStack::reorder, "new_order"_a, "t"_a, "duration"_a, "profile"_a = Profile::Cubic,
           "Moves to new_order (levels of ids, every task once) over duration s from t.")
      .def("insertStateDriven", &TransitionStack::insertStateDriven, "id"_a, "level"_a, "new_level"_a,
           "initial_beta"_a = 0.0, "Inserts a task whose beta the caller sets every tick (setBeta).")
      .def("setBeta", &TransitionStack::setBeta, "id"_a, "beta"_a,
           "Sets a state-driven task's beta for the next solve.")
      .def("tick", &TransitionStack::tick, "t"_a,
           "The tick at time t: advances beta, starts queued requests, solves every problem, retires finished "
           "transitions.")
      .def_prop_ro("x", [](const TransitionStack& s) { return Vec(s.x()); })
      .def("solution", &TransitionStack::solution, nb::rv_policy::reference_internal,
           "The main problem's solution of the last tick.")
      .def("mainProblem", &TransitionStack::mainProblem, nb::rv_policy::reference_internal,
           "The main problem of the last tick.")
      .def("hqpSolves", &TransitionStack::hqpSolves, "Hierarchies solved in the last tick (main and auxiliary).")
      .def("qpSolves", &TransitionStack::qpSolves,
           "QPs solved in the last tick, as the solvers count them (1 per hierarchy for native).")
      .def("levelSolves", &TransitionStack::levelSolves, "Level QPs solved in the last tick (the paper's count).")
      .def("queuedRequests", &TransitionStack::queuedRequests, "requests waiting to start")
      .def("tookUpQueue", &TransitionStack::tookUpQueue,
           "the last tick() started, dropped or re-checked a queued request (that tick may allocate)")
      .def("droppedRequests", &TransitionStack::droppedRequests,
           "queued requests that could no longer start at their turn, with the reason")
      .def("busy", &TransitionStack::busy, "Whether a timed transition is running.")
      .def("beta", &TransitionStack::beta, "id"_a, "The beta of task id.")
      .def("phase", &TransitionStack::phase, "id"_a, "The phase of task id.")
      .def("progress", &TransitionStack::progress, "t"_a, "Every task's place, beta, phase and time left at t.")
      .def(
          "problems",
          [](const TransitionStack& s) {
            std::vector<std::pair<std::string, Hierarchy>> out;
            for (const auto& p : s.problems()) out.emplace_back(p.name, *p.hierarchy);
            return out;
          },
          "(name, Hierarchy) of the last tick: main first, then the auxiliary problems.");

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
      .def_static("load", &RobotModel::load, "name_or_path"_a, "'panda', 'ur5', or a URDF path")
      .def_static(
          "fromUrdf",
          [](const std::string& path, const std::vector<std::string>& locked, const std::string& name,
             const std::string& collision) {
            return RobotModel::fromUrdf(path, locked, name, collision.empty() ? path : collision);
          },
          "path"_a, "locked_joints"_a = std::vector<std::string>{}, "name"_a = "", "collision_urdf"_a = "",
          "A URDF file (fixed base), joints to lock, a name, and optionally another URDF to read the collision "
          "geometry from")
      .def_static("knownRobots", &RobotModel::knownRobots, "The robots load() knows by name.")
      .def_prop_ro("name", &RobotModel::name)
      .def_prop_ro("nq", &RobotModel::nq)
      .def_prop_ro("nv", &RobotModel::nv)
      .def_prop_ro("positionLower", [](const RobotModel& r) { return Vec(r.positionLower()); })
      .def_prop_ro("positionUpper", [](const RobotModel& r) { return Vec(r.positionUpper()); })
      .def_prop_ro("velocityLimit", [](const RobotModel& r) { return Vec(r.velocityLimit()); })
      .def_prop_ro("effortLimit", [](const RobotModel& r) { return Vec(r.effortLimit()); })
      .def("neutral", &RobotModel::neutral, "The neutral configuration q (nq).")
      .def("hasFrame", &RobotModel::hasFrame, "frame"_a, "Whether the model has a frame of that name.")
      .def("frameId", &RobotModel::frameId, "frame"_a, "The index of a frame; raises ValueError for an unknown name.")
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
      .def_rw("seed", &PlantSettings::seed);
  nb::class_<Plant>(m, "Plant", "ABA forward dynamics, semi-implicit Euler at the control rate.")
      .def(nb::init<RobotModel, const Vec&, const Vec&, PlantSettings>(), "robot"_a, "q0"_a, "v0"_a,
           "settings"_a = PlantSettings{})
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
      .def("time", &Plant::time, "The simulated time (s).");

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
  nb::class_<IdSettings>(
      m, "IdSettings",
      "Inverse-dynamics settings: torque limits, acceleration limits, the joint bounds level, the control period.")
      .def(nb::init<>())
      .def_rw("torqueLimits", &IdSettings::torqueLimits)
      .def_rw("accelerationLimit", &IdSettings::accelerationLimit)
      .def_rw("jointBounds", &IdSettings::jointBounds)
      .def_rw("period", &IdSettings::period);
  nb::class_<Formulation>(m, "Formulation",
                          "The common part of InverseKinematics and InverseDynamics: the robot, the tasks, the "
                          "transition stack and its requests.")
      .def("robot", &Formulation::robot, nb::rv_policy::reference_internal,
           "The robot model the controller was made with.")
      .def("problem", &Formulation::problem, nb::rv_policy::reference_internal,
           "The main problem of the last step (a Hierarchy).")
      .def("solution", &Formulation::solution, nb::rv_policy::reference_internal,
           "The main problem's solution of the last step.")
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
          "torque", [](const InverseDynamics& f) { return Vec(f.torque()); }, "(nv) N m (a copy)");
}
