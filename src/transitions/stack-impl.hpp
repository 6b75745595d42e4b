#pragma once
// The transition stack's insides, shared by its translation units: each
// task's state, the problems (the main one and the auxiliary ones) and the
// transitions running (the chain). transition-stack.cpp: set-up and the
// tick; stack-requests.cpp: the requests and the queue; stack-problems.cpp:
// building and filling the problems, the rank profile; stack-chain.cpp: the
// chain's life cycle (join, rebase, leave) and the structure's edits.
#include <algorithm>
#include <cmath>
#include <deque>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "hqp/solvers/orthogonal-basis.hpp"
#include "hqp/transitions/transition-stack.hpp"

namespace hqp {

using Structure = std::vector<std::vector<int>>;

// A valid request that cannot start in the current state (a reorder
// running, a task it names in a transition): it is queued, not refused.
struct NotNow : std::logic_error {
  using std::logic_error::logic_error;
};

enum class Mode { Plain, Free, Blend, Scaled };

// A task on its way out of the stack (absent at its transition's end).
inline bool leaving(TaskPhase p) { return p == TaskPhase::Removing || p == TaskPhase::ReplacedOut; }

struct TaskState {
  std::string name;
  Level rows;
  int rowCount = 0;  // as registered: the caller rewrites `rows`, not its shape
  TaskPhase phase = TaskPhase::Absent;
  double beta = 0.0;
  bool inStructure = false;
  bool dormant = false;  // in the structure as free rows (removed)
  bool timed = false;
  bool stateDriven = false;
  TimedActivation act;
  Eigen::VectorXd ref;
  // While a rebase runs: the reference as the views after it give it (every
  // task seen as after the rebasing transition's end), read by those views.
  Eigen::VectorXd refAfter;
  int transition = -1;        // index (in Impl::transitions) of the transition that drives it; -1: none
  Mode before = Mode::Plain;  // how it looked before its transition started
  bool afterPlain = true;     // how it will look after its end (fixed when a rebase starts)
};

// What an auxiliary problem is for.
enum class Role { Main, Without, ReplaceRef, ReorderOld, ReorderNew, NewOrder, After };

// A problem the tick solves: the main one, or one a transition takes a
// reference from, seen as the chain says; with its solver and solution.
struct View {
  std::string name;
  Role role = Role::Main;
  Structure structure;
  Hierarchy h;
  std::vector<int> levelOf, offsetOf;  // per task id, -1 if not in this problem
  std::unique_ptr<HierarchicalSolver> solver;
  HierarchySolution sol;
  int transition = -1;          // index of its transition; -1 for main
  int excluded = -1;            // left free
  std::vector<int> plainTasks;  // treated as plain (or scaled by scaledBy's β)
  int scaledBy = -1;
  std::vector<int> writes;          // tasks whose reference this problem gives
  int mirrors = -1;                 // a reorder's new-order view: the view it mirrors
  int seesAfter = -1;               // a new-order or after view sees this transition's tasks as after its end
  std::unique_ptr<View> afterView;  // the same problem for a rebase of a later transition
};

struct Transition {
  enum Kind { Insert, Remove, Replace, Reorder, State } kind = Insert;
  std::vector<int> tasks;
  Structure after;  // reorder: the structure at its end
  // A reorder by ReorderRule::RiseFromOld: the main problem takes `after`
  // at once, `before` is the old order (its auxiliary problem's, and that of
  // the transitions before it in the chain, until it leaves or rebases).
  bool newRule = false;
  Structure before;
  std::vector<int> views;  // its problems: indices into Impl::views
  bool inChain = false;
  bool retired = false;
  int pos = -1;  // position in the chain this tick
  // A reorder's new-order views of every other transition's views, in the new order
  // and seeing it as after its end: for its rebase, and they become those
  // views at its end. (Other transitions rebase on the views' after views.)
  std::vector<int> newOrderViews;
  // A reorder by ReorderRule::Paper: the main problem in the new order,
  // seeing it as after its end (the main problem from its end on).
  std::unique_ptr<View> mainNewOrder;
  TimedActivation rebase;  // γ while its rebase runs (0 -> 1, or back to 0)
  double joinGamma = 0.0;  // γ of the rebase running when it joined the chain behind it (0: none)
};

// A request as made, kept while it waits.
struct TransitionStack::Request {
  enum Kind { Insert, Remove, Replace, Reorder, StateDriven } kind = Insert;
  int id = -1, other = -1, level = 0;
  bool newLevel = true;
  Structure order;
  double t = 0.0, duration = 0.0, initialBeta = 0.0;
  Profile profile = Profile::Cubic;
  static Request timed(Kind kind, int id, double t, double duration, Profile p) {
    Request r;
    r.kind = kind;
    r.id = id;
    r.t = t;
    r.duration = duration;
    r.profile = p;
    return r;
  }
  std::vector<int> names() const {
    if (kind == Replace) return {id, other};
    if (kind != Reorder) return {id};
    std::vector<int> all;
    for (const auto& lv : order) all.insert(all.end(), lv.begin(), lv.end());
    return all;
  }
};

struct TransitionStack::Impl {
  std::deque<Request> queue;         // requests waiting to start, in order
  std::vector<std::string> dropped;  // queued requests that could no longer start, and why
  bool queueTaken = false;           // the last tick() took up the queue (started, dropped, re-checked)
  long version = 0;                  // counts changes of the chain and the structure
  long checkedAt = -1;               // the version at which the queue's head last had to wait
  int n;
  SolverFactory factory;
  TransitionSettings settings;
  std::vector<TaskState> tasks;
  Level hard;
  int hardRowCount = 0;
  Level top;  // the level right below the hard rows, above every task
  int topRowCount = 0;
  Level bottom;  // the level below every task
  int bottomRowCount = 0;
  Structure structure;  // of the main problem, dormant tasks included
  View main;
  // The main problem seeing the rebasing transition as after its end (its
  // tasks that end at β = 0 then blend toward its answer): see tick().
  View mainAfter;
  View* pendingMain = nullptr;  // its problem becomes main at the next tick() (a paper reorder's end)
  std::vector<std::unique_ptr<View>> views;
  std::vector<Transition> transitions;
  std::vector<int> chain;           // transitions indices in the order they started
  std::vector<const View*> solved;  // problems solved so far in this tick
  int rebasing = -1;                // the transition whose rebase runs (-1: none)
  double gamma = 0.0;               // its γ this tick
  // The rebasing transition has tasks that end at β = 0 (pinned to their
  // reference): the transitions after it and the main problem move too.
  bool laterViews = false;

  // Number of leading levels with identical rows and bounds.
  static int sharedPrefix(const Hierarchy& a, const Hierarchy& b);

  Impl(int n_, SolverFactory f, TransitionSettings s);

  // ---------------------------------------------------------------- idle references
  // Whether x is fixed in the main problem above `level`, whatever the
  // levels from there on hold: the equality rows of the levels above have
  // rank n. (On the minimisers of a level, A x of its equality rows is the
  // same everywhere: ‖A x − b‖² is strictly convex in A x and the set is
  // convex. Stacked to rank n, those rows leave one point.) The margin of
  // 1e-6 per row keeps the decision well above any solver's rank tolerance.
  // Once per tick, the rank after each level (fixRank); the leading rows
  // equal to the last tick's (a posture task's) keep their part of the basis.
  OrthogonalBasis fixBasis;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> fixRows;  // gathered rows
  std::vector<int> fixEnd, fixRank;  // per level: rows gathered up to its end, the rank there
  std::vector<int> fixRowRank;       // per gathered row: the basis rank after it (-1: not added)
  int fixCount = 0;                  // rows gathered in the last profile
  bool fixKnown = false;             // the profile is this tick's
  // at build(main): allocates
  void setupFixed(const View& s);
  void fixProfile();

  bool fixedAbove(int level);

  // Aux view si's references move nothing this tick: each task it writes is,
  // in the main problem, below levels that fix x (or at β = 1, where its
  // reference is not read), and no other auxiliary problem reads it.
  bool referencesIdle(int si);

  TaskState& task(int id);

  // ---------------------------------------------------------------- shapes (allocate)
  void build(View& s, const Structure& st);

  int newTransition(Transition::Kind kind, std::vector<int> ids);

  void joinChain(int mi);

  View& addView(const std::string& name, Role role, const Structure& st, int transition, int excluded,
                std::vector<int> plainTasks, std::vector<int> writes);

  // A copy of view o's problem (same rows, modes, writes), unsolved.
  std::unique_ptr<View> afterViewOf(const View& o, const Structure* st = nullptr);

  // A reorder's new-order views: of every view of every live transition, in the new order.
  void addNewOrderViews(int b);

  // View si's new-order view for reorder r (its problem in r's new order), or nullptr.
  View* newOrderViewOf(int si, int r) const;

  // The live reorder by ReorderRule::RiseFromOld (-1: none; one at a time).
  int liveNewRuleReorder() const;

  int chainIndex(int mi) const;

  // The problem view si solves this tick: a transition after a live
  // RiseFromOld reorder in the chain sees it blended, so in the new order
  // (the view's new-order view); the others see it as before it started.
  View& primary(int si, int reorder);

  // View si's problem as the rebasing transition will leave it, or nullptr:
  // for the transitions before it in the chain (they see it in its
  // before-mode), and with laterViews for those after it (they see its tasks
  // that end at β = 0 pinned to their references).
  View* rebaseView(int si, View& primary) const;

  // How far transition mi's references have moved to its rebase view: γ for
  // those that were in the chain when the rebase started; for one that joined
  // behind it since, from 0 at its join to 1 with γ (its join stays exact).
  double viewWeight(int mi) const;

  // The main problem seeing the rebasing transition as after its end.
  View& mainView();

  // The structure view s is built in: the structure of the problems at its
  // place in the chain (see primary()).
  const Structure& structureFor(const View& s) const;

  // Starts transition b's rebase at t: its γ rises over its own duration (a
  // state-driven one: settings.rebaseDuration).
  void startRebase(int b, double t);

  // The transition to rebase next, among those at their end: a timed one
  // first, the one that reached its end first; else the first state-driven
  // one in the chain. -1: none at its end.
  int nextRebase(double t) const;

  void rebuildAll();

  // A copy of the main problem (in `st`) that sees the rebasing transition,
  // or the reorder it belongs to, as after its end.
  void buildMainView(View& s, const Structure& st);

  // The structure without the tasks no longer in the stack and empty levels.
  Structure present(const Structure& st) const;

  // Drops dormant tasks, empty levels and retired transitions (at a request).
  void purge();

  Structure visibleOrder() const;

  static int levelIndex(const Structure& st, int id);

  // Starts a timed transition of one task whose reference is the stack
  // without it (insert, remove): its transition, auxiliary problem, chain place.
  void startAlone(int id, Transition::Kind kind, TaskPhase phase, double from, double to, Mode before, double t,
                  double duration, Profile p);

  // Puts a task into the structure at `level` of order() (a request: allocates).
  // A refused request changes nothing: every check comes before purge().
  // Levels are counted as the stack will be once the tasks leaving it are
  // gone: only levels that hold a task that stays.
  std::vector<int> stayingLevels(const Structure& st) const;

  // Whether inserting `id` (being removed) at (level, newLevel) puts it back
  // where it is: then the insert reverses the removal.
  bool samePlace(int id, int level, bool newLevel) const;

  void place(int id, int level, bool newLevel, const char* what);

  void noReorderRunning(const char* what) const;

  // ---------------------------------------------------------------- rows (allocation-free)
  // The rows of this tick: the hard rows and every task in the stack (a
  // removed one is left out of every problem). Throws std::invalid_argument
  // naming the task and the field; allocates only then.
  void checkInputs(double t) const;

  Mode modeOf(const View& s, int id) const;

  // The view's problem from the tasks' rows this tick. Raw loops: ten tasks
  // of a row or a few cost more in Eigen's block dispatch than in copying.
  void fill(View& s, bool afterRefs = false);

  bool viewNeeded(const View& s) const;

  bool atEnd(const Transition& m, double t) const;

  // Whether a transition at its end may leave the chain exactly: from the
  // front, if later ones see it at β = 1 (plain, as after); from the back, if
  // earlier ones already see it as it will be after (its before-mode).
  bool canLeave(const Transition& m, bool front, bool alone) const;

  // Exchanges two views' problems (shape, solver and solution): no allocation.
  static void swapProblem(View& a, View& b);

  // A transition leaves the chain: its tasks settle, leave or go idle.
  void leave(int mi);
};

// Called every tick from tick(): defined here to be inlined there.
inline bool TransitionStack::Impl::viewNeeded(const View& s) const {
  if (s.transition < 0 || !transitions[s.transition].inChain) return false;
  for (int id : s.writes)
    if (tasks[id].beta < 1.0) return true;
  return false;
}

inline double TransitionStack::Impl::viewWeight(int mi) const {
  const double g0 = transitions[mi].joinGamma;
  if (g0 == 0.0) return gamma;
  if (g0 < 0.0) return 0.0;
  return g0 >= 1.0 ? 1.0 : std::clamp((gamma - g0) / (1.0 - g0), 0.0, 1.0);
}

inline View* TransitionStack::Impl::rebaseView(int si, View& primary) const {
  if (rebasing < 0) return nullptr;
  const int pos = transitions[views[si]->transition].pos, rb = transitions[rebasing].pos;
  if (pos == rb || (pos > rb && !laterViews)) return nullptr;
  if (transitions[rebasing].kind != Transition::Reorder) return primary.afterView.get();
  return newOrderViewOf(si, rebasing);
}

inline View* TransitionStack::Impl::newOrderViewOf(int si, int r) const {
  for (int tw : transitions[r].newOrderViews)
    if (views[tw]->mirrors == si) return views[tw].get();
  return nullptr;
}

inline View& TransitionStack::Impl::primary(int si, int reorder) {
  View& s = *views[si];
  if (reorder < 0 || s.transition == reorder || transitions[s.transition].pos < transitions[reorder].pos) return s;
  View* tw = newOrderViewOf(si, reorder);
  return tw ? *tw : s;
}

inline View& TransitionStack::Impl::mainView() {
  Transition& B = transitions[rebasing];
  return B.mainNewOrder ? *B.mainNewOrder : mainAfter;
}

inline int TransitionStack::Impl::liveNewRuleReorder() const {
  for (std::size_t mi = 0; mi < transitions.size(); ++mi)
    if (!transitions[mi].retired && transitions[mi].kind == Transition::Reorder && transitions[mi].newRule)
      return static_cast<int>(mi);
  return -1;
}

inline bool TransitionStack::Impl::atEnd(const Transition& m, double t) const {
  for (int id : m.tasks) {
    const TaskState& T = tasks[id];
    if (T.timed ? !T.act.finished(t) : (T.beta > 0.0 && T.beta < 1.0)) return false;
  }
  return true;
}

inline int TransitionStack::Impl::chainIndex(int mi) const {
  const auto it = std::find(chain.begin(), chain.end(), mi);
  return it == chain.end() ? -1 : static_cast<int>(it - chain.begin());
}

}  // namespace hqp
