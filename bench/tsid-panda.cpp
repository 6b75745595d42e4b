// The Panda inverse-dynamics tick of bench-cases.cpp ("panda-id/steady")
// written with TSID (stack-of-tasks/tsid, the C++ library), for the
// benchmark's side-by-side comparison: the same robot (the same URDF, the
// fingers locked), the same three tasks with the same gains and references,
// the same plant, TSID's own formulation (InverseDynamicsFormulationAccForce)
// and its fastest general solver (eiquadprog-fast). TSID has two priorities:
// constraints (here its joint position/velocity bounds and the actuation
// bounds, where hqp has its joint-limit tasks and torque limits) and one
// weighted level, where hqp's three levels become weights 1e4, 1e2, 1.
// Built only when CMake finds TSID (`make bench-deps` installs it).

#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <tsid/formulations/inverse-dynamics-formulation-acc-force.hpp>
#include <tsid/robots/robot-wrapper.hpp>
#include <tsid/solvers/solver-HQP-base.hpp>
#include <tsid/solvers/solver-HQP-factory.hxx>
#include <tsid/tasks/task-actuation-bounds.hpp>
#include <tsid/tasks/task-joint-posVelAcc-bounds.hpp>
#include <tsid/tasks/task-joint-posture.hpp>
#include <tsid/tasks/task-se3-equality.hpp>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "bench-cases.hpp"
#include "hqp/robot/robot-model.hpp"
#include "hqp/sim/plant.hpp"

namespace hqp::bench {

namespace {

struct TsidRig {
  RobotModel model = RobotModel::load("panda");  // for the plant
  std::unique_ptr<tsid::robots::RobotWrapper> robot;
  std::unique_ptr<tsid::InverseDynamicsFormulationAccForce> id;
  std::unique_ptr<tsid::tasks::TaskJointPosture> posture, joints;
  std::unique_ptr<tsid::tasks::TaskSE3Equality> ee;
  std::unique_ptr<tsid::tasks::TaskJointPosVelAccBounds> limits;
  std::unique_ptr<tsid::tasks::TaskActuationBounds> torques;
  std::unique_ptr<tsid::solvers::SolverHQPBase> solver;
  std::unique_ptr<Plant> plant;
  pinocchio::SE3 start;
  Eigen::VectorXd tau;
  int k = 0;
};

}  // namespace

Runner tsidPandaRunner(int ticks) {
  auto rig = std::make_shared<TsidRig>();
  pinocchio::Model full, reduced;
  pinocchio::urdf::buildModel(rig->model.urdfPath(), full);
  std::vector<pinocchio::JointIndex> locked;
  for (const char* j : {"panda_finger_joint1", "panda_finger_joint2"}) locked.push_back(full.getJointId(j));
  reduced = pinocchio::buildReducedModel(full, locked, pinocchio::neutral(full));
  rig->robot = std::make_unique<tsid::robots::RobotWrapper>(reduced, tsid::robots::RobotWrapper::FIXED_BASE_SYSTEM);
  tsid::robots::RobotWrapper& robot = *rig->robot;
  rig->id = std::make_unique<tsid::InverseDynamicsFormulationAccForce>("tsid", robot);
  Eigen::VectorXd q0(7);
  q0 << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  const Eigen::VectorXd v0 = Eigen::VectorXd::Zero(7);
  rig->id->computeProblemData(0.0, q0, v0);
  pinocchio::Data& data = rig->id->data();

  auto gains = [](double kp, double kd, int n) {
    return std::make_pair(Eigen::VectorXd::Constant(n, kp), Eigen::VectorXd::Constant(n, kd));
  };
  tsid::trajectories::TrajectorySample postureRef(7);
  postureRef.setValue(q0);
  rig->posture = std::make_unique<tsid::tasks::TaskJointPosture>("T1_posture", robot);
  auto [pk, pd] = gains(25.0, 10.0, 7);
  rig->posture->Kp(pk);
  rig->posture->Kd(pd);
  rig->posture->setReference(postureRef);
  rig->joints = std::make_unique<tsid::tasks::TaskJointPosture>("T3_joints", robot);
  Eigen::VectorXd mask = Eigen::VectorXd::Zero(7);
  mask[0] = mask[3] = 1.0;
  rig->joints->setMask(mask);
  auto [jk, jd] = gains(100.0, 20.0, 7);  // full size; the mask picks joints 1 and 4
  rig->joints->Kp(jk);
  rig->joints->Kd(jd);
  rig->joints->setReference(postureRef);
  rig->ee = std::make_unique<tsid::tasks::TaskSE3Equality>("T2_ee", robot, "panda_hand_tcp");
  auto [ek, ed] = gains(400.0, 40.0, 6);
  rig->ee->Kp(ek);
  rig->ee->Kd(ed);
  rig->start = robot.framePosition(data, robot.model().getFrameId("panda_hand_tcp"));
  rig->ee->setReference(rig->start);
  rig->limits = std::make_unique<tsid::tasks::TaskJointPosVelAccBounds>("limits", robot, 5e-4, false);
  rig->limits->setPositionBounds(robot.model().lowerPositionLimit, robot.model().upperPositionLimit);
  rig->limits->setVelocityBounds(robot.model().velocityLimit);
  rig->limits->setImposeBounds(true, true, false, false);
  rig->torques = std::make_unique<tsid::tasks::TaskActuationBounds>("torque_limits", robot);
  rig->torques->setBounds(-robot.model().effortLimit, robot.model().effortLimit);
  rig->id->addMotionTask(*rig->limits, 1.0, 0);
  rig->id->addActuationTask(*rig->torques, 1.0, 0);
  rig->id->addMotionTask(*rig->posture, 1e4, 1);
  rig->id->addMotionTask(*rig->joints, 1e2, 1);
  rig->id->addMotionTask(*rig->ee, 1.0, 1);
  rig->solver.reset(
      tsid::solvers::SolverHQPFactory::createNewSolver(tsid::solvers::SOLVER_HQP_EIQUADPROG_FAST, "eiquadprog-fast"));
  rig->solver->resize(rig->id->nVar(), rig->id->nEq(), rig->id->nIn());
  rig->plant = std::make_unique<AbaPlant>(rig->model, q0, v0);
  rig->tau = Eigen::VectorXd::Zero(7);

  Runner r;
  r.ticks = ticks;
  r.prepare = [rig] {  // the plant moves between ticks (untimed), as in pandaRunner
    if (rig->k > 0) rig->plant->step(rig->tau);
  };
  r.tick = [rig] {
    TsidRig& g = *rig;
    const double t = g.k * 5e-4;
    pinocchio::SE3 ref = g.start;
    ref.translation().x() += 0.05 * std::sin(0.5 * t);
    g.ee->setReference(ref);
    const tsid::solvers::HQPData& data = g.id->computeProblemData(t, g.plant->q(), g.plant->v());
    const tsid::solvers::HQPOutput& sol = g.solver->solve(data);
    if (sol.status != tsid::solvers::HQP_STATUS_OPTIMAL)  // a failed tick is no tick to time
      throw std::runtime_error("tsid: the solver failed at tick " + std::to_string(g.k) + " (status " +
                               std::to_string(sol.status) + ")");
    g.tau = g.id->getActuatorForces(sol);
    if (!g.tau.allFinite()) throw std::runtime_error("tsid: non-finite torque at tick " + std::to_string(g.k));
    ++g.k;
    return true;  // a failed solve throws above
  };
  return r;
}

}  // namespace hqp::bench
