// The legged inverse-dynamics ticks of `hqp bench`: a humanoid standing on
// both soles (surface contacts, four corner forces each, or each sole's
// wrench in its wrench cone: the "-wrench" cases), inverse dynamics
// with the contact forces, five levels below the hard one:
//   feet held (J_c q̈ + J̇_c q̇ = 0) | centre of mass (swaying 2 cm sideways
//   at 0.5 Hz, velocity and acceleration fed forward) | base orientation |
//   the left hand's position | posture | force regularisation (the bottom)
// on Pinocchio's contact dynamics with both soles held (the plant steps
// between ticks, untimed).
#include <cmath>
#include <memory>

#include "bench-cases.hpp"
#include "hqp/formulations/inverse-dynamics.hpp"
#include "hqp/sim/plant.hpp"
#include "hqp/solvers/make-solver.hpp"
#include "hqp/tasks/center-of-mass-task.hpp"
#include "hqp/tasks/frame-task.hpp"
#include "hqp/tasks/joint-task.hpp"

namespace hqp::bench {

namespace {

struct HumanoidRig {
  RobotModel robot;
  std::unique_ptr<Plant> plant;
  std::shared_ptr<CenterOfMassTask> com;
  CenterOfMassReference start;
  std::unique_ptr<InverseDynamics> id;
  double dt = 1e-3;
  int k = 0;
};

}  // namespace

const Humanoid& talosHumanoid() {
  static const Humanoid h{"talos", {"left_sole_link", "right_sole_link"}, "gripper_left_base_link"};
  return h;
}

const Humanoid& g1Humanoid() {
  static const Humanoid h{"g1", {"left_ankle_roll_link", "right_ankle_roll_link"}, "left_wrist_yaw_link"};
  return h;
}

void comSway(double t, const Eigen::Vector3d& start, Eigen::Vector3d& p, Eigen::Vector3d& v, Eigen::Vector3d& a) {
  const double w = M_PI, amp = 0.02;  // 0.5 Hz, 2 cm
  p = start;
  v.setZero();
  a.setZero();
  p.y() += amp * std::sin(w * t);
  v.y() = amp * w * std::cos(w * t);
  a.y() = -amp * w * w * std::sin(w * t);
}

Runner humanoidRunner(const Humanoid& h, const std::string& solver, int ticks, bool wrench) {
  auto rig = std::make_shared<HumanoidRig>(HumanoidRig{RobotModel::load(h.robot), nullptr, nullptr, {}, nullptr, h.dt});
  const RobotModel& r = rig->robot;
  rig->plant =
      std::make_unique<AbaPlant>(r, r.defaultConfiguration(), Eigen::VectorXd::Zero(r.nv()), PlantSettings{rig->dt});
  RobotData d = r.createData();
  r.update(d, r.defaultConfiguration(), Eigen::VectorXd::Zero(r.nv()));
  IdSettings settings;
  settings.period = rig->dt;
  StackLevel feet;
  for (const char* foot : h.feet) {
    rig->plant->hold(foot, true);
    ContactSettings c;
    c.name = c.frame = foot;
    c.surface = true;
    c.wrench = wrench;
    c.halfLength = h.halfLength;
    c.halfWidth = h.halfWidth;
    c.friction = h.friction;
    c.maxNormalForce = r.mass() * 9.81;
    settings.contacts.push_back(c);
    auto hold = std::make_shared<FrameTask>(foot, r, foot, FrameTaskMode::Full);
    hold->setReference(hold->currentAsReference(r, d));
    hold->setGains(0.0, 0.0);
    feet.push_back(hold);
  }
  rig->com = std::make_shared<CenterOfMassTask>("com", r);
  rig->start = rig->com->currentAsReference(r, d);
  rig->com->setReference(rig->start);
  rig->com->setGains(100.0, 20.0);
  auto base = std::make_shared<FrameTask>("base", r, "root_joint", FrameTaskMode::Orientation);
  base->setReference(base->currentAsReference(r, d));
  base->setGains(100.0, 20.0);
  auto hand = std::make_shared<FrameTask>("hand", r, h.hand, FrameTaskMode::Position);
  hand->setReference(hand->currentAsReference(r, d));
  hand->setGains(100.0, 20.0);
  auto posture = std::make_shared<JointTask>("posture", r);
  posture->setReference(r.defaultConfiguration().tail(r.actuatedDofs()));
  posture->setGains(25.0, 10.0);
  rig->id = std::make_unique<InverseDynamics>(r, std::vector<StackLevel>{feet, {rig->com}, {base}, {hand}, {posture}},
                                              factoryFor(solver), settings);
  Runner run;
  run.ticks = ticks;
  run.tick = [rig] {
    HumanoidRig& g = *rig;
    const double t = g.k * g.dt;
    CenterOfMassReference ref = g.start;
    comSway(t, g.start.position, ref.position, ref.velocity, ref.acceleration);
    g.com->setReference(ref);
    return g.id->step(g.plant->q(), g.plant->v(), t) == SolveStatus::Optimal;
  };
  run.prepare = [rig] {
    HumanoidRig& g = *rig;
    if (g.k > 0) g.plant->step(g.id->torque());
    ++g.k;
  };
  return run;
}

}  // namespace hqp::bench
