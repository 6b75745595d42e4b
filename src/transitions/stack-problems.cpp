#include "stack-impl.hpp"

namespace hqp {

void TransitionStack::Impl::setupFixed(const View& s) {
  int rows = hard.rows() + top.rows();
  for (const auto& lv : s.structure)
    for (int id : lv) rows += tasks[id].rows.rows();
  fixRows.setZero(std::max(rows, 1), n);
  fixRowRank.assign(std::max(rows, 1), -1);
  // A reorder's end may bring main another level count: room for one per task.
  fixEnd.assign(tasks.size() + 3, -1);
  fixRank.assign(tasks.size() + 3, 0);
  fixCount = 0;
}

int TransitionStack::Impl::sharedPrefix(const Hierarchy& a, const Hierarchy& b) {
  const std::size_t L = std::min(a.levels.size(), b.levels.size());
  std::size_t k = 0;
  for (; k < L; ++k) {
    const Level &x = a.levels[k], &y = b.levels[k];
    if (x.rows() != y.rows() || x.hard != y.hard || !(x.A == y.A) || !(x.lower == y.lower) || !(x.upper == y.upper))
      break;
  }
  return static_cast<int>(k);
}

void TransitionStack::Impl::fixProfile() {
  int count = 0, k = 0, changed = -1;  // changed: the first row unlike the last tick's
  auto gather = [&](const Level& lv) {
    for (int i = 0; i < lv.rows() && count < fixRows.rows(); ++i) {
      if (!(lv.lower[i] == lv.upper[i] && std::isfinite(lv.lower[i]))) continue;
      double* dst = fixRows.data() + static_cast<long>(count) * n;
      for (int c = 0; c < n; ++c) {
        const double v = lv.A(i, c);
        if (changed < 0 && !(dst[c] == v)) changed = count;
        dst[c] = v;
      }
      ++count;
    }
  };
  // Rows as last tick's up to where the rank reached n then: every level
  // from there on has rank n (the rest need not be gathered).
  auto settled = [&] { return changed < 0 && count > 0 && count <= fixCount && fixRowRank[count - 1] == n; };
  // Else, once a row differs, the basis over the rows gathered so far
  // (from the last tick's over the rows before it), level by level up to
  // rank n: the rest need not be gathered either.
  int row = -1;  // rows [0, row) are in the basis; -1: not started
  auto extend = [&] {
    if (row < 0) {
      const int same = std::min(changed < 0 ? count : changed, fixCount);
      if (same > 0 && fixRowRank[same - 1] >= 0) {
        row = same;
        fixBasis.truncate(fixRowRank[same - 1]);
      } else {
        row = 0;
        fixBasis.clear();
      }
    }
    for (; row < count; ++row) {
      if (fixBasis.rank() < n)
        fixBasis.add(Eigen::Map<const Eigen::VectorXd>(fixRows.data() + static_cast<long>(row) * n, n), 1e-6);
      fixRowRank[row] = fixBasis.rank();
    }
    return count > 0 && fixRowRank[count - 1] == n;
  };
  bool full = false, settledRows = false;  // full: the levels gathered reach rank n
  auto endLevel = [&] {  // the same rows split into other levels: the ranks per level differ, not the basis
    fixEnd[k++] = count;
    if (settled())
      full = settledRows = true;
    else if (changed >= 0)
      full = extend();
  };
  for (const Level* fixed : {&hard, &top})
    if (fixed->rows() > 0) {
      gather(*fixed);
      endLevel();
    }
  for (std::size_t j = 0; j < main.structure.size() && !full; ++j) {
    for (int id : main.structure[j])
      if (modeOf(main, id) != Mode::Free) gather(tasks[id].rows);
    endLevel();
  }
  if (!full) extend();
  if (!settledRows) fixCount = count;  // settled: last tick's rows beyond these are not compared
  for (int j = 0; j < k; ++j) fixRank[j] = fixEnd[j] > 0 ? fixRowRank[fixEnd[j] - 1] : 0;
  if (full)
    for (std::size_t j = k; j < fixRank.size(); ++j) fixRank[j] = n;
  fixKnown = true;
}

bool TransitionStack::Impl::fixedAbove(int level) {
  if (level <= 0 || !main.solver->capabilities().fullRankFixes) return false;
  if (!fixKnown) fixProfile();
  return fixRank[level - 1] == n;
}

bool TransitionStack::Impl::referencesIdle(int si) {
  const View& s = *views[si];
  for (int id : s.writes) {
    const TaskState& T = tasks[id];
    if (T.beta >= 1.0) continue;
    const auto levelIn = [id](const View& p) { return id < static_cast<int>(p.levelOf.size()) ? p.levelOf[id] : -1; };
    for (std::size_t o = 0; o < views.size(); ++o) {
      const View& other = *views[o];
      if (static_cast<int>(o) == si || levelIn(other) < 0 || !viewNeeded(other)) continue;
      if (modeOf(other, id) == Mode::Blend) return false;
    }
    if (levelIn(main) >= 0 && !fixedAbove(levelIn(main))) return false;
  }
  return true;
}

void TransitionStack::Impl::build(View& s, const Structure& st) {
  s.structure = st;
  s.h = Hierarchy(n);
  if (hard.rows() > 0) s.h.levels.push_back(hard);
  if (top.rows() > 0) s.h.levels.push_back(top);
  s.levelOf.assign(tasks.size(), -1);
  s.offsetOf.assign(tasks.size(), -1);
  for (const auto& lv : st) {
    int rows = 0;
    std::string name;
    for (int id : lv) {
      s.levelOf[id] = static_cast<int>(s.h.levels.size());
      s.offsetOf[id] = rows;
      rows += tasks[id].rows.rows();
      name += (name.empty() ? "" : "+") + tasks[id].name;
    }
    s.h.addLevel(name, rows);
  }
  if (bottom.rows() > 0) s.h.levels.push_back(bottom);
  s.solver = factory();
  s.solver->setup(s.h);
  s.sol.resize(n, static_cast<int>(s.h.levels.size()));
}

std::unique_ptr<View> TransitionStack::Impl::afterViewOf(const View& o, const Structure* st) {
  auto w = std::make_unique<View>();
  w->name = "rebase:" + o.name;
  w->role = Role::After;
  w->transition = o.transition;
  w->excluded = o.excluded;
  w->plainTasks = o.plainTasks;
  w->scaledBy = o.scaledBy;
  w->writes = o.writes;
  build(*w, st ? *st : o.structure);
  return w;
}

void TransitionStack::Impl::addNewOrderViews(int b) {
  const int count = static_cast<int>(transitions.size());
  for (int mi = 0; mi < count; ++mi) {
    if (mi == b || transitions[mi].retired) continue;
    const std::vector<int> own = transitions[mi].views;
    for (int si : own) {
      auto w = afterViewOf(*views[si], &transitions[b].after);
      w->name = "new-order:" + views[si]->name;
      w->role = Role::NewOrder;
      w->mirrors = si;
      w->seesAfter = b;
      w->afterView = afterViewOf(*w);
      views.push_back(std::move(w));
      transitions[b].newOrderViews.push_back(static_cast<int>(views.size()) - 1);
    }
  }
}

const Structure& TransitionStack::Impl::structureFor(const View& s) const {
  const Transition& m = transitions[s.transition];
  if (m.kind == Transition::Reorder && s.role == Role::ReorderNew) return m.after;
  const int r = liveNewRuleReorder();
  if (r >= 0) {
    if (s.transition == r) return transitions[r].before;
    const int ci = chainIndex(s.transition), cr = chainIndex(r);
    if (ci >= 0 && (cr < 0 || ci < cr)) return transitions[r].before;
  }
  return structure;
}

void TransitionStack::Impl::rebuildAll() {
  pendingMain = nullptr;  // main is built from the structure (the new order) here
  build(main, structure);
  setupFixed(main);
  buildMainView(mainAfter, structure);
  for (auto& m : transitions) {
    if (m.retired) continue;
    for (int si : m.views) {
      const Structure st = structureFor(*views[si]);
      build(*views[si], st);
      build(*views[si]->afterView, st);
    }
    for (int tw : m.newOrderViews) {
      build(*views[tw], m.after);
      build(*views[tw]->afterView, m.after);
    }
    if (m.mainNewOrder) buildMainView(*m.mainNewOrder, m.after);
  }
  chain.reserve(transitions.size() + tasks.size());
  solved.reserve(views.size() + 2 * transitions.size() + 4);
}

void TransitionStack::Impl::buildMainView(View& s, const Structure& st) {
  s.role = &s == &mainAfter ? Role::After : Role::NewOrder;
  s.name = &s == &mainAfter ? "rebase:main" : "new-order:main";
  s.transition = -1;
  build(s, st);
}

Structure TransitionStack::Impl::present(const Structure& st) const {
  Structure out;
  for (const auto& lv : st) {
    std::vector<int> keep;
    for (int id : lv)
      if (tasks[id].inStructure) keep.push_back(id);
    if (!keep.empty()) out.push_back(keep);
  }
  return out;
}

void TransitionStack::Impl::checkInputs(double t) const {
  if (!std::isfinite(t)) throw std::invalid_argument("TransitionStack::tick: t is not finite");
  if (hard.rows() > 0 || hardRowCount > 0)
    if (std::string d = rowsDefect(hard, n, hardRowCount); !d.empty())
      throw std::invalid_argument("hard rows '" + hard.name + "': " + d);
  if (top.rows() > 0 || topRowCount > 0)
    if (std::string d = rowsDefect(top, n, topRowCount); !d.empty())
      throw std::invalid_argument("top rows '" + top.name + "': " + d);
  if (bottom.rows() > 0 || bottomRowCount > 0)
    if (std::string d = rowsDefect(bottom, n, bottomRowCount); !d.empty())
      throw std::invalid_argument("bottom rows '" + bottom.name + "': " + d);
  for (const TaskState& T : tasks)
    if (T.inStructure && !T.dormant)
      if (std::string d = rowsDefect(T.rows, n, T.rowCount); !d.empty())
        throw std::invalid_argument("task '" + T.name + "': " + d);
}

Mode TransitionStack::Impl::modeOf(const View& s, int id) const {
  const TaskState& T = tasks[id];
  if (T.dormant) return Mode::Free;
  const int mi = T.transition;
  // An after view, or a view of the main problem: as after that transition's
  // end. A new-order view: the same for a transition before the reorder in the chain
  // and after a paper reorder (a new-order view of a transition after a RiseFromOld
  // reorder is its problem, seeing the reorder blended).
  if (s.seesAfter >= 0 && mi == s.seesAfter &&
      (s.role == Role::After || s.transition < 0 || transitions[s.transition].pos < transitions[mi].pos ||
       !transitions[mi].newRule))
    return T.afterPlain ? Mode::Plain : Mode::Free;
  if (mi < 0 || !transitions[mi].inChain) {  // not in transition
    if (T.phase == TaskPhase::Settled) return Mode::Plain;
    if (T.stateDriven) return T.beta >= 1.0 ? Mode::Plain : Mode::Free;
    return Mode::Free;
  }
  if (s.transition < 0) return Mode::Blend;  // main
  const int pi = transitions[mi].pos, pj = transitions[s.transition].pos;
  if (pi < pj) return Mode::Blend;
  if (pi > pj) return T.before;
  if (id == s.excluded) return Mode::Free;
  if (std::find(s.plainTasks.begin(), s.plainTasks.end(), id) != s.plainTasks.end())
    return s.scaledBy >= 0 ? Mode::Scaled : Mode::Plain;
  return Mode::Blend;
}

void TransitionStack::Impl::fill(View& s, bool afterRefs) {
  int fixed = 0;
  for (const Level* src : {&hard, &top})
    if (src->rows() > 0) {
      Level& L = s.h.levels[fixed++];
      L.A = src->A;
      L.lower = src->lower;
      L.upper = src->upper;
    }
  for (const auto& lv : s.structure)
    for (int id : lv) {
      const TaskState& T = tasks[id];
      Level& L = s.h.levels[s.levelOf[id]];
      const int r = s.offsetOf[id], m = T.rowCount;
      const long ldL = L.A.rows(), ldT = m;
      const double* src = T.rows.A.data();
      double* dst = L.A.data() + r;
      if (T.dormant) {  // removed: free zero rows (the caller may no longer write them)
        for (int c = 0; c < n; ++c)
          for (int i = 0; i < m; ++i) dst[i + c * ldL] = 0.0;
        std::fill(L.lower.data() + r, L.lower.data() + r + m, -kInf);
        std::fill(L.upper.data() + r, L.upper.data() + r + m, kInf);
        continue;
      }
      if (m == 1)  // a joint-limit row
        for (int c = 0; c < n; ++c) dst[c * ldL] = src[c];
      else if (m == ldL)  // the level's only task: one block
        std::copy(src, src + static_cast<long>(m) * n, dst);
      else
        for (int c = 0; c < n; ++c)
          for (int i = 0; i < m; ++i) dst[i + c * ldL] = src[i + c * ldT];
      const double* tlo = T.rows.lower.data();
      const double* tup = T.rows.upper.data();
      double* lo = L.lower.data() + r;
      double* up = L.upper.data() + r;
      switch (modeOf(s, id)) {
        case Mode::Plain:
          std::copy(tlo, tlo + m, lo);
          std::copy(tup, tup + m, up);
          break;
        case Mode::Free:
          std::fill(lo, lo + m, -kInf);
          std::fill(up, up + m, kInf);
          break;
        case Mode::Scaled: {
          const double b = tasks[s.scaledBy].beta;
          for (int i = 0; i < m; ++i) {
            lo[i] = std::isinf(tlo[i]) ? tlo[i] : b * tlo[i];
            up[i] = std::isinf(tup[i]) ? tup[i] : b * tup[i];
          }
          break;
        }
        case Mode::Blend: {  // β [l, u] + (1 − β) A x_ref
          const double b = T.beta;
          const double* ref = afterRefs ? T.refAfter.data() : T.ref.data();
          for (int i = 0; i < m; ++i) {
            double a = 0.0;
            if (b < 1.0)
              for (int c = 0; c < n; ++c) a += src[i + c * ldT] * ref[c];
            lo[i] = std::isinf(tlo[i]) ? tlo[i] : b * tlo[i] + (1.0 - b) * a;
            up[i] = std::isinf(tup[i]) ? tup[i] : b * tup[i] + (1.0 - b) * a;
          }
          break;
        }
      }
    }
  if (bottom.rows() > 0) {
    Level& L = s.h.levels.back();
    L.A = bottom.A;
    L.lower = bottom.lower;
    L.upper = bottom.upper;
  }
}

void TransitionStack::Impl::swapProblem(View& a, View& b) {
  std::swap(a.structure, b.structure);
  std::swap(a.h, b.h);
  std::swap(a.levelOf, b.levelOf);
  std::swap(a.offsetOf, b.offsetOf);
  std::swap(a.solver, b.solver);
  std::swap(a.sol, b.sol);
}

}  // namespace hqp
