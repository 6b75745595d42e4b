// MuJoCo as the plant: its model of a robot's URDF against the controller's
// (Pinocchio's) at random states of robots drawn at random (mass matrix,
// accelerations under random torques, body placements), the state
// conversions both ways, a torque step from rest, a box dropped on the floor,
// the settings' errors.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "hqp/sim/mujoco-plant.hpp"

namespace hqp {
namespace {

// A random state inside the joint limits (5 % margins), a random base pose
// and velocity for a floating base.
void randomState(const RobotModel& r, std::mt19937& rng, Eigen::VectorXd& q, Eigen::VectorXd& v) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd angles(r.nv());
  for (const JointInfo& j : r.joints()) {
    if (j.nv != 1) continue;
    double lo = r.positionLower()[j.idxQ], up = r.positionUpper()[j.idxQ];
    if (j.continuous() || !std::isfinite(lo) || !std::isfinite(up) || up - lo > 2 * M_PI) {
      lo = -M_PI;
      up = M_PI;
    }
    const double mid = 0.5 * (lo + up), half = 0.45 * (up - lo);
    angles[j.idxV] = mid + half * u(rng);
  }
  if (r.floatingBase()) angles.head<6>().setZero();
  q.resize(r.nq());
  r.fromAngles(angles, q);
  if (r.floatingBase()) {
    q.head<3>() << u(rng), u(rng), 1.0 + u(rng);
    const Eigen::Quaterniond Q = Eigen::Quaterniond::UnitRandom();
    q.segment<4>(3) << Q.x(), Q.y(), Q.z(), Q.w();
  }
  v = Eigen::VectorXd::NullaryExpr(r.nv(), [&] { return u(rng); });
}

// T with v_mujoco = T v_pinocchio at q: the plant's conversion of each unit
// velocity (the joints matched by name, MuJoCo's order may differ; the
// base's linear velocity to world axes). Checked on its own by the
// accelerations below and by the placements (qpos).
Eigen::MatrixXd velocityMap(const MujocoPlant& plant, const RobotModel& r, const Eigen::VectorXd& q) {
  Eigen::MatrixXd T(r.nv(), r.nv());
  std::vector<double> qpos(plant.mujocoNq()), qvel(plant.mujocoNv());
  for (int k = 0; k < r.nv(); ++k) {
    plant.toMujoco(q, Eigen::VectorXd::Unit(r.nv(), k), qpos.data(), qvel.data());
    T.col(k) = Eigen::Map<const Eigen::VectorXd>(qvel.data(), r.nv());
  }
  return T;
}

// Robots MuJoCo's URDF import reads (ANYmal's URDF has an inertia MuJoCo
// rejects); the Kinova's continuous joints (its COLLADA collision meshes left out).
const std::vector<std::string>& robots() {
  static const std::vector<std::string> names{"panda", "ur5", "kinova", "talos", "g1", "go2", "solo12"};
  return names;
}

TEST(MujocoPlant, ModelMatchesPinocchioAtRandomStates) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 14; ++trial) {
    const std::string name = robots()[std::uniform_int_distribution<int>(0, robots().size() - 1)(rng)];
    SCOPED_TRACE(name);
    const RobotModel r = RobotModel::load(name);
    MujocoSettings ms;
    ms.floor = false;
    MujocoPlant plant(r, r.defaultConfiguration(), Eigen::VectorXd::Zero(r.nv()), PlantSettings{1e-3}, ms);
    const mjModel* m = plant.model();
    mjData* d = mj_makeData(m);
    RobotData rd = r.createData();
    std::vector<double> Mmj(static_cast<std::size_t>(m->nv) * m->nv);
    for (int s = 0; s < 3; ++s) {
      Eigen::VectorXd q, v;
      randomState(r, rng, q, v);
      plant.toMujoco(q, v, d->qpos, d->qvel);
      // Round trip.
      Eigen::VectorXd q2(r.nq()), v2(r.nv());
      plant.fromMujoco(d->qpos, d->qvel, q2, v2);
      Eigen::VectorXd dq(r.nv());
      r.difference(q, q2, dq);
      EXPECT_LT(dq.norm(), 1e-12);
      EXPECT_LT((v2 - v).norm(), 1e-12 * (1 + v.norm()));
      // Joint-space inertia: M_pin = Tᵀ M_mj T.
      mj_forward(m, d);
      mj_fullM(m, d, Mmj.data());
      const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> M(Mmj.data(),
                                                                                                       m->nv, m->nv);
      const Eigen::MatrixXd T = velocityMap(plant, r, q);
      r.update(rd, q, v);
      const Eigen::MatrixXd Mp = T.transpose() * M * T;
      EXPECT_LT((Mp - rd.M).norm(), 1e-9 * rd.M.norm()) << "state " << s;
      // Bias forces: with v_mj = T v, h = Tᵀ (b_mj + M_mj Ṫ v), Ṫ v = (R (ω × v_lin), 0) on a floating base
      // (MuJoCo's free joint comes first: its dofs are 0..5).
      Eigen::VectorXd Tdv = Eigen::VectorXd::Zero(r.nv());
      if (r.floatingBase())
        Tdv.head<3>() = T.topLeftCorner<3, 3>() * Eigen::Vector3d(v.segment<3>(3)).cross(Eigen::Vector3d(v.head<3>()));
      const Eigen::VectorXd hMj = T.transpose() * (Eigen::Map<const Eigen::VectorXd>(d->qfrc_bias, m->nv) + M * Tdv);
      EXPECT_LT((hMj - rd.h).norm(), 1e-9 * (1 + rd.h.norm())) << "state " << s;
      // Accelerations under random actuated torques, no constraint active
      // (inside the limits, no floor): MuJoCo's qacc converted = ABA's.
      Eigen::VectorXd tau = Eigen::VectorXd::Zero(r.nv());
      for (const JointInfo& j : r.joints())
        if (j.nv == 1) tau[j.idxV] = 0.3 * r.effortLimit()[j.idxV] * std::uniform_real_distribution<double>(-1, 1)(rng);
      // MuJoCo's generalized force on the joints is τ itself (the joints' coordinates are the same).
      for (int i = 0; i < m->nv; ++i) d->qfrc_applied[i] = 0.0;
      for (const JointInfo& j : r.joints())
        if (j.nv == 1) d->qfrc_applied[m->jnt_dofadr[mj_name2id(m, mjOBJ_JOINT, j.name.c_str())]] = tau[j.idxV];
      for (int i = 0; i < m->nv; ++i) d->qfrc_passive[i] = 0.0;
      mj_forward(m, d);
      Eigen::VectorXd aMj = Eigen::Map<const Eigen::VectorXd>(d->qacc, m->nv);
      // In Pinocchio's coordinates (the joints' order matched by name).
      Eigen::VectorXd aPin(r.nv());
      {
        Eigen::VectorXd qz(r.nq()), vz(r.nv());
        // The joints' accelerations by the same map as velocities (qacc is a velocity-shaped vector).
        plant.fromMujoco(d->qpos, d->qacc, qz, aPin);
      }
      if (r.floatingBase()) {  // v̇_lin = Rᵀ p̈ − ω × (Rᵀ ṗ): fromMujoco gave Rᵀ p̈
        aPin.head<3>() -= Eigen::Vector3d(v.segment<3>(3)).cross(Eigen::Vector3d(v.head<3>()));
      }
      // MuJoCo's passive forces (the URDF's damping) and its friction loss (a
      // constraint, the URDF's friction) act on the joints: add them to τ for ABA.
      Eigen::VectorXd extra = Eigen::VectorXd::Zero(r.nv());
      {
        std::vector<double> f(m->nv);
        for (int i = 0; i < m->nv; ++i) f[i] = d->qfrc_passive[i] + d->qfrc_constraint[i];
        Eigen::VectorXd qz(r.nq()), fp(r.nv());
        plant.fromMujoco(d->qpos, f.data(), qz, fp);  // joint entries: generalized forces
        for (const JointInfo& j : r.joints())
          if (j.nv == 1) extra[j.idxV] = fp[j.idxV];
      }
      Eigen::VectorXd aAba(r.nv());
      r.forwardDynamics(rd, q, v, tau + extra, aAba);
      EXPECT_LT((aPin - aAba).norm(), 1e-7 * (1 + aAba.norm())) << "state " << s;
      // Placements of the links MuJoCo keeps as bodies.
      int compared = 0;
      for (int b = 1; b < m->nbody; ++b) {
        const char* link = mj_id2name(m, mjOBJ_BODY, b);
        if (!link || !r.hasFrame(link)) continue;
        const FramePose X = r.framePose(rd, r.frameId(link));
        const Eigen::Vector3d p(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
        const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d->xmat + 9 * b);
        EXPECT_LT((p - X.translation).norm(), 1e-9) << link;
        EXPECT_LT((Eigen::Matrix3d(R) - X.rotation).norm(), 1e-9) << link;
        ++compared;
      }
      EXPECT_GE(compared, r.actuatedDofs());
    }
    mj_deleteData(d);
  }
}

TEST(MujocoPlant, TorqueStepFromRestGivesTheInverseInertiaTimesTheNetTorque) {
  std::mt19937 rng(5);
  for (const std::string name : {"panda", "ur5"}) {
    SCOPED_TRACE(name);
    const RobotModel r = RobotModel::load(name);
    Eigen::VectorXd q, v;
    randomState(r, rng, q, v);
    v.setZero();
    MujocoSettings ms;
    ms.floor = false;
    MujocoPlant plant(r, q, v, PlantSettings{1e-3}, ms);
    Eigen::VectorXd tau =
        Eigen::VectorXd::NullaryExpr(r.nv(), [&] { return std::uniform_real_distribution<double>(-5, 5)(rng); });
    ASSERT_TRUE(plant.step(tau));
    RobotData d = r.createData();
    r.update(d, q, v);
    const Eigen::VectorXd expect = d.M.ldlt().solve(tau - d.h);
    EXPECT_LT((plant.a() - expect).norm(), 1e-8 * (1 + expect.norm()));
    EXPECT_EQ(plant.appliedTorque(), tau);
    EXPECT_NEAR(plant.time(), 1e-3, 1e-15);
    // One semi-implicit step: v = a dt (implicit damping aside: v = 0 before).
    EXPECT_LT((plant.v() - 1e-3 * expect).norm(), 1e-6 * (1 + expect.norm()));
  }
}

TEST(MujocoPlant, TorquesSaturateAtTheEffortLimits) {
  const RobotModel r = RobotModel::load("panda");
  MujocoPlant plant(r, r.configuration("neutral"), Eigen::VectorXd::Zero(7), PlantSettings{1e-3});
  const Eigen::VectorXd big = 10 * r.effortLimit();
  ASSERT_TRUE(plant.step(big));
  EXPECT_EQ(plant.appliedTorque(), r.effortLimit());
  EXPECT_FALSE(plant.step(Eigen::VectorXd::Constant(7, NAN)));
  EXPECT_FALSE(plant.step(Eigen::VectorXd::Zero(3)));
}

std::filesystem::path writeUrdf(const std::string& file, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "hqp-mujoco-test";
  std::filesystem::create_directories(dir);
  const auto path = dir / file;
  std::ofstream(path) << text;
  return path;
}

// A floating box of mass m (kg) and edge lengths a x b x c (m), its inertia the solid box's.
RobotModel floatingBox(const std::string& file, double m, double a, double b, double c) {
  std::ostringstream os;
  os << "<robot name=\"box\"><link name=\"box\"><inertial><mass value=\"" << m << "\"/><inertia ixx=\""
     << m * (b * b + c * c) / 12 << "\" iyy=\"" << m * (a * a + c * c) / 12 << "\" izz=\"" << m * (a * a + b * b) / 12
     << "\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial><collision><geometry><box size=\"" << a << ' ' << b << ' ' << c
     << "\"/></geometry></collision></link></robot>";
  UrdfOptions o;
  o.floatingBase = true;
  return RobotModel::fromUrdf(writeUrdf(file, os.str()).string(), o);
}

TEST(MujocoPlant, ADroppedBoxComesToRestOnTheFloor) {
  // A floating 0.4 x 0.3 x 0.2 m box of 2 kg, let go tilted and spinning
  // 0.5 m above the floor: it falls, lands on a face and stops there.
  const RobotModel r = floatingBox("box.urdf", 2.0, 0.4, 0.3, 0.2);
  ASSERT_EQ(r.nv(), 6);
  Eigen::VectorXd q(7), v(6);
  const Eigen::Quaterniond Q(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 0).normalized()));
  q << 0.1, -0.2, 0.5, Q.x(), Q.y(), Q.z(), Q.w();
  v << 0.2, 0.0, 0.0, 0.0, 0.0, 2.0;
  MujocoPlant plant(r, q, v, PlantSettings{1e-3});
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(6);
  // In the air, the first step's acceleration is the free body's (ABA at the start state).
  ASSERT_TRUE(plant.step(zero));
  RobotData d = r.createData();
  Eigen::VectorXd aFree(6);
  r.forwardDynamics(d, q, v, zero, aFree);
  EXPECT_LT((plant.a() - aFree).norm(), 1e-9 * aFree.norm()) << plant.a().transpose() << " vs " << aFree.transpose();
  double lowest = q[2];
  for (int k = 1; k < 3000; ++k) {
    ASSERT_TRUE(plant.step(zero)) << "tick " << k;
    lowest = std::min(lowest, plant.q()[2]);
  }
  EXPECT_GT(lowest, 0.05);               // never through the floor
  EXPECT_NEAR(plant.q()[2], 0.1, 2e-3);  // on its largest face: the centre half its height up
  EXPECT_LT(plant.v().norm(), 1e-3);     // at rest
  const Eigen::Quaterniond R(plant.q()[6], plant.q()[3], plant.q()[4], plant.q()[5]);
  EXPECT_GT(std::abs((R * Eigen::Vector3d::UnitZ()).z()), 0.999);  // flat
  EXPECT_LT(plant.a().norm(), 1e-2);
  // The floor carries its weight.
  const Eigen::Vector3d F = plant.floorForce("box");
  EXPECT_NEAR(F.z(), 2.0 * 9.81, 1e-3 * 2.0 * 9.81);
  EXPECT_LT(F.head<2>().norm(), 1e-3);
  EXPECT_THROW(plant.floorForce("nowhere"), std::invalid_argument);
}

TEST(MujocoPlant, ASoleIsTheOnlyGeometryOfItsFootOnTheFloor) {
  // The box with a 0.1 x 0.05 m sole in its frame's x-y plane (its centre):
  // it comes to rest on the sole's four corners, its frame at the floor,
  // its own box no longer touching it.
  const RobotModel r = floatingBox("box3.urdf", 2.0, 0.4, 0.3, 0.2);
  Eigen::VectorXd q(7);
  q << 0, 0, 0.02, 0, 0, 0, 1;
  MujocoSettings ms;
  ms.soles = {{"box", 0.1, 0.05}};
  MujocoPlant plant(r, q, Eigen::VectorXd::Zero(6), PlantSettings{1e-3}, ms);
  for (int k = 0; k < 2000; ++k) ASSERT_TRUE(plant.step(Eigen::VectorXd::Zero(6)));
  EXPECT_NEAR(plant.q()[2], 0.0, 3e-3);
  EXPECT_NEAR(plant.floorForce("box").z(), 2.0 * 9.81, 2e-2);
  const mjModel* m = plant.model();
  const mjData* d = plant.data();
  const int sole = mj_name2id(m, mjOBJ_GEOM, "sole_box");
  ASSERT_GE(sole, 0);
  int corners = 0;
  for (int i = 0; i < d->ncon; ++i) {
    EXPECT_TRUE(d->contact[i].geom[0] == sole || d->contact[i].geom[1] == sole);
    ++corners;
  }
  EXPECT_EQ(corners, 4);
  MujocoSettings bad;
  bad.soles = {{"nowhere", 0.1, 0.05}};
  EXPECT_THROW(MujocoPlant(r, q, Eigen::VectorXd::Zero(6), {}, bad), std::invalid_argument);
  bad.soles = {{"box", 0.0, 0.05}};
  EXPECT_THROW(MujocoPlant(r, q, Eigen::VectorXd::Zero(6), {}, bad), std::invalid_argument);
}

TEST(MujocoPlant, AMovingObstaclePushesTheBoxAlong) {
  // A sphere moving along x through where a box rests pushes it: the
  // obstacle follows its motion and the box collides with it.
  const RobotModel r = floatingBox("box2.urdf", 1.0, 0.2, 0.2, 0.2);
  Eigen::VectorXd q(7);
  q << 0, 0, 0.1, 0, 0, 0, 1;
  auto ball = std::make_shared<Obstacle>(Obstacle::sphere("ball", 0.1));
  ball->setPose(Eigen::Vector3d(-0.5, 0, 0.1));
  ball->setMove(Eigen::Vector3d(0.6, 0, 0), 0.2, 1.0);  // ends at x = 0.1: its surface at 0.2
  MujocoSettings ms;
  ms.obstacles = {ball};
  MujocoPlant plant(r, q, Eigen::VectorXd::Zero(6), PlantSettings{1e-3}, ms);
  for (int k = 0; k < 2000; ++k) ASSERT_TRUE(plant.step(Eigen::VectorXd::Zero(6)));
  EXPECT_GT(plant.q()[0], 0.25);         // pushed ahead of the ball's surface
  EXPECT_NEAR(plant.q()[2], 0.1, 5e-3);  // still on the floor
  const mjData* d = plant.data();
  EXPECT_NEAR(d->mocap_pos[0], ball->position(plant.time() - 1e-3)[0], 1e-12);
  // Without the obstacle it stays where it was.
  MujocoPlant still(r, q, Eigen::VectorXd::Zero(6), PlantSettings{1e-3});
  for (int k = 0; k < 2000; ++k) ASSERT_TRUE(still.step(Eigen::VectorXd::Zero(6)));
  EXPECT_NEAR(still.q()[0], 0.0, 1e-6);
}

TEST(MujocoPlant, RefusesBadSettingsAndHolds) {
  const RobotModel r = RobotModel::load("panda");
  const Eigen::VectorXd q = r.configuration("neutral"), v = Eigen::VectorXd::Zero(7);
  MujocoSettings bad;
  bad.integrator = "leapfrog";
  EXPECT_THROW(MujocoPlant(r, q, v, {}, bad), std::invalid_argument);
  bad = {};
  bad.substeps = 0;
  EXPECT_THROW(MujocoPlant(r, q, v, {}, bad), std::invalid_argument);
  bad = {};
  bad.floorFriction = -1;
  EXPECT_THROW(MujocoPlant(r, q, v, {}, bad), std::invalid_argument);
  bad = {};
  bad.cone = "round";
  EXPECT_THROW(MujocoPlant(r, q, v, {}, bad), std::invalid_argument);
  bad = {};
  bad.contactTimeConstant = 1e-4;  // below two timesteps of 0.5 ms
  EXPECT_THROW(MujocoPlant(r, q, v, {}, bad), std::invalid_argument);
  bad = {};
  bad.cone = "elliptic";
  bad.contactTimeConstant = 0.01;
  MujocoPlant elliptic(r, q, v, {}, bad);
  EXPECT_EQ(elliptic.model()->opt.cone, mjCONE_ELLIPTIC);
  EXPECT_EQ(elliptic.model()->geom_solref[0], 0.01);
  EXPECT_THROW(MujocoPlant(r, Eigen::VectorXd::Zero(3), v), std::invalid_argument);
  MujocoPlant plant(r, q, v);
  EXPECT_THROW(plant.hold("panda_link7", true), std::invalid_argument);
  EXPECT_FALSE(plant.held("panda_link7"));
  EXPECT_THROW(plant.heldForce("panda_link7"), std::invalid_argument);
  try {
    bad = {};
    bad.integrator = "leapfrog";
    MujocoPlant p(r, q, v, {}, bad);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("leapfrog"), std::string::npos) << e.what();
  }
}

TEST(MujocoPlant, AUrdfWithAMissingMeshIsRefusedWithItsName) {
  const auto path = writeUrdf("broken.urdf", R"(<robot name="broken">
  <link name="base"/>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><mesh filename="nowhere/arm.stl"/></geometry></collision></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
</robot>)");
  const RobotModel r = RobotModel::fromUrdf(path.string());
  try {
    MujocoPlant p(r, r.neutral(), Eigen::VectorXd::Zero(1));
    ADD_FAILURE() << "loaded";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("arm.stl"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hqp
