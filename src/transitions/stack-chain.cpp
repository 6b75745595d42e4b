#include "stack-impl.hpp"

namespace hqp {

TransitionStack::Impl::Impl(int n_, SolverFactory f, TransitionSettings s) : n(n_), factory(std::move(f)), settings(s), hard("hard", 0, n_, true), top("top", 0, n_) {
  main.name = "main";
  fixBasis.setup(n_);
}


TaskState& TransitionStack::Impl::task(int id) {
  if (id < 0 || id >= static_cast<int>(tasks.size()))
    throw std::invalid_argument("unknown task id " + std::to_string(id));
  return tasks[id];
}

int TransitionStack::Impl::newMember(Member::Kind kind, std::vector<int> ids) {
  Member m;
  m.kind = kind;
  m.tasks = std::move(ids);
  pool.push_back(std::move(m));
  const int mi = static_cast<int>(pool.size()) - 1;
  for (int id : pool[mi].tasks) tasks[id].member = mi;
  return mi;
}

void TransitionStack::Impl::joinChain(int mi) {
  ++version;
  pool[mi].inChain = true;
  pool[mi].joinGamma = rebasing >= 0 && laterViews ? -1.0 : 0.0;  // -1: set to this tick's γ in solve()
  chain.push_back(mi);  // capacity reserved in rebuildAll(): no allocation in a tick
}

Slot& TransitionStack::Impl::addAux(const std::string& name, Role role, const Structure& st, int member, int excluded, std::vector<int> forcedPlain, std::vector<int> writes) {
  auto s = std::make_unique<Slot>();
  s->name = name;
  s->role = role;
  s->member = member;
  s->excluded = excluded;
  s->forcedPlain = std::move(forcedPlain);
  s->writes = std::move(writes);
  build(*s, st);
  s->spare = spareOf(*s);
  if (rebasing >= 0 && pool[rebasing].kind != Member::Reorder) s->spare->afterOf = rebasing;  // a rebase runs
  aux.push_back(std::move(s));
  pool[member].slots.push_back(static_cast<int>(aux.size()) - 1);
  return *aux.back();
}



void TransitionStack::Impl::startRebase(int b, double t) {
  Member& B = pool[b];
  const TaskState& T = tasks[B.tasks.front()];
  B.rebase = {t, T.timed ? T.act.duration : settings.rebaseDuration, 0.0, 1.0,
              T.timed ? T.act.profile : Profile::Cubic};
  rebasing = b;
  laterViews = false;
  for (int id : B.tasks) {
    tasks[id].afterPlain = B.kind == Member::Reorder || tasks[id].beta >= 1.0;
    laterViews = laterViews || tasks[id].beta < 1.0;
  }
  for (int mi : chain) pool[mi].joinGamma = 0.0;
  if (B.kind != Member::Reorder) {
    for (auto& s : aux)  // the slots' and the twins' spares
      if (s->spare) s->spare->afterOf = b;
    mainSpare.afterOf = b;
  }
}

int TransitionStack::Impl::nextRebase(double t) const {
  int best = -1, state = -1;
  double bestEnd = 0.0;
  for (int mi : chain) {
    const Member& m = pool[mi];
    if (!atEnd(m, t)) continue;
    if (m.kind == Member::State) {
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
  pendingMain = nullptr;  // the slot may go; main is rebuilt from the structure after every purge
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
  for (auto& m : pool) {
    m.after = present(m.after);
    m.before = present(m.before);
  }
  // Compact the pool and the slots (twins follow the slots they mirror).
  std::vector<Member> keptPool;
  std::vector<std::unique_ptr<Slot>> keptAux;
  std::vector<int> remap(pool.size(), -1), slotRemap(aux.size(), -1);
  for (std::size_t i = 0; i < pool.size(); ++i) {
    if (pool[i].retired) continue;
    remap[i] = static_cast<int>(keptPool.size());
    keptPool.push_back(std::move(pool[i]));
    for (int& si : keptPool.back().slots) {
      const int was = si;
      si = slotRemap[was] = static_cast<int>(keptAux.size());
      aux[was]->member = aux[was]->spare->member = remap[i];
      keptAux.push_back(std::move(aux[was]));
    }
  }
  for (auto& m : keptPool) {
    std::vector<int> twins;
    for (int tw : m.twins) {
      Slot& w = *aux[tw];
      if (w.twinOf < 0 || slotRemap[w.twinOf] < 0) continue;  // what it mirrors is gone
      w.twinOf = slotRemap[w.twinOf];
      w.member = w.spare->member = keptAux[w.twinOf]->member;
      w.afterOf = static_cast<int>(&m - keptPool.data());
      twins.push_back(static_cast<int>(keptAux.size()));
      keptAux.push_back(std::move(aux[tw]));
    }
    m.twins = twins;
  }
  for (auto& s : keptAux)  // a running rebase keeps its view (the slots' and the twins' spares)
    if (int& a = s->spare->afterOf; a >= 0) a = remap[a];
  if (mainSpare.afterOf >= 0) mainSpare.afterOf = remap[mainSpare.afterOf];
  for (std::size_t i = 0; i < keptPool.size(); ++i)
    if (keptPool[i].mainTwin) keptPool[i].mainTwin->afterOf = static_cast<int>(i);
  pool = std::move(keptPool);
  aux = std::move(keptAux);
  rebasing = rebasing >= 0 ? remap[rebasing] : -1;
  for (int& c : chain) c = remap[c];
  for (auto& T : tasks) T.member = T.member >= 0 ? remap[T.member] : -1;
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

void TransitionStack::Impl::startAlone(int id, Member::Kind kind, TaskPhase phase, double from, double to, Mode before, double t, double duration, Profile p) {
  TaskState& T = tasks[id];
  T.phase = phase;
  T.timed = true;
  T.beta = from;
  T.act = {t, duration, from, to, p};
  T.before = before;
  const int mi = newMember(kind, {id});
  rebuildAll();
  addAux("without:" + T.name, Role::Without, structure, mi, id, {}, {id});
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
    return newLevel && level == static_cast<int>(std::count_if(staying.begin(), staying.end(),
                                                                [k](int s) { return s < k; }));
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
  for (const auto& m : pool)
    if (!m.retired && m.kind == Member::Reorder)
      throw NotNow(std::string(what) + ": a reorder is running; structural requests wait for its end");
}


bool TransitionStack::Impl::canLeave(const Member& m, bool front, bool alone) const {
  if (alone) return true;
  if (m.kind == Member::Replace) return false;
  // A RiseFromOld reorder at its end is the new order, plain, for those
  // after it; those before it see the old order until it rebases.
  if (m.kind == Member::Reorder && (!m.newRule || !front)) return false;
  for (int id : m.tasks) {
    const TaskState& T = tasks[id];
    const bool one = T.beta >= 1.0;
    if (front ? !one : !((one && T.before == Mode::Plain) || (!one && T.before == Mode::Free))) return false;
  }
  return true;
}

void TransitionStack::Impl::leave(int mi) {
  ++version;
  Member& m = pool[mi];
  m.inChain = false;
  for (int id : m.tasks) {
    TaskState& T = tasks[id];
    T.timed = false;
    if (T.stateDriven && m.kind == Member::State) {
      T.phase = TaskPhase::StateDriven;  // idle at 0 or 1, its member kept for the next time
      continue;
    }
    const bool out = m.kind != Member::Reorder && T.beta <= 0.0;  // fallers stay, in the new order
    T.phase = out ? TaskPhase::Absent : TaskPhase::Settled;
    T.beta = out ? 0.0 : 1.0;
    T.dormant = out;
    T.stateDriven = false;
    T.member = -1;
  }
  if (m.kind == Member::Reorder) {
    for (int tw : m.twins) {  // the other transitions' slots take the new order
      Slot& w = *aux[tw];
      swapProblem(*aux[w.twinOf], w);
      std::swap(aux[w.twinOf]->spare, w.spare);
      w.twinOf = -1;  // spent
    }
    // The main problem in the new order becomes main at the start of the
    // next tick (now would hand this tick's command over to an unsolved
    // problem).
    if (m.mainTwin) pendingMain = m.mainTwin.get();
    if (!m.newRule) structure.swap(m.after);  // the new order, allocated at the request (a copy could allocate)
  }
  if (m.kind != Member::State) m.retired = true;
}

}  // namespace hqp
