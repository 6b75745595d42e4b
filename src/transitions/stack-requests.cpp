#include "stack-impl.hpp"

namespace hqp {

// ---------------------------------------------------------------- requests and the queue
void TransitionStack::insert(int id, int level, bool newLevel, double t, double duration, Profile p) {
  Request r = Request::timed(Request::Insert, id, t, duration, p);
  r.level = level;
  r.newLevel = newLevel;
  submit(r);
}

void TransitionStack::remove(int id, double t, double duration, Profile p) {
  submit(Request::timed(Request::Remove, id, t, duration, p));
}

void TransitionStack::replace(int oldId, int newId, double t, double duration, Profile p) {
  Request r = Request::timed(Request::Replace, oldId, t, duration, p);
  r.other = newId;
  submit(r);
}

void TransitionStack::reorder(const std::vector<std::vector<int>>& newOrder, double t, double duration, Profile p) {
  Request r = Request::timed(Request::Reorder, -1, t, duration, p);
  r.order = newOrder;
  submit(r);
}

void TransitionStack::insertStateDriven(int id, int level, bool newLevel, double initialBeta) {
  Request r = Request::timed(Request::StateDriven, id, 0.0, 0.0, Profile::Cubic);
  r.level = level;
  r.newLevel = newLevel;
  r.initialBeta = initialBeta;
  submit(r);
}

// Checked at once as far as the current state allows: what can never be
// valid throws; what is valid but cannot start yet (or waits behind an
// earlier request) is queued.
void TransitionStack::submit(const Request& r) {
  Impl& I = *impl_;
  if (!std::isfinite(r.t)) throw std::invalid_argument(describe(r) + ": t must be finite");
  if (!(r.duration >= 0) || !std::isfinite(r.duration))
    throw std::invalid_argument(describe(r) + ": duration must be finite and >= 0");
  for (int id : r.names()) I.task(id);
  if (r.kind == Request::Replace && r.id == r.other)
    throw std::invalid_argument("replace: a task cannot replace itself");
  if (r.kind == Request::Reorder) {  // its shape; whether it is a permutation depends on the stack at its start
    std::set<int> seen;
    for (const auto& lv : r.order) {
      if (lv.empty()) throw std::invalid_argument("reorder: empty level");
      for (int id : lv)
        if (!seen.insert(id).second) throw std::invalid_argument("reorder: task '" + taskName(id) + "' appears twice");
    }
  }
  if (I.queue.empty()) {
    try {
      start(r, r.t, false);
      ++I.version;
      return;
    } catch (const NotNow&) {
      I.checkedAt = I.version;
    }
  }
  I.queue.push_back(r);
}

void TransitionStack::start(const Request& r, double t, bool queued) {
  Impl& I = *impl_;
  if (queued)  // a queued request waits for the tasks it names to be out of transition (no reversal)
    for (int id : r.names()) {
      const TaskState& T = I.tasks[id];
      if (T.timed || T.phase == TaskPhase::Inserting || T.phase == TaskPhase::Removing ||
          T.phase == TaskPhase::ReplacedIn || T.phase == TaskPhase::ReplacedOut || T.phase == TaskPhase::Rising ||
          T.phase == TaskPhase::Falling)
        throw NotNow("a task it names is in a transition");
    }
  switch (r.kind) {
    case Request::Insert: startInsert(r.id, r.level, r.newLevel, t, r.duration, r.profile); break;
    case Request::Remove: startRemove(r.id, t, r.duration, r.profile); break;
    case Request::Replace: startReplace(r.id, r.other, t, r.duration, r.profile); break;
    case Request::Reorder: startReorder(r.order, t, r.duration, r.profile); break;
    case Request::StateDriven: startStateDriven(r.id, r.level, r.newLevel, r.initialBeta); break;
  }
}

// In a tick: the queued requests that can start now, in order, at t. The
// head is tried again only once the chain or the structure changed since it
// last had to wait (trying allocates: the refusal is an exception).
void TransitionStack::startQueued(double t) {
  Impl& I = *impl_;
  while (!I.queue.empty() && I.version != I.checkedAt) {
    I.queueTaken = true;
    const Request& r = I.queue.front();
    try {
      start(r, t, true);
      ++I.version;
    } catch (const NotNow&) {
      I.checkedAt = I.version;
      return;
    } catch (const std::exception& e) {  // no longer valid (a task it names is gone, ...): recorded
      I.dropped.push_back(describe(r) + ": " + e.what());
    }
    I.queue.pop_front();
  }
}

int TransitionStack::queuedRequests() const { return static_cast<int>(impl_->queue.size()); }
bool TransitionStack::tookUpQueue() const { return impl_->queueTaken; }
const std::vector<std::string>& TransitionStack::droppedRequests() const { return impl_->dropped; }

std::string TransitionStack::describe(const Request& r) const {
  auto name = [&](int id) { return id >= 0 && id < taskCount() ? "'" + taskName(id) + "'" : "#" + std::to_string(id); };
  switch (r.kind) {
    case Request::Insert: return "insert " + name(r.id);
    case Request::Remove: return "remove " + name(r.id);
    case Request::Replace: return "replace " + name(r.id) + " by " + name(r.other);
    case Request::Reorder: return "reorder";
    case Request::StateDriven: return "insertStateDriven " + name(r.id);
  }
  return "request";
}

void TransitionStack::startInsert(int id, int level, bool newLevel, double t, double duration, Profile p) {
  Impl& I = *impl_;
  TaskState& T = I.task(id);
  if (T.phase == TaskPhase::Removing && T.transition >= 0) {
    if (!I.samePlace(id, level, newLevel))  // elsewhere: once the removal ends
      throw NotNow("insert: task '" + T.name + "' is being removed from another place");
    T.phase = TaskPhase::Inserting;  // back where it is: reverse from the current β
    T.act = {t, duration, T.beta, 1.0, p};
    I.transitions[T.transition].kind = Transition::Insert;
    return;
  }
  if (T.phase == TaskPhase::ReplacedOut)  // out of the stack at the replace's end: then it can come in
    throw NotNow("insert: task '" + T.name + "' is being replaced");
  if (T.inStructure && !T.dormant) throw std::logic_error("insert: task '" + T.name + "' is already in the stack");
  I.place(id, level, newLevel, "insert");
  I.startAlone(id, Transition::Insert, TaskPhase::Inserting, 0.0, 1.0, Mode::Free, t, duration, p);
}

void TransitionStack::startRemove(int id, double t, double duration, Profile p) {
  Impl& I = *impl_;
  TaskState& T = I.task(id);
  if (!T.inStructure || T.dormant) throw std::logic_error("remove: task '" + T.name + "' is not in the stack");
  if (T.phase == TaskPhase::Inserting || (T.stateDriven && T.transition >= 0 && I.transitions[T.transition].inChain)) {
    T.phase = TaskPhase::Removing;  // reverse (or end a state-driven task) from the current β
    T.timed = true;
    T.stateDriven = false;
    T.act = {t, duration, T.beta, 0.0, p};
    I.transitions[T.transition].kind = Transition::Remove;
    return;
  }
  if (T.stateDriven && T.beta <= 0.0) {  // idle at 0: nothing to fade
    T.stateDriven = false;
    T.phase = TaskPhase::Absent;
    T.dormant = true;
    I.transitions[T.transition].retired = true;
    T.transition = -1;
    return;
  }
  if (T.phase != TaskPhase::Settled && !T.stateDriven)
    throw NotNow("remove: task '" + T.name + "' is in a transition (" + toString(T.phase) + ")");
  for (const auto& m : I.transitions)  // its problems would stay in the old order (they have no new-order views)
    if (!m.retired && m.kind == Transition::Reorder && !m.newRule)
      throw NotNow("remove: a reorder by the paper's rule is running; a removal waits for its end");
  if (T.stateDriven) {  // idle at 1: fade out like a settled task
    I.transitions[T.transition].retired = true;
    T.stateDriven = false;
  }
  I.purge();
  I.startAlone(id, Transition::Remove, TaskPhase::Removing, 1.0, 0.0, Mode::Plain, t, duration, p);
}

void TransitionStack::startReplace(int oldId, int newId, double t, double duration, Profile p) {
  Impl& I = *impl_;
  TaskState& O = I.task(oldId);
  TaskState& N = I.task(newId);
  if (oldId == newId) throw std::invalid_argument("replace: a task cannot replace itself");
  if (!O.inStructure || O.dormant) throw std::logic_error("replace: task '" + O.name + "' is not in the stack");
  if (O.phase != TaskPhase::Settled)
    throw NotNow("replace: task '" + O.name + "' is in a transition (" + toString(O.phase) + ")");
  if (leaving(N.phase))  // out at that transition's end
    throw NotNow("replace: task '" + N.name + "' is leaving the stack (" + toString(N.phase) + ")");
  if (N.inStructure && !N.dormant) throw std::logic_error("replace: task '" + N.name + "' is already in the stack");
  I.noReorderRunning("replace");
  I.purge();
  const int k = Impl::levelIndex(I.structure, oldId);
  if (I.structure[k].size() > 1)
    I.structure[k].push_back(newId);  // ends sharing the level-mates' level
  else
    I.structure.insert(I.structure.begin() + k + 1, std::vector<int>{newId});
  N.inStructure = true;
  N.dormant = false;
  O.phase = TaskPhase::ReplacedOut;
  N.phase = TaskPhase::ReplacedIn;
  O.timed = N.timed = true;
  O.beta = 1.0;
  N.beta = 0.0;
  O.act = {t, duration, 1.0, 0.0, p};
  N.act = {t, duration, 0.0, 1.0, p};
  O.before = Mode::Plain;
  N.before = Mode::Free;
  const int mi = I.newTransition(Transition::Replace, {oldId, newId});
  I.rebuildAll();
  View& a = I.addView("replace-ref:" + O.name, Role::ReplaceRef, I.structure, mi, oldId, {newId}, {oldId});
  View& b = I.addView("replace-ref:" + N.name, Role::ReplaceRef, I.structure, mi, newId, {oldId}, {newId});
  if (I.settings.paperScaledAuxiliary) {
    a.scaledBy = newId;
    b.scaledBy = oldId;
  }
  I.joinChain(mi);
}

void TransitionStack::startReorder(const std::vector<std::vector<int>>& newOrder, double t, double duration,
                                   Profile p) {
  Impl& I = *impl_;
  I.noReorderRunning("reorder");
  const Structure old = I.visibleOrder();  // the structure purge() leaves, checked before it runs
  std::multiset<int> a, b;
  for (const auto& lv : old) a.insert(lv.begin(), lv.end());
  for (const auto& lv : newOrder) {
    if (lv.empty()) throw std::invalid_argument("reorder: empty level");
    b.insert(lv.begin(), lv.end());
  }
  if (a != b) {
    std::multiset<int> staying;  // without the tasks leaving the stack: the order once they are gone
    for (int x : a)
      if (!leaving(I.tasks[x].phase)) staying.insert(x);
    if (staying == b) throw NotNow("reorder: tasks it leaves out are leaving the stack");
    throw std::invalid_argument("reorder: the new order must hold exactly the tasks of order(), once each");
  }
  const bool paper = I.settings.reorderRule == ReorderRule::Paper;
  if (paper)
    for (const Structure* st : {&old, &newOrder})
      for (std::size_t k = 0; k < st->size(); ++k)
        if ((*st)[k].size() > 1)
          throw std::invalid_argument(std::string("reorder: the paper's rule (ReorderRule::Paper) is exact with one "
                                                  "task per level only; level ") +
                                      std::to_string(k) + " of the " + (st == &old ? "current" : "new") +
                                      " order holds " + std::to_string((*st)[k].size()) +
                                      " tasks (ReorderRule::RiseFromOld is exact for every reorder)");
  std::vector<int> fallers, risers;
  for (const int x : a) {
    bool loses = false, gains = false;
    for (const int y : a) {
      if (x == y) continue;
      const int ox = Impl::levelIndex(old, x), oy = Impl::levelIndex(old, y);
      const int nx = Impl::levelIndex(newOrder, x), ny = Impl::levelIndex(newOrder, y);
      if (ox < oy && nx >= ny) loses = true;  // was above y, no longer
      if (ox > oy && nx <= ny) gains = true;
      if (ox == oy && nx != ny) (nx > ny ? loses : gains) = true;
    }
    if (!loses && !gains) continue;
    const TaskState& T = I.tasks[x];
    if (T.stateDriven)  // its β is the caller's: it cannot also rise with the reorder's
      throw std::invalid_argument("reorder: task '" + T.name + "' is state-driven and cannot change rank");
    if (T.phase != TaskPhase::Settled)
      throw NotNow("reorder: task '" + T.name + "' changes rank but is in a transition (" + toString(T.phase) + ")");
    if (paper)
      (loses ? fallers : risers).push_back(x);
    else if (gains)
      risers.push_back(x);
  }
  I.purge();
  if (fallers.empty() && risers.empty()) {  // the same ranks: nothing moves
    I.structure = newOrder;
    I.rebuildAll();
    return;
  }
  std::vector<int> group = fallers;
  group.insert(group.end(), risers.begin(), risers.end());
  for (int x : fallers) {
    TaskState& T = I.tasks[x];
    T.phase = TaskPhase::Falling;
    T.beta = 1.0;
    T.act = {t, duration, 1.0, 0.0, p};
  }
  for (int x : risers) {
    TaskState& T = I.tasks[x];
    T.phase = TaskPhase::Rising;
    T.beta = 0.0;
    T.act = {t, duration, 0.0, 1.0, p};
  }
  for (int x : group) {
    I.tasks[x].timed = true;
    I.tasks[x].before = Mode::Plain;  // before: the old order, plain
  }
  const int mi = I.newTransition(Transition::Reorder, group);
  Transition& R = I.transitions[mi];
  R.after = newOrder;
  if (paper) {
    I.rebuildAll();
    I.addView("reorder:old", Role::ReorderOld, I.structure, mi, -1, group, risers);
    I.addView("reorder:new", Role::ReorderNew, newOrder, mi, -1, group, fallers);
  } else {  // the new order at once; the risers' references: the old order
    R.newRule = true;
    R.before = I.structure;
    I.structure = newOrder;
    I.rebuildAll();
    I.addView("reorder:old", Role::ReorderOld, R.before, mi, -1, risers, risers);
  }
  I.addNewOrderViews(mi);  // every other view: they take the new order at its end
  if (paper) {
    I.transitions[mi].mainNewOrder = std::make_unique<View>();
    I.transitions[mi].mainNewOrder->seesAfter = mi;
    I.buildMainView(*I.transitions[mi].mainNewOrder, I.transitions[mi].after);
  }
  I.joinChain(mi);
}

void TransitionStack::startStateDriven(int id, int level, bool newLevel, double initialBeta) {
  Impl& I = *impl_;
  TaskState& T = I.task(id);
  if (T.inStructure && !T.dormant)
    throw std::logic_error("insertStateDriven: task '" + T.name + "' is already in the stack");
  if (!std::isfinite(initialBeta)) throw std::invalid_argument("insertStateDriven: initialBeta is not finite");
  I.place(id, level, newLevel, "insertStateDriven");
  T.phase = TaskPhase::StateDriven;
  T.stateDriven = true;
  T.timed = false;
  T.beta = 0.0;  // enters as absent; initialBeta is applied by the first tick's setBeta
  const int mi = I.newTransition(Transition::State, {id});
  I.rebuildAll();
  I.addView("without:" + T.name, Role::Without, I.structure, mi, id, {}, {id});
  T.beta = std::clamp(initialBeta, 0.0, 1.0);
  if (T.beta > 0.0 && T.beta < 1.0) {
    T.before = Mode::Free;
    I.joinChain(mi);
  }
}

void TransitionStack::setBeta(int id, double beta) {
  Impl& I = *impl_;
  TaskState& T = I.task(id);
  if (!T.stateDriven) throw std::logic_error("setBeta: task '" + T.name + "' is not state-driven");
  if (!std::isfinite(beta)) throw std::invalid_argument("setBeta: beta is not finite");
  const double b = std::clamp(beta, 0.0, 1.0);
  Transition& m = I.transitions[T.transition];
  if (!m.inChain && b > 0.0 && b < 1.0) {  // leaves an end value: joins the chain
    T.before = T.beta >= 1.0 ? Mode::Plain : Mode::Free;
    I.joinChain(T.transition);
  }
  T.beta = b;
}

}  // namespace hqp
