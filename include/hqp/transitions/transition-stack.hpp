#pragma once
// A stack of tasks whose structure changes while it runs, continuously
// (DESIGN.md §3, paper Sec. III). Eigen only: a task here is a block of rows
// (A, lower, upper) over x that the caller rewrites every tick; the robot
// formulations feed it their tasks' rows.
//
// Blended bounds: a task T in transition, with activation β and reference
// point x_ref, uses  [l̃, ũ] = β [l, u] + (1 − β) A x_ref.
//
// Which x_ref each task blends toward (computed in the same tick):
//   insert / remove T       : the stack without T
//   replace T_k by T'       : T_k toward the stack with T' in T_k's place,
//                             T' toward the stack with T_k. T' sits just
//                             below T_k in a level of its own when T_k is
//                             alone in its level, in T_k's level otherwise,
//                             and ends in T_k's place either way
//   reorder (default rule)  : the problem takes the new order at once; a
//                             task that gains over any other (from below it
//                             to its level or above, or from its level to
//                             above) rises (β 0 → 1) toward the old order's
//                             solution; every other task keeps its bounds.
//                             Exact for any permutation, levels split and
//                             merged included; one auxiliary problem
//   reorder (ReorderRule::Paper, eq. 17-18): the old order kept until the
//                             end; a task that loses priority falls (β 1 → 0)
//                             toward the new order, one that only gains rises
//                             toward the old. Exact with one task per level
//                             only, so refused for a shared level; two
//                             auxiliary problems
//
// Cost: a problem's levels shared with one solved earlier in the tick are
// reused (shareLevels); a problem with the same rows as one solved earlier
// takes that one's factorization where it fits (Reuse::rows); an auxiliary
// problem whose references are read only below rows that fix x in the main
// problem is not solved (skipIdleReferences).
//
// Concurrency: running transitions form a chain in the order they started.
// The auxiliary problems of a transition see the transitions before it as
// the main problem does (blended, with this tick's references) and those
// after it as they were before they started; so each start is exact and no
// reference feeds back into an earlier one (no iteration, no drift). A
// transition at its end leaves the chain where that changes nothing: from
// the front when it ends at β = 1; from the back when it ends as the
// earlier ones already see it (an insertion that ends at 0 again, a removal
// that ends at 1 again); at any place once it is alone. Otherwise it
// rebases, wherever it is in the chain: every reference that sees it moves
// continuously (γ from 0 to 1 over its own duration; a state-driven task's
// over settings.rebaseDuration) to the same problem seeing it as after its
// end (for a reorder: in the new order; those problems are built at the
// request, and at its end they replace the old ones). The transitions before
// it see it in its before-mode until then; those after it, and the main
// problem, see its tasks that end at β = 0 pinned to their references: those
// move with γ to the answer of the main problem without them. A transition
// that joins during a rebase starts its share of that move at 0 (its start
// stays exact) and ends it with γ. At γ = 1 it leaves exactly. If it leaves
// its end during the rebase (a reversal, a state-driven β moving again), γ
// returns to 0 the same way. One rebase runs at a time: the timed transition
// that reached its end first goes next, then a state-driven one.
//
// Finish bound: a timed transition that starts at t with duration d (a
// queued request: when it leaves the queue) has left the chain, its tasks
// settled or absent, by
//   t + 2 d + 2 settings.rebaseDuration + Σ d_i,
// the sum over the timed transitions that reached their end before it and
// were still in the chain then (their rebases go first), whatever
// state-driven tasks do meanwhile. A reversal starts it again.
// State-driven tasks (setBeta) join the chain when β leaves 0 or 1.
//
// Endpoints: a transition running alone starts at the old stack's solution
// and ends at the new stack's (to solver tolerance), so the switch of
// structure at the end is invisible.
//
// Requests on a task already in transition: insert() of a task being
// removed back at its place, or remove() of a task being inserted (or
// state-driven), reverses it from its current β (an insert elsewhere waits
// for the removal's end); any other request on a transitioning task waits
// (queued, see the requests below), and so do structural requests (insert,
// replace, reorder, a new state-driven task) while a reorder runs. A removed task
// stays in the problems as free rows ("dormant") until the next structural
// request, so ending a transition allocates nothing.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hqp/problem/hierarchy.hpp"
#include "hqp/solvers/hierarchical-solver.hpp"
#include "hqp/transitions/activation.hpp"

namespace hqp {

/// How a reorder blends (see the table above).
enum class ReorderRule {
  RiseFromOld,  ///< new order at once, the tasks that gain rise from the old order's solution
  Paper,        ///< the paper's eq. 17-18: one task per level only
};
const char* toString(ReorderRule r);
/// "rise_from_old" | "paper"; throws std::invalid_argument naming both.
ReorderRule reorderRuleFromName(const std::string& name);

struct TransitionSettings {
  /// Replace only: scale the other task's bounds by its β inside the
  /// auxiliary problems (the paper's eq. 14-15). Default off: plain bounds;
  /// both keep the endpoints exact.
  bool paperScaledAuxiliary = false;
  /// Reuse the levels a problem shares with one solved earlier in the tick
  /// (off: solve every problem in full, e.g. to count as the paper does).
  bool shareLevels = true;
  /// How long a state-driven task's rebase takes (s); a timed transition's
  /// takes its own duration (see "Concurrency" above).
  double rebaseDuration = 0.25;
  /// Skip an auxiliary problem whose references cannot move the command in
  /// this tick: every task it gives a reference to sits, in the main
  /// problem, below levels whose equality rows alone have rank n (with a
  /// margin of 1e-6 per row over any solver's rank tolerance), so x is fixed
  /// above it whatever its bounds; no other problem reads those references;
  /// no rebase runs. Their references keep the last value (they are fresh
  /// again in the first tick they matter). Off: solve every problem.
  bool skipIdleReferences = true;
  /// How a reorder blends.
  ReorderRule reorderRule = ReorderRule::RiseFromOld;
};

enum class TaskPhase { Absent, Settled, Inserting, Removing, ReplacedOut, ReplacedIn, Falling, Rising, StateDriven };
const char* toString(TaskPhase p);

struct TaskProgress {
  std::string name;
  int level = -1;     ///< index in order(), -1 when absent
  double beta = 0.0;  ///< 0 .. 1
  TaskPhase phase = TaskPhase::Absent;
  double remaining = 0;  ///< s left in its transition, 0 if none
  int queued = 0;        ///< queued requests that name it
};

class TransitionStack {
 public:
  using SolverFactory = std::function<std::unique_ptr<HierarchicalSolver>()>;

  TransitionStack(int n, SolverFactory factory, TransitionSettings settings = {});
  ~TransitionStack();

  // ---- setup (allocates) ---------------------------------------------------
  /// Registers a task of `rows` rows (not in the stack yet). Returns its id.
  int addTask(const std::string& name, int rows);
  /// Unregisters the task registered last, if nothing names it (never
  /// placed, requested or queued); returns whether it did. For a caller
  /// that registered a task for a request the stack then refused.
  bool forgetLastTask();
  int taskCount() const;
  int findTask(const std::string& name) const;  ///< -1 if unknown
  const std::string& taskName(int id) const;
  /// The task's rows, rewritten by the caller before every tick().
  Level& taskRows(int id);
  /// Rows of the hard level shared by every problem (0 rows: none; < 0 throws).
  /// rowNames: empty, or one per row (Level::rowNames of every problem's hard level).
  void setHardRows(int rows, const std::string& name = "hard", std::vector<std::string> rowNames = {});
  Level& hardRows();
  /// Rows of a level right below the hard rows and above every task, shared
  /// by every problem (0 rows: none; < 0 throws): held as well as the hard
  /// rows allow, before any task (e.g. joint position and velocity bounds).
  void setTopRows(int rows, const std::string& name = "top");
  Level& topRows();
  /// Rows of a level below every task, shared by every problem (0 rows:
  /// none; < 0 throws): what is left free after the tasks (e.g. a
  /// regularisation of variables no task reads).
  void setBottomRows(int rows, const std::string& name = "bottom");
  Level& bottomRows();
  /// The structure, at once: levels of task ids, highest priority first.
  void setOrder(const std::vector<std::vector<int>>& levels);
  /// The structure the main problem uses (dormant tasks left out).
  std::vector<std::vector<int>> order() const;

  // ---- requests (allocate: the problems' shapes are rebuilt) ----------------
  // A request is checked at once against the current state: one that can
  // never be valid there throws (std::invalid_argument: unknown task, level
  // out of range, not a permutation, a bad duration or t; std::logic_error:
  // a task already in / not in the stack). One that is valid but cannot
  // start yet (a reorder running; a task it names in a transition, other
  // than a reversal; valid once tasks leaving the stack are gone: an insert
  // of a task being replaced, a replace by a task being removed, a reorder
  // that leaves out tasks leaving) is queued, and so is every request made while others
  // wait: queued requests start in order, in the first tick() whose state
  // lets them, at that tick's t and with their own duration (their end is
  // that start plus the duration). A queued request waits for the tasks it
  // names to leave their transitions (a queued remove of a task being
  // inserted lets the insertion finish). Levels are indices of order() at
  // its start, counting only levels that hold a task not leaving the stack
  // (the stack as it will be once the removals and replaces running end).
  // One that is no longer valid when its turn comes (its task
  // removed meanwhile) is dropped and listed in droppedRequests().
  /// Inserts `id` at level `level` of order(): as a new level there
  /// (newLevel) or joining that level. β: 0 → 1 over [t, t + duration].
  void insert(int id, int level, bool newLevel, double t, double duration, Profile p = Profile::Cubic);
  void remove(int id, double t, double duration, Profile p = Profile::Cubic);
  /// Replaces `oldId` by `newId` (placed just below it, then in its place).
  void replace(int oldId, int newId, double t, double duration, Profile p = Profile::Cubic);
  /// Moves to `newOrder`: the same tasks as order(), any permutation; a
  /// state-driven task keeps its rank (std::invalid_argument otherwise).
  void reorder(const std::vector<std::vector<int>>& newOrder, double t, double duration, Profile p = Profile::Cubic);
  /// Puts `id` in the stack at `level` with β set by the caller through
  /// setBeta() every tick (e.g. a BufferActivation of the state).
  void insertStateDriven(int id, int level, bool newLevel, double initialBeta = 0.0);
  void setBeta(int id, double beta);

  // ---- the tick (allocation-free) -------------------------------------------
  /// Advances to time t: starts the queued requests that can start, moves
  /// every β, solves the auxiliary problems, then the main, and retires the
  /// transitions that ended.
  /// First checks t and the rows (hard rows and every task in the stack: the
  /// registered shape, finite A, no NaN bound, lower <= upper, lower < +inf,
  /// upper > -inf): std::invalid_argument naming the task and the field, and
  /// nothing changed. A removed task's rows are not read. Returns the main
  /// problem's status, or, when that is Optimal, the first failure of an
  /// auxiliary problem (its reference, and so the command, is then not exact).
  SolveStatus tick(double t);
  const Eigen::VectorXd& x() const;
  const HierarchySolution& solution() const;
  /// The main problem of the last tick().
  const Hierarchy& mainProblem() const;
  /// Hierarchies (main + auxiliary), QPs (as each solver counts them: one
  /// per hierarchy for native) and soft levels optimised (the paper's count,
  /// the same for every solver) by the last tick(). Levels shared with a
  /// problem solved earlier in the tick are reused, not counted.
  int hqpSolves() const { return hqpSolves_; }
  int qpSolves() const { return qpSolves_; }
  int levelSolves() const { return levelSolves_; }
  /// Requests waiting to start.
  int queuedRequests() const;
  /// The last tick() took up the queue: it started or dropped a queued
  /// request, or checked the head again after the chain changed. Such a tick
  /// may allocate, as a request does; every other tick allocates nothing.
  bool tookUpQueue() const;
  /// Queued requests that could no longer start, with the reason, in order.
  const std::vector<std::string>& droppedRequests() const;
  /// Some timed transition is running.
  bool busy() const;
  double beta(int id) const;
  TaskPhase phase(int id) const;
  std::vector<TaskProgress> progress(double t) const;

  /// The problems of the last tick(): "main" first, then the auxiliary ones
  /// it solved (not those skipped, see skipIdleReferences).
  struct Problem {
    std::string name;
    const Hierarchy* hierarchy;
  };
  std::vector<Problem> problems() const;

 private:
  struct Request;
  void submit(const Request& r);
  void start(const Request& r, double t, bool queued);
  void startQueued(double t);
  std::string describe(const Request& r) const;
  void startInsert(int id, int level, bool newLevel, double t, double duration, Profile p);
  void startRemove(int id, double t, double duration, Profile p);
  void startReplace(int oldId, int newId, double t, double duration, Profile p);
  void startReorder(const std::vector<std::vector<int>>& newOrder, double t, double duration, Profile p);
  void startStateDriven(int id, int level, bool newLevel, double initialBeta);
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int hqpSolves_ = 0, qpSolves_ = 0, levelSolves_ = 0;
};

}  // namespace hqp
