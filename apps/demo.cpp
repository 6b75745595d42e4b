#include "demo.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <vector>

#include "hqp/diagnostics/percentile.hpp"
#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/sim/plant.hpp"
#include "hqp/solvers/backends.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-bounds-task.hpp"
#include "hqp/tasks/joint-task.hpp"

namespace hqp::apps {

namespace {
using diagnostics::percentile;

}  // namespace

int runDemo(const DemoOptions& opt) {
  const double dt = 0.0005, moveTime = 2.0, dy = -0.20;
  const int swapTick = static_cast<int>(2.5 / dt), swapBackTick = static_cast<int>(4.0 / dt);
  RobotModel robot = RobotModel::load("panda");
  auto bounds = std::make_shared<JointBoundsTask>("joint_bounds", robot, 0.05);
  auto ee = std::make_shared<FrameTask>("ee", robot, "panda_hand_tcp");
  ee->setGains(400.0, 40.0);
  auto posture = std::make_shared<JointTask>("posture", robot);
  posture->setGains(25.0, 10.0);

  Eigen::VectorXd q(7), v = Eigen::VectorXd::Zero(7), a(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  posture->setReference(q);

  InverseDynamics id(robot, {{bounds}, {ee}, {posture}}, solverFactory(opt.solver));
  RobotData sim = robot.createData();
  robot.update(sim, q, v);
  const FrameReference start = ee->currentAsReference(robot, sim);

  std::filesystem::create_directories(opt.outDir);
  const std::string csvPath = opt.outDir + "/log.csv";
  std::ofstream csv(csvPath);
  csv << "time";
  for (int j = 1; j <= 7; ++j) csv << ",q" << j;
  for (int j = 1; j <= 7; ++j) csv << ",dq" << j;
  for (int j = 1; j <= 7; ++j) csv << ",tau" << j;
  csv << ",ee_err_x,ee_err_y,ee_err_z,solve_us,status\n";

  std::printf("hqp demo: Panda, ID stack [torque limits (hard)] > joint_bounds > ee 6-D > posture, solver %s\n",
              opt.solver.c_str());
  std::printf("%8s %12s %12s %12s %10s\n", "t [s]", "|e_ee| [mm]", "max|tau|", "solve [us]", "status");
  std::vector<double> times, steadyTimes, transitionTimes;
  times.reserve(opt.ticks);
  steadyTimes.reserve(opt.ticks);
  transitionTimes.reserve(opt.ticks);
  Eigen::VectorXd prevTau = Eigen::VectorXd::Zero(7);
  double maxStep = 0.0;
  int maxHqp = 1;
  int failures = 0;
  double maxTau = 0.0, maxErrAfter = 0.0;
  Plant plant(robot, q, v, PlantSettings{dt});  // ABA, semi-implicit Euler at the control rate
  for (int k = 0; k < opt.ticks; ++k) {
    const double t = k * dt;
    const double s = t / moveTime, p = shape(Profile::Quintic, s), dp = shapeSlope(Profile::Quintic, s),
                 ddp = shapeCurvature(Profile::Quintic, s);
    FrameReference ref = start;
    ref.position.y() += dy * p;
    ref.velocity[1] = dy * dp / moveTime;
    ref.acceleration[1] = dy * ddp / (moveTime * moveTime);
    ee->setReference(ref);

    // After the reach, the posture takes priority over the EE (a swap over
    // 1 s), then gives it back: the torque stays continuous.
    if (k == swapTick) id.reorder({{bounds}, {posture}, {ee}}, t, 1.0);
    if (k == swapBackTick) id.reorder({{bounds}, {ee}, {posture}}, t, 1.0);
    const bool busy = id.transitions().busy();
    const auto t0 = std::chrono::steady_clock::now();
    const SolveStatus st = id.step(q, v, t);
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    times.push_back(us);
    (busy ? transitionTimes : steadyTimes).push_back(us);
    maxHqp = std::max(maxHqp, id.transitions().hqpSolves());
    if (k > 0) maxStep = std::max(maxStep, (id.torque() - prevTau).cwiseAbs().maxCoeff());
    prevTau = id.torque();
    if (st != SolveStatus::Optimal) ++failures;
    const Eigen::VectorXd& tau = id.torque();
    maxTau = std::max(maxTau, tau.cwiseAbs().maxCoeff());
    const Eigen::Vector3d e = ee->error().head<3>();
    if (t > moveTime + 0.2 && t < 2.5) maxErrAfter = std::max(maxErrAfter, e.norm());

    csv << t;
    for (int j = 0; j < 7; ++j) csv << ',' << q[j];
    for (int j = 0; j < 7; ++j) csv << ',' << v[j];
    for (int j = 0; j < 7; ++j) csv << ',' << tau[j];
    csv << ',' << e.x() << ',' << e.y() << ',' << e.z() << ',' << us << ',' << toString(st) << '\n';
    if (k % 500 == 0 || k == opt.ticks - 1)
      std::printf("%8.3f %12.3f %12.3f %12.1f %10s\n", t, 1000 * e.norm(), tau.cwiseAbs().maxCoeff(), us, toString(st));

    plant.step(tau);
    q = plant.q();
    v = plant.v();
  }
  std::printf("solve time: median %.1f us, p99 %.1f us, max %.1f us over %d ticks; non-optimal ticks: %d\n",
              percentile(times, 0.5), percentile(times, 0.99), percentile(times, 1.0), opt.ticks, failures);
  std::printf(
      "  steady ticks: median %.1f us, p99 %.1f us (%zu ticks); during swaps: median %.1f us, p99 %.1f us "
      "(%zu ticks, up to %d hierarchies a tick)\n",
      percentile(steadyTimes, 0.5), percentile(steadyTimes, 0.99), steadyTimes.size(), percentile(transitionTimes, 0.5),
      percentile(transitionTimes, 0.99), transitionTimes.size(), maxHqp);
  std::printf("max torque step between ticks: %.4f N m\n", maxStep);
  std::printf("max |tau| %.2f N m; tracking error after the move: max %.3f mm; log: %s\n", maxTau, 1000 * maxErrAfter,
              csvPath.c_str());
  return failures == 0 ? 0 : 1;
}

}  // namespace hqp::apps
