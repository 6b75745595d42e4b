#include "hqp/transitions/transition-stack.hpp"

#include "stack-impl.hpp"

namespace hqp {

const char* toString(TaskPhase p) {
  switch (p) {
    case TaskPhase::Absent: return "absent";
    case TaskPhase::Settled: return "settled";
    case TaskPhase::Inserting: return "inserting";
    case TaskPhase::Removing: return "removing";
    case TaskPhase::ReplacedOut: return "replaced_out";
    case TaskPhase::ReplacedIn: return "replaced_in";
    case TaskPhase::Falling: return "falling";
    case TaskPhase::Rising: return "rising";
    case TaskPhase::StateDriven: return "state_driven";
  }
  return "unknown";
}

const char* toString(ReorderRule r) { return r == ReorderRule::Paper ? "paper" : "rise_from_old"; }

ReorderRule reorderRuleFromName(const std::string& name) {
  if (name == "rise_from_old") return ReorderRule::RiseFromOld;
  if (name == "paper") return ReorderRule::Paper;
  throw std::invalid_argument("unknown reorder rule '" + name + "' (rise_from_old, paper)");
}

TransitionStack::TransitionStack(int n, SolverFactory factory, TransitionSettings settings)
    : impl_(std::make_unique<Impl>(n, std::move(factory), settings)) {
  if (n < 0) throw std::invalid_argument("TransitionStack: n must be >= 0");
  if (!impl_->factory) throw std::invalid_argument("TransitionStack: empty solver factory");
  impl_->rebuildAll();
}

TransitionStack::~TransitionStack() = default;

int TransitionStack::addTask(const std::string& name, int rows) {
  if (rows < 0) throw std::invalid_argument("task '" + name + "': rows must be >= 0");
  if (findTask(name) >= 0) throw std::invalid_argument("task '" + name + "' already exists");
  TaskState T;
  T.name = name;
  T.rows = Level(name, rows, impl_->n);
  T.rowCount = rows;
  T.ref.setZero(impl_->n);
  T.refAfter.setZero(impl_->n);
  impl_->tasks.push_back(std::move(T));
  return static_cast<int>(impl_->tasks.size()) - 1;
}

bool TransitionStack::forgetLastTask() {
  Impl& I = *impl_;
  if (I.tasks.empty()) return false;
  const int id = static_cast<int>(I.tasks.size()) - 1;
  const TaskState& T = I.tasks.back();
  if (T.inStructure || T.transition >= 0 || T.phase != TaskPhase::Absent) return false;
  for (const Request& r : I.queue)
    for (int k : r.names())
      if (k == id) return false;
  I.tasks.pop_back();
  return true;
}

int TransitionStack::taskCount() const { return static_cast<int>(impl_->tasks.size()); }

int TransitionStack::findTask(const std::string& name) const {
  for (std::size_t i = 0; i < impl_->tasks.size(); ++i)
    if (impl_->tasks[i].name == name) return static_cast<int>(i);
  return -1;
}

const std::string& TransitionStack::taskName(int id) const { return impl_->task(id).name; }
Level& TransitionStack::taskRows(int id) { return impl_->task(id).rows; }

namespace {
// One of the levels every problem shares (hard, top, bottom): `rows` rows.
void setShared(Level& level, int& count, int rows, int n, const std::string& name, const char* call, bool hard) {
  if (rows < 0)
    throw std::invalid_argument(std::string(call) + " '" + name + "': rows must be >= 0, got " + std::to_string(rows));
  level = Level(name, rows, n, hard);
  count = rows;
}
}  // namespace

void TransitionStack::setHardRows(int rows, const std::string& name, std::vector<std::string> rowNames) {
  if (!rowNames.empty() && static_cast<int>(rowNames.size()) != rows)
    throw std::invalid_argument("setHardRows '" + name + "': " + std::to_string(rowNames.size()) + " row names for " +
                                std::to_string(rows) + " rows");
  setShared(impl_->hard, impl_->hardRowCount, rows, impl_->n, name, "setHardRows", true);
  impl_->hard.rowNames = std::move(rowNames);
  impl_->rebuildAll();
}

Level& TransitionStack::hardRows() { return impl_->hard; }

void TransitionStack::setTopRows(int rows, const std::string& name) {
  setShared(impl_->top, impl_->topRowCount, rows, impl_->n, name, "setTopRows", false);
  impl_->rebuildAll();
}

Level& TransitionStack::topRows() { return impl_->top; }

void TransitionStack::setBottomRows(int rows, const std::string& name) {
  setShared(impl_->bottom, impl_->bottomRowCount, rows, impl_->n, name, "setBottomRows", false);
  impl_->rebuildAll();
}

Level& TransitionStack::bottomRows() { return impl_->bottom; }

void TransitionStack::setOrder(const std::vector<std::vector<int>>& levels) {
  Impl& I = *impl_;
  std::set<int> seen;
  for (const auto& lv : levels) {
    if (lv.empty()) throw std::invalid_argument("setOrder: empty level");
    for (int id : lv) {
      I.task(id);
      if (!seen.insert(id).second) throw std::invalid_argument("setOrder: task '" + taskName(id) + "' appears twice");
    }
  }
  for (auto& T : I.tasks) {
    T.inStructure = T.dormant = T.timed = T.stateDriven = false;
    T.phase = TaskPhase::Absent;
    T.beta = 0.0;
    T.transition = -1;
  }
  for (int id : seen) {
    I.tasks[id].inStructure = true;
    I.tasks[id].phase = TaskPhase::Settled;
    I.tasks[id].beta = 1.0;
  }
  I.structure = levels;
  I.queue.clear();
  ++I.version;
  I.views.clear();
  I.transitions.clear();
  I.chain.clear();
  I.rebasing = -1;
  I.rebuildAll();
}

std::vector<std::vector<int>> TransitionStack::order() const { return impl_->visibleOrder(); }

SolveStatus TransitionStack::tick(double t) {
  Impl& I = *impl_;
  I.checkInputs(t);     // before anything changes
  if (I.pendingMain) {  // a reorder ended in the last tick: main takes the new order now
    Impl::swapProblem(I.main, *I.pendingMain);
    I.pendingMain = nullptr;
  }
  I.queueTaken = false;
  if (!I.queue.empty()) startQueued(t);  // allocates only when it takes the queue up
  hqpSolves_ = qpSolves_ = 0;
  for (auto& T : I.tasks)
    if (T.timed) T.beta = T.act.at(t);
  for (std::size_t c = 0; c < I.chain.size(); ++c) I.transitions[I.chain[c]].pos = static_cast<int>(c);
  // Auxiliary problems in chain order: each sees only references made before
  // it. Levels identical to those of a problem solved earlier in the tick
  // (the shared prefix above the first level that differs) are not solved again.
  I.solved.clear();
  auto solveView = [&](View& s, bool afterRefs = false) {
    I.fill(s, afterRefs);
    const View* donor = nullptr;
    int shared = 0;
    for (const View* d : I.solved) {
      if (!I.settings.shareLevels || !s.solver->capabilities().sharedLevels) break;
      const int k = Impl::sharedPrefix(d->h, s.h);
      if (k > shared) {
        shared = k;
        donor = d;
      }
    }
    // Else a problem with the same rows (the same structure: only bounds
    // differ, as between the main problem and a reorder's old order).
    const View* same = nullptr;
    if (!donor && s.solver->capabilities().sameRows)
      for (const View* d : I.solved)
        if (d->structure == s.structure) same = d;
    const SolveStatus st = donor  ? s.solver->solveReusing(s.h, Reuse::levels(*donor->solver, shared), s.sol)
                           : same ? s.solver->solveReusing(s.h, Reuse::rows(*same->solver), s.sol)
                                  : s.solver->solve(s.h, s.sol);
    I.solved.push_back(&s);  // capacity reserved: no allocation
    ++hqpSolves_;
    qpSolves_ += s.sol.qpSolves;
    levelSolves_ += s.sol.levelSolves;
    return st;
  };
  levelSolves_ = 0;
  // A reference from a failed auxiliary solve makes the command inexact:
  // the tick's status says so even when the main problem solves.
  SolveStatus auxStatus = SolveStatus::Optimal;
  auto noteAux = [&](SolveStatus st) {
    if (auxStatus == SolveStatus::Optimal && st != SolveStatus::Optimal && st != SolveStatus::HardInfeasible)
      auxStatus = st;
  };
  I.gamma = I.rebasing >= 0 ? I.transitions[I.rebasing].rebase.at(t) : 0.0;
  const bool skipIdle = I.settings.skipIdleReferences && I.rebasing < 0;
  I.fixKnown = false;
  // While a rebase runs, two views: as now (before) and as after the
  // rebasing transition's end (after: its tasks at their end values, every
  // reference from the after views). Each reference blends from the first to
  // the second with γ (viewWeight()). With laterViews, the transitions after
  // it see its tasks that end at β = 0 pinned to a reference that itself
  // moves, with γ, to the answer of the main problem's after view: their
  // before views are solved once that is known (the second pass).
  const bool laterViews = I.rebasing >= 0 && I.laterViews;
  const int rebasePos = I.rebasing >= 0 ? I.transitions[I.rebasing].pos : -1;
  if (laterViews)  // transitions that joined since the last tick: their views start from 0 now
    for (int mi : I.chain)
      if (I.transitions[mi].joinGamma < 0.0) I.transitions[mi].joinGamma = std::max(I.gamma, 1e-12);
  const int newRuleReorder = I.liveNewRuleReorder();
  for (int mi : I.chain) {
    const bool later = laterViews && I.transitions[mi].pos > rebasePos;
    for (int si : I.transitions[mi].views) {
      if (!I.viewNeeded(*I.views[si])) continue;
      if (skipIdle && I.referencesIdle(si)) continue;
      View& s = I.primary(si, newRuleReorder);
      View* w = I.rebaseView(si, s);
      if (later) {  // its after view now, its before view in the second pass
        noteAux(solveView(*w, true));
        for (int id : s.writes) I.tasks[id].refAfter = w->sol.x;
        continue;
      }
      noteAux(solveView(s));
      if (w) {  // a rebase: the reference moves to the view after it
        noteAux(solveView(*w, true));
        const double g = I.viewWeight(mi);
        for (int id : s.writes) {
          I.tasks[id].ref = (1.0 - g) * s.sol.x + g * w->sol.x;
          I.tasks[id].refAfter = w->sol.x;
        }
      } else {
        for (int id : s.writes) {
          I.tasks[id].ref = s.sol.x;
          if (I.rebasing >= 0) I.tasks[id].refAfter = s.sol.x;  // read by after views only
        }
      }
    }
  }
  if (laterViews) {
    View& v = I.mainView();
    noteAux(solveView(v, true));
    for (int id : I.transitions[I.rebasing].tasks)
      if (I.tasks[id].beta < 1.0) I.tasks[id].ref = (1.0 - I.gamma) * I.tasks[id].ref + I.gamma * v.sol.x;
    for (int mi : I.chain) {
      if (I.transitions[mi].pos <= rebasePos) continue;
      const double g = I.viewWeight(mi);
      for (int si : I.transitions[mi].views) {
        if (!I.viewNeeded(*I.views[si])) continue;
        View& s = I.primary(si, newRuleReorder);
        noteAux(solveView(s));
        for (int id : s.writes) I.tasks[id].ref = (1.0 - g) * s.sol.x + g * I.tasks[id].refAfter;
      }
    }
  }
  SolveStatus status = solveView(I.main);
  if (status == SolveStatus::Optimal) status = auxStatus;

  // Transitions that have reached their end leave the chain where that is
  // exact (see the header): from the front when they end at β = 1, from the
  // back when their end equals how the earlier ones see them, or alone.
  bool changed = true;
  while (changed && !I.chain.empty()) {
    changed = false;
    while (!I.chain.empty() && I.atEnd(I.transitions[I.chain.front()], t) &&
           I.canLeave(I.transitions[I.chain.front()], true, I.chain.size() == 1)) {
      I.leave(I.chain.front());
      I.chain.erase(I.chain.begin());
      changed = true;
    }
    // (Not while a rebase blends the earlier ones' references toward another
    // view of it: it leaves by its rebase, or once γ is back at 0.)
    while (!I.chain.empty() && I.atEnd(I.transitions[I.chain.back()], t) &&
           (I.chain.back() != I.rebasing || I.chain.size() == 1) &&
           I.canLeave(I.transitions[I.chain.back()], false, I.chain.size() == 1)) {
      I.leave(I.chain.back());
      I.chain.pop_back();
      changed = true;
    }
    // A transition at its end that cannot leave so (held by others in the
    // chain, before or after it) rebases: the references that see it move,
    // along γ over its own duration, to how they will see it after its end;
    // then it leaves exactly, wherever it is. If it leaves its end meanwhile
    // (a reversal, a state-driven β), γ goes back.
    if (!changed && I.rebasing >= 0) {
      const int b = I.rebasing;
      Transition& B = I.transitions[b];
      const bool up = B.rebase.to > 0.5;
      if (!B.inChain) {
        I.rebasing = -1;  // left by the plain rules (then nothing depends on γ)
      } else if (up && !I.atEnd(B, t)) {
        B.rebase = {t, B.rebase.duration, I.gamma, 0.0, B.rebase.profile};
      } else if (!up && B.rebase.finished(t)) {
        I.rebasing = -1;
      } else if (up && B.rebase.finished(t)) {
        I.leave(b);
        I.chain.erase(I.chain.begin() + I.chainIndex(b));
        I.rebasing = -1;
        changed = true;
        continue;
      }
    }
    if (!changed && I.rebasing < 0 && I.chain.size() > 1) {
      const int b = I.nextRebase(t);
      if (b >= 0) {
        I.startRebase(b, t);
        if (I.transitions[b].rebase.duration <= 0.0) {  // abrupt, as it was asked: leaves on the next pass
          changed = true;
          continue;
        }
      }
    }
  }
  return status;
}

const Eigen::VectorXd& TransitionStack::x() const { return impl_->main.sol.x; }
const HierarchySolution& TransitionStack::solution() const { return impl_->main.sol; }
const Hierarchy& TransitionStack::mainProblem() const { return impl_->main.h; }

bool TransitionStack::busy() const {
  for (int mi : impl_->chain)
    if (impl_->transitions[mi].kind != Transition::State) return true;
  return false;
}

double TransitionStack::beta(int id) const { return impl_->tasks.at(id).beta; }
TaskPhase TransitionStack::phase(int id) const { return impl_->tasks.at(id).phase; }

std::vector<TaskProgress> TransitionStack::progress(double t) const {
  std::vector<TaskProgress> out;
  const Structure st = impl_->visibleOrder();
  for (std::size_t i = 0; i < impl_->tasks.size(); ++i) {
    const TaskState& T = impl_->tasks[i];
    int queued = 0;
    for (const Request& r : impl_->queue) {
      const std::vector<int> ids = r.names();
      queued += std::count(ids.begin(), ids.end(), static_cast<int>(i)) > 0;
    }
    out.push_back({T.name, Impl::levelIndex(st, static_cast<int>(i)), T.beta, T.phase,
                   T.timed ? T.act.remaining(t) : 0.0, queued});
  }
  return out;
}

std::vector<TransitionStack::Problem> TransitionStack::problems() const {
  std::vector<Problem> out{{"main", &impl_->main.h}};
  for (const View* s : impl_->solved)  // in the order solved; main last
    if (s != &impl_->main) out.push_back({s->name, &s->h});
  return out;
}

}  // namespace hqp
