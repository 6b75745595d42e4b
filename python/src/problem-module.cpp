// The _hqp module's problem and solver names: enums, Level, Hierarchy, the
// solvers and their settings, problem files.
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

#include "bindings.hpp"
#include "hqp/formulations/formulation.hpp"
#include "hqp/io/problem-file.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/solvers/native-solver.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/transitions/transition-stack.hpp"

using namespace nanobind::literals;

namespace hqp::python {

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

}  // namespace

void bindProblem(nb::module_& m) {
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
      .def_rw("rowNames", &Level::rowNames, "one name per row, or empty (rows are then 'name[i]')")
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

  nb::class_<ConflictRow>(m, "ConflictRow", "A hard row violated at a point of least violation.")
      .def_ro("row", &ConflictRow::row)
      .def_ro("name", &ConflictRow::name)
      .def_ro("value", &ConflictRow::value)
      .def_ro("lower", &ConflictRow::lower)
      .def_ro("upper", &ConflictRow::upper)
      .def_ro("violation", &ConflictRow::violation, "> 0 above upper, < 0 below lower")
      .def("__repr__", [](const ConflictRow& r) {
        return "ConflictRow(" + r.name + ", violation=" + std::to_string(r.violation) + ")";
      });
  nb::class_<HardConflict>(m, "HardConflict",
                           "The hard rows that conflict: violated at the least-violation point, their violations "
                           "a certificate that they cannot hold together (certified).")
      .def_ro("rows", &HardConflict::rows)
      .def_ro("stationarity", &HardConflict::stationarity)
      .def_ro("gap", &HardConflict::gap)
      .def_ro("certified", &HardConflict::certified)
      .def(
          "names",
          [](const HardConflict& c) {
            std::vector<std::string> out;
            for (const ConflictRow& r : c.rows) out.push_back(r.name);
            return out;
          },
          "The rows' names, largest violation first.");
  m.def(
      "hardConflict",
      [](const Hierarchy& h, const Vec& x) {
        h.validate();
        return hardConflict(h, x);
      },
      "problem"_a, "x"_a,
      "The hard level's rows violated at x (a solve's x when its status is HardInfeasible), largest first, with "
      "the check that they conflict.");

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
      [](const std::string& name, int maxIterations, double timeBudget, double damping, double violationSlack,
         double softHold) {
        if (!(timeBudget >= 0.0)) throw nb::value_error("time_budget must be >= 0 (seconds)");
        if (!(damping >= 0.0)) throw nb::value_error("damping must be >= 0");
        if (!(violationSlack >= 0.0) || !std::isfinite(violationSlack))
          throw nb::value_error("violation_slack must be finite and >= 0");
        if (!(softHold >= 0.0) || !std::isfinite(softHold)) throw nb::value_error("soft_hold must be finite and >= 0");
        SolverSettings settings = SolverSettings::withMaxIterations(maxIterations);
        settings.native.timeBudget = timeBudget;
        settings.setDamping(damping);
        settings.setViolationSlack(violationSlack);
        settings.setSoftHold(softHold);
        return makeSolver(name, settings);
      },
      "name"_a, "max_iterations"_a = 0, "time_budget"_a = 0.0, "damping"_a = 0.0,
      "violation_slack"_a = NativeSettings{}.violationSlack, "soft_hold"_a = NativeSettings{}.softHold,
      "'native' (hqp's hierarchical solver, the default) | 'eiquadprog' | 'proxqp' | 'qpoases' (the cascade on "
      "that QP backend). max_iterations > 0 bounds working-set changes (native) or backend iterations per level "
      "(cascade); 0 keeps the solver's default. time_budget > 0 (native only): seconds a solve may take; when it "
      "runs out the status is TimeLimit and the levels with status Optimal are solved (solvedLevels()). damping > 0: "
      "every soft level minimises ||w||^2 + damping^2 ||x||^2 (damped least squares); the levels below a violated "
      "inequality row may then add at most violation_slack of its violation (1 %: NativeSettings::violationSlack), "
      "and a level's directions of singular value below soft_hold x damping hold the levels below softly "
      "(NativeSettings::softHold; 0: exactly).");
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
}

}  // namespace hqp::python
