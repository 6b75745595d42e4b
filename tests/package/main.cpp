// Solves a 2-level problem and one inverse-dynamics tick on the Panda with
// the installed library.
#include <hqp/formulations/inverse-dynamics.hpp>
#include <hqp/io/problem-file.hpp>
#include <hqp/solvers/make-solver.hpp>
#include <hqp/tasks/joint-task.hpp>
#include <iostream>

int main() {
  const hqp::Hierarchy h = hqp::io::parseProblem(
      R"({"format": "hqp-problem/1", "n": 2, "levels": [{"A": [[1, 1]], "lower": [1], "upper": [1]}]})");
  hqp::HierarchySolution sol;
  if (hqp::makeSolver("eiquadprog")->solve(h, sol) != hqp::SolveStatus::Optimal) return 1;
  const hqp::RobotModel robot = hqp::RobotModel::load("panda");
  hqp::InverseDynamics id(robot, {{std::make_shared<hqp::JointTask>("posture", robot)}});
  if (id.step(robot.neutral(), Eigen::VectorXd::Zero(robot.nv()), 0.0) != hqp::SolveStatus::Optimal) return 2;
  std::cout << "consumer ok: x = " << sol.x.transpose() << ", tau0 = " << id.torque()[0] << "\n";
  return 0;
}
