#include "stack-impl.hpp"

namespace hqp {

TransitionStack::Impl::Impl(int n_, SolverFactory f, TransitionSettings s)
    : n(n_), factory(std::move(f)), settings(s), hard("hard", 0, n_, true), top("top", 0, n_) {
  main.name = "main";
  fixBasis.setup(n_);
}

TaskState& TransitionStack::Impl::task(int id) {
  if (id < 0 || id >= static_cast<int>(tasks.size()))
    throw std::invalid_argument("unknown task id " + std::to_string(id));
  return tasks[id];
}

int TransitionStack::Impl::newTransition(Transition::Kind kind, std::vector<int> ids) {
  Transition m;
  m.kind = kind;
  m.tasks = std::move(ids);
  transitions.push_back(std::move(m));
  const int mi = static_cast<int>(transitions.size()) - 1;
  for (int id : transitions[mi].tasks) tasks[id].transition = mi;
  return mi;
}

void TransitionStack::Impl::joinChain(int mi) {
  ++version;
  transitions[mi].inChain = true;
  transitions[mi].joinGamma = rebasing >= 0 && laterViews ? -1.0 : 0.0;  // -1: set to this tick's γ in tick()
  chain.push_back(mi);  // capacity reserved in rebuildAll(): no allocation in a tick
}

View& TransitionStack::Impl::addView(const std::string& name, Role role, const Structure& st, int transition,
                                     int excluded, std::vector<int> plainTasks, std::vector<int> writes) {
  auto s = std::make_unique<View>();
  s->name = name;
  s->role = role;
  s->transition = transition;
  s->excluded = excluded;
  s->plainTasks = std::move(plainTasks);
  s->writes = std::move(writes);
  build(*s, st);
  s->afterView = afterViewOf(*s);
  if (rebasing >= 0 && transitions[rebasing].kind != Transition::Reorder)
    s->afterView->seesAfter = rebasing;  // a rebase runs
  views.push_back(std::move(s));
  transitions[transition].views.push_back(static_cast<int>(views.size()) - 1);
  return *views.back();
}

void TransitionStack::Impl::startRebase(int b, double t) {
  Transition& B = transitions[b];
  const TaskState& T = tasks[B.tasks.front()];
  B.rebase = {t, T.timed ? T.act.duration : settings.rebaseDuration, 0.0, 1.0,
              T.timed ? T.act.profile : Profile::Cubic};
  rebasing = b;
  laterViews = false;
  for (int id : B.tasks) {
    tasks[id].afterPlain = B.kind == Transition::Reorder || tasks[id].beta >= 1.0;
    laterViews = laterViews || tasks[id].beta < 1.0;
  }
  for (int mi : chain) transitions[mi].joinGamma = 0.0;
  if (B.kind != Transition::Reorder) {
    for (auto& s : views)  // the views' and the new-order views' after views
      if (s->afterView) s->afterView->seesAfter = b;
    mainAfter.seesAfter = b;
  }
}

int TransitionStack::Impl::nextRebase(double t) const {
  int best = -1, state = -1;
  double bestEnd = 0.0;
  for (int mi : chain) {
    const Transition& m = transitions[mi];
    if (!atEnd(m, t)) continue;
    if (m.kind == Transition::State) {
      if (state < 0) state = mi;
      continue;
    }
    const TimedActivation& a = tasks[m.tasks.front()].act;
    if (best < 0 || a.start + a.duration < bestEnd) {
      best = mi;
      bestEnd = a.start + a.duration;
    }
  }
  return best >= 0 ? best : state;
}

void TransitionStack::Impl::purge() {
  pendingMain = nullptr;  // the view may go; main is rebuilt from the structure after every purge
  Structure st;
  for (auto& lv : structure) {
    std::vector<int> keep;
    for (int id : lv) {
      if (tasks[id].dormant) {
        tasks[id].dormant = false;
        tasks[id].inStructure = false;
      } else {
        keep.push_back(id);
      }
    }
    if (!keep.empty()) st.push_back(keep);
  }
  structure = st;
  for (auto& m : transitions) {
    m.after = present(m.after);
    m.before = present(m.before);
  }
  // Compact the transitions and the views (new-order views follow the views they mirror).
  std::vector<Transition> keptTransitions;
  std::vector<std::unique_ptr<View>> keptViews;
  std::vector<int> remap(transitions.size(), -1), viewRemap(views.size(), -1);
  for (std::size_t i = 0; i < transitions.size(); ++i) {
    if (transitions[i].retired) continue;
    remap[i] = static_cast<int>(keptTransitions.size());
    keptTransitions.push_back(std::move(transitions[i]));
    for (int& si : keptTransitions.back().views) {
      const int was = si;
      si = viewRemap[was] = static_cast<int>(keptViews.size());
      views[was]->transition = views[was]->afterView->transition = remap[i];
      keptViews.push_back(std::move(views[was]));
    }
  }
  for (auto& m : keptTransitions) {
    std::vector<int> newOrderViews;
    for (int tw : m.newOrderViews) {
      View& w = *views[tw];
      if (w.mirrors < 0 || viewRemap[w.mirrors] < 0) continue;  // what it mirrors is gone
      w.mirrors = viewRemap[w.mirrors];
      w.transition = w.afterView->transition = keptViews[w.mirrors]->transition;
      w.seesAfter = static_cast<int>(&m - keptTransitions.data());
      newOrderViews.push_back(static_cast<int>(keptViews.size()));
      keptViews.push_back(std::move(views[tw]));
    }
    m.newOrderViews = newOrderViews;
  }
  for (auto& s : keptViews)  // a running rebase keeps its view (the views' and the new-order views' after views)
    if (int& a = s->afterView->seesAfter; a >= 0) a = remap[a];
  if (mainAfter.seesAfter >= 0) mainAfter.seesAfter = remap[mainAfter.seesAfter];
  for (std::size_t i = 0; i < keptTransitions.size(); ++i)
    if (keptTransitions[i].mainNewOrder) keptTransitions[i].mainNewOrder->seesAfter = static_cast<int>(i);
  transitions = std::move(keptTransitions);
  views = std::move(keptViews);
  rebasing = rebasing >= 0 ? remap[rebasing] : -1;
  for (int& c : chain) c = remap[c];
  for (auto& T : tasks) T.transition = T.transition >= 0 ? remap[T.transition] : -1;
}

Structure TransitionStack::Impl::visibleOrder() const {
  Structure st;
  for (const auto& lv : structure) {
    std::vector<int> keep;
    for (int id : lv)
      if (!tasks[id].dormant) keep.push_back(id);
    if (!keep.empty()) st.push_back(keep);
  }
  return st;
}

int TransitionStack::Impl::levelIndex(const Structure& st, int id) {
  for (std::size_t k = 0; k < st.size(); ++k)
    if (std::find(st[k].begin(), st[k].end(), id) != st[k].end()) return static_cast<int>(k);
  return -1;
}

void TransitionStack::Impl::startAlone(int id, Transition::Kind kind, TaskPhase phase, double from, double to,
                                       Mode before, double t, double duration, Profile p) {
  TaskState& T = tasks[id];
  T.phase = phase;
  T.timed = true;
  T.beta = from;
  T.act = {t, duration, from, to, p};
  T.before = before;
  const int mi = newTransition(kind, {id});
  rebuildAll();
  addView("without:" + T.name, Role::Without, structure, mi, id, {}, {id});
  joinChain(mi);
}

std::vector<int> TransitionStack::Impl::stayingLevels(const Structure& st) const {
  std::vector<int> out;
  for (std::size_t k = 0; k < st.size(); ++k)
    if (std::any_of(st[k].begin(), st[k].end(), [&](int x) { return !leaving(tasks[x].phase); }))
      out.push_back(static_cast<int>(k));
  return out;
}

bool TransitionStack::Impl::samePlace(int id, int level, bool newLevel) const {
  const Structure vis = visibleOrder();
  const int k = levelIndex(vis, id);
  if (k < 0) return false;
  const std::vector<int> staying = stayingLevels(vis);
  const auto at = std::find(staying.begin(), staying.end(), k);
  if (at == staying.end())  // alone in its level (with tasks leaving): a level of its own
    return newLevel &&
           level == static_cast<int>(std::count_if(staying.begin(), staying.end(), [k](int s) { return s < k; }));
  return !newLevel && level == static_cast<int>(at - staying.begin());
}

void TransitionStack::Impl::place(int id, int level, bool newLevel, const char* what) {
  noReorderRunning(what);
  const int L = static_cast<int>(stayingLevels(visibleOrder()).size());
  if (level < 0 || level > (newLevel ? L : L - 1))
    throw std::invalid_argument(std::string(what) + " '" + tasks[id].name + "': level " + std::to_string(level) +
                                " out of range [0, " + std::to_string(newLevel ? L : L - 1) + "]");
  purge();  // the structure is visibleOrder() now
  const std::vector<int> staying = stayingLevels(structure);
  if (newLevel) {
    const int at = level < static_cast<int>(staying.size()) ? staying[level] : static_cast<int>(structure.size());
    structure.insert(structure.begin() + at, std::vector<int>{id});
  } else {
    structure[staying[level]].push_back(id);
  }
  tasks[id].inStructure = true;
  tasks[id].dormant = false;
}

void TransitionStack::Impl::noReorderRunning(const char* what) const {
  for (const auto& m : transitions)
    if (!m.retired && m.kind == Transition::Reorder)
      throw NotNow(std::string(what) + ": a reorder is running; structural requests wait for its end");
}

bool TransitionStack::Impl::canLeave(const Transition& m, bool front, bool alone) const {
  if (alone) return true;
  if (m.kind == Transition::Replace) return false;
  // A RiseFromOld reorder at its end is the new order, plain, for those
  // after it; those before it see the old order until it rebases.
  if (m.kind == Transition::Reorder && (!m.newRule || !front)) return false;
  for (int id : m.tasks) {
    const TaskState& T = tasks[id];
    const bool one = T.beta >= 1.0;
    if (front ? !one : !((one && T.before == Mode::Plain) || (!one && T.before == Mode::Free))) return false;
  }
  return true;
}

void TransitionStack::Impl::leave(int mi) {
  ++version;
  Transition& m = transitions[mi];
  m.inChain = false;
  for (int id : m.tasks) {
    TaskState& T = tasks[id];
    T.timed = false;
    if (T.stateDriven && m.kind == Transition::State) {
      T.phase = TaskPhase::StateDriven;  // idle at 0 or 1, its transition kept for the next time
      continue;
    }
    const bool out = m.kind != Transition::Reorder && T.beta <= 0.0;  // fallers stay, in the new order
    T.phase = out ? TaskPhase::Absent : TaskPhase::Settled;
    T.beta = out ? 0.0 : 1.0;
    T.dormant = out;
    T.stateDriven = false;
    T.transition = -1;
  }
  if (m.kind == Transition::Reorder) {
    for (int tw : m.newOrderViews) {  // the other transitions' views take the new order
      View& w = *views[tw];
      swapProblem(*views[w.mirrors], w);
      std::swap(views[w.mirrors]->afterView, w.afterView);
      w.mirrors = -1;  // spent
    }
    // The main problem in the new order becomes main at the start of the
    // next tick (now would hand this tick's command over to an unsolved
    // problem).
    if (m.mainNewOrder) pendingMain = m.mainNewOrder.get();
    if (!m.newRule) structure.swap(m.after);  // the new order, allocated at the request (a copy could allocate)
  }
  if (m.kind != Transition::State) m.retired = true;
}

}  // namespace hqp
