// An inverse-dynamics controller on the Panda (the README's example):
// torque limits (hard) ≺ the URDF's joint position and velocity bounds (the
// formulation's own level) ≺ end-effector 6-D ≺ posture, simulated for one
// second at 2 kHz.
#include <cstdio>
#include <hqp/formulations/inverse-dynamics.hpp>
#include <hqp/sim/plant.hpp>
#include <hqp/solvers/make-solver.hpp>
#include <hqp/tasks/frame-task.hpp>
#include <hqp/tasks/joint-task.hpp>
#include <iostream>

int main() {
  using namespace hqp;
  const RobotModel robot = RobotModel::load("panda");  // or RobotModel::fromUrdf("my.urdf")

  auto ee = std::make_shared<FrameTask>("ee", robot, "panda_hand_tcp");
  ee->setGains(/*kp*/ 400.0, /*kd*/ 40.0);
  auto posture = std::make_shared<JointTask>("posture", robot);

  IdSettings settings;
  settings.period = 0.0005;  // the control period the joint bounds hold over
  InverseDynamics controller(robot, {{ee}, {posture}}, solverFactory("eiquadprog"), settings);

  Eigen::VectorXd q(7), v = Eigen::VectorXd::Zero(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  posture->setReference(q);
  RobotData plant = robot.createData();
  robot.update(plant, q, v);
  FrameReference target = ee->currentAsReference(robot, plant);
  target.position.z() -= 0.05;  // 5 cm down
  ee->setReference(target);

  AbaPlant sim(robot, q, v, PlantSettings{settings.period});  // ABA, semi-implicit Euler
  for (int k = 0; k < 2000; ++k) {
    const double t = k * settings.period;
    if (controller.step(sim.q(), sim.v(), t) != SolveStatus::Optimal) std::cerr << "tick " << k << ": not optimal\n";
    sim.step(controller.torque());
  }
  std::printf("position error after 1 s: %.4f mm\n", ee->error().head<3>().norm() * 1000);
  return 0;
}
