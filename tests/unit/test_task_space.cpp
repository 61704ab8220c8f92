// Task-space loads on a planar tip (control/task_space.hpp): the hand and the
// wall against their closed forms, the pantograph's tip velocity and joint
// torques against the kinematics, and the MuJoCo joint plant that applies
// them every substep (one or several mechanisms, its setup errors).
#include "teleop/control/task_space.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <iostream>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <mujoco/mujoco.h>

#include "mujoco_test.hpp"
#include "teleop/control/mujoco_plant.hpp"

using namespace teleop::control;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
// The scenarios' start: the dexterous centre, tip (0, −69.17185750503863) mm.
constexpr double kCentreTheta_rad = 1.0774964670;
constexpr double kCentreY_m = -69.17185750503863e-3;
// The scenarios' drive: rotor inertia and joint damping of each motor.
constexpr double kArmature_kg_m2 = 6.5e-7;
constexpr double kDamping_Nms_per_rad = 1e-5;
constexpr double kTorqueConstant_Nm_per_A = 0.02;

double norm(PlanarForce f) { return std::hypot(f.x_N, f.y_N); }

void expect_zero(const TipForces& f) {
  EXPECT_EQ(f.f_op.x_N, 0.0);
  EXPECT_EQ(f.f_op.y_N, 0.0);
  EXPECT_EQ(f.f_env.x_N, 0.0);
  EXPECT_EQ(f.f_env.y_N, 0.0);
  EXPECT_FALSE(f.contact);
  EXPECT_FALSE(f.penetration);
}

// ------------------------------------------------------------------ the hand

// x_h = 2 mm + 5 mm sin(3 t + 0.4), y_h = −70 mm + 4 mm sin(5 t).
TipOperator sine_hand(double stiffness, double damping) {
  return {stiffness, damping, sine_signal(2e-3, 5e-3, 3.0, 0.4), sine_signal(-70e-3, 4e-3, 5.0)};
}

TEST(TipForces, TheHandIsASpringDamperToItsMovingTarget) {
  // F_op = C_h (p_h − p) + D_h (ṗ_h − ṗ) with p_h(t) and ṗ_h(t) of the sines
  // in closed form; the spring and the damper apart show each term.
  const struct {
    double t;
    TipState s;
  } cases[] = {{0.0, {{0.0, -0.069}, {0.0, 0.0}}},
               {0.37, {{1e-3, -0.072}, {0.05, -0.02}}},
               {1.9, {{-4e-3, -0.065}, {-0.1, 0.3}}}};
  for (const auto& c : cases) {
    const double xh = 2e-3 + 5e-3 * std::sin(3.0 * c.t + 0.4);
    const double yh = -70e-3 + 4e-3 * std::sin(5.0 * c.t);
    const double vxh = 15e-3 * std::cos(3.0 * c.t + 0.4);
    const double vyh = 20e-3 * std::cos(5.0 * c.t);
    const TipForces spring = tip_forces({sine_hand(300.0, 0.0), {}}, c.t, c.s);
    EXPECT_NEAR(spring.hand.x_m, xh, 1e-16) << c.t;
    EXPECT_NEAR(spring.hand.y_m, yh, 1e-16) << c.t;
    EXPECT_NEAR(spring.f_op.x_N, 300.0 * (xh - c.s.p.x_m), 1e-14) << c.t;
    EXPECT_NEAR(spring.f_op.y_N, 300.0 * (yh - c.s.p.y_m), 1e-14) << c.t;
    const TipForces damper = tip_forces({sine_hand(0.0, 2.5), {}}, c.t, c.s);
    EXPECT_NEAR(damper.f_op.x_N, 2.5 * (vxh - c.s.v.x_m_s), 1e-15) << c.t;
    EXPECT_NEAR(damper.f_op.y_N, 2.5 * (vyh - c.s.v.y_m_s), 1e-15) << c.t;
    const TipForces both = tip_forces({sine_hand(300.0, 2.5), {}}, c.t, c.s);
    EXPECT_NEAR(both.f_op.x_N, spring.f_op.x_N + damper.f_op.x_N, 1e-14) << c.t;
    EXPECT_NEAR(both.f_op.y_N, spring.f_op.y_N + damper.f_op.y_N, 1e-14) << c.t;
    // No wall: nothing from the environment.
    EXPECT_EQ(both.f_env.x_N, 0.0);
    EXPECT_EQ(both.f_env.y_N, 0.0);
    EXPECT_FALSE(both.contact || both.penetration);
  }
}

// ------------------------------------------------------------------ the wall

// A face at y = −1/16 m with its free space above (+y); binary fractions
// make δ and K δ exact.
TipWall floor_wall(double stiffness, double damping) {
  return {stiffness, damping, {0.0, -0.0625}, 0.0, 1.0};
}

TEST(TipForces, OutsideTheWallThereIsNoForceAndNoPenetration) {
  const TipLoads loads{{}, floor_wall(1024.0, 10.0)};
  // Above the face, moving toward it; and exactly on it (δ = 0), at rest.
  expect_zero(tip_forces(loads, 0.0, {{0.003, -0.0600}, {0.0, -0.5}}));
  expect_zero(tip_forces(loads, 0.0, {{0.003, -0.0625}, {0.0, 0.0}}));
}

TEST(TipForces, InsideTheWallAtRestItPushesKDeltaAlongTheNormal) {
  // δ = −1/16 + 9/128 = 1/128 m: 1024 N/m × δ = 8 N along +y, whatever x.
  const TipForces f = tip_forces({{}, floor_wall(1024.0, 10.0)}, 0.0, {{0.01, -0.0703125}, {}});
  EXPECT_EQ(f.f_env.x_N, 0.0);
  EXPECT_EQ(f.f_env.y_N, 8.0);
  EXPECT_TRUE(f.contact);
  EXPECT_TRUE(f.penetration);
  // Moving in at 0.1 m/s adds the damper's 10 N·s/m × 0.1 m/s = 1 N.
  const TipForces in =
      tip_forces({{}, floor_wall(1024.0, 10.0)}, 0.0, {{0.01, -0.0703125}, {0.0, -0.1}});
  EXPECT_NEAR(in.f_env.y_N, 9.0, 1e-14);
}

TEST(TipForces, AnObliqueWallPushesAlongItsNormalOnly) {
  // n = (1, 1)/√2, the tip 2 mm inside along −n: K δ = 500 N/m × 2 mm = 1 N
  // along n. Sliding along the face (ṗ ⊥ n) leaves the damper out of it.
  const double c = 1.0 / std::sqrt(2.0);
  const TipWall wall{500.0, 20.0, {0.01, -0.07}, c, c};
  const TipState inside{{0.01 - 2e-3 * c, -0.07 - 2e-3 * c}, {0.3 * c, -0.3 * c}};
  const TipForces f = tip_forces({{}, wall}, 0.0, inside);
  EXPECT_NEAR(f.f_env.x_N, c, 1e-14);
  EXPECT_NEAR(f.f_env.y_N, c, 1e-14);
  EXPECT_NEAR(f.f_env.x_N * c - f.f_env.y_N * c, 0.0, 1e-15);  // no tangential part
  EXPECT_TRUE(f.contact);
}

TEST(TipForces, MovingOutFastThePenetratedWallDoesNotPull) {
  // C_e δ + D_e δ̇ = 1024 × 1/128 − 10 × 1 = −2 N < 0: the damper would pull,
  // so the wall gives nothing, penetrated but out of contact.
  const TipForces f =
      tip_forces({{}, floor_wall(1024.0, 10.0)}, 0.0, {{0.0, -0.0703125}, {0.0, 1.0}});
  EXPECT_EQ(f.f_env.x_N, 0.0);
  EXPECT_EQ(f.f_env.y_N, 0.0);
  EXPECT_TRUE(f.penetration);
  EXPECT_FALSE(f.contact);
}

TEST(TipForces, ANonFiniteStateOrTimeGivesZeroForces) {
  const TipLoads loads{sine_hand(300.0, 2.5), floor_wall(1024.0, 10.0)};
  const TipState inside{{0.0, -0.0703125}, {0.0, 0.0}};
  ASSERT_TRUE(tip_forces(loads, 0.0, inside).contact);
  TipState s = inside;
  s.p.x_m = kNaN;
  expect_zero(tip_forces(loads, 0.0, s));
  s = inside;
  s.v.y_m_s = kInf;
  expect_zero(tip_forces(loads, 0.0, s));
  expect_zero(tip_forces(loads, kNaN, inside));
}

TEST(TipForces, TheTotalIsTheHandPlusTheWall) {
  const TipForces f = tip_forces({sine_hand(300.0, 2.5), floor_wall(1024.0, 10.0)}, 0.2,
                                 {{1e-3, -0.0703125}, {0.02, -0.01}});
  ASSERT_TRUE(f.contact);
  EXPECT_EQ(f.total().x_N, f.f_op.x_N + f.f_env.x_N);
  EXPECT_EQ(f.total().y_N, f.f_op.y_N + f.f_env.y_N);
}

// ------------------------------------------------------------------ pantograph maps

// Points of the dexterous square (±10 mm about the centre) and a joint rate.
std::vector<PantographAngles> dexterous_points() {
  std::vector<PantographAngles> out;
  for (const PlanarPoint p : {PlanarPoint{0.0, kCentreY_m}, PlanarPoint{-8e-3, -77e-3},
                              PlanarPoint{9e-3, -61e-3}, PlanarPoint{5e-3, -75e-3}}) {
    out.push_back(inverse(PantographGeometry{}, p).value());
  }
  return out;
}
constexpr std::array<double, 2> kQdot{0.7, -1.3};

TEST(PantographTipState, TheVelocityIsTheDerivativeOfForwardAlongTheMotion) {
  // ṗ = d/dh forward(q + h q̇) at h = 0, by central differences (h = 1e-6 s:
  // truncation ~1e-12, rounding ~1e-10 of |ṗ|).
  const PantographGeometry g;
  constexpr double h = 1e-6;
  for (const PantographAngles& q : dexterous_points()) {
    const TipState s = pantograph_tip_state(g, q, kQdot).value();
    const PlanarPoint p = forward(g, q).value();
    EXPECT_EQ(s.p.x_m, p.x_m);
    EXPECT_EQ(s.p.y_m, p.y_m);
    const PlanarPoint up =
        forward(g, {q.theta1_rad + h * kQdot[0], q.theta5_rad + h * kQdot[1]}).value();
    const PlanarPoint down =
        forward(g, {q.theta1_rad - h * kQdot[0], q.theta5_rad - h * kQdot[1]}).value();
    const double dx = (up.x_m - down.x_m) / (2 * h), dy = (up.y_m - down.y_m) / (2 * h);
    const double speed = std::hypot(s.v.x_m_s, s.v.y_m_s);
    EXPECT_GT(speed, 0.01);
    EXPECT_LT(std::hypot(s.v.x_m_s - dx, s.v.y_m_s - dy), 1e-7 * speed);
  }
  // Where the loop cannot close there is no tip.
  EXPECT_FALSE(pantograph_tip_state(g, {0.0, 0.0}, kQdot));
}

TEST(PantographJointTorques, AreJacobianTransposeForceAndDoTheTipsWork) {
  // τ = Jᵀ F, so the motors' power τ·q̇ is the force's power F·ṗ (virtual work).
  const PantographGeometry g;
  const PlanarForce f{0.6, -1.1};
  for (const PantographAngles& q : dexterous_points()) {
    const Eigen::Matrix2d j = tip_jacobian(g, q).value();
    const std::array<double, 2> tau = pantograph_joint_torques(g, q, f);
    const Eigen::Vector2d expected = j.transpose() * Eigen::Vector2d(f.x_N, f.y_N);
    EXPECT_NEAR(tau[0], expected(0), 1e-15);
    EXPECT_NEAR(tau[1], expected(1), 1e-15);
    const TipState s = pantograph_tip_state(g, q, kQdot).value();
    const double motor_power = tau[0] * kQdot[0] + tau[1] * kQdot[1];
    const double tip_power = f.x_N * s.v.x_m_s + f.y_N * s.v.y_m_s;
    EXPECT_NEAR(motor_power, tip_power, 1e-12 * std::abs(tip_power));
  }
  // No Jacobian, or no finite force: no torques.
  const std::array<double, 2> none = pantograph_joint_torques(g, {0.0, 0.0}, f);
  EXPECT_EQ(none[0], 0.0);
  EXPECT_EQ(none[1], 0.0);
  const std::array<double, 2> nan = pantograph_joint_torques(g, dexterous_points()[0], {kNaN, 1.0});
  EXPECT_EQ(nan[0], 0.0);
  EXPECT_EQ(nan[1], 0.0);
}

// ------------------------------------------------------------------ MuJoCo joint plant

std::string model_path() { return std::string(TELEOP_SOURCE_DIR) + "/models/pantograph.xml"; }

MujocoJoint joint(const char* actuator, std::size_t mechanism) {
  MujocoJoint j;
  j.actuator = actuator;
  j.torque_constant_Nm_per_A = kTorqueConstant_Nm_per_A;
  j.damping_Nms_per_rad = kDamping_Nms_per_rad;
  j.armature_kg_m2 = kArmature_kg_m2;
  j.initial_angle_rad = kCentreTheta_rad;
  j.mechanism = mechanism;
  return j;
}

// One pantograph with the given loads, motor1 then motor2 (1 ms, 10 substeps).
MujocoJointPlantConfig one_pantograph(const TipLoads& loads) {
  return {{{"pantograph", model_path(), {}, loads}},
          {joint("motor1", 0), joint("motor2", 0)},
          1e-3,
          10,
          {}};
}

// Two pantographs, joints 0, 1 on mechanism 0 and 2, 3 on mechanism 1.
MujocoJointPlantConfig two_pantographs(const TipLoads& loads0, const TipLoads& loads1) {
  return {{{"master", model_path(), {}, loads0}, {"slave", model_path(), {}, loads1}},
          {joint("motor1", 0), joint("motor2", 0), joint("motor1", 1), joint("motor2", 1)},
          1e-3,
          10,
          {}};
}

// The hand holds the tip at (0, y_h) below a wall whose face is y = y_w.
constexpr double kHandK = 200.0, kHandD = 4.0, kHandY = -78e-3;
constexpr double kWallK = 600.0, kWallD = 4.0, kWallY = -72e-3;

TipLoads hand_below_wall() {
  return {TipOperator{kHandK, kHandD, constant_signal(0.0), constant_signal(kHandY)},
          TipWall{kWallK, kWallD, {0.0, kWallY}, 0.0, 1.0}};
}

TEST(MujocoJointPlantLoads, AHandPressingIntoAWallSettlesAtTheSeriesSpringEquilibrium) {
  // Two springs on the tip along y, the hand's C_h to y_h and the wall's
  // C_e to its face: F_op + F_env = 0 at y* = (C_h y_h + C_e y_w)/(C_h + C_e)
  // = (200 × −78 + 600 × −72)/800 mm = −73.5 mm, x* = 0. With a tip mass of
  // some 50 g the dampers give ζ ≈ 0.6 in x and y: 2 s settles it many
  // times over.
  MujocoJointPlant plant(one_pantograph(hand_below_wall()));
  const double zero[2] = {0.0, 0.0};
  double worst_loop = 0.0, lowest = 0.0;
  for (int k = 0; k < 2000; ++k) {
    plant.advance(k * 1e-3, zero);
    worst_loop = std::max(worst_loop, plant.mechanism().loop_closure_violation_m());
    lowest = std::min(lowest, plant.mechanism().tip_state()->p.y_m);
  }
  const double expected_y = (kHandK * kHandY + kWallK * kWallY) / (kHandK + kWallK);
  const TipState s = plant.mechanism().tip_state().value();
  const TipForces f = plant.tip_forces_at(0, 2.0);
  std::cout << "hand into wall: y* = " << expected_y * 1e3
            << " mm; MuJoCo y − y* = " << (s.p.y_m - expected_y) * 1e9
            << " nm, x = " << s.p.x_m * 1e9 << " nm (lowest y " << lowest * 1e3
            << " mm); F_env = " << f.f_env.y_N << " N, |F_op + F_env| = " << norm(f.total())
            << " N, truth f_ext = (" << plant.truth(0, 2.0).f_ext_N << ", "
            << plant.truth(1, 2.0).f_ext_N << ") N·m; loop gap max " << worst_loop * 1e9 << " nm\n";
  EXPECT_EQ(plant.diverged_periods(), 0u);
  EXPECT_NEAR(s.p.y_m, expected_y, 1e-6);
  EXPECT_NEAR(s.p.x_m, 0.0, 1e-6);
  EXPECT_NEAR(plant.mechanism().tip().y_m, expected_y, 1e-6);
  // The wall carries C_e (y_w − y*) = 0.9 N, the hand as much the other way.
  EXPECT_TRUE(f.contact);
  EXPECT_NEAR(f.f_env.y_N, kWallK * (kWallY - expected_y), 1e-6);
  EXPECT_NEAR(f.f_op.y_N, -f.f_env.y_N, 1e-9);
  EXPECT_LT(norm(f.total()), 1e-9);
  EXPECT_LT(std::abs(plant.truth(0, 2.0).f_ext_N), 1e-10);
  EXPECT_LT(std::abs(plant.truth(1, 2.0).f_ext_N), 1e-10);
  EXPECT_LT(worst_loop, 1e-6);
}

// Currents that swing the tip about: joint i gets 10 mA sin(2π (3 + i) t).
std::vector<double> swing_currents(std::size_t n, double t) {
  std::vector<double> c(n);
  for (std::size_t i = 0; i < n; ++i) {
    c[i] = 0.01 * std::sin(2.0 * std::numbers::pi * (3.0 + static_cast<double>(i)) * t);
  }
  return c;
}

TEST(MujocoJointPlantLoads, TheTruthsExternalTorqueIsJacobianTransposeOfTheTipLoads) {
  // motor2 first: joint 0 drives θ5, joint 1 θ1, so the component is picked
  // by the joint's motor, not its index.
  MujocoJointPlantConfig c = one_pantograph({sine_hand(150.0, 1.0), floor_wall(800.0, 2.0)});
  c.mechanisms[0].loads.wall->point = {0.0, -64e-3};
  std::swap(c.joints[0], c.joints[1]);
  MujocoJointPlant plant(c);
  ASSERT_TRUE(plant.drives_theta5(0));
  ASSERT_FALSE(plant.drives_theta5(1));
  for (int k = 0; k < 300; ++k) plant.advance(k * 1e-3, swing_currents(2, k * 1e-3).data());
  const double t = 0.3;
  const TipState s = plant.mechanism().tip_state().value();
  const TipForces f = plant.tip_forces_at(0, t);
  EXPECT_GT(std::hypot(s.v.x_m_s, s.v.y_m_s), 1e-3);  // in motion
  std::cout << "in motion at t = 0.3 s: tip (" << s.p.x_m * 1e3 << ", " << s.p.y_m * 1e3
            << ") mm, F_op = (" << f.f_op.x_N << ", " << f.f_op.y_N << ") N, F_env = ("
            << f.f_env.x_N << ", " << f.f_env.y_N << ") N, truth f_ext = ("
            << plant.truth(0, t).f_ext_N << ", " << plant.truth(1, t).f_ext_N << ") N·m\n";
  EXPECT_GT(norm(f.f_op), 0.02);
  EXPECT_TRUE(f.contact);
  const std::array<double, 2> tau =
      pantograph_joint_torques(PantographGeometry{}, plant.mechanism().motor_angles(), f.total());
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(plant.truth(i, t).f_ext_N, tau[plant.drives_theta5(i) ? 1 : 0]) << i;
    EXPECT_EQ(plant.truth(i, t).x_m, plant.mechanism().joint_angle_rad(i)) << i;
  }
  EXPECT_NE(tau[0], tau[1]);
}

TEST(MujocoJointPlantLoads, AnOperatorPullsTheTipFromRestAlongItsForce) {
  // The hand 3 mm to the right and 3 mm above the tip at rest: 100 N/m ×
  // 4.24 mm = 0.42 N along (1, 1)/√2. Over the first 1 ms the tip moves by
  // ½ Λ⁻¹ F T², a few µm with a positive component along F (about 2.7 µm
  // in x and 3.1 µm in y: some 55 g and 49 g of tip mass).
  const TipLoads pull{
      TipOperator{100.0, 0.0, constant_signal(3e-3), constant_signal(kCentreY_m + 3e-3)}, {}};
  MujocoJointPlant plant(one_pantograph(pull));
  const PlanarForce f = plant.tip_forces_at(0, 0.0).f_op;
  const PlanarPoint start = plant.mechanism().tip_state()->p;
  const double zero[2] = {0.0, 0.0};
  plant.advance(0.0, zero);
  const PlanarPoint now = plant.mechanism().tip_state()->p;
  const double dx = now.x_m - start.x_m, dy = now.y_m - start.y_m;
  const double along = (dx * f.x_N + dy * f.y_N) / (std::hypot(dx, dy) * norm(f));
  std::cout << "pull from rest: F = (" << f.x_N << ", " << f.y_N << ") N, Δp after 1 ms = ("
            << dx * 1e6 << ", " << dy * 1e6 << ") µm, cos(Δp, F) = " << along << "\n";
  // The start's tip lies within 10 pm of (0, y_c): 100 N/m × 10 pm.
  EXPECT_NEAR(f.x_N, 0.3, 1e-9);
  EXPECT_NEAR(f.y_N, 0.3, 1e-9);
  EXPECT_GT(dx, 0.0);
  EXPECT_GT(dy, 0.0);
  // The tip's inertia at the dexterous centre is nearly isotropic: Δp lies
  // close to F, not only on its side.
  EXPECT_GT(along, 0.9);
}

// qpos and qvel of a MuJoCo plant, for bitwise comparisons.
std::vector<double> state_of(const MujocoPlant& p) {
  const int nq = p.model()->nq, nv = p.model()->nv;
  std::vector<double> s(p.data()->qpos, p.data()->qpos + nq);
  s.insert(s.end(), p.data()->qvel, p.data()->qvel + nv);
  return s;
}

bool bit_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(MujocoJointPlantLoads, WithoutLoadsItIsThePlainPlantBitForBit) {
  // TipLoads{} adds nothing to the tip: the joint plant runs the very
  // MujocoPlant a caller would set up by hand with the same drive.
  MujocoJointPlant joints(one_pantograph(TipLoads{}));
  MujocoPlant plain({model_path(), {{"motor1", 0}, {"motor2", 1}}, 1e-3, 10, {}});
  for (std::size_t i = 0; i < 2; ++i) {
    plain.set_joint_damping(i, kDamping_Nms_per_rad);
    plain.set_armature(i, kArmature_kg_m2);
  }
  plain.set_start({kCentreTheta_rad, kCentreTheta_rad});
  for (int k = 0; k < 200; ++k) {
    const double t = k * 1e-3;
    const std::vector<double> currents = swing_currents(2, t);
    const double torques[2] = {kTorqueConstant_Nm_per_A * currents[0],
                               kTorqueConstant_Nm_per_A * currents[1]};
    joints.advance(t, currents.data());
    plain.advance(torques, t);
    ASSERT_TRUE(bit_equal(state_of(joints.mechanism()), state_of(plain))) << "period " << k;
  }
  EXPECT_NE(plain.joint_angle_rad(0), kCentreTheta_rad);
  EXPECT_EQ(joints.truth(0, 0.2).f_ext_N, 0.0);
  EXPECT_EQ(joints.truth(1, 0.2).f_ext_N, 0.0);
}

TEST(MujocoJointPlantLoads, TwoMechanismsDoNotTouchEachOther) {
  // Currents on mechanism 0's joints only; mechanism 1 carries a wall 5.8 mm
  // below its tip, so nothing acts on it. Each mechanism runs as it would
  // alone, bit for bit, and mechanism 1's angles keep their start's bits:
  // the loop solver leaves it a rate of ~1e-14 rad/s, whose 1e-18 rad per
  // 0.1 ms substep is far below half an ulp of the angle (1.1e-16 rad).
  const TipWall wall{800.0, 2.0, {0.0, -75e-3}, 0.0, 1.0};
  MujocoJointPlant pair(two_pantographs(TipLoads{}, {{}, wall}));
  MujocoJointPlant driven_alone(one_pantograph(TipLoads{}));
  MujocoJointPlant idle_alone(one_pantograph({{}, wall}));
  ASSERT_EQ(pair.mechanisms(), 2u);
  ASSERT_EQ(pair.mechanism_of(2), 1u);
  ASSERT_TRUE(pair.drives_theta5(3));
  const double idle[2] = {0.0, 0.0};
  for (int k = 0; k < 200; ++k) {
    const double t = k * 1e-3;
    const std::vector<double> two = swing_currents(2, t);
    const double four[4] = {two[0], two[1], 0.0, 0.0};
    pair.advance(t, four);
    driven_alone.advance(t, two.data());
    idle_alone.advance(t, idle);
    ASSERT_TRUE(bit_equal(state_of(pair.mechanism(0)), state_of(driven_alone.mechanism())))
        << "period " << k;
    ASSERT_TRUE(bit_equal(state_of(pair.mechanism(1)), state_of(idle_alone.mechanism())))
        << "period " << k;
    ASSERT_EQ(pair.mechanism(1).motor_angles().theta1_rad, kCentreTheta_rad) << "period " << k;
    ASSERT_EQ(pair.mechanism(1).motor_angles().theta5_rad, kCentreTheta_rad) << "period " << k;
  }
  EXPECT_LT(std::abs(pair.truth(2, 0.2).v_m_s), 1e-12);
  EXPECT_LT(std::abs(pair.truth(3, 0.2).v_m_s), 1e-12);
  EXPECT_FALSE(pair.tip_forces_at(1, 0.2).penetration);
  EXPECT_EQ(pair.truth(3, 0.2).f_ext_N, 0.0);
  // Mechanism 0 did move: 10 mA × 0.02 N·m/A for 0.2 s.
  EXPECT_GT(std::abs(pair.mechanism(0).motor_angles().theta1_rad - kCentreTheta_rad), 1e-3);
}

// ------------------------------------------------------------------ bad configs

std::string thrown_by(const MujocoJointPlantConfig& c) {
  return teleop::test::mujoco_error<MujocoJointPlant>(c);
}

void expect_one_line_starting(const std::string& message, const std::string& start) {
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  EXPECT_EQ(message.rfind(start, 0), 0u) << "expected \"" << start << "…\", got: " << message;
}

TEST(MujocoJointPlantSetup, BadConfigsNameTheField) {
  MujocoJointPlantConfig c = two_pantographs({}, {});
  c.mechanisms.clear();
  expect_one_line_starting(thrown_by(c), "mechanisms: expected at least one mechanism, got none");

  c = two_pantographs({}, {});
  c.joints[2].mechanism = 2;
  expect_one_line_starting(thrown_by(c), "joints[2].mechanism: expected an index < 2, got 2");

  c = two_pantographs({}, {});
  c.joints.resize(2);
  expect_one_line_starting(thrown_by(c), "mechanisms[1]: no joint drives mechanism \"slave\"");

  c = two_pantographs({}, {});
  c.mechanisms[1].model_path = "/nonexistent/pantograph.xml";
  expect_one_line_starting(thrown_by(c),
                           "mechanisms[1].model_path: no such file: /nonexistent/pantograph.xml");

  // motor3 is the second joint of mechanism 1, manipulator 3 of the plant.
  c = two_pantographs({}, {});
  c.joints[3].actuator = "motor3";
  expect_one_line_starting(thrown_by(c), "joints[3].actuator: \"motor3\" is not an actuator of " +
                                             model_path() + " (it has motor1, motor2)");

  // A joint's parameters name the joint of the plant, not of its mechanism.
  c = two_pantographs({}, {});
  c.joints[3].damping_Nms_per_rad = -1.0;
  expect_one_line_starting(thrown_by(c),
                           "joints[3].damping_Nms_per_rad: expected a finite number ≥ 0, got -1");
  c = two_pantographs({}, {});
  c.joints[3].actuator = c.joints[2].actuator;
  expect_one_line_starting(thrown_by(c),
                           "joints[3].actuator: \"motor1\" is mapped twice (also "
                           "joints[2])");
  // Messages about a model name its path; the period is the plant's own.
  c = two_pantographs({}, {});
  c.substeps = 7;
  expect_one_line_starting(thrown_by(c), "period_s: ");
  // A model's actuator that no joint drives (its motor would be passive).
  c = two_pantographs({}, {});
  c.joints.pop_back();
  expect_one_line_starting(thrown_by(c), "mechanisms[1]: actuator \"motor2\" of " + model_path() +
                                             " drives no joint");
  c = two_pantographs({}, {});
  c.joints.resize(9, c.joints[0]);
  expect_one_line_starting(thrown_by(c), "joints: expected at most 8 joints, got 9");
}

}  // namespace
