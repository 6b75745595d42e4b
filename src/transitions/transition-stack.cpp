#include "hqp/transitions/transition-stack.hpp"

#include "hqp/solvers/orthogonal-basis.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <set>
#include <stdexcept>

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

namespace {

using Structure = std::vector<std::vector<int>>;

// A valid request that cannot start in the current state (a reorder
// running, a task it names in a transition): it is queued, not refused.
struct NotNow : std::logic_error {
  using std::logic_error::logic_error;
};

enum class Mode { Plain, Free, Blend, Scaled };

// A task on its way out of the stack (absent at its transition's end).
bool leaving(TaskPhase p) { return p == TaskPhase::Removing || p == TaskPhase::ReplacedOut; }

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
  int member = -1;   // pool index of the transition that drives it (-1: none)
  Mode before = Mode::Plain;  // how it looked before its transition started
  bool afterPlain = true;     // how it will look after its end (fixed when a rebase starts)
};

// What an auxiliary problem is for.
enum class Role { Main, Without, ReplaceRef, ReorderOld, ReorderNew, Twin, Spare };

struct Slot {
  std::string name;
  Role role = Role::Main;
  Structure structure;
  Hierarchy h;
  std::vector<int> levelOf, offsetOf;  // per task id, -1 if not in this problem
  std::unique_ptr<HierarchicalSolver> solver;
  HierarchySolution sol;
  int member = -1;               // pool index of its transition; -1 for main
  int excluded = -1;             // left free
  std::vector<int> forcedPlain;  // treated as plain (or scaled by scaledBy's β)
  int scaledBy = -1;
  std::vector<int> writes;  // tasks whose reference this problem gives
  int twinOf = -1;   // a reorder's twin: the aux slot it mirrors (in the new order)
  int afterOf = -1;  // a twin or spare sees this member's tasks as after its end
  std::unique_ptr<Slot> spare;  // the same problem for a rebase of a later transition
};

struct Member {
  enum Kind { Insert, Remove, Replace, Reorder, State } kind = Insert;
  std::vector<int> tasks;
  Structure after;         // reorder: the structure at its end
  // A reorder by ReorderRule::RiseFromOld: the main problem takes `after`
  // at once, `before` is the old order (its auxiliary problem's, and that of
  // the transitions before it in the chain, until it leaves or rebases).
  bool newRule = false;
  Structure before;
  std::vector<int> slots;  // indices into aux
  bool inChain = false;
  bool retired = false;
  int pos = -1;  // position in the chain this tick
  // A reorder's twins of every other transition's slots, in the new order
  // and seeing it as after its end: for its rebase, and they become those
  // slots at its end. (Other transitions rebase on the slots' spares.)
  std::vector<int> twins;
  // A reorder by ReorderRule::Paper: the main problem in the new order,
  // seeing it as after its end (the main problem from its end on).
  std::unique_ptr<Slot> mainTwin;
  TimedActivation rebase;  // γ while its rebase runs (0 -> 1, or back to 0)
  double joinGamma = 0.0;  // γ of the rebase running when it joined the chain behind it (0: none)
};

}  // namespace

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
  std::deque<Request> queue;             // requests waiting to start, in order
  std::vector<std::string> dropped;      // queued requests that could no longer start, and why
  bool queueTaken = false;               // the last solve() took up the queue (started, dropped, re-checked)
  long version = 0;                      // counts changes of the chain and the structure
  long checkedAt = -1;                   // the version at which the queue's head last had to wait
  int n;
  SolverFactory factory;
  TransitionSettings settings;
  std::vector<TaskState> tasks;
  Level hard;
  int hardRowCount = 0;
  Level top;  // the level right below the hard rows, above every task
  int topRowCount = 0;
  Structure structure;  // of the main problem, dormant tasks included
  Slot main;
  // The main problem seeing the rebasing transition as after its end (its
  // tasks that end at β = 0 then blend toward its answer): see solve().
  Slot mainSpare;
  Slot* pendingMain = nullptr;  // its problem becomes main at the next solve() (a paper reorder's end)
  std::vector<std::unique_ptr<Slot>> aux;
  std::vector<Member> pool;
  std::vector<int> chain;  // pool indices in the order they started
  std::vector<const Slot*> solved;  // problems solved so far in this tick
  int rebasing = -1;   // the member whose rebase runs (-1: none)
  double gamma = 0.0;  // its γ this tick
  // The rebasing transition has tasks that end at β = 0 (pinned to their
  // reference): the transitions after it and the main problem move too.
  bool laterViews = false;

  // Number of leading levels with identical rows and bounds.
  static int sharedPrefix(const Hierarchy& a, const Hierarchy& b) {
    const std::size_t L = std::min(a.levels.size(), b.levels.size());
    std::size_t k = 0;
    for (; k < L; ++k) {
      const Level &x = a.levels[k], &y = b.levels[k];
      if (x.rows() != y.rows() || x.hard != y.hard || !(x.A == y.A) || !(x.lower == y.lower) || !(x.upper == y.upper))
        break;
    }
    return static_cast<int>(k);
  }

  Impl(int n_, SolverFactory f, TransitionSettings s)
      : n(n_), factory(std::move(f)), settings(s), hard("hard", 0, n_, true), top("top", 0, n_) {
    main.name = "main";
    fixBasis.setup(n_);
  }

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
  void setupFixed(const Slot& s) {   // at build(main): allocates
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
  void fixProfile() {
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

  bool fixedAbove(int level) {
    if (level <= 0) return false;
    if (!fixKnown) fixProfile();
    return fixRank[level - 1] == n;
  }

  // Aux slot si's references move nothing this tick: each task it writes is,
  // in the main problem, below levels that fix x (or at β = 1, where its
  // reference is not read), and no other auxiliary problem reads it.
  bool referencesIdle(int si) {
    const Slot& s = *aux[si];
    for (int id : s.writes) {
      const TaskState& T = tasks[id];
      if (T.beta >= 1.0) continue;
      const auto levelIn = [id](const Slot& p) {
        return id < static_cast<int>(p.levelOf.size()) ? p.levelOf[id] : -1;
      };
      for (std::size_t o = 0; o < aux.size(); ++o) {
        const Slot& other = *aux[o];
        if (static_cast<int>(o) == si || levelIn(other) < 0 || !slotNeeded(other)) continue;
        if (modeOf(other, id) == Mode::Blend) return false;
      }
      if (levelIn(main) >= 0 && !fixedAbove(levelIn(main))) return false;
    }
    return true;
  }

  TaskState& task(int id) {
    if (id < 0 || id >= static_cast<int>(tasks.size()))
      throw std::invalid_argument("unknown task id " + std::to_string(id));
    return tasks[id];
  }

  // ---------------------------------------------------------------- shapes (allocate)
  void build(Slot& s, const Structure& st) {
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
    s.solver = factory();
    s.solver->setup(s.h);
    s.sol.resize(n, static_cast<int>(s.h.levels.size()));
  }

  int newMember(Member::Kind kind, std::vector<int> ids) {
    Member m;
    m.kind = kind;
    m.tasks = std::move(ids);
    pool.push_back(std::move(m));
    const int mi = static_cast<int>(pool.size()) - 1;
    for (int id : pool[mi].tasks) tasks[id].member = mi;
    return mi;
  }

  void joinChain(int mi) {
    ++version;
    pool[mi].inChain = true;
    pool[mi].joinGamma = rebasing >= 0 && laterViews ? -1.0 : 0.0;  // -1: set to this tick's γ in solve()
    chain.push_back(mi);  // capacity reserved in rebuildAll(): no allocation in a tick
  }

  Slot& addAux(const std::string& name, Role role, const Structure& st, int member, int excluded,
               std::vector<int> forcedPlain, std::vector<int> writes) {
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

  // A copy of slot o's problem (same rows, modes, writes), unsolved.
  std::unique_ptr<Slot> spareOf(const Slot& o, const Structure* st = nullptr) {
    auto w = std::make_unique<Slot>();
    w->name = "rebase:" + o.name;
    w->role = Role::Spare;
    w->member = o.member;
    w->excluded = o.excluded;
    w->forcedPlain = o.forcedPlain;
    w->scaledBy = o.scaledBy;
    w->writes = o.writes;
    build(*w, st ? *st : o.structure);
    return w;
  }

  // A reorder's twins: of every slot of every live transition, in the new order.
  void addTwins(int b) {
    const int members = static_cast<int>(pool.size());
    for (int mi = 0; mi < members; ++mi) {
      if (mi == b || pool[mi].retired) continue;
      const std::vector<int> slots = pool[mi].slots;
      for (int si : slots) {
        auto w = spareOf(*aux[si], &pool[b].after);
        w->name = "new-order:" + aux[si]->name;
        w->role = Role::Twin;
        w->twinOf = si;
        w->afterOf = b;
        w->spare = spareOf(*w);
        aux.push_back(std::move(w));
        pool[b].twins.push_back(static_cast<int>(aux.size()) - 1);
      }
    }
  }

  // Slot si's twin for reorder r (its problem in r's new order), or nullptr.
  Slot* twinOf(int si, int r) const {
    for (int tw : pool[r].twins)
      if (aux[tw]->twinOf == si) return aux[tw].get();
    return nullptr;
  }

  // The live reorder by ReorderRule::RiseFromOld (-1: none; one at a time).
  int liveNewRuleReorder() const {
    for (std::size_t mi = 0; mi < pool.size(); ++mi)
      if (!pool[mi].retired && pool[mi].kind == Member::Reorder && pool[mi].newRule) return static_cast<int>(mi);
    return -1;
  }

  int chainIndex(int mi) const {
    const auto it = std::find(chain.begin(), chain.end(), mi);
    return it == chain.end() ? -1 : static_cast<int>(it - chain.begin());
  }

  // The problem slot si solves this tick: a transition after a live
  // RiseFromOld reorder in the chain sees it blended, so in the new order
  // (the slot's twin); the others see it as before it started.
  Slot& primary(int si, int reorder) {
    Slot& s = *aux[si];
    if (reorder < 0 || s.member == reorder || pool[s.member].pos < pool[reorder].pos) return s;
    Slot* tw = twinOf(si, reorder);
    return tw ? *tw : s;
  }

  // Slot si's problem as the rebasing transition will leave it, or nullptr:
  // for the transitions before it in the chain (they see it in its
  // before-mode), and with laterViews for those after it (they see its tasks
  // that end at β = 0 pinned to their references).
  Slot* rebaseView(int si, Slot& primary) const {
    if (rebasing < 0) return nullptr;
    const int pos = pool[aux[si]->member].pos, rb = pool[rebasing].pos;
    if (pos == rb || (pos > rb && !laterViews)) return nullptr;
    if (pool[rebasing].kind != Member::Reorder) return primary.spare.get();
    return twinOf(si, rebasing);
  }

  // How far member mi's references have moved to its rebase view: γ for
  // those that were in the chain when the rebase started; for one that joined
  // behind it since, from 0 at its join to 1 with γ (its join stays exact).
  double viewWeight(int mi) const {
    const double g0 = pool[mi].joinGamma;
    if (g0 == 0.0) return gamma;
    if (g0 < 0.0) return 0.0;
    return g0 >= 1.0 ? 1.0 : std::clamp((gamma - g0) / (1.0 - g0), 0.0, 1.0);
  }

  // The main problem seeing the rebasing transition as after its end.
  Slot& mainView() {
    Member& B = pool[rebasing];
    return B.mainTwin ? *B.mainTwin : mainSpare;
  }

  // The structure slot s is built in: the structure of the problems at its
  // place in the chain (see primary()).
  const Structure& structureFor(const Slot& s) const {
    const Member& m = pool[s.member];
    if (m.kind == Member::Reorder && s.role == Role::ReorderNew) return m.after;
    const int r = liveNewRuleReorder();
    if (r >= 0) {
      if (s.member == r) return pool[r].before;
      const int ci = chainIndex(s.member), cr = chainIndex(r);
      if (ci >= 0 && (cr < 0 || ci < cr)) return pool[r].before;
    }
    return structure;
  }

  // Starts member b's rebase at t: its γ rises over its own duration (a
  // state-driven one: settings.rebaseDuration).
  void startRebase(int b, double t) {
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

  // The transition to rebase next, among those at their end: a timed one
  // first, the one that reached its end first; else the first state-driven
  // one in the chain. -1: none at its end.
  int nextRebase(double t) const {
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

  void rebuildAll() {
    pendingMain = nullptr;  // main is built from the structure (the new order) here
    build(main, structure);
    setupFixed(main);
    buildMainView(mainSpare, structure);
    for (auto& m : pool) {
      if (m.retired) continue;
      for (int si : m.slots) {
        const Structure st = structureFor(*aux[si]);
        build(*aux[si], st);
        build(*aux[si]->spare, st);
      }
      for (int tw : m.twins) {
        build(*aux[tw], m.after);
        build(*aux[tw]->spare, m.after);
      }
      if (m.mainTwin) buildMainView(*m.mainTwin, m.after);
    }
    chain.reserve(pool.size() + tasks.size());
    solved.reserve(aux.size() + 2 * pool.size() + 4);
  }

  // A copy of the main problem (in `st`) that sees the rebasing transition,
  // or the reorder it belongs to, as after its end.
  void buildMainView(Slot& s, const Structure& st) {
    s.role = &s == &mainSpare ? Role::Spare : Role::Twin;
    s.name = &s == &mainSpare ? "rebase:main" : "new-order:main";
    s.member = -1;
    build(s, st);
  }

  // The structure without the tasks no longer in the stack and empty levels.
  Structure present(const Structure& st) const {
    Structure out;
    for (const auto& lv : st) {
      std::vector<int> keep;
      for (int id : lv)
        if (tasks[id].inStructure) keep.push_back(id);
      if (!keep.empty()) out.push_back(keep);
    }
    return out;
  }

  // Drops dormant tasks, empty levels and retired transitions (at a request).
  void purge() {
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

  Structure visibleOrder() const {
    Structure st;
    for (const auto& lv : structure) {
      std::vector<int> keep;
      for (int id : lv)
        if (!tasks[id].dormant) keep.push_back(id);
      if (!keep.empty()) st.push_back(keep);
    }
    return st;
  }

  static int levelIndex(const Structure& st, int id) {
    for (std::size_t k = 0; k < st.size(); ++k)
      if (std::find(st[k].begin(), st[k].end(), id) != st[k].end()) return static_cast<int>(k);
    return -1;
  }

  // Starts a timed transition of one task whose reference is the stack
  // without it (insert, remove): its member, auxiliary problem, chain place.
  void startAlone(int id, Member::Kind kind, TaskPhase phase, double from, double to, Mode before, double t,
                  double duration, Profile p) {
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

  // Puts a task into the structure at `level` of order() (a request: allocates).
  // A refused request changes nothing: every check comes before purge().
  // Levels are counted as the stack will be once the tasks leaving it are
  // gone: only levels that hold a task that stays.
  std::vector<int> stayingLevels(const Structure& st) const {
    std::vector<int> out;
    for (std::size_t k = 0; k < st.size(); ++k)
      if (std::any_of(st[k].begin(), st[k].end(), [&](int x) { return !leaving(tasks[x].phase); }))
        out.push_back(static_cast<int>(k));
    return out;
  }

  // Whether inserting `id` (being removed) at (level, newLevel) puts it back
  // where it is: then the insert reverses the removal.
  bool samePlace(int id, int level, bool newLevel) const {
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

  void place(int id, int level, bool newLevel, const char* what) {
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

  void noReorderRunning(const char* what) const {
    for (const auto& m : pool)
      if (!m.retired && m.kind == Member::Reorder)
        throw NotNow(std::string(what) + ": a reorder is running; structural requests wait for its end");
  }

  // ---------------------------------------------------------------- rows (allocation-free)
  // The rows of this tick: the hard rows and every task in the stack (a
  // removed one is left out of every problem). Throws std::invalid_argument
  // naming the task and the field; allocates only then.
  void checkInputs(double t) const {
    if (!std::isfinite(t)) throw std::invalid_argument("TransitionStack::solve: t is not finite");
    if (hard.rows() > 0 || hardRowCount > 0)
      if (std::string d = rowsDefect(hard, n, hardRowCount); !d.empty())
        throw std::invalid_argument("hard rows '" + hard.name + "': " + d);
    if (top.rows() > 0 || topRowCount > 0)
      if (std::string d = rowsDefect(top, n, topRowCount); !d.empty())
        throw std::invalid_argument("top rows '" + top.name + "': " + d);
    for (const TaskState& T : tasks)
      if (T.inStructure && !T.dormant)
        if (std::string d = rowsDefect(T.rows, n, T.rowCount); !d.empty())
          throw std::invalid_argument("task '" + T.name + "': " + d);
  }

  Mode modeOf(const Slot& s, int id) const {
    const TaskState& T = tasks[id];
    if (T.dormant) return Mode::Free;
    const int mi = T.member;
    // A spare, or a view of the main problem: as after that transition's
    // end. A twin: the same for a transition before the reorder in the chain
    // and after a paper reorder (a twin of a transition after a RiseFromOld
    // reorder is its problem, seeing the reorder blended).
    if (s.afterOf >= 0 && mi == s.afterOf &&
        (s.role == Role::Spare || s.member < 0 || pool[s.member].pos < pool[mi].pos || !pool[mi].newRule))
      return T.afterPlain ? Mode::Plain : Mode::Free;
    if (mi < 0 || !pool[mi].inChain) {  // not in transition
      if (T.phase == TaskPhase::Settled) return Mode::Plain;
      if (T.stateDriven) return T.beta >= 1.0 ? Mode::Plain : Mode::Free;
      return Mode::Free;
    }
    if (s.member < 0) return Mode::Blend;  // main
    const int pi = pool[mi].pos, pj = pool[s.member].pos;
    if (pi < pj) return Mode::Blend;
    if (pi > pj) return T.before;
    if (id == s.excluded) return Mode::Free;
    if (std::find(s.forcedPlain.begin(), s.forcedPlain.end(), id) != s.forcedPlain.end())
      return s.scaledBy >= 0 ? Mode::Scaled : Mode::Plain;
    return Mode::Blend;
  }

  // The slot's problem from the tasks' rows this tick. Raw loops: ten tasks
  // of a row or a few cost more in Eigen's block dispatch than in copying.
  void fill(Slot& s, bool afterRefs = false) {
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
  }

  bool slotNeeded(const Slot& s) const {
    if (s.member < 0 || !pool[s.member].inChain) return false;
    for (int id : s.writes)
      if (tasks[id].beta < 1.0) return true;
    return false;
  }

  bool atEnd(const Member& m, double t) const {
    for (int id : m.tasks) {
      const TaskState& T = tasks[id];
      if (T.timed ? !T.act.finished(t) : (T.beta > 0.0 && T.beta < 1.0)) return false;
    }
    return true;
  }

  // Whether a transition at its end may leave the chain exactly: from the
  // front, if later ones see it at β = 1 (plain, as after); from the back, if
  // earlier ones already see it as it will be after (its before-mode).
  bool canLeave(const Member& m, bool front, bool alone) const {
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

  // Exchanges two slots' problems (shape, solver and solution): no allocation.
  static void swapProblem(Slot& a, Slot& b) {
    std::swap(a.structure, b.structure);
    std::swap(a.h, b.h);
    std::swap(a.levelOf, b.levelOf);
    std::swap(a.offsetOf, b.offsetOf);
    std::swap(a.solver, b.solver);
    std::swap(a.sol, b.sol);
  }

  // A transition leaves the chain: its tasks settle, leave or go idle.
  void leave(int mi) {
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
};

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
  if (T.inStructure || T.member >= 0 || T.phase != TaskPhase::Absent) return false;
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

void TransitionStack::setHardRows(int rows, const std::string& name) {
  if (rows < 0) throw std::invalid_argument("setHardRows '" + name + "': rows must be >= 0, got " + std::to_string(rows));
  impl_->hard = Level(name, rows, impl_->n, true);
  impl_->hardRowCount = rows;
  impl_->rebuildAll();
}

Level& TransitionStack::hardRows() { return impl_->hard; }

void TransitionStack::setTopRows(int rows, const std::string& name) {
  if (rows < 0) throw std::invalid_argument("setTopRows '" + name + "': rows must be >= 0, got " + std::to_string(rows));
  impl_->top = Level(name, rows, impl_->n);
  impl_->topRowCount = rows;
  impl_->rebuildAll();
}

Level& TransitionStack::topRows() { return impl_->top; }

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
    T.member = -1;
  }
  for (int id : seen) {
    I.tasks[id].inStructure = true;
    I.tasks[id].phase = TaskPhase::Settled;
    I.tasks[id].beta = 1.0;
  }
  I.structure = levels;
  I.queue.clear();
  ++I.version;
  I.aux.clear();
  I.pool.clear();
  I.chain.clear();
  I.rebasing = -1;
  I.rebuildAll();
}

std::vector<std::vector<int>> TransitionStack::order() const { return impl_->visibleOrder(); }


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
  if (T.phase == TaskPhase::Removing && T.member >= 0) {
    if (!I.samePlace(id, level, newLevel))  // elsewhere: once the removal ends
      throw NotNow("insert: task '" + T.name + "' is being removed from another place");
    T.phase = TaskPhase::Inserting;  // back where it is: reverse from the current β
    T.act = {t, duration, T.beta, 1.0, p};
    I.pool[T.member].kind = Member::Insert;
    return;
  }
  if (T.phase == TaskPhase::ReplacedOut)  // out of the stack at the replace's end: then it can come in
    throw NotNow("insert: task '" + T.name + "' is being replaced");
  if (T.inStructure && !T.dormant) throw std::logic_error("insert: task '" + T.name + "' is already in the stack");
  I.place(id, level, newLevel, "insert");
  I.startAlone(id, Member::Insert, TaskPhase::Inserting, 0.0, 1.0, Mode::Free, t, duration, p);
}

void TransitionStack::startRemove(int id, double t, double duration, Profile p) {
  Impl& I = *impl_;
  TaskState& T = I.task(id);
  if (!T.inStructure || T.dormant) throw std::logic_error("remove: task '" + T.name + "' is not in the stack");
  if (T.phase == TaskPhase::Inserting || (T.stateDriven && T.member >= 0 && I.pool[T.member].inChain)) {
    T.phase = TaskPhase::Removing;  // reverse (or end a state-driven task) from the current β
    T.timed = true;
    T.stateDriven = false;
    T.act = {t, duration, T.beta, 0.0, p};
    I.pool[T.member].kind = Member::Remove;
    return;
  }
  if (T.stateDriven && T.beta <= 0.0) {  // idle at 0: nothing to fade
    T.stateDriven = false;
    T.phase = TaskPhase::Absent;
    T.dormant = true;
    I.pool[T.member].retired = true;
    T.member = -1;
    return;
  }
  if (T.phase != TaskPhase::Settled && !T.stateDriven)
    throw NotNow("remove: task '" + T.name + "' is in a transition (" + toString(T.phase) + ")");
  for (const auto& m : I.pool)  // its problems would stay in the old order (they have no twins)
    if (!m.retired && m.kind == Member::Reorder && !m.newRule)
      throw NotNow("remove: a reorder by the paper's rule is running; a removal waits for its end");
  if (T.stateDriven) {  // idle at 1: fade out like a settled task
    I.pool[T.member].retired = true;
    T.stateDriven = false;
  }
  I.purge();
  I.startAlone(id, Member::Remove, TaskPhase::Removing, 1.0, 0.0, Mode::Plain, t, duration, p);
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
  if (I.structure[k].size() > 1) I.structure[k].push_back(newId);  // ends sharing the level-mates' level
  else I.structure.insert(I.structure.begin() + k + 1, std::vector<int>{newId});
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
  const int mi = I.newMember(Member::Replace, {oldId, newId});
  I.rebuildAll();
  Slot& a = I.addAux("replace-ref:" + O.name, Role::ReplaceRef, I.structure, mi, oldId, {newId}, {oldId});
  Slot& b = I.addAux("replace-ref:" + N.name, Role::ReplaceRef, I.structure, mi, newId, {oldId}, {newId});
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
      throw NotNow("reorder: task '" + T.name + "' changes rank but is in a transition (" +
                             toString(T.phase) + ")");
    if (paper) (loses ? fallers : risers).push_back(x);
    else if (gains) risers.push_back(x);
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
  const int mi = I.newMember(Member::Reorder, group);
  Member& R = I.pool[mi];
  R.after = newOrder;
  if (paper) {
    I.rebuildAll();
    I.addAux("reorder:old", Role::ReorderOld, I.structure, mi, -1, group, risers);
    I.addAux("reorder:new", Role::ReorderNew, newOrder, mi, -1, group, fallers);
  } else {  // the new order at once; the risers' references: the old order
    R.newRule = true;
    R.before = I.structure;
    I.structure = newOrder;
    I.rebuildAll();
    I.addAux("reorder:old", Role::ReorderOld, R.before, mi, -1, risers, risers);
  }
  I.addTwins(mi);  // every other slot: they take the new order at its end
  if (paper) {
    I.pool[mi].mainTwin = std::make_unique<Slot>();
    I.pool[mi].mainTwin->afterOf = mi;
    I.buildMainView(*I.pool[mi].mainTwin, I.pool[mi].after);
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
  const int mi = I.newMember(Member::State, {id});
  I.rebuildAll();
  I.addAux("without:" + T.name, Role::Without, I.structure, mi, id, {}, {id});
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
  Member& m = I.pool[T.member];
  if (!m.inChain && b > 0.0 && b < 1.0) {  // leaves an end value: joins the chain
    T.before = T.beta >= 1.0 ? Mode::Plain : Mode::Free;
    I.joinChain(T.member);
  }
  T.beta = b;
}

SolveStatus TransitionStack::solve(double t) {
  Impl& I = *impl_;
  I.checkInputs(t);  // before anything changes
  if (I.pendingMain) {  // a reorder ended in the last tick: main takes the new order now
    Impl::swapProblem(I.main, *I.pendingMain);
    I.pendingMain = nullptr;
  }
  I.queueTaken = false;
  if (!I.queue.empty()) startQueued(t);  // allocates only when it takes the queue up
  hqpSolves_ = qpSolves_ = 0;
  for (auto& T : I.tasks)
    if (T.timed) T.beta = T.act.at(t);
  for (std::size_t c = 0; c < I.chain.size(); ++c) I.pool[I.chain[c]].pos = static_cast<int>(c);
  // Auxiliary problems in chain order: each sees only references made before
  // it. Levels identical to those of a problem solved earlier in the tick
  // (the shared prefix above the first level that differs) are not solved again.
  I.solved.clear();
  auto solveSlot = [&](Slot& s, bool afterRefs = false) {
    I.fill(s, afterRefs);
    const Slot* donor = nullptr;
    int shared = 0;
    for (const Slot* d : I.solved) {
      if (!I.settings.shareLevels || !s.solver->reusesLevels()) break;
      const int k = Impl::sharedPrefix(d->h, s.h);
      if (k > shared) {
        shared = k;
        donor = d;
      }
    }
    // Else a problem with the same rows (the same structure: only bounds
    // differ, as between the main problem and a reorder's old order).
    const Slot* same = nullptr;
    if (!donor && s.solver->reusesRows())
      for (const Slot* d : I.solved)
        if (d->structure == s.structure) same = d;
    const SolveStatus st = donor  ? s.solver->solveReusing(s.h, *donor->solver, shared, s.sol)
                           : same ? s.solver->solveSameRows(s.h, *same->solver, s.sol)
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
  I.gamma = I.rebasing >= 0 ? I.pool[I.rebasing].rebase.at(t) : 0.0;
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
  const int rebasePos = I.rebasing >= 0 ? I.pool[I.rebasing].pos : -1;
  if (laterViews)  // transitions that joined since the last tick: their views start from 0 now
    for (int mi : I.chain)
      if (I.pool[mi].joinGamma < 0.0) I.pool[mi].joinGamma = std::max(I.gamma, 1e-12);
  const int newRuleReorder = I.liveNewRuleReorder();
  for (int mi : I.chain) {
    const bool later = laterViews && I.pool[mi].pos > rebasePos;
    for (int si : I.pool[mi].slots) {
      if (!I.slotNeeded(*I.aux[si])) continue;
      if (skipIdle && I.referencesIdle(si)) continue;
      Slot& s = I.primary(si, newRuleReorder);
      Slot* w = I.rebaseView(si, s);
      if (later) {  // its after view now, its before view in the second pass
        noteAux(solveSlot(*w, true));
        for (int id : s.writes) I.tasks[id].refAfter = w->sol.x;
        continue;
      }
      noteAux(solveSlot(s));
      if (w) {  // a rebase: the reference moves to the view after it
        noteAux(solveSlot(*w, true));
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
    Slot& v = I.mainView();
    noteAux(solveSlot(v, true));
    for (int id : I.pool[I.rebasing].tasks)
      if (I.tasks[id].beta < 1.0) I.tasks[id].ref = (1.0 - I.gamma) * I.tasks[id].ref + I.gamma * v.sol.x;
    for (int mi : I.chain) {
      if (I.pool[mi].pos <= rebasePos) continue;
      const double g = I.viewWeight(mi);
      for (int si : I.pool[mi].slots) {
        if (!I.slotNeeded(*I.aux[si])) continue;
        Slot& s = I.primary(si, newRuleReorder);
        noteAux(solveSlot(s));
        for (int id : s.writes) I.tasks[id].ref = (1.0 - g) * s.sol.x + g * I.tasks[id].refAfter;
      }
    }
  }
  SolveStatus status = solveSlot(I.main);
  if (status == SolveStatus::Optimal) status = auxStatus;

  // Transitions that have reached their end leave the chain where that is
  // exact (see the header): from the front when they end at β = 1, from the
  // back when their end equals how the earlier ones see them, or alone.
  bool changed = true;
  while (changed && !I.chain.empty()) {
    changed = false;
    while (!I.chain.empty() && I.atEnd(I.pool[I.chain.front()], t) &&
           I.canLeave(I.pool[I.chain.front()], true, I.chain.size() == 1)) {
      I.leave(I.chain.front());
      I.chain.erase(I.chain.begin());
      changed = true;
    }
    // (Not while a rebase blends the earlier ones' references toward another
    // view of it: it leaves by its rebase, or once γ is back at 0.)
    while (!I.chain.empty() && I.atEnd(I.pool[I.chain.back()], t) &&
           (I.chain.back() != I.rebasing || I.chain.size() == 1) &&
           I.canLeave(I.pool[I.chain.back()], false, I.chain.size() == 1)) {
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
      Member& B = I.pool[b];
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
        if (I.pool[b].rebase.duration <= 0.0) {  // abrupt, as it was asked: leaves on the next pass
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
    if (impl_->pool[mi].kind != Member::State) return true;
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
  for (const Slot* s : impl_->solved)  // in the order solved; main last
    if (s != &impl_->main) out.push_back({s->name, &s->h});
  return out;
}

}  // namespace hqp
