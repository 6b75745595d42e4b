// The _hqp module's transition names: activation profiles and the
// transition stack (rows only).
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/unique_ptr.h>
#include <nanobind/stl/vector.h>

#include "bindings.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/transitions/transition-stack.hpp"

using namespace nanobind::literals;

namespace hqp::python {

void bindTransitions(nb::module_& m) {
  // ------------------------------------------------------------ activations
  m.def("shape", &shape, "profile"_a, "s"_a, "The profile's value at s in [0, 1].");
  m.def("shapeSlope", &shapeSlope, "profile"_a, "s"_a, "d shape / ds at s (clamped to [0, 1]).");
  m.def("shapeCurvature", &shapeCurvature, "profile"_a, "s"_a, "d2 shape / ds2 at s (clamped to [0, 1]).");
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
           "row_names"_a = std::vector<std::string>{},
           "The number of hard rows (level 0), their level's name and, optionally, one name per row.")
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
}

}  // namespace hqp::python
