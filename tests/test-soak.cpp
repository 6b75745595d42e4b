// Soak: the Panda at 2 kHz under random transition requests (insert,
// remove, replace, reorder at random times, overlapping and reversing),
// joint-limit tasks switching in and out by the state, for every solver
// that promises allocation-free ticks. Checks every tick: finite torque, an
// honest status, the per-tick torque change under a continuity bound, no
// heap allocation in step() (where counted), no growth in time per tick.
// HQP_SOAK_SECONDS sets the simulated time (default 20 s; `make soak`: 600);
// HQP_SOAK_TRACE prints requests and large steps, HQP_SOAK_DUMP, HQP_SOAK_DT,
// HQP_SOAK_DAMPING and HQP_SOAK_SOLVER are described where they are read.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>

#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/io/problem-file.hpp"
#include "hqp/sim/plant.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-limit-task.hpp"
#include "hqp/tasks/joint-task.hpp"
#include "panda.hpp"
#ifdef HQP_COUNT_ALLOCATIONS
#include "hqp/diagnostics/alloc-counter.hpp"
#endif

using namespace hqp;

namespace {

double soakSeconds() {
  if (const char* s = std::getenv("HQP_SOAK_SECONDS")) return std::atof(s);
  return std::getenv("HQP_FAST_TESTS") ? 3.0 : 20.0;
}

std::string fmt(const Eigen::VectorXd& v) {
  std::string s;
  char buf[32];
  for (int i = 0; i < v.size(); ++i) {
    std::snprintf(buf, sizeof buf, " %9.4f", v[i]);
    s += buf;
  }
  return s;
}

// A refusal's reason without the task names in it ('...').
std::string withoutNames(const std::string& what) {
  std::string out;
  bool quoted = false;
  for (char c : what) {
    if (c == '\'') {
      if (!quoted) out += "'*'";
      quoted = !quoted;
    } else if (!quoted) {
      out += c;
    }
  }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

struct Soak {
  long ticks = 0, requests = 0, refused = 0, allocations = 0;
  long queued = 0;                            // requests that waited before they started
  long startTicks = 0, startAllocations = 0;  // ticks that started a queued request, their allocations
  std::map<std::string, int> refusedBy;       // reason (task names left out) -> count
  std::vector<std::string> dropped;
  double worstStep = 0.0, firstQuarterUs = 0.0, lastQuarterUs = 0.0;
  int nonOptimal = 0;
};

// HQP_SOAK_DT: the control period (default 5e-4 s, 2 kHz). A continuous
// command's per-tick change scales with it, a jump does not.
double soakDt() {
  const char* s = std::getenv("HQP_SOAK_DT");
  return s ? std::atof(s) : 5e-4;
}

// HQP_SOAK_DAMPING: λ of the damped runs (default 0.01).
double soakDamping() {
  const char* s = std::getenv("HQP_SOAK_DAMPING");
  return s ? std::atof(s) : 0.01;
}

Soak soak(const std::string& solver, double seconds, unsigned seed, double damping) {
  const RobotModel& robot = test::panda();
  const Eigen::VectorXd q0 = test::ready();
  auto ee = std::make_shared<FrameTask>("ee", robot, "panda_hand_tcp");
  ee->setGains(400.0, 40.0);
  auto eePos = std::make_shared<FrameTask>("ee_position", robot, "panda_hand_tcp", FrameTaskMode::Position);
  eePos->setGains(400.0, 40.0);
  auto posture = std::make_shared<JointTask>("posture", robot);
  posture->setGains(25.0, 10.0);
  posture->setReference(q0);
  auto joints = std::make_shared<JointTask>("joints", robot, std::vector<std::string>{"panda_joint1", "panda_joint4"});
  joints->setGains(100.0, 20.0);
  Eigen::VectorXd j0(2);
  j0 << q0[0] + 0.1, q0[3];
  joints->setReference(j0);
  RobotData d = robot.createData();
  robot.update(d, q0, Eigen::VectorXd::Zero(7));
  const FrameReference start = ee->currentAsReference(robot, d);
  ee->setReference(start);
  eePos->setReference(start);
  SolverSettings settings;
  settings.setDamping(damping);
  InverseDynamics id(robot, {{ee}, {posture}}, solverFactory(solver, settings));
  int j = 0;
  std::vector<std::shared_ptr<Task>> byName = {ee, eePos, posture, joints};
  for (const auto& name : robot.jointNames()) {  // joint 1 narrowed so that its limit task comes and goes
    const double lo = j == 0 ? -0.35 : JointLimitTask::kInfinity, up = j == 0 ? 0.35 : JointLimitTask::kInfinity;
    byName.push_back(std::make_shared<JointLimitTask>("limit_" + name, robot, name, JointLimitSettings{}, lo, up));
    id.insertStateDriven(byName.back(), 0, j++ == 0);
  }
  auto taskNamed = [&](const std::string& name) {
    for (const auto& t : byName)
      if (t->name() == name) return t;
    throw std::logic_error("no task named " + name);
  };
  // Requests move ee, ee_position and joints; the posture stays the last
  // level (a stack with no task covering every joint can be algorithmically
  // singular: large accelerations that are the stack's, not a transition's).
  const std::vector<std::shared_ptr<Task>> pool = {ee, eePos, joints};
  PlantSettings ps;
  ps.dt = soakDt();
  AbaPlant plant(robot, q0, Eigen::VectorXd::Zero(7), ps);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  Soak out;
  const long ticks = std::lround(seconds / ps.dt);
  std::vector<double> us;
  us.reserve(ticks);
  Eigen::VectorXd prevTau = Eigen::VectorXd::Zero(7);
  double nextRequest = 0.2;
  const bool trace = std::getenv("HQP_SOAK_TRACE") != nullptr;
  for (long k = 0; k < ticks; ++k) {
    const double t = k * ps.dt;
    FrameReference ref = start;  // a slow figure eight that drives joint 1 into and out of its buffer
    ref.position.y() += 0.25 * std::sin(0.7 * t);
    ref.position.z() += 0.05 * std::sin(1.4 * t);
    ee->setReference(ref);
    eePos->setReference(ref);
    if (t >= nextRequest) {
      nextRequest = t + 0.1 + 1.4 * U(rng);
      const double duration = 0.2 + 1.3 * U(rng);
      const int what = static_cast<int>(4 * U(rng));
      const auto& task = pool[static_cast<std::size_t>(3 * U(rng)) % pool.size()];
      const auto& other = pool[static_cast<std::size_t>(3 * U(rng)) % pool.size()];
      ++out.requests;
      const int waitingBefore = id.transitions().queuedRequests();
      try {
        const auto order = id.order();
        const int levels = static_cast<int>(order.size());
        if (what == 0) {  // insert at a random place, new level or joining one
          id.insert(task, 1 + static_cast<int>(U(rng) * (levels - 1)), U(rng) < 0.7, t, duration);
        } else if (what == 1) {
          id.remove(*task, t, duration);
        } else if (what == 2) {
          id.replace(*task, other, t, duration);
        } else {  // a random permutation of the levels below the limits (any, adjacent or not)
          std::vector<std::vector<std::string>> names(order.begin() + 1, order.end() - 1);
          std::shuffle(names.begin(), names.end(), rng);
          names.insert(names.begin(), order[0]);
          names.push_back(order.back());
          std::vector<StackLevel> next;
          for (const auto& lv : names) {
            StackLevel l;
            for (const auto& n : lv) l.push_back(taskNamed(n));
            next.push_back(l);
          }
          id.reorder(next, t, duration);
        }
        if (trace) std::printf("t=%.4f request %d %s %s ok\n", t, what, task->name().c_str(), other->name().c_str());
        out.queued += id.transitions().queuedRequests() > waitingBefore;
      } catch (const std::logic_error& e) {  // and invalid_argument: a clear refusal
        ++out.refused;                       // (not present, already present, ...)
        ++out.refusedBy[withoutNames(e.what())];
        if (trace) std::printf("t=%.4f request %d refused: %s\n", t, what, e.what());
      }
    }
#ifdef HQP_COUNT_ALLOCATIONS
    diagnostics::startCountingAllocations();
#endif
    const auto t0 = std::chrono::steady_clock::now();
    const SolveStatus st = id.step(plant.q(), plant.v(), t);
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
#ifdef HQP_COUNT_ALLOCATIONS
    const long allocated = static_cast<long>(diagnostics::stopCountingAllocations());
    if (id.transitions().tookUpQueue()) {  // a request started in it: allocates, as requests do
      ++out.startTicks;
      out.startAllocations += allocated;
    } else {
      out.allocations += allocated;
    }
    if (allocated && trace) std::printf("t=%.4f %ld allocations in step()\n", t, allocated);
#endif
    if (st != SolveStatus::Optimal) ++out.nonOptimal;
    const Eigen::VectorXd& tau = id.torque();
    EXPECT_TRUE(tau.allFinite()) << solver << " t = " << t;
    const double change = k > 0 ? (tau - prevTau).cwiseAbs().maxCoeff() : 0.0;
    if (trace && change > 1.0) {
      std::printf("t=%.4f torque step %.3f; order:", t, change);
      for (const auto& lv : id.order()) {
        std::printf(" [");
        for (const auto& n : lv) std::printf(" %s", n.c_str());
        std::printf(" ]");
      }
      std::printf("\n");
      for (const auto& pr : id.transitions().progress(t))
        if (pr.level >= 0)
          std::printf("    %s level %d beta %.6f %s\n", pr.name.c_str(), pr.level, pr.beta, toString(pr.phase));
      for (const auto& pb : id.transitions().problems()) std::printf("    problem %s\n", pb.name.c_str());
      std::printf("    tau before %s\n    tau now    %s\n", fmt(prevTau).c_str(), fmt(tau).c_str());
    }
    // HQP_SOAK_DUMP=dir: the main problem of every tick whose torque step is above 1 N·m.
    if (const char* dir = std::getenv("HQP_SOAK_DUMP"); dir && change > 1.0)
      io::writeProblemFile(id.transitions().mainProblem(),
                           std::string(dir) + "/" + solver + "-tick-" + std::to_string(k) + ".json");
    out.worstStep = std::max(out.worstStep, change);
    prevTau = tau;
    if (!plant.step(tau)) {
      ADD_FAILURE() << solver << ": the plant diverged at t = " << t;
      break;
    }
  }
  out.ticks = static_cast<long>(us.size());
  out.dropped = id.transitions().droppedRequests();
  const std::size_t q = us.size() / 4;
  out.firstQuarterUs = median(std::vector<double>(us.begin(), us.begin() + q));
  out.lastQuarterUs = median(std::vector<double>(us.end() - q, us.end()));
  return out;
}

}  // namespace

TEST(Soak, RandomRequestsStayContinuousFiniteAndAllocationFree) {
  // Each solver strict and damped. The continuity bound holds with damping:
  // the strict hierarchy's optimum itself jumps where a task loses rank under
  // saturated limits (at t = 303.07 s of `make soak`: a replace's auxiliary
  // problem, five torque limits saturated, the incoming task at rank 2 of 3:
  // 11.2 N·m with every solver), which damping (λ = 0.01 here) smooths to
  // 1.59 N·m. The strict runs are held to everything else.
  const double seconds = soakSeconds();
  for (const std::string solver : {"native", "eiquadprog"}) {
    // HQP_SOAK_SOLVER: only this one.
    if (const char* only = std::getenv("HQP_SOAK_SOLVER"); only && solver != only) continue;
    for (const double damping : {0.0, soakDamping()}) {
      const Soak s = soak(solver, seconds, 2026, damping);
      std::printf(
          "[ soak ] %-10s damping %.3g: %.0f s simulated, %ld ticks, %ld requests (%ld refused), worst torque "
          "step %.3f N m, non-optimal ticks %d, allocations in step() %ld, tick median first quarter %.1f us, "
          "last %.1f us\n",
          solver.c_str(), damping, seconds, s.ticks, s.requests, s.refused, s.worstStep, s.nonOptimal, s.allocations,
          s.firstQuarterUs, s.lastQuarterUs);
      EXPECT_EQ(s.ticks, std::lround(seconds / soakDt()));
      if (damping > 0.0) {
        EXPECT_LT(s.worstStep, 2.0) << solver;  // continuity: transitions of >= 0.2 s, 2 kHz
      }
      std::printf(
          "[ soak ]   %ld requests waited (queued); %ld ticks started one (%ld allocations there); %zu "
          "dropped at their turn\n",
          s.queued, s.startTicks, s.startAllocations, s.dropped.size());
      for (const auto& [reason, n] : s.refusedBy) {
        std::printf("[ soak ]   refused %4d x %s\n", n, reason.c_str());
        // Never refused only because something else is running: those wait.
        EXPECT_EQ(reason.find("running"), std::string::npos) << reason;
        EXPECT_EQ(reason.find("in a transition"), std::string::npos) << reason;
      }
      for (const auto& d : s.dropped) std::printf("[ soak ]   dropped: %s\n", d.c_str());
      EXPECT_EQ(s.allocations, 0) << solver;
      EXPECT_GT(s.requests - s.refused, s.requests / 4) << solver;
      EXPECT_LT(s.lastQuarterUs, 2.0 * s.firstQuarterUs + 20.0) << solver;  // no growth in time per tick
    }
  }
}
