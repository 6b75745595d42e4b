#include "bench-cases.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>
#include <sstream>

#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/formulations/inverse-kinematics.hpp"
#include "hqp/sim/plant.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-limit-task.hpp"
#include "hqp/tasks/joint-task.hpp"

namespace hqp::bench {

bool haveTsid() {
#ifdef HQP_HAVE_TSID
  return true;
#else
  return false;
#endif
}

bool haveDaqp() {
#ifdef HQP_HAVE_DAQP
  return true;
#else
  return false;
#endif
}

std::vector<std::string> benchSolvers() {
  std::vector<std::string> s = {"native", "native-damped", "eiquadprog", "proxqp", "qpoases", "qpoases-cold"};
  if (haveTsid()) s.push_back("tsid");
  if (haveDaqp()) {
    s.push_back("daqp");
    s.push_back("native-unit");  // native on DAQP's (row-normalised) version of the random cases
  }
  return s;
}

TransitionStack::SolverFactory factoryFor(const std::string& solver) {
  if (solver == "qpoases-cold") {
    CascadeSettings cold;
    cold.qp.warmStart = false;  // the paper's use: init() for every level of every tick
    return solverFactory("qpoases", cold);
  }
#ifdef HQP_HAVE_DAQP
  if (solver == "daqp") return [] { return makeDaqpHierarchy(); };
#endif
  if (solver == "native-unit") return solverFactory("native");
  if (solver == "native-damped") {
    SolverSettings damped;
    damped.native.damping = 0.01;
    return solverFactory("native", damped);
  }
  return solverFactory(solver);
}

namespace {

// ---------------------------------------------------------------- random drifting hierarchies
struct Drift {
  Hierarchy h;
  std::vector<Eigen::MatrixXd> A0;
  std::vector<Eigen::VectorXd> c0, phase;
};

Drift makeDrift(int n, int levels, unsigned seed, double halfWidth) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Drift d;
  d.h = Hierarchy(n);
  Level& box = d.h.addLevel("box", n, true);
  box.A.setIdentity();
  box.lower.setConstant(-halfWidth);
  box.upper.setConstant(halfWidth);
  for (int k = 0; k < levels; ++k) {
    const bool last = k == levels - 1;
    const int m = last ? n : k == 0 ? std::min(n, 4) : k == 1 ? 6 : 3;
    Level& l = d.h.addLevel(last ? "posture" : k == 0 ? "inequalities" : "task" + std::to_string(k), m);
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < n; ++j) l.A(i, j) = last ? (i == j ? 1.0 : 0.0) : U(rng);
  }
  for (const auto& l : d.h.levels) {
    d.A0.push_back(l.A);
    Eigen::VectorXd c(l.rows()), ph(l.rows());
    for (int i = 0; i < l.rows(); ++i) {
      c[i] = 0.5 * U(rng);
      ph[i] = 3.0 * U(rng);
    }
    d.c0.push_back(c);
    d.phase.push_back(ph);
  }
  return d;
}

// Tick k of the drift: slowly rotating targets and rows (a 2 kHz control loop's pace).
void driftTo(Drift& d, int k) {
  const double t = k * 5e-4;
  for (std::size_t lv = 1; lv < d.h.levels.size(); ++lv) {
    Level& l = d.h.levels[lv];
    const bool ineq = lv == 1, posture = lv + 1 == d.h.levels.size();
    for (int i = 0; i < l.rows(); ++i) {
      const double s = std::sin(2.0 * t + d.phase[lv][i]), c = std::cos(1.3 * t + d.phase[lv][i]);
      if (!posture) l.A.row(i) = d.A0[lv].row(i) * (1.0 + 0.05 * s) + 0.05 * c * d.A0[lv].row((i + 1) % l.rows());
      const double target = d.c0[lv][i] + 0.3 * s;
      if (ineq) {
        l.lower[i] = target;  // one-sided: A x >= target
      } else {
        l.lower[i] = l.upper[i] = target;
      }
    }
  }
}

Runner randomRunner(int n, int levels, const std::string& solver, int ticks, double halfWidth = 1.0) {
  auto d = std::make_shared<Drift>(makeDrift(n, levels, 1000u + 37u * n + levels, halfWidth));
  std::shared_ptr<HierarchicalSolver> s = factoryFor(solver)();
  auto sol = std::make_shared<HierarchySolution>();
  auto k = std::make_shared<int>(0);
  s->setup(d->h);
  Runner r;
  r.ticks = ticks;
  r.prepare = [d, k, ticks] { driftTo(*d, *k % ticks); };
  r.tick = [d, s, sol, k] {
    const bool ok = s->solve(d->h, *sol) == SolveStatus::Optimal;
    ++*k;
    return ok;
  };
  if (solver == "daqp" || solver == "native-unit") {
    // DAQP normalises every row, so where a level conflicts with those above
    // it minimises the normalised violations: it gets the drift with every
    // row normalised (untimed), and so does native-unit, native timed on
    // that same problem; for DAQP native also solves it untimed, to say how
    // often the two answers agree.
    auto unit = std::make_shared<Hierarchy>(d->h);
    auto normalise = [d, unit] {
      for (std::size_t l = 0; l < d->h.levels.size(); ++l) {
        const Level& from = d->h.levels[l];
        Level& to = unit->levels[l];
        for (int i = 0; i < from.A.rows(); ++i) {
          const double norm = from.A.row(i).norm(), scale = norm > 0.0 ? 1.0 / norm : 1.0;
          to.A.row(i) = scale * from.A.row(i);
          to.lower[i] = scale * from.lower[i];
          to.upper[i] = scale * from.upper[i];
        }
      }
    };
    r.tick = [unit, s, sol, k] {
      const bool ok = s->solve(*unit, *sol) == SolveStatus::Optimal;
      ++*k;
      return ok;
    };
    if (solver == "native-unit") {
      r.prepare = [d, k, ticks, normalise] {
        driftTo(*d, *k % ticks);
        normalise();
      };
      return r;
    }
    auto native = std::shared_ptr<HierarchicalSolver>(factoryFor("native")());
    auto ref = std::make_shared<HierarchySolution>();
    auto counts = std::make_shared<std::array<int, 2>>(std::array<int, 2>{0, 0});  // compared, agreed
    auto compare = [sol, ref, counts] {
      bool same = (sol->x - ref->x).norm() <= 1e-5 * (1.0 + ref->x.norm());
      for (std::size_t l = 0; l < ref->levels.size(); ++l)
        same = same &&
               std::abs(sol->levels[l].residual - ref->levels[l].residual) <= 1e-5 * (1.0 + ref->levels[l].residual);
      (*counts)[0] += 1;
      (*counts)[1] += same;
    };
    r.prepare = [d, k, ticks, normalise, unit, native, ref, compare] {
      if (*k > 0) compare();  // the last tick's answer, before the drift moves on
      driftTo(*d, *k % ticks);
      normalise();
      native->solve(*unit, *ref);
    };
    r.agreement = [compare, counts] {
      compare();
      return (*counts)[0] ? static_cast<double>((*counts)[1]) / (*counts)[0] : 0.0;
    };
  }
  return r;
}

// ---------------------------------------------------------------- the Panda ID tick
struct PandaRig {
  RobotModel robot = RobotModel::load("panda");
  std::shared_ptr<JointTask> posture, joints;
  std::shared_ptr<FrameTask> ee;
  std::vector<std::shared_ptr<Task>> limits;
  std::unique_ptr<InverseDynamics> id;
  std::unique_ptr<Plant> plant;
  FrameReference start;
  int k = 0;
  bool swapped = false;
};

Runner pandaRunner(const std::string& solver, bool swap, int ticks) {
  auto rig = std::make_shared<PandaRig>();
  const RobotModel& robot = rig->robot;
  Eigen::VectorXd q0(7);
  q0 << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  rig->posture = std::make_shared<JointTask>("T1_posture", robot);
  rig->posture->setGains(25.0, 10.0);
  rig->posture->setReference(q0);
  rig->joints =
      std::make_shared<JointTask>("T3_joints", robot, std::vector<std::string>{"panda_joint1", "panda_joint4"});
  rig->joints->setGains(100.0, 20.0);
  Eigen::VectorXd j0(2);
  j0 << q0[0], q0[3];
  rig->joints->setReference(j0);
  rig->ee = std::make_shared<FrameTask>("T2_ee", robot, "panda_hand_tcp");
  rig->ee->setGains(400.0, 40.0);
  RobotData d = robot.createData();
  robot.update(d, q0, Eigen::VectorXd::Zero(7));
  rig->start = rig->ee->currentAsReference(robot, d);
  rig->ee->setReference(rig->start);
  rig->id = std::make_unique<InverseDynamics>(robot, std::vector<StackLevel>{{rig->posture}, {rig->joints}, {rig->ee}},
                                              factoryFor(solver));
  int j = 0;
  for (const auto& name : robot.jointNames()) {
    auto t = std::make_shared<JointLimitTask>("limit_" + name, robot, name);
    rig->id->insertStateDriven(t, 0, j++ == 0);
    rig->limits.push_back(t);
  }
  rig->plant = std::make_unique<AbaPlant>(robot, q0, Eigen::VectorXd::Zero(7));
  Runner r;
  r.ticks = ticks;
  // The simulated robot moves between ticks (untimed): the tick is the controller's.
  r.prepare = [rig] {
    if (rig->k > 0) rig->plant->step(rig->id->torque());
  };
  r.tick = [rig, swap, ticks] {
    PandaRig& g = *rig;
    const double t = g.k * 5e-4;
    // The non-adjacent swap and back, each over half the ticks (ending two
    // ticks before the next starts): both directions cost differently.
    const int half = std::max(4, ticks / 2);
    if (swap && g.k % half == 0) {
      StackLevel top(g.limits.begin(), g.limits.end());
      std::vector<StackLevel> order = g.swapped ? std::vector<StackLevel>{top, {g.posture}, {g.joints}, {g.ee}}
                                                : std::vector<StackLevel>{top, {g.ee}, {g.joints}, {g.posture}};
      g.id->reorder(order, t, (half - 2) * 5e-4);
      g.swapped = !g.swapped;
    }
    FrameReference ref = g.start;
    ref.position.x() += 0.05 * std::sin(0.5 * t);
    g.ee->setReference(ref);
    const bool ok = g.id->step(g.plant->q(), g.plant->v(), t) == SolveStatus::Optimal;
    ++g.k;
    return ok;
  };
  return r;
}

// ---------------------------------------------------------------- Talos IK
struct TalosRig {
  RobotModel robot;
  std::vector<std::shared_ptr<FrameTask>> frames;
  std::shared_ptr<JointTask> posture;
  std::unique_ptr<InverseKinematics> ik;
  Eigen::VectorXd q;
  std::vector<FrameReference> start;
  int k = 0;
};

Runner talosRunner(const std::string& solver, int ticks) {
  auto rig = std::make_shared<TalosRig>(TalosRig{
      RobotModel::fromUrdf(RobotModel::exampleRobotDataDir() + "/talos_data/robots/talos_reduced.urdf", {}, "talos"),
      {},
      nullptr,
      nullptr,
      {},
      {},
      0});
  const RobotModel& robot = rig->robot;
  rig->q = robot.neutral();
  for (const auto& j : {"leg_left_4_joint", "leg_right_4_joint"}) rig->q[robot.jointIndexQ(j)] = 0.6;
  for (const auto& j : {"arm_left_4_joint", "arm_right_4_joint"}) rig->q[robot.jointIndexQ(j)] = -0.8;
  RobotData d = robot.createData();
  robot.update(d, rig->q, Eigen::VectorXd::Zero(robot.nv()));
  const std::vector<std::pair<const char*, FrameTaskMode>> frames = {
      {"left_sole_link", FrameTaskMode::Full},
      {"right_sole_link", FrameTaskMode::Full},
      {"gripper_left_base_link", FrameTaskMode::Full},
      {"gripper_right_base_link", FrameTaskMode::Position},
      {"head_2_link", FrameTaskMode::Orientation}};
  for (const auto& [name, mode] : frames) {
    auto t = std::make_shared<FrameTask>(name, robot, name, mode);
    t->setGains(10.0, 0.0);
    rig->start.push_back(t->currentAsReference(robot, d));
    t->setReference(rig->start.back());
    rig->frames.push_back(t);
  }
  rig->posture = std::make_shared<JointTask>("posture", robot);
  rig->posture->setGains(1.0, 0.0);
  rig->posture->setReference(rig->q);
  const auto& f = rig->frames;
  rig->ik = std::make_unique<InverseKinematics>(
      robot, std::vector<StackLevel>{{f[0], f[1]}, {f[2]}, {f[3]}, {f[4]}, {rig->posture}}, factoryFor(solver));
  Runner r;
  r.ticks = ticks;
  r.tick = [rig] {
    TalosRig& g = *rig;
    const double t = g.k * 5e-4;
    for (std::size_t i = 2; i < 4; ++i) {
      FrameReference ref = g.start[i];
      ref.position.z() += 0.1 * std::sin(t + static_cast<double>(i));
      g.frames[i]->setReference(ref);
    }
    const bool ok = g.ik->step(g.q, Eigen::VectorXd::Zero(g.robot.nv()), t) == SolveStatus::Optimal;
    g.q += 5e-4 * g.ik->velocity();
    ++g.k;
    return ok;
  };
  return r;
}

}  // namespace

std::vector<Case> allCases(bool quick) {
  const int ticks = quick ? 100 : 2000;
  std::vector<Case> cases;
  // ProxQP's cascade and the cold qpOASES take seconds a case at the sizes
  // of legged robots (random n >= 60, the humanoid ticks): left out there.
  const std::vector<std::string> slow = {"proxqp", "qpoases-cold"};
  // Random n >= 60 (60-100 variables, as legged robots with contact forces):
  // 500 ticks, the hot cascades take 5-30 ms a solve there.
  for (int n : {7, 20, 40, 60, 100})
    for (int levels : {3, 5, 8}) {
      const int t = n >= 60 && !quick ? 500 : ticks;
      cases.push_back({"random/n" + std::to_string(n) + "/L" + std::to_string(levels),
                       [n, levels, t](const std::string& s) { return randomRunner(n, levels, s, t); }, t, false,
                       n >= 60 ? slow : std::vector<std::string>{}, true});
    }
  // The same drift with the box at ±0.2: 40-55 % of x at its bounds.
  for (int n : {20, 40, 100}) {
    const int t = n >= 60 && !quick ? 500 : ticks;
    cases.push_back({"saturated/n" + std::to_string(n) + "/L5",
                     [n, t](const std::string& s) { return randomRunner(n, 5, s, t, 0.2); }, t, false,
                     n >= 60 ? slow : std::vector<std::string>{}, true});
  }
  cases.push_back({"panda-id/steady",
                   [ticks](const std::string& s) {
#ifdef HQP_HAVE_TSID
                     if (s == "tsid") return tsidPandaRunner(ticks);
#endif
                     return pandaRunner(s, false, ticks);
                   },
                   ticks,
                   haveTsid(),
                   {}});
  cases.push_back(
      {"panda-id/swap", [ticks](const std::string& s) { return pandaRunner(s, true, ticks); }, ticks, false, {}});
  cases.push_back(
      {"talos-ik/6-levels", [ticks](const std::string& s) { return talosRunner(s, ticks); }, ticks, false, {}});
  // The other cascades take 5-25 ms a humanoid tick: 1000 ticks.
  const int legged = quick ? ticks : 1000;
  for (const Humanoid* h : {&talosHumanoid(), &g1Humanoid()})
    cases.push_back({std::string(h->robot) + "-id/standing",
                     [h, legged](const std::string& s) {
#ifdef HQP_HAVE_TSID
                       if (s == "tsid") return tsidHumanoidRunner(*h, legged);
#endif
                       return humanoidRunner(*h, s, legged);
                     },
                     legged, haveTsid(), slow});
  for (const Humanoid* h : {&talosHumanoid(), &g1Humanoid()})
    cases.push_back({std::string(h->robot) + "-id/standing-wrench",
                     [h, legged](const std::string& s) { return humanoidRunner(*h, s, legged, true); }, legged, false,
                     slow});
  return cases;
}

bool matchesFilter(const std::string& name, const std::string& filter) {
  if (filter.empty()) return true;
  const std::size_t bar = filter.find('|');
  if (bar != std::string::npos)
    return matchesFilter(name, filter.substr(0, bar)) || matchesFilter(name, filter.substr(bar + 1));
  if (filter.back() != '$') return name.find(filter) != std::string::npos;
  const std::string tail = filter.substr(0, filter.size() - 1);
  return name.size() >= tail.size() && name.compare(name.size() - tail.size(), tail.size(), tail) == 0;
}

std::vector<Result> runAll(bool quick, const std::string& filter, bool alone) {
  // A case's solvers run tick by tick in an order shuffled every tick (fixed
  // seed), each on its own copy of the problems: no solver is timed right
  // after a second instance of itself, and the machine's drift is shared.
  // Alone: each solver's ticks one after another, the solvers in turn.
  std::vector<Result> out;
  std::mt19937 rng(20261224);
  for (const auto& c : allCases(quick)) {
    std::vector<std::string> solvers;
    std::vector<Runner> runners;
    for (const auto& s : benchSolvers())
      if (c.accepts(s) && matchesFilter(c.name + "/" + s, filter)) {
        solvers.push_back(s);
        runners.push_back(c.make(s));
      }
    const int m = static_cast<int>(runners.size());
    if (m == 0) continue;
    std::vector<std::vector<double>> us(m);
    std::vector<int> notOptimal(m, 0), order(m);
    for (int i = 0; i < m; ++i) us[i].reserve(runners[i].ticks);
    int ticks = 0;
    for (const Runner& r : runners) ticks = std::max(ticks, r.ticks);
    auto tick = [&](int i) {
      Runner& r = runners[i];
      if (r.prepare) r.prepare();
      const auto t0 = std::chrono::steady_clock::now();
      const bool ok = r.tick();
      us[i].push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
      notOptimal[i] += !ok;
    };
    if (alone) {
      for (int i = 0; i < m; ++i)
        for (int k = 0; k < runners[i].ticks; ++k) tick(i);
    } else {
      for (int k = 0; k < ticks; ++k) {
        std::iota(order.begin(), order.end(), 0);
        std::shuffle(order.begin(), order.end(), rng);
        for (const int i : order)
          if (k < runners[i].ticks) tick(i);
      }
    }
    for (int i = 0; i < m; ++i) {
      const Runner& r = runners[i];
      out.push_back({c.name, solvers[i], percentile(us[i], 0.5), percentile(us[i], 0.99), r.ticks, notOptimal[i],
                     r.agreement ? r.agreement() : -1.0});
      std::fprintf(stderr, "  %-26s %-13s median %9.2f us  p99 %9.2f us  not optimal %d/%d\n", c.name.c_str(),
                   solvers[i].c_str(), out.back().medianUs, out.back().p99Us, notOptimal[i], r.ticks);
    }
  }
  return out;
}

std::string table(const std::vector<Result>& results) {
  std::map<std::string, double> nativeMedian;
  for (const auto& r : results)
    if (r.solver == "native") nativeMedian[r.bench] = r.medianUs;
  std::ostringstream os;
  char line[256];
  std::snprintf(line, sizeof line, "%-26s %-13s %12s %12s %10s %12s %8s\n", "case", "solver", "median [us]", "p99 [us]",
                "x native", "not optimal", "agrees");
  os << line;
  for (const auto& r : results) {
    const auto it = nativeMedian.find(r.bench);
    const double ratio = it != nativeMedian.end() && it->second > 0 ? r.medianUs / it->second : 0.0;
    char agrees[16] = "";
    if (r.agreement >= 0.0) std::snprintf(agrees, sizeof agrees, "%.1f%%", 100.0 * r.agreement);
    std::snprintf(line, sizeof line, "%-26s %-13s %12.2f %12.2f %10.2f %12d %8s\n", r.bench.c_str(), r.solver.c_str(),
                  r.medianUs, r.p99Us, ratio, r.notOptimal, agrees);
    os << line;
  }
  return os.str();
}

std::string json(const std::vector<Result>& results) {
  nlohmann::json js = nlohmann::json::array();
  for (const auto& r : results)
    js.push_back(
        {{"case", r.bench},
         {"solver", r.solver},
         {"median_us", r.medianUs},
         {"p99_us", r.p99Us},
         {"ticks", r.ticks},
         {"not_optimal", r.notOptimal},
         {"agreement_with_native", r.agreement >= 0.0 ? nlohmann::json(r.agreement) : nlohmann::json(nullptr)}});
  return js.dump(2);
}

}  // namespace hqp::bench
