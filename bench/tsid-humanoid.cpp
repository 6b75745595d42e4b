// The humanoid standing ticks of legged-cases.cpp ("talos-id/standing",
// "g1-id/standing") written with TSID (stack-of-tasks/tsid, the C++
// library), for the benchmark's side-by-side comparison: the same URDF with
// a free-flyer root, both soles as TSID's Contact6d (the same four corners,
// friction pyramid, normal-force bounds), the same tasks, gains and
// references, the same contact plant, TSID's own formulation
// (InverseDynamicsFormulationAccForce) and its fastest general solver
// (eiquadprog-fast). TSID has two priorities: constraints (the contacts'
// kinematics, the joint position and velocity bounds, the actuation bounds,
// the base dynamics and the cones) and one weighted level, where hqp's
// levels below the feet become weights: centre of mass 1e4, base orientation
// 1e3, hand 1e2, posture 1, force regularisation 1e-5.
// Built only when CMake finds TSID (`make bench-deps` installs it).

#include <pinocchio/multibody/joint/joint-free-flyer.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <tsid/contacts/contact-6d.hpp>
#include <tsid/formulations/inverse-dynamics-formulation-acc-force.hpp>
#include <tsid/robots/robot-wrapper.hpp>
#include <tsid/solvers/solver-HQP-base.hpp>
#include <tsid/solvers/solver-HQP-factory.hxx>
#include <tsid/tasks/task-actuation-bounds.hpp>
#include <tsid/tasks/task-com-equality.hpp>
#include <tsid/tasks/task-joint-posVelAcc-bounds.hpp>
#include <tsid/tasks/task-joint-posture.hpp>
#include <tsid/tasks/task-se3-equality.hpp>

#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "bench-cases.hpp"
#include "hqp/robot/robot-model.hpp"
#include "hqp/sim/plant.hpp"

namespace hqp::bench {

namespace {

struct TsidHumanoidRig {
  explicit TsidHumanoidRig(RobotModel m) : model(std::move(m)) {}
  RobotModel model;  // for the plant
  std::unique_ptr<tsid::robots::RobotWrapper> robot;
  std::unique_ptr<tsid::InverseDynamicsFormulationAccForce> id;
  std::vector<std::unique_ptr<tsid::contacts::Contact6d>> feet;
  std::unique_ptr<tsid::tasks::TaskComEquality> com;
  std::unique_ptr<tsid::tasks::TaskSE3Equality> base, hand;
  std::unique_ptr<tsid::tasks::TaskJointPosture> posture;
  std::unique_ptr<tsid::tasks::TaskJointPosVelAccBounds> limits;
  std::unique_ptr<tsid::tasks::TaskActuationBounds> torques;
  std::unique_ptr<tsid::solvers::SolverHQPBase> solver;
  std::unique_ptr<Plant> plant;
  Eigen::Vector3d comStart;
  tsid::trajectories::TrajectorySample comRef{3};
  Eigen::VectorXd tau;
  double dt = 1e-3;
  int k = 0;
};

}  // namespace

Runner tsidHumanoidRunner(const Humanoid& h, int ticks) {
  auto rig = std::make_shared<TsidHumanoidRig>(RobotModel::load(h.robot));
  TsidHumanoidRig& g = *rig;
  g.dt = h.dt;
  const RobotModel& m = g.model;
  pinocchio::Model model;
  pinocchio::urdf::buildModel(m.urdfPath(), pinocchio::JointModelFreeFlyer(), model);
  if (model.nq != m.nq() || model.nv != m.nv())
    throw std::runtime_error("tsid: the model of " + m.urdfPath() + " differs from hqp's");
  g.robot = std::make_unique<tsid::robots::RobotWrapper>(model, tsid::robots::RobotWrapper::FLOATING_BASE_SYSTEM);
  tsid::robots::RobotWrapper& robot = *g.robot;
  const int na = robot.na();
  g.id = std::make_unique<tsid::InverseDynamicsFormulationAccForce>("tsid", robot);
  const Eigen::VectorXd q0 = m.defaultConfiguration(), v0 = Eigen::VectorXd::Zero(m.nv());
  g.id->computeProblemData(0.0, q0, v0);
  pinocchio::Data& data = g.id->data();

  Eigen::Matrix<double, 3, 4> corners;
  corners << h.halfLength, h.halfLength, -h.halfLength, -h.halfLength,  //
      h.halfWidth, -h.halfWidth, h.halfWidth, -h.halfWidth,             //
      0.0, 0.0, 0.0, 0.0;
  const double weight = m.mass() * 9.81;
  for (const char* foot : h.feet) {
    g.feet.push_back(std::make_unique<tsid::contacts::Contact6d>(std::string(foot), robot, std::string(foot), corners,
                                                                 Eigen::Vector3d::UnitZ(), h.friction, 0.0, weight));
    tsid::contacts::Contact6d& c = *g.feet.back();
    c.Kp(Eigen::VectorXd::Zero(6));  // held: J_c q̈ + J̇_c v = 0, as hqp's feet (gains 0)
    c.Kd(Eigen::VectorXd::Zero(6));
    c.setReference(robot.framePosition(data, model.getFrameId(foot)));
    g.id->addRigidContact(c, 1e-5, 1.0, 0);
  }
  g.com = std::make_unique<tsid::tasks::TaskComEquality>("com", robot);
  g.com->Kp(Eigen::VectorXd::Constant(3, 100.0));
  g.com->Kd(Eigen::VectorXd::Constant(3, 20.0));
  g.comStart = robot.com(data);
  g.comRef.setValue(g.comStart);
  g.com->setReference(g.comRef);
  Eigen::VectorXd orientation = Eigen::VectorXd::Zero(6), position = Eigen::VectorXd::Zero(6);
  orientation.tail(3).setOnes();  // TSID's SE3 error: linear then angular
  position.head(3).setOnes();
  g.base = std::make_unique<tsid::tasks::TaskSE3Equality>("base", robot, "root_joint");
  g.base->setMask(orientation);
  g.base->Kp(Eigen::VectorXd::Constant(6, 100.0));
  g.base->Kd(Eigen::VectorXd::Constant(6, 20.0));
  g.base->setReference(robot.framePosition(data, model.getFrameId("root_joint")));
  g.hand = std::make_unique<tsid::tasks::TaskSE3Equality>("hand", robot, h.hand);
  g.hand->setMask(position);
  g.hand->Kp(Eigen::VectorXd::Constant(6, 100.0));
  g.hand->Kd(Eigen::VectorXd::Constant(6, 20.0));
  g.hand->setReference(robot.framePosition(data, model.getFrameId(h.hand)));
  g.posture = std::make_unique<tsid::tasks::TaskJointPosture>("posture", robot);
  g.posture->Kp(Eigen::VectorXd::Constant(na, 25.0));
  g.posture->Kd(Eigen::VectorXd::Constant(na, 10.0));
  tsid::trajectories::TrajectorySample postureRef(na);
  postureRef.setValue(q0.tail(na));
  g.posture->setReference(postureRef);
  g.limits = std::make_unique<tsid::tasks::TaskJointPosVelAccBounds>("limits", robot, g.dt, false);
  g.limits->setPositionBounds(model.lowerPositionLimit.tail(na), model.upperPositionLimit.tail(na));
  g.limits->setVelocityBounds(model.velocityLimit.tail(na));
  g.limits->setImposeBounds(true, true, false, false);
  g.torques = std::make_unique<tsid::tasks::TaskActuationBounds>("torque_limits", robot);
  g.torques->setBounds(-model.effortLimit.tail(na), model.effortLimit.tail(na));
  g.id->addMotionTask(*g.limits, 1.0, 0);
  g.id->addActuationTask(*g.torques, 1.0, 0);
  g.id->addMotionTask(*g.com, 1e4, 1);
  g.id->addMotionTask(*g.base, 1e3, 1);
  g.id->addMotionTask(*g.hand, 1e2, 1);
  g.id->addMotionTask(*g.posture, 1.0, 1);
  g.solver.reset(
      tsid::solvers::SolverHQPFactory::createNewSolver(tsid::solvers::SOLVER_HQP_EIQUADPROG_FAST, "eiquadprog-fast"));
  g.solver->resize(g.id->nVar(), g.id->nEq(), g.id->nIn());
  g.plant = std::make_unique<AbaPlant>(m, q0, v0, PlantSettings{g.dt});
  for (const char* foot : h.feet) g.plant->hold(foot, true);
  g.tau = Eigen::VectorXd::Zero(m.nv());

  Runner r;
  r.ticks = ticks;
  r.prepare = [rig] {  // the plant moves between ticks (untimed), as in humanoidRunner
    if (rig->k > 0) rig->plant->step(rig->tau);
  };
  r.tick = [rig, na] {
    TsidHumanoidRig& g = *rig;
    const double t = g.k * g.dt;
    Eigen::Vector3d p, v, a;
    comSway(t, g.comStart, p, v, a);
    g.comRef.setValue(p);
    g.comRef.setDerivative(v);
    g.comRef.setSecondDerivative(a);
    g.com->setReference(g.comRef);
    const tsid::solvers::HQPData& data = g.id->computeProblemData(t, g.plant->q(), g.plant->v());
    const tsid::solvers::HQPOutput& sol = g.solver->solve(data);
    if (sol.status != tsid::solvers::HQP_STATUS_OPTIMAL)  // a failed tick is no tick to time
      throw std::runtime_error("tsid: the solver failed at tick " + std::to_string(g.k) + " (status " +
                               std::to_string(sol.status) + ")");
    g.tau.tail(na) = g.id->getActuatorForces(sol);
    if (!g.tau.allFinite()) throw std::runtime_error("tsid: non-finite torque at tick " + std::to_string(g.k));
    ++g.k;
    return true;  // a failed solve throws above
  };
  return r;
}

}  // namespace hqp::bench
