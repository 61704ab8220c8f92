// The MuJoCo three-legged platform (models/three_legged.xml): its assembly,
// its statics under gravity, the platform's pose against the small-angle
// plane through the legs' tops, its loop closure, the load shares, the
// hands, determinism, the real-time contract and the setup errors.
#include "teleop/control/mujoco_platform.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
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

using namespace teleop::control;
using teleop::test::all_allocations_during;
using teleop::test::expect_one_line_containing;

namespace {

constexpr double kForceConstant = 2.92;  // N/A, the chapter-4 arm
constexpr double kRadius_m = 0.05;       // base and platform circumradius
constexpr double kTwoPi = 2.0 * std::numbers::pi;
// The PD that positions the legs: 2e4 N/m, 170 N·s/m on about 0.75 kg
// (the leg and its share of the platform): 163 rad/s, ζ ≈ 0.7.
constexpr double kKp = 2e4, kKd = 170.0;

std::string model_path() { return std::string(TELEOP_SOURCE_DIR) + "/models/three_legged.xml"; }

MujocoPlatformConfig config() {
  MujocoPlatformConfig c;
  c.model_path = model_path();
  for (const char* name : {"leg1", "leg2", "leg3"}) {
    MujocoLeg leg;
    leg.actuator = name;
    leg.force_constant_N_per_A = kForceConstant;
    c.legs.push_back(leg);
  }
  return c;
}

// The assembled attachment points relative to the centre: leg i at
// φ = 90°, 210°, 330° on the 50 mm circle.
std::array<std::array<double, 2>, 3> corners() {
  std::array<std::array<double, 2>, 3> xy{};
  for (int i = 0; i < 3; ++i) {
    const double phi = (90.0 + 120.0 * i) * std::numbers::pi / 180.0;
    xy[static_cast<std::size_t>(i)] = {kRadius_m * std::cos(phi), kRadius_m * std::sin(phi)};
  }
  return xy;
}

// (z, roll, pitch) of the small-angle plane z_i = z + roll·y_i − pitch·x_i
// through the assembled corners risen by x.
Eigen::Vector3d plane_through(const std::array<double, 3>& x) {
  Eigen::Matrix3d m;
  const auto xy = corners();
  for (int i = 0; i < 3; ++i) {
    const auto& c = xy[static_cast<std::size_t>(i)];
    m.row(i) << 1.0, c[1], -c[0];
  }
  return m.inverse() * Eigen::Vector3d(x[0], x[1], x[2]);
}

// Each leg's static force: its sliding part's weight plus its share of the
// platform's (the model's masses).
std::array<double, 3> static_forces(const MujocoPlatformPlant& plant) {
  const mjModel* m = plant.model();
  const double g = -m->opt.gravity[2];
  const double platform = m->body_mass[mj_name2id(m, mjOBJ_BODY, "platform")];
  const std::array<double, 3> share = plant.load_shares(platform * g, 0.0, 0.0);
  std::array<double, 3> f{};
  for (int i = 0; i < 3; ++i) {
    const int body = m->jnt_bodyid[m->actuator_trnid[2 * i]];
    f[static_cast<std::size_t>(i)] = m->body_mass[body] * g + share[static_cast<std::size_t>(i)];
  }
  return f;
}

// The currents of the static forces.
std::array<double, 3> static_currents(const MujocoPlatformPlant& plant) {
  std::array<double, 3> current = static_forces(plant);
  for (double& c : current) c /= kForceConstant;
  return current;
}

// The currents of the static forces plus a PD to the references r.
std::array<double, 3> pd_currents(const MujocoPlatformPlant& plant,
                                  const std::array<double, 3>& hold,
                                  const std::array<double, 3>& r) {
  std::array<double, 3> current{};
  for (std::size_t i = 0; i < 3; ++i) {
    const PlantTruthSample s = plant.truth(i, plant.time_s());
    current[i] = (hold[i] + kKp * (r[i] - s.x_m) - kKd * s.v_m_s) / kForceConstant;
  }
  return current;
}

// The sweep: leg i follows 1 mm sin(2π f_i t), f = 1, 1.5, 2 Hz.
std::array<double, 3> sweep_reference(double t) {
  return {1e-3 * std::sin(kTwoPi * 1.0 * t), 1e-3 * std::sin(kTwoPi * 1.5 * t),
          1e-3 * std::sin(kTwoPi * 2.0 * t)};
}

void advance(MujocoPlatformPlant& plant, const std::array<double, 3>& currents) {
  plant.advance(plant.time_s(), currents.data());
}

std::string thrown_by(const MujocoPlatformConfig& c) {
  return teleop::test::mujoco_error<MujocoPlatformPlant>(c);
}

// ------------------------------------------------------------------ assembly

TEST(MujocoPlatform, AssembledAtQpos0WithTheDocumentedMasses) {
  const MujocoPlatformPlant plant(config());
  const mjModel* m = plant.model();
  EXPECT_EQ(plant.size(), 3u);
  EXPECT_LT(plant.loop_closure_violation_m(), 1e-9);
  const PlatformPose p = plant.platform_pose();
  EXPECT_EQ(p.z_m, 0.0);
  EXPECT_NEAR(p.roll_rad, 0.0, 1e-15);
  EXPECT_NEAR(p.pitch_rad, 0.0, 1e-15);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(plant.measured_position(i), 0.0);
  EXPECT_DOUBLE_EQ(m->body_mass[mj_name2id(m, mjOBJ_BODY, "platform")], 0.3);
  for (const char* body : {"slider1", "slider2", "slider3"}) {
    EXPECT_DOUBLE_EQ(m->body_mass[mj_name2id(m, mjOBJ_BODY, body)], 0.644);
  }
  for (const char* body : {"tube1", "tube2", "tube3"}) {
    EXPECT_DOUBLE_EQ(m->body_mass[mj_name2id(m, mjOBJ_BODY, body)], 0.02);
  }
  // The legs' tops at the corners, 100 mm above the base's.
  const auto xy = corners();
  const mjData* d = plant.data();
  for (int i = 0; i < 3; ++i) {
    const std::string hinge = "tilt" + std::to_string(i + 1);
    const mjtNum* a = d->xanchor + 3 * mj_name2id(m, mjOBJ_JOINT, hinge.c_str());
    EXPECT_NEAR(a[0], xy[static_cast<std::size_t>(i)][0], 1e-15) << hinge;
    EXPECT_NEAR(a[1], xy[static_cast<std::size_t>(i)][1], 1e-15) << hinge;
    EXPECT_NEAR(a[2], 0.0, 1e-15) << hinge;
  }
  EXPECT_NEAR(d->site_xpos[3 * mj_name2id(m, mjOBJ_SITE, "platform_centre") + 2], 0.1, 1e-15);
  // Symmetric: a third of a vertical force on each leg.
  const std::array<double, 3> f = plant.load_shares(3.0, 0.0, 0.0);
  for (double fi : f) EXPECT_NEAR(fi, 1.0, 1e-12);
}

// ------------------------------------------------------------------ gravity

TEST(MujocoPlatform, EachLegsStaticShareOfTheWeightHoldsThePlatform) {
  MujocoPlatformPlant plant(config());
  const std::array<double, 3> f = static_forces(plant);
  const std::array<double, 3> current = static_currents(plant);
  double worst_z = 0.0, worst_tilt = 0.0, worst_gap = 0.0;
  for (int k = 0; k < 5000; ++k) {
    advance(plant, current);
    const PlatformPose p = plant.platform_pose();
    worst_z = std::max(worst_z, std::abs(p.z_m));
    worst_tilt = std::max({worst_tilt, std::abs(p.roll_rad), std::abs(p.pitch_rad)});
    worst_gap = std::max(worst_gap, plant.loop_closure_violation_m());
  }
  std::cout << "held 0.5 s by " << f[0] << " N a leg: |z| max " << worst_z * 1e9 << " nm, tilt max "
            << worst_tilt << " rad, loop gap max " << worst_gap * 1e9 << " nm\n";
  EXPECT_NEAR(plant.time_s(), 0.5, 1e-9);
  EXPECT_NEAR(f[0], (0.644 + 0.1) * 9.81, 1e-12);
  EXPECT_LT(worst_z, 10e-9);
  EXPECT_LT(worst_tilt, 1e-9);
  EXPECT_LT(worst_gap, 10e-9);
  EXPECT_EQ(plant.diverged_periods(), 0u);
}

TEST(MujocoPlatform, WithoutForceItFallsFreely) {
  // Nothing but gravity acts along the vertical legs: the legs and the
  // platform fall together at g, the connects carrying nothing.
  MujocoPlatformPlant plant(config());
  const std::array<double, 3> zero{};
  for (int k = 0; k < 200; ++k) advance(plant, zero);
  const double t = plant.time_s();
  const double expected = -0.5 * 9.81 * t * t;
  const PlatformPose p = plant.platform_pose();
  std::cout << "free fall for " << t * 1e3 << " ms: z = " << p.z_m * 1e3 << " mm, ½ g t² says "
            << expected * 1e3 << " mm\n";
  EXPECT_NEAR(p.z_m, expected, 1e-6 * std::abs(expected));
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(plant.measured_position(i), expected, 1e-6 * std::abs(expected));
  }
  EXPECT_LT(std::max(std::abs(p.roll_rad), std::abs(p.pitch_rad)), 1e-9);
}

// ------------------------------------------------------------------ kinematics

TEST(MujocoPlatform, ThePoseIsThePlaneThroughTheLegsTops) {
  // PD to +1, −0.5, +0.2 mm for 0.3 s. The centre is the corners' centroid,
  // so z = mean(x) up to the legs' tilt (79 µrad, its cosine 3e-9 off 1) and
  // the connects' sag under the platform's weight (about 1 nm, as held);
  // the tilt differs from the small-angle plane's by terms of relative order
  // θ² (θ = 0.015 rad here: a few 1e-6 rad).
  MujocoPlatformPlant plant(config());
  const std::array<double, 3> hold = static_forces(plant);
  const std::array<double, 3> target{1e-3, -0.5e-3, 0.2e-3};
  double worst_gap = 0.0;
  for (int k = 0; k < 3000; ++k) {
    advance(plant, pd_currents(plant, hold, target));
    worst_gap = std::max(worst_gap, plant.loop_closure_violation_m());
  }
  std::array<double, 3> x{};
  for (std::size_t i = 0; i < 3; ++i) x[i] = plant.measured_position(i);
  const Eigen::Vector3d plane = plane_through(x);
  const PlatformPose p = plant.platform_pose();
  const double mean = (x[0] + x[1] + x[2]) / 3.0;
  const mjModel* m = plant.model();
  double tilt = 0.0;
  for (const char* hinge : {"tilt1", "tilt2", "tilt3"}) {
    tilt = std::max(
        tilt, std::abs(plant.data()->qpos[m->jnt_qposadr[mj_name2id(m, mjOBJ_JOINT, hinge)]]));
  }
  std::cout << "legs at (" << x[0] * 1e3 << ", " << x[1] * 1e3 << ", " << x[2] * 1e3
            << ") mm, tilted by up to " << tilt * 1e6
            << " µrad: z − mean(x) = " << (p.z_m - mean) * 1e9 << " nm; roll " << p.roll_rad
            << " (plane " << plane(1) << "), pitch " << p.pitch_rad << " (plane " << plane(2)
            << ") rad; loop gap max " << worst_gap * 1e9 << " nm\n";
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(x[i], target[i], 0.1e-6);
  EXPECT_NEAR(p.z_m, mean, 5e-9);
  EXPECT_NEAR(p.roll_rad, plane(1), 1e-5);
  EXPECT_NEAR(p.pitch_rad, plane(2), 1e-5);
  EXPECT_GT(std::abs(p.roll_rad), 0.01);
  EXPECT_LT(worst_gap, 1e-6);
  EXPECT_LT(tilt, 1e-4);
}

TEST(MujocoPlatform, TheLoopsStayClosedWhileTheLegsSweep) {
  MujocoPlatformPlant plant(config());
  const std::array<double, 3> hold = static_forces(plant);
  double worst_gap = 0.0;
  std::array<double, 3> lo{}, hi{};
  for (int k = 0; k < 20000; ++k) {
    advance(plant, pd_currents(plant, hold, sweep_reference(plant.time_s())));
    worst_gap = std::max(worst_gap, plant.loop_closure_violation_m());
    for (std::size_t i = 0; i < 3; ++i) {
      lo[i] = std::min(lo[i], plant.measured_position(i));
      hi[i] = std::max(hi[i], plant.measured_position(i));
    }
  }
  std::cout << "2 s sweep (1 mm at 1, 1.5, 2 Hz): leg 1 " << lo[0] * 1e3 << " … " << hi[0] * 1e3
            << " mm; loop gap max " << worst_gap * 1e9 << " nm\n";
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_LT(lo[i], -0.95e-3);
    EXPECT_GT(hi[i], 0.95e-3);
  }
  EXPECT_LT(worst_gap, 1e-6);
  EXPECT_EQ(plant.diverged_periods(), 0u);
}

// ------------------------------------------------------------------ load shares

TEST(MujocoPlatform, LoadSharesBalanceTheWrenchAndDoItsVirtualWork) {
  MujocoPlatformPlant plant(config());
  const std::array<double, 3> f = plant.load_shares(2.0, 0.05, -0.03);
  EXPECT_NEAR(f[0] + f[1] + f[2], 2.0, 1e-12);
  const std::array<double, 3> torque = plant.load_shares(0.0, 0.05, -0.03);
  EXPECT_NEAR(torque[0] + torque[1] + torque[2], 0.0, 1e-12);
  EXPECT_GT(plant.load_shares(0.0, 0.05, 0.0)[0], 0.0);  // τ_x lifts leg 1 (on +y)
  // A small δx in the simulation against the pose it gives: f·δx = w·δp,
  // δx and δp between two equilibria after 0.3 s of PD (at 0 and at δx), so
  // that the connects' sag (about 1 nm) drops out.
  MujocoPlatformPlant still(config());
  const std::array<double, 3> hold = static_forces(plant);
  const std::array<double, 3> target{20e-6, -10e-6, 5e-6};
  for (int k = 0; k < 3000; ++k) {
    advance(plant, pd_currents(plant, hold, target));
    advance(still, pd_currents(still, hold, {}));
  }
  double work_legs = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    work_legs += f[i] * (plant.measured_position(i) - still.measured_position(i));
  }
  const PlatformPose p = plant.platform_pose(), p0 = still.platform_pose();
  const double work_platform = 2.0 * (p.z_m - p0.z_m) + 0.05 * (p.roll_rad - p0.roll_rad) -
                               0.03 * (p.pitch_rad - p0.pitch_rad);
  std::cout << "virtual work over δx = (20, −10, 5) µm: legs " << work_legs * 1e6
            << " µJ, platform " << work_platform * 1e6 << " µJ, relative difference "
            << (work_legs - work_platform) / work_platform << "\n";
  EXPECT_NEAR(work_legs, work_platform, 1e-6 * std::abs(work_platform));
}

TEST(MujocoPlatform, AnUpwardPlatformLoadIsAPositiveExternalForceOnTheLegs) {
  MujocoPlatformConfig c = config();
  c.load.force_z_N = constant_signal(3.0);
  c.load.torque_x_Nm = step_signal(0.0, 0.06, 0.01);
  MujocoPlatformPlant plant(c);
  const std::array<double, 3> before = plant.load_shares(3.0, 0.0, 0.0);
  const std::array<double, 3> after = plant.load_shares(3.0, 0.06, 0.0);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_GT(plant.truth(i, 0.0).f_ext_N, 0.0);
    EXPECT_DOUBLE_EQ(plant.truth(i, 0.0).f_ext_N, before[i]);
    EXPECT_DOUBLE_EQ(plant.truth(i, 0.02).f_ext_N, after[i]);
    EXPECT_EQ(plant.truth(i, 0.0).f_hand_N, 0.0);
  }
  EXPECT_GT(after[0], before[0]);
  // Held by the weight's shares only, the 3 N lifts the platform.
  const std::array<double, 3> current = static_currents(plant);
  for (int k = 0; k < 100; ++k) advance(plant, current);
  EXPECT_GT(plant.platform_pose().z_m, 1e-6);
}

// ------------------------------------------------------------------ hands

TEST(MujocoPlatform, AHandOnLegTwoPushesLegTwo) {
  MujocoPlatformConfig c = config();
  MujocoPlatformPlant free_plant(c);
  c.hands.push_back({1, constant_signal(2.0), 0.005});
  MujocoPlatformPlant pushed(c);
  EXPECT_EQ(pushed.truth(1, 0.004).f_hand_N, 0.0);
  EXPECT_EQ(pushed.truth(1, 0.005).f_hand_N, 2.0);
  EXPECT_EQ(pushed.truth(1, 0.005).f_ext_N, 2.0);
  EXPECT_EQ(pushed.truth(0, 0.005).f_hand_N, 0.0);
  EXPECT_EQ(pushed.truth(2, 0.005).f_ext_N, 0.0);
  const std::array<double, 3> current = static_currents(free_plant);
  for (int k = 0; k < 150; ++k) {
    advance(free_plant, current);
    advance(pushed, current);
  }
  std::array<double, 3> dx{};
  for (std::size_t i = 0; i < 3; ++i) {
    dx[i] = pushed.measured_position(i) - free_plant.measured_position(i);
  }
  std::cout << "2 N on leg 2 for 10 ms: legs moved (" << dx[0] * 1e6 << ", " << dx[1] * 1e6 << ", "
            << dx[2] * 1e6 << ") µm\n";
  EXPECT_GT(dx[1], 10e-6);
  EXPECT_GT(dx[1], 2.0 * std::max(std::abs(dx[0]), std::abs(dx[2])));
}

// ------------------------------------------------------------------ drive

TEST(MujocoPlatform, DriveParametersGoIntoTheModel) {
  MujocoPlatformConfig c = config();
  c.legs[1].viscous_friction_Ns_per_m = 0.1;
  c.legs[1].friction_loss_N = 0.2;
  c.legs[1].armature_kg = 0.05;
  c.legs[1].brake_damping_Ns_per_m = 30.0;
  c.legs[2].encoder_resolution_m = 1e-6;
  MujocoPlatformPlant plant(c);
  const mjModel* m = plant.model();
  const int dof = m->jnt_dofadr[m->actuator_trnid[2 * 1]];
  EXPECT_EQ(m->dof_damping[dof], 0.1);
  EXPECT_EQ(m->dof_frictionloss[dof], 0.2);
  EXPECT_EQ(m->dof_armature[dof], 0.05);
  plant.set_braking(1, true);
  EXPECT_EQ(m->dof_damping[dof], 30.1);
  plant.set_braking(1, false);
  EXPECT_EQ(m->dof_damping[dof], 0.1);
  plant.set_braking(1, true);
  plant.reset();
  EXPECT_EQ(m->dof_damping[dof], 0.1);
  // A NaN current is 0 N: the legs fall as with zero current.
  const std::array<double, 3> nan{NAN, NAN, NAN};
  for (int k = 0; k < 100; ++k) advance(plant, nan);
  EXPECT_LT(plant.platform_pose().z_m, -0.4e-3);
  // Leg 3's encoder counts whole µm.
  const double x = plant.truth(2, 0.0).x_m;
  EXPECT_EQ(plant.measured_position(2), 1e-6 * std::round(x / 1e-6));
  EXPECT_NE(plant.measured_position(2), x);
  EXPECT_LE(std::abs(plant.measured_position(2) - x), 0.5e-6);
}

// ------------------------------------------------------------------ determinism

TEST(MujocoPlatform, TheSameCurrentsGiveBitIdenticalRuns) {
  MujocoPlatformConfig c = config();
  for (MujocoLeg& leg : c.legs) leg.brake_damping_Ns_per_m = 50.0;
  MujocoPlatformPlant a(c), b(c);
  const std::array<double, 3> hold = static_forces(a);
  // Leg 1 brakes half way: reset() releases it, so the rerun starts alike.
  teleop::test::expect_bit_identical_runs(a, b, 500, [&](MujocoPlatformPlant& plant, int k) {
    if (k == 250) plant.set_braking(0, true);
    advance(plant, pd_currents(plant, hold, sweep_reference(5.0 * plant.time_s())));
  });
}

// ------------------------------------------------------------------ real time

TEST(MujocoPlatform, AdvanceAllocatesNothing) {
  MujocoPlatformConfig c = config();
  c.load.force_z_N = sine_signal(0.0, 0.5, 10.0);
  c.hands.push_back({0, constant_signal(0.1)});
  MujocoPlatformPlant plant(c);
  // The counter sees MuJoCo's allocations, or the zero below means nothing.
  ASSERT_GT(all_allocations_during([&] { mj_deleteData(mj_makeData(plant.model())); }), 0);
  const std::array<double, 3> hold = static_forces(plant);
  advance(plant, pd_currents(plant, hold, {}));  // warm-up
  double sink = 0.0;
  const long n = all_allocations_during([&] {
    for (int k = 0; k < 1000; ++k) {
      advance(plant, pd_currents(plant, hold, sweep_reference(plant.time_s())));
      sink += plant.truth(0, plant.time_s()).f_ext_N + plant.loop_closure_violation_m() +
              plant.platform_pose().roll_rad + plant.load_shares(1.0, 0.0, 0.0)[2];
      plant.set_braking(2, k % 2 == 0);
    }
    plant.reset();
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(MujocoPlatform, CostPerAdvance) {
  MujocoPlatformPlant plant(config());
  const std::array<double, 3> hold = static_forces(plant);
  constexpr int kPeriods = 2000;
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < kPeriods; ++k) {
    advance(plant, pd_currents(plant, hold, sweep_reference(plant.time_s())));
  }
  const std::chrono::duration<double, std::micro> spent = std::chrono::steady_clock::now() - start;
  std::cout << "cost per 0.1 ms advance() (one RK4 step, 12 dofs, 3 connects): "
            << spent.count() / kPeriods << " µs\n";
}

// ------------------------------------------------------------------ bad input

// A model of `slides` slide legs and `hinges` hinge legs, each with an
// actuator leg1, leg2, …, and no platform.
std::string write_legs_model(const teleop::test::TempDir& dir, int slides, int hinges) {
  const std::string path = (dir / "legs.xml").string();
  std::ofstream out(path);
  out << "<mujoco><option timestep=\"1e-4\"/><worldbody>\n";
  for (int k = 0; k < slides + hinges; ++k) {
    out << "<body pos=\"" << k << " 0 0\"><joint name=\"j" << k << "\" type=\""
        << (k < slides ? "slide" : "hinge") << "\"/><geom size=\"0.1\" mass=\"1\"/></body>\n";
  }
  out << "</worldbody><actuator>\n";
  for (int k = 0; k < slides + hinges; ++k) {
    out << "<motor name=\"leg" << k + 1 << "\" joint=\"j" << k << "\"/>\n";
  }
  out << "</actuator></mujoco>\n";
  return path;
}

TEST(MujocoPlatformSetup, AMissingOrEmptyModelPathIsNamed) {
  MujocoPlatformConfig c = config();
  for (const auto& [path, expected] :
       {std::pair<std::string, std::string>{
            "/nonexistent/three_legged.xml",
            "model_path: no such file: /nonexistent/three_legged.xml"},
        {"", "model_path: expected the path of an MJCF file, got an empty string"}}) {
    c.model_path = path;
    expect_one_line_containing(thrown_by(c), {expected});
  }
}

TEST(MujocoPlatformSetup, AModelWithFewerLegsThanManipulatorsSaysHowMany) {
  teleop::test::TempDir dir("mujoco-platform");
  MujocoPlatformConfig c = config();
  c.model_path = write_legs_model(dir, 2, 0);
  expect_one_line_containing(thrown_by(c), {"legs: " + c.model_path +
                                            " has 2 legs (its actuators: leg1, leg2), 3 legs "
                                            "were given (one per actuator)"});
  c = config();
  c.legs.pop_back();
  expect_one_line_containing(thrown_by(c),
                             {"legs: " + model_path() + " has 3 legs", "2 legs were given"});
}

TEST(MujocoPlatformSetup, AnActuatorOnAHingeIsNotALeg) {
  teleop::test::TempDir dir("mujoco-platform");
  MujocoPlatformConfig c = config();
  c.model_path = write_legs_model(dir, 2, 1);
  expect_one_line_containing(
      thrown_by(c), {"legs[2].actuator: \"leg3\" drives joint j2", "a leg must be a slide joint"});
}

TEST(MujocoPlatformSetup, AModelWithoutAPlatformIsRefused) {
  teleop::test::TempDir dir("mujoco-platform");
  MujocoPlatformConfig c = config();
  c.model_path = write_legs_model(dir, 3, 0);
  expect_one_line_containing(
      thrown_by(c), {"model_path: " + c.model_path + ": the model has no body named platform"});
}

TEST(MujocoPlatformSetup, ActuatorErrorsNameTheLeg) {
  MujocoPlatformConfig c = config();
  c.legs[1].actuator = "leg7";
  expect_one_line_containing(thrown_by(c), {"legs[1].actuator: \"leg7\" is not an actuator of " +
                                            model_path() + " (it has leg1, leg2, leg3)"});
  c.legs[1].actuator = "leg1";
  expect_one_line_containing(thrown_by(c),
                             {"legs[1].actuator: \"leg1\" is named twice (also legs[0])"});
}

TEST(MujocoPlatformSetup, ThePeriodMustBeWholeSubsteps) {
  MujocoPlatformConfig c = config();
  c.period_s = 1e-3;
  expect_one_line_containing(
      thrown_by(c),
      {"period_s: expected substeps × timestep = 1 × 1e-04 s = 1e-04 s (", "), got 0.001"});
  c.substeps = 0;
  expect_one_line_containing(thrown_by(c), {"substeps: expected an integer ≥ 1, got 0"});
  c.period_s = 1e-3;
  c.substeps = 10;
  EXPECT_NO_THROW({ MujocoPlatformPlant plant(c); });
}

TEST(MujocoPlatformSetup, DriveParametersAndHandsAreChecked) {
  MujocoPlatformConfig c = config();
  c.legs[0].viscous_friction_Ns_per_m = -1.0;
  expect_one_line_containing(
      thrown_by(c), {"legs[0].viscous_friction_Ns_per_m: expected a finite number ≥ 0, got -1"});
  c = config();
  c.legs[2].force_constant_N_per_A = 0.0;
  expect_one_line_containing(
      thrown_by(c), {"legs[2].force_constant_N_per_A: expected a finite number > 0, got 0"});
  c = config();
  c.legs[1].armature_kg = NAN;
  expect_one_line_containing(thrown_by(c), {"legs[1].armature_kg: expected a finite number ≥ 0"});
  c = config();
  c.hands.push_back({HandForce::kOnLoad, constant_signal(1.0)});
  expect_one_line_containing(thrown_by(c), {"hands[0].on: expected a leg index < 3", "got -1"});
  c.hands[0].on = 3;
  expect_one_line_containing(thrown_by(c), {"hands[0].on: expected a leg index < 3", "got 3"});
  c.hands[0] = {0, constant_signal(1.0), 0.2, 0.1};
  expect_one_line_containing(thrown_by(c), {"hands[0]: expected 0 <= from_s < to_s"});
}

}  // namespace
