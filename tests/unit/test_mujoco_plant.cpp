// The MuJoCo pantograph (models/pantograph.xml) against the kinematics of
// thesis eq. 49–62, its loop closure, its dynamics, its determinism and its
// real-time contract.
#include "teleop/control/mujoco_plant.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <mujoco/mujoco.h>

#include "all_alloc_counter.hpp"
#include "mujoco_test.hpp"
#include "temp_dir.hpp"

// MuJoCo allocates with posix_memalign (and its parser with operator new,
// which alloc_counter.hpp counts): c_alloc_counter.hpp counts the C side.

using namespace teleop::control;
using teleop::test::all_allocations_during;
using teleop::test::expect_one_line_containing;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
// The assembly of models/pantograph.xml: the dexterous centre (kinematics.hpp).
constexpr double kCentreTheta_rad = 61.736 * kDeg;
constexpr double kCentreY_m = -69.172e-3;

std::string model_path() { return std::string(TELEOP_SOURCE_DIR) + "/models/pantograph.xml"; }

MujocoPlantConfig config(double period_s = 1e-3, int substeps = 10) {
  MujocoPlantConfig c;
  c.model_path = model_path();
  c.actuators = {{"motor1", 0}, {"motor2", 1}};
  c.period_s = period_s;
  c.substeps = substeps;
  return c;
}

PlanarPoint forward_of(const MujocoPlant& plant) {
  const std::optional<PlanarPoint> p =
      forward(PantographGeometry{}, {plant.joint_angle_rad(0), plant.joint_angle_rad(1)});
  return p.value_or(PlanarPoint{NAN, NAN});
}

double distance(PlanarPoint a, PlanarPoint b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }

// The workspace sweep: a joint PD (stiffness 0.3 N·m/rad, damping
// 4e-3 N·m·s/rad, about 100 rad/s and ζ ≈ 0.7 on the links' inertia)
// tracking the inverse kinematics of a Lissajous path over the dexterous
// square, x = 9.5 mm sin(2π 1.25 t), y = y_c + 9.5 mm sin(2π 2 t): nearly
// sinusoidal motor torques of a few mN·m, held per period.
std::array<double, 2> sweep_torques(const MujocoPlant& plant) {
  constexpr double kp = 0.3, kd = 4e-3, a = 9.5e-3, two_pi = 2.0 * std::numbers::pi;
  const double t = plant.time_s();
  const PlanarPoint target{a * std::sin(two_pi * 1.25 * t),
                           kCentreY_m + a * std::sin(two_pi * 2 * t)};
  const PantographAngles ref = inverse(PantographGeometry{}, target).value();
  const double r[2] = {ref.theta1_rad, ref.theta5_rad};
  std::array<double, 2> tau{};
  for (std::size_t i = 0; i < 2; ++i) {
    tau[i] = kp * (r[i] - plant.joint_angle_rad(i)) - kd * plant.joint_velocity_rad_s(i);
  }
  return tau;
}

std::string thrown_by(const MujocoPlantConfig& c) {
  return teleop::test::mujoco_error<MujocoPlant>(c);
}

// ------------------------------------------------------------------ geometry

TEST(MujocoPantograph, QposIsTheKinematicsAnglesAtTheDexterousCentre) {
  const MujocoPlant plant(config());
  EXPECT_EQ(plant.joint_angle_rad(0), kCentreTheta_rad);
  EXPECT_EQ(plant.joint_angle_rad(1), kCentreTheta_rad);
  const PlanarPoint tip = plant.tip();
  EXPECT_NEAR(tip.x_m, 0.0, 1e-12);
  EXPECT_NEAR(tip.y_m, kCentreY_m, 0.5e-6);
  EXPECT_LT(plant.loop_closure_violation_m(), 1e-15);
}

TEST(MujocoPantograph, TipSiteMatchesForwardKinematicsOverTheDexterousSquare) {
  // A 21 × 21 grid of the 20 × 20 mm square: all four joints from inverse()
  // and pose() (set_start), mj_forward, and the site against forward(). The
  // loop closure at the same poses checks chain 2 of the XML as well.
  MujocoPlant plant(config());
  double worst_tip = 0.0, worst_loop = 0.0;
  for (int i = -10; i <= 10; ++i) {
    for (int j = -10; j <= 10; ++j) {
      const PlanarPoint p{1e-3 * i, kCentreY_m + 1e-3 * j};
      const PantographAngles q = inverse(PantographGeometry{}, p).value();
      plant.set_start(q);
      ASSERT_EQ(plant.joint_angle_rad(0), q.theta1_rad);
      ASSERT_EQ(plant.joint_angle_rad(1), q.theta5_rad);
      worst_tip =
          std::max(worst_tip, distance(plant.tip(), forward(PantographGeometry{}, q).value()));
      worst_loop = std::max(worst_loop, plant.loop_closure_violation_m());
    }
  }
  std::cout << "tip site vs forward(), 441 poses: max " << worst_tip * 1e9 << " nm; loop gap max "
            << worst_loop * 1e9 << " nm\n";
  EXPECT_LT(worst_tip, 1e-6);
  EXPECT_LT(worst_loop, 1e-6);
}

// ------------------------------------------------------------------ dynamics

TEST(MujocoPantograph, LoopStaysClosedAndTipFollowsForwardOverAWorkspaceSweep) {
  MujocoPlant plant(config());
  double worst_loop = 0.0, worst_tip = 0.0;
  double x_lo = 0.0, x_hi = 0.0, y_lo = 0.0, y_hi = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const std::array<double, 2> tau = sweep_torques(plant);
    ASSERT_EQ(plant.advance(tau.data()), MujocoStepStatus::ok);
    worst_loop = std::max(worst_loop, plant.loop_closure_violation_m());
    worst_tip = std::max(worst_tip, distance(plant.tip(), forward_of(plant)));
    x_lo = std::min(x_lo, plant.tip().x_m);
    x_hi = std::max(x_hi, plant.tip().x_m);
    y_lo = std::min(y_lo, plant.tip().y_m - kCentreY_m);
    y_hi = std::max(y_hi, plant.tip().y_m - kCentreY_m);
  }
  std::cout << "2 s sweep: x " << x_lo * 1e3 << " … " << x_hi * 1e3 << " mm, y − y_c " << y_lo * 1e3
            << " … " << y_hi * 1e3 << " mm; loop gap max " << worst_loop * 1e9
            << " nm; tip vs forward(qpos) max " << worst_tip * 1e9 << " nm\n";
  EXPECT_NEAR(plant.time_s(), 2.0, 1e-9);
  EXPECT_LT(x_lo, -8e-3);
  EXPECT_GT(x_hi, 8e-3);
  EXPECT_LT(y_lo, -8e-3);
  EXPECT_GT(y_hi, 8e-3);
  EXPECT_LT(worst_loop, 1e-6);
  EXPECT_LT(worst_tip, 1e-6);
}

TEST(MujocoPantograph, WithoutTorqueItStaysAtRest) {
  MujocoPlant plant(config());
  plant.set_joint_damping(0, 1e-3);
  plant.set_joint_damping(1, 1e-3);
  const double zero[2] = {0.0, 0.0};
  for (int k = 0; k < 1000; ++k) ASSERT_EQ(plant.advance(zero), MujocoStepStatus::ok);
  EXPECT_NEAR(plant.joint_angle_rad(0), kCentreTheta_rad, 1e-12);
  EXPECT_NEAR(plant.joint_angle_rad(1), kCentreTheta_rad, 1e-12);
  EXPECT_NEAR(plant.joint_velocity_rad_s(0), 0.0, 1e-12);
  EXPECT_NEAR(plant.joint_velocity_rad_s(1), 0.0, 1e-12);
}

// ∂(θ1, ψ2, θ5, ψ3)/∂(θ1, θ5) at q, by central differences of pose()
// (h = 1e-6 rad: truncation ~1e-12, rounding ~1e-10), in MuJoCo's qpos order.
Eigen::Matrix<double, 4, 2> passive_jacobian(const PantographAngles& q) {
  constexpr double h = 1e-6;
  Eigen::Matrix<double, 4, 2> s = Eigen::Matrix<double, 4, 2>::Zero();
  s(0, 0) = s(2, 1) = 1.0;
  for (int c = 0; c < 2; ++c) {
    PantographAngles up = q, down = q;
    (c == 0 ? up.theta1_rad : up.theta5_rad) += h;
    (c == 0 ? down.theta1_rad : down.theta5_rad) -= h;
    const PantographPose pu = pose(PantographGeometry{}, up).value();
    const PantographPose pd = pose(PantographGeometry{}, down).value();
    s(1, c) = (pu.psi2_rad - pd.psi2_rad) / (2 * h);
    s(3, c) = (pu.psi3_rad - pd.psi3_rad) / (2 * h);
  }
  return s;
}

TEST(MujocoPantograph, FromRestTheMotorsAccelerateAsTheReducedInertiaSays) {
  // The closed chain with q = q(θ1, θ5): from rest, q̇ = 0 kills every
  // velocity term, so θ̈ = M_r⁻¹ τ with M_r = Sᵀ M S, M = MuJoCo's joint-space
  // inertia of the open tree (mj_fullM, armature included), S the passive
  // angles' Jacobian from the kinematics. After T = 5 ms of constant torque,
  // Δθ = ½ θ̈ T² up to the loop constraint's settling (time constant 1 ms)
  // and O(T²) terms of the motion itself.
  MujocoPlant plant(config());
  const mjModel* m = plant.model();
  Eigen::Matrix4d full;
  std::vector<mjtNum> dense(static_cast<std::size_t>(m->nv * m->nv));
  mj_fullM(m, dense.data(), plant.data()->qM);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) full(r, c) = dense[static_cast<std::size_t>(r * 4 + c)];
  const Eigen::Matrix<double, 4, 2> s = passive_jacobian({kCentreTheta_rad, kCentreTheta_rad});
  const Eigen::Matrix2d reduced = s.transpose() * full * s;
  const Eigen::Vector2d tau(2e-4, -1e-4);
  const Eigen::Vector2d expected = reduced.inverse() * tau;

  const double torques[2] = {tau(0), tau(1)};
  for (int k = 0; k < 5; ++k) ASSERT_EQ(plant.advance(torques), MujocoStepStatus::ok);
  const double t = plant.time_s();
  Eigen::Vector2d measured;
  for (std::size_t i = 0; i < 2; ++i) {
    measured(static_cast<int>(i)) = 2.0 * (plant.joint_angle_rad(i) - kCentreTheta_rad) / (t * t);
  }
  const double error = (measured - expected).norm() / expected.norm();
  std::cout << "M_r = [" << reduced(0, 0) << ", " << reduced(0, 1) << "; " << reduced(1, 0) << ", "
            << reduced(1, 1) << "] kg·m²; θ̈ expected (" << expected.transpose()
            << ") rad/s², measured (" << measured.transpose() << "), relative error " << error
            << "\n";
  EXPECT_LT(error, 1e-4);
}

// Kinetic energy ½ q̇ᵀ M(q) q̇ of the plant's state (J), on a scratch mjData.
double kinetic_energy(const MujocoPlant& plant, mjData* scratch) {
  const mjModel* m = plant.model();
  std::copy_n(plant.data()->qpos, m->nq, scratch->qpos);
  std::copy_n(plant.data()->qvel, m->nv, scratch->qvel);
  mj_forward(m, scratch);
  std::vector<mjtNum> mv(static_cast<std::size_t>(m->nv));
  mj_mulM(m, scratch, mv.data(), scratch->qvel);
  return 0.5 * mju_dot(mv.data(), scratch->qvel, m->nv);
}

TEST(MujocoPantograph, TheMotorsWorkGoesIntoKineticEnergyAndDamping) {
  // Torques held over each 0.1 ms step do the work τ·Δθ exactly; the joint
  // dampers dissipate ∫ b θ̇² dt (trapezoidal rule per step). The balance
  // W = E_kin + D holds up to the loop constraint's own (soft) work and the
  // quadrature, over 1 s of swept motion.
  MujocoPlant plant(config(1e-4, 1));
  const double b = 2e-4;
  plant.set_joint_damping(0, b);
  plant.set_joint_damping(1, b);
  mjData* scratch = mj_makeData(plant.model());
  double work = 0.0, dissipated = 0.0;
  for (int k = 0; k < 10000; ++k) {
    const std::array<double, 2> tau = sweep_torques(plant);
    const double before[2] = {plant.joint_angle_rad(0), plant.joint_angle_rad(1)};
    const double v0[2] = {plant.joint_velocity_rad_s(0), plant.joint_velocity_rad_s(1)};
    ASSERT_EQ(plant.advance(tau.data()), MujocoStepStatus::ok);
    for (std::size_t i = 0; i < 2; ++i) {
      const double v1 = plant.joint_velocity_rad_s(i);
      work += tau[i] * (plant.joint_angle_rad(i) - before[i]);
      dissipated += b * 0.5 * (v0[i] * v0[i] + v1 * v1) * plant.period_s();
    }
  }
  const double kinetic = kinetic_energy(plant, scratch);
  mj_deleteData(scratch);
  const double residual = (work - kinetic - dissipated) / work;
  std::cout << "energy over 1 s: work " << work * 1e6 << " µJ = kinetic " << kinetic * 1e6
            << " µJ + damping " << dissipated * 1e6 << " µJ, residual " << residual * 100
            << " % of the work\n";
  EXPECT_GT(dissipated, 0.2 * work);
  EXPECT_LT(std::abs(residual), 1e-4);
}

TEST(MujocoPantograph, ATipForceBalancedByJacobianTransposeTorquesHoldsStill) {
  // Statics, τ = Jᵀ F (eq. 49–55's Jacobian): the tip force acts at P4 and the
  // torques are the generalised forces of θ1, θ5, so τ = −Jᵀ F holds the
  // mechanism where it is, up to the loop constraint's settling under load.
  MujocoPlant plant(config());
  const Eigen::Matrix2d j =
      tip_jacobian(PantographGeometry{}, {kCentreTheta_rad, kCentreTheta_rad}).value();
  const Eigen::Vector2d f(0.5, -0.8);
  const Eigen::Vector2d tau = -j.transpose() * f;
  plant.set_tip_force(f(0), f(1));
  const double torques[2] = {tau(0), tau(1)};
  for (int k = 0; k < 500; ++k) ASSERT_EQ(plant.advance(torques), MujocoStepStatus::ok);
  const PlanarPoint tip = plant.tip();
  std::cout << "0.94 N at the tip against −Jᵀ F for 0.5 s: tip moved "
            << std::hypot(tip.x_m, tip.y_m - (-69.17185750503863e-3)) * 1e9 << " nm, loop gap "
            << plant.loop_closure_violation_m() * 1e9 << " nm\n";
  EXPECT_LT(std::hypot(tip.x_m, tip.y_m - (-69.17185750503863e-3)), 10e-9);
  // Unbalanced, the same force moves the tip along it.
  plant.reset();
  plant.set_tip_force(f(0), f(1));
  const double zero[2] = {0.0, 0.0};
  for (int k = 0; k < 5; ++k) ASSERT_EQ(plant.advance(zero), MujocoStepStatus::ok);
  const Eigen::Vector2d moved(plant.tip().x_m, plant.tip().y_m + 69.17185750503863e-3);
  EXPECT_GT(moved.dot(f), 0.5 * moved.norm() * f.norm());
}

TEST(MujocoPantograph, TheWallStopsTheTipAtItsFaceOnceEnabled) {
  // models/pantograph.xml's wall: face at y = −75 mm, contact off until its
  // conaffinity is 2; the tip sphere (r = 1 mm) then rests on it with P4 at
  // −74 mm less MuJoCo's default contact softness. 0.2 N pushes the tip
  // down (−y) against joint damping for 0.5 s, with the wall off and on.
  std::array<char, 1024> error{};
  mjModel* m = mj_loadXML(model_path().c_str(), nullptr, error.data(), 1024);
  ASSERT_NE(m, nullptr) << error.data();
  const int wall = mj_name2id(m, mjOBJ_GEOM, "wall");
  const int tip = mj_name2id(m, mjOBJ_SITE, "tip");
  ASSERT_GE(wall, 0);
  for (int dof = 0; dof < m->nv; ++dof) m->dof_damping[dof] = 2e-3;
  double lowest_y[2] = {0.0, 0.0};
  for (int enabled = 0; enabled < 2; ++enabled) {
    m->geom_conaffinity[wall] = enabled != 0 ? 2 : 0;
    mjData* d = mj_makeData(m);
    d->xfrc_applied[6 * m->site_bodyid[tip] + 1] = -0.2;
    for (int k = 0; k < 5000; ++k) mj_step(m, d);
    mj_kinematics(m, d);
    lowest_y[enabled] = d->site_xpos[3 * tip + 1];
    mj_deleteData(d);
  }
  mj_deleteModel(m);
  std::cout << "tip after 0.5 s at 0.2 N: wall off y = " << lowest_y[0] * 1e3
            << " mm, wall on y = " << lowest_y[1] * 1e3 << " mm\n";
  EXPECT_LT(lowest_y[0], -76e-3);
  EXPECT_LT(lowest_y[1], -74e-3);
  EXPECT_GT(lowest_y[1], -75e-3);
}

// ------------------------------------------------------------------ determinism

TEST(MujocoPantograph, TheSameTorquesGiveBitIdenticalRuns) {
  MujocoPlant a(config()), b(config());
  teleop::test::expect_bit_identical_runs(a, b, 500, [](MujocoPlant& plant, int k) {
    const std::array<double, 2> tau = sweep_torques(plant);
    plant.set_tip_force(0.01 * std::sin(k * 0.01), 0.0);
    EXPECT_EQ(plant.advance(tau.data()), MujocoStepStatus::ok);
  });
}

// ------------------------------------------------------------------ bad input

TEST(MujocoPlantSetup, AMissingFileIsNamed) {
  MujocoPlantConfig c = config();
  c.model_path = "/nonexistent/pantograph.xml";
  expect_one_line_containing(thrown_by(c),
                             {"model_path: no such file: /nonexistent/pantograph.xml"});
}

TEST(MujocoPlantSetup, MuJoCosParserMessageIsPassedOn) {
  teleop::test::TempDir dir("mujoco-plant");
  const std::string mismatched = (dir / "mismatched.xml").string();
  std::ofstream(mismatched)
      << "<mujoco>\n  <worldbody>\n    <body name=\"a\">\n  </worldbody>\n</mujoco>\n";
  MujocoPlantConfig c = config();
  c.model_path = mismatched;
  expect_one_line_containing(thrown_by(c), {"model_path: MuJoCo cannot load " + mismatched + ": ",
                                            "XML_ERROR_MISMATCHED_ELEMENT", "Line number=3"});

  const std::string schema = (dir / "schema.xml").string();
  std::ofstream(schema)
      << "<mujoco>\n  <worldbody>\n    <body><joint bogus=\"1\"/><geom size=\"0.1\"/></body>\n"
         "  </worldbody>\n</mujoco>\n";
  c.model_path = schema;
  expect_one_line_containing(thrown_by(c),
                             {"unrecognized attribute: 'bogus'; Element 'joint', line 3"});
}

TEST(MujocoPlantSetup, ActuatorMappingErrorsNameTheBinding) {
  MujocoPlantConfig c = config();
  c.actuators = {{"motor1", 0}, {"motor3", 1}};
  expect_one_line_containing(thrown_by(c),
                             {"actuators[1].actuator: \"motor3\" is not an actuator of " +
                              model_path() + " (it has motor1, motor2)"});
  c.actuators = {{"motor1", 0}, {"motor1", 1}};
  expect_one_line_containing(
      thrown_by(c), {"actuators[1].actuator: \"motor1\" is mapped twice (also actuators[0])"});
  c.actuators = {{"motor1", 1}, {"motor2", 1}};
  expect_one_line_containing(thrown_by(c),
                             {"actuators[1].manipulator: 1 is mapped twice (also actuators[0])"});
  c.actuators = {{"motor1", 0}, {"motor2", 2}};
  expect_one_line_containing(
      thrown_by(c), {"actuators[1].manipulator: expected an index < 2 (one per binding), got 2"});
  c.actuators = {};
  expect_one_line_containing(thrown_by(c), {"actuators: expected at least one actuator binding"});
}

TEST(MujocoPlantSetup, ThePeriodMustBeWholeSubsteps) {
  expect_one_line_containing(
      thrown_by(config(1e-3, 5)),
      {"period_s: expected substeps × timestep = 5 × 1e-04 s = 5e-04 s (", "), got 0.001"});
  expect_one_line_containing(thrown_by(config(1e-3, 0)),
                             {"substeps: expected an integer ≥ 1, got 0"});
}

TEST(MujocoPlantSetup, AModelWithoutThePantographsNamesIsRefused) {
  teleop::test::TempDir dir("mujoco-plant");
  const std::string path = (dir / "pendulum.xml").string();
  std::ofstream(path)
      << "<mujoco><option timestep=\"1e-4\"/><worldbody><body><joint name=\"j\"/><geom size=\"0.1\"/></body>"
         "</worldbody><actuator><motor name=\"motor1\" joint=\"j\"/></actuator></mujoco>\n";
  MujocoPlantConfig c = config();
  c.model_path = path;
  c.actuators = {{"motor1", 0}};
  expect_one_line_containing(thrown_by(c), {path + ": the model has no joint named theta1"});
}

TEST(MujocoPlantSetup, AnUnassemblableStartIsRefused) {
  MujocoPlant plant(config());
  // θ1 = θ5 = 0: the elbows 110 mm apart, beyond a2 + a3 = 96 mm.
  try {
    plant.set_start({0.0, 0.0});
    FAIL() << "no throw";
  } catch (const MujocoPlantError& e) {
    expect_one_line_containing(e.what(),
                               {"start: the loop cannot close at theta1 = 0 rad, theta5 = 0 rad"});
  }
  // The plant keeps its previous start.
  EXPECT_EQ(plant.joint_angle_rad(0), kCentreTheta_rad);
}

TEST(MujocoPlantSetup, ParameterSettersCheckIndexAndValue) {
  MujocoPlant plant(config());
  try {
    plant.set_joint_damping(2, 0.0);
    FAIL() << "no throw";
  } catch (const MujocoPlantError& e) {
    EXPECT_STREQ(e.what(), "joint_damping: expected a manipulator index < 2, got 2");
  }
  try {
    plant.set_joint_friction_loss(1, -1.0);
    FAIL() << "no throw";
  } catch (const MujocoPlantError& e) {
    EXPECT_STREQ(e.what(), "joint_friction_loss[1]: expected a finite number ≥ 0, got -1");
  }
  EXPECT_THROW(plant.set_armature(0, NAN), MujocoPlantError);
  // Armature: the joint's diagonal of M grows by the change.
  const mjModel* m = plant.model();
  std::vector<mjtNum> before(16), after(16);
  mj_fullM(m, before.data(), plant.data()->qM);
  plant.set_armature(0, 1e-3);
  mj_fullM(m, after.data(), plant.data()->qM);
  EXPECT_NEAR(after[0] - before[0], 1e-3 - 6.5e-7, 1e-15);
  EXPECT_EQ(after[5], before[5]);
  plant.set_joint_friction_loss(0, 1e-3);
  EXPECT_EQ(plant.model()->dof_frictionloss[plant.model()->jnt_dofadr[0]], 1e-3);
}

// ------------------------------------------------------------------ real time

TEST(MujocoPantograph, AdvanceAllocatesNothing) {
  MujocoPlant plant(config());
  // The counter sees MuJoCo's allocations, or the zero below means nothing.
  ASSERT_GT(all_allocations_during([&] { mj_deleteData(mj_makeData(plant.model())); }), 0);
  const double tau[2] = {1e-4, -1e-4};
  plant.advance(tau);  // warm-up
  plant.set_joint_friction_loss(0, 1e-5);
  const long n = all_allocations_during([&] {
    for (int k = 0; k < 1000; ++k) {
      plant.set_tip_force(0.01, -0.02);
      plant.advance(tau);
      (void)plant.loop_closure_violation_m();
      (void)plant.tip();
    }
    plant.reset();
  });
  EXPECT_EQ(n, 0);
}

TEST(MujocoPantograph, NonFiniteTorquesAreHeldAtZero) {
  MujocoPlant plant(config());
  const double tau[2] = {NAN, 0.0};
  EXPECT_EQ(plant.advance(tau), MujocoStepStatus::non_finite_torque);
  EXPECT_EQ(plant.joint_angle_rad(0), kCentreTheta_rad);
}

TEST(MujocoPantograph, CostPerPeriod) {
  MujocoPlant plant(config());
  constexpr int kPeriods = 2000;
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < kPeriods; ++k) {
    const std::array<double, 2> tau = sweep_torques(plant);
    plant.advance(tau.data());
  }
  const std::chrono::duration<double, std::micro> spent = std::chrono::steady_clock::now() - start;
  std::cout << "cost per 1 ms period (10 RK4 substeps of 0.1 ms): " << spent.count() / kPeriods
            << " µs\n";
}

}  // namespace
