// The first multi-DOF scenario end to end: scenarios/pantograph_xy_tracking.yaml
// on the MuJoCo plant. Its keys (plant, joint, actuator, maps) and their
// errors, the MujocoJointPlant the builders make of it, the tracking bar of
// the in-process run, and the singular-configuration HOLD.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "scenario_error.hpp"
#include "shipped_scenarios.hpp"
#include "teleop/control/mujoco_plant.hpp"
#include "teleop/control/node_safety.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/record/metrics.hpp"
#include "teleop/record/trace.hpp"
#include "teleop/scenario/builders.hpp"
#include "teleop/scenario/scenario.hpp"

namespace control = teleop::control;
namespace scenario = teleop::scenario;
namespace record = teleop::record;
namespace process = teleop::process;
using teleop::test::replaced;
using teleop::test::scenario_error;
using teleop::test::shipped_text;

namespace {

const std::string kName = "pantograph_xy_tracking";
// Parsed as if it were the shipped file, so `../models/pantograph.xml` resolves.
const std::string kSource = std::string(TELEOP_SOURCE_DIR) + "/scenarios/" + kName + ".yaml";

std::string error_of(const std::string& from, const std::string& to) {
  return scenario_error(replaced(shipped_text(kName), from, to), kSource);
}

std::string after_line(const std::string& what) { return teleop::test::after_line(what, kSource); }

struct RunResult {
  record::Metrics metrics;
  process::InProcessResult result;
  std::vector<std::uint8_t> modes;  // motor1's mode per tick
};

RunResult run(const scenario::Scenario& s, std::uint64_t ticks = 0) {
  RunResult out;
  record::MetricsAccumulator metrics(s, record::make_trace_layout(s));
  process::InProcessOptions options;
  options.ticks = ticks;
  out.result = process::run_inprocess(s, options, [&](const record::TickRecord& r) {
    metrics.add(r);
    out.modes.push_back(r.mode[0]);
  });
  out.metrics = metrics.result();
  return out;
}

TEST(PantographScenario, LoadsTheKeys) {
  const scenario::Scenario s = teleop::test::load_shipped(kName);
  EXPECT_EQ(s.plant.engine, scenario::PlantEngine::mujoco);
  EXPECT_EQ(s.plant.model_path,
            std::string(TELEOP_SOURCE_DIR) + "/scenarios/../models/pantograph.xml");
  ASSERT_EQ(s.manipulators.size(), 2u);
  EXPECT_EQ(s.manipulators[0].joint, scenario::Joint::revolute);
  EXPECT_EQ(s.manipulators[1].actuator, "motor2");
  ASSERT_EQ(s.function_maps.size(), 2u);
  ASSERT_EQ(s.function_maps[1].size(), 1u);
  const scenario::MapSpec& y = s.function_maps[1][0];
  EXPECT_EQ(y.axis, control::TipAxis::y);
  EXPECT_EQ(y.joints, (std::vector<std::size_t>{0, 1}));
  EXPECT_DOUBLE_EQ(y.a2_m, 0.048);
  EXPECT_EQ(s.functions[0].coefficients, (std::vector<double>{0.0, 0.0}));
  const auto functions = scenario::function_configs(s);
  ASSERT_EQ(functions[0].maps.size(), 1u);
  EXPECT_EQ(functions[0].maps[0].joints, (std::vector<std::size_t>{0, 1}));
}

TEST(PantographScenario, BadPlantKeysNameTheKey) {
  EXPECT_EQ(after_line(error_of("engine: mujoco", "engine: bullet")),
            "plant.engine: expected one of: rk4, mujoco, got 'bullet'");
  EXPECT_EQ(after_line(error_of("model: ../models/pantograph.xml", "model: ../models/none.xml")),
            "plant.model: no such file: " + std::string(TELEOP_SOURCE_DIR) +
                "/scenarios/../models/none.xml");
  EXPECT_EQ(
      after_line(error_of("  model: ../models/pantograph.xml\n", "")),
      "plant.model: missing required key (expected the MJCF file of a mujoco plant, or `mechanisms`)");
  // MuJoCo's own parser message is part of the error.
  const std::string not_mjcf =
      error_of("model: ../models/pantograph.xml", "model: " + kName + ".yaml");
  EXPECT_NE(not_mjcf.find("plant.model: MuJoCo cannot load"), std::string::npos) << not_mjcf;
}

TEST(PantographScenario, BadManipulatorKeysNameTheKey) {
  const std::string unknown = error_of("actuator: motor2", "actuator: motor3");
  EXPECT_NE(unknown.find("manipulators[1].actuator: \"motor3\" is not an actuator of"),
            std::string::npos)
      << unknown;
  // {text in the file, replaced by, the message after file:line}
  const std::array<std::array<const char*, 3>, 4> cases = {{
      {"actuator: motor2", "actuator: motor1",
       "manipulators[1].actuator: actuator 'motor1' drives manipulators[0] already"},
      {"    actuator: motor2\n", "",
       "manipulators[1].actuator: missing required key (expected the model actuator that "
       "drives it)"},
      {"joint: revolute", "joint: prismatic",
       "manipulators[0].joint: expected revolute on a mujoco plant, got prismatic"},
      {"joint: revolute", "joint: ball",
       "manipulators[0].joint: expected one of: prismatic, revolute, got 'ball'"},
  }};
  for (const auto& [from, to, message] : cases) {
    EXPECT_EQ(after_line(error_of(from, to)), message) << to;
  }
  const std::string op =
      error_of("functions:",
               "operator: {manipulator: motor1, stiffness_N_per_m: 1, damping_Ns_per_m: 0, "
               "intent: {type: constant, value_m: 0}}\nfunctions:");
  EXPECT_NE(op.find("operator: not on a mujoco plant"), std::string::npos) << op;
}

TEST(PantographScenario, BadMapsNameTheKey) {
  // {text in the file, replaced by, the message after file:line}
  const std::array<std::array<const char*, 3>, 4> cases = {{
      {"type: pantograph_tip, axis: x", "type: delta_tip, axis: x",
       "functions[0].maps[0].type: expected one of: pantograph_tip, got 'delta_tip'"},
      {"axis: x, joints", "axis: x, a2_m: -1, joints",
       "functions[0].maps[0].a2_m: expected a number > 0, got -1"},
      {"joints: [motor1, motor2]}]", "joints: [motor1, motor9]}]",
       "functions[0].maps[0].joints[1]: no manipulator with id 'motor9' (have: motor1, "
       "motor2)"},
      {"joints: [motor1, motor2]}]", "joints: [motor1]}]",
       "functions[0].maps[0].joints: expected 2 manipulator ids (theta1, theta5), got 1"},
  }};
  for (const auto& [from, to, message] : cases) {
    EXPECT_EQ(after_line(error_of(from, to)), message) << to;
  }
  // Both motors at 0 rad: the links point outward and the loop cannot close.
  const std::string open =
      scenario_error(replaced(replaced(shipped_text(kName), "initial_position_m: 1.0774964670",
                                       "initial_position_m: 0.0"),
                              "initial_position_m: 1.0774964670", "initial_position_m: 0.0"),
                     kSource);
  EXPECT_NE(open.find("functions[0].maps[0]: the map is undefined at the start angles"),
            std::string::npos)
      << open;
}

TEST(PantographScenario, TheMujocoPlantSimulatesAllManipulatorsInOnePlant) {
  const scenario::Scenario s = teleop::test::load_shipped(kName);
  EXPECT_THROW((void)scenario::make_plant(s, {0}), std::invalid_argument);
  const std::unique_ptr<control::Plant> plant = scenario::make_plant(s, {0, 1});
  ASSERT_NE(dynamic_cast<control::MujocoJointPlant*>(plant.get()), nullptr);
  EXPECT_EQ(plant->size(), 2u);
  EXPECT_DOUBLE_EQ(plant->measured_position(1), 1.0774964670);
}

// The plant's current → torque is K_t I held over the period: the same
// trajectory, bit for bit, as the MuJoCo plant driven by K_t I directly.
TEST(PantographScenario, JointPlantAppliesTorqueConstantTimesCurrent) {
  const scenario::Scenario s = teleop::test::load_shipped(kName);
  const control::MujocoJointPlantConfig c = scenario::mujoco_config(s);
  control::MujocoJointPlant joints(c);
  control::MujocoPlant direct(
      {c.mechanisms.at(0).model_path, {{"motor1", 0}, {"motor2", 1}}, c.period_s, c.substeps, {}});
  for (std::size_t i = 0; i < 2; ++i) {
    direct.set_joint_damping(i, c.joints[i].damping_Nms_per_rad);
    direct.set_joint_friction_loss(i, c.joints[i].friction_loss_Nm);
    direct.set_armature(i, c.joints[i].armature_kg_m2);
  }
  direct.set_start({c.joints[0].initial_angle_rad, c.joints[1].initial_angle_rad});
  const double currents[2] = {0.01, -0.005};
  const double torques[2] = {c.joints[0].torque_constant_Nm_per_A * currents[0],
                             c.joints[1].torque_constant_Nm_per_A * currents[1]};
  for (int k = 0; k < 50; ++k) {
    joints.advance(k * c.period_s, currents);
    (void)direct.advance(torques);
  }
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(joints.truth(i, 0.0).x_m, direct.joint_angle_rad(i));
    EXPECT_EQ(joints.truth(i, 0.0).v_m_s, direct.joint_velocity_rad_s(i));
    EXPECT_EQ(joints.truth(i, 0.0).f_ext_N, 0.0);
  }
  EXPECT_NE(direct.joint_angle_rad(0), c.joints[0].initial_angle_rad);
}

// The bar: each tip coordinate's error rms ≤ 10 µm after settle_s, and no
// singular tick.
TEST(PantographScenario, TipTracksTheCircleWithinTenMicrometres) {
  const scenario::Scenario s = teleop::test::load_shipped(kName);
  const RunResult r = run(s);
  ASSERT_EQ(r.metrics.functions.size(), 2u);
  for (const record::FunctionMetrics& f : r.metrics.functions) {
    ASSERT_TRUE(f.error_rms && f.error_max) << f.name;
    std::printf("%s: error rms %.3f um, max %.3f um\n", f.name.c_str(), *f.error_rms * 1e6,
                *f.error_max * 1e6);
    EXPECT_LE(*f.error_rms, 10e-6) << f.name;
  }
  EXPECT_EQ(r.metrics.singular_ticks, 0u);
  EXPECT_EQ(r.result.singular_ticks, 0u);
  EXPECT_TRUE(r.metrics.finite);
}

// A manipulability floor above the mechanism's (1.467e-3 m²/rad² at the
// centre) makes every tick singular: a = 0 and the nodes HOLD.
TEST(PantographScenario, SingularConfigurationHoldsTheNodes) {
  scenario::Scenario s = teleop::test::load_shipped(kName);
  s.function_maps[0][0].min_manipulability = 1.0;
  const RunResult r = run(s, 100);
  EXPECT_EQ(r.metrics.singular_ticks, 100u);
  EXPECT_EQ(r.result.singular_ticks, 100u);
  ASSERT_TRUE(r.result.singular_from);
  EXPECT_EQ(*r.result.singular_from, 0u);
  EXPECT_EQ(r.modes.back(), static_cast<std::uint8_t>(control::NodeMode::hold));
}

// The loop-closure bar in every single-pantograph file (pantograph_bilateral
// has its own, test_pantograph_bilateral): the run's recorded currents,
// applied to a plant of the file's own, repeat its angles bit for bit, and
// the loop stays closed within 1 µm at every tick.
TEST(PantographScenario, EveryPantographFileKeepsTheLoopClosed) {
  for (const char* name :
       {"pantograph_xy_tracking", "thesis_pantograph_classical", "thesis_pantograph_functional"}) {
    const scenario::Scenario s = teleop::test::load_shipped(name);
    std::vector<std::array<double, 2>> x, current;
    process::run_inprocess(s, {}, [&](const record::TickRecord& r) {
      x.push_back({r.x[0], r.x[1]});
      current.push_back({r.current[0], r.current[1]});
    });
    control::MujocoJointPlant plant(scenario::mujoco_config(s));
    double worst = 0.0;
    for (std::size_t k = 0; k < x.size(); ++k) {
      ASSERT_EQ(plant.truth(0, 0.0).x_m, x[k][0]) << name << " tick " << k;
      ASSERT_EQ(plant.truth(1, 0.0).x_m, x[k][1]) << name << " tick " << k;
      worst = std::max(worst, plant.mechanism().loop_closure_violation_m());
      plant.advance(static_cast<double>(k) * s.period_s, current[k].data());
    }
    std::printf("%s: loop closure %.1f nm at worst over %zu ticks\n", name, worst * 1e9, x.size());
    EXPECT_LE(worst, 1e-6) << name;
  }
}

// The tip workspace limit (eq. 70's position-limit function): a 12 mm
// circle asked of a tip limited to the ±10 mm square. Without the limit the
// tip follows the circle out; with it the tip stays within the square but
// for the wall's give (K = 2500 1/s², B = 100 1/s: critically damped, the
// tip crossing at up to 75 mm/s stops within about v/(e ω) ≈ 0.55 mm), and
// the limit's bit shows on both motors.
TEST(PantographScenario, TheTipWorkspaceLimitKeepsTheTipInTheSquare) {
  scenario::Scenario s = teleop::test::load_shipped(kName);
  s.duration_s = 2.0;
  for (control::FunctionConfig& f : s.functions) f.reference.amplitude = 0.012;
  const double cy = s.functions[1].reference.offset;
  const auto widest = [&](const scenario::Scenario& sc, std::uint64_t& limited) {
    double worst = 0.0;
    limited = 0;
    process::run_inprocess(sc, {}, [&](const record::TickRecord& r) {
      const auto tip = control::forward({}, {r.x[0], r.x[1]});
      if (!tip || r.t_s < 1.0) return;  // the last turn
      worst = std::max({worst, std::abs(tip->x_m), std::abs(tip->y_m - cy)});
      if ((r.limits[0] & control::limit_workspace) && (r.limits[1] & control::limit_workspace)) {
        ++limited;
      }
    });
    return worst;
  };
  std::uint64_t limited = 0;
  const double free_m = widest(s, limited);
  EXPECT_NEAR(free_m, 0.012, 0.2e-3);
  EXPECT_EQ(limited, 0u);
  ASSERT_EQ(s.plant.mechanisms.size(), 1u);
  s.plant.mechanisms[0].workspace = scenario::WorkspaceSpec{-0.010, 0.010, cy - 0.010, cy + 0.010};
  const double held_m = widest(s, limited);
  std::printf("free: %.3f mm; limited to the square: %.3f mm, %llu limited ticks\n", free_m * 1e3,
              held_m * 1e3, static_cast<unsigned long long>(limited));
  EXPECT_LE(held_m, 0.0106);
  EXPECT_GT(limited, 100u);
}

}  // namespace

// ------------------------------------------------------------ the platform

TEST(PlatformScenario, BadInputNamesTheKey) {
  using teleop::test::shipped_error;
  const std::string name = "thesis_three_legged_robot_dob";
  // A model whose legs do not match the manipulators: two legs given.
  std::string text = teleop::test::shipped_text(name);
  const auto leg3 = text.find("  - id: leg3");
  const auto hands = text.find("hand:");
  ASSERT_NE(leg3, std::string::npos);
  ASSERT_NE(hands, std::string::npos);
  text.erase(leg3, hands - leg3);
  text = teleop::test::replaced(text,
                                "  - {on: leg3, force: {type: noise, amplitude: 2.0e-6, "
                                "bandwidth_hz: 100, seed: 3}}\n",
                                "");
  text = teleop::test::replaced(text, "coefficients: [1, 1, 1]", "coefficients: [1, 1]");
  text = teleop::test::replaced(text, "coefficients: [1, -1, 0]", "coefficients: [1, -1]");
  const auto rot13 = text.find("  - name: rotation_13");
  ASSERT_NE(rot13, std::string::npos);
  text.erase(rot13);
  const std::string source = std::string(TELEOP_SOURCE_DIR) + "/scenarios/" + name + ".yaml";
  EXPECT_EQ(teleop::test::after_line(teleop::test::scenario_error(text, source), source),
            "plant.model: " + std::string(TELEOP_SOURCE_DIR) +
                "/scenarios/../models/three_legged.xml has 3 legs (its actuators: leg1, leg2, "
                "leg3), 2 legs were given (one per actuator)");
  EXPECT_EQ(shipped_error(name, "actuator: leg2", "actuator: leg9"),
            "manipulators[1].actuator: \"leg9\" is not an actuator of " +
                std::string(TELEOP_SOURCE_DIR) +
                "/scenarios/../models/three_legged.xml (it has leg1, leg2, leg3)");
  EXPECT_EQ(
      shipped_error(name, "    actuator: leg1\n", "    actuator: leg1\n    joint: revolute\n"),
      "manipulators[0].joint: expected prismatic on a platform (its legs), got revolute");
  EXPECT_EQ(shipped_error(name, "    actuator: leg1\n",
                          "    actuator: leg1\n    initial_position_m: 0.001\n"),
            "manipulators[0].initial_position_m: expected 0 (a platform starts assembled, at its "
            "legs' zero extension), got 0.001");
  EXPECT_EQ(shipped_error(name, "kind: platform", "kind: tripod"),
            "plant.kind: expected one of: pantograph, platform, got 'tripod'");
  EXPECT_EQ(shipped_error(name, "  kind: platform\n", ""),
            "manipulators[0].joint: expected revolute on a mujoco plant, got prismatic");
  EXPECT_EQ(shipped_error(name, "  kind: platform\n",
                          "  kind: platform\n  platform_load: {force_z_N: {type: noise, "
                          "amplitude: 0.1, bandwidth_hz: 9000}}\n"),
            "plant.platform_load.force_z_N.bandwidth_hz: expected at most the Nyquist rate "
            "1/(2 period_s) = 5000 Hz, got 9000");
  EXPECT_EQ(shipped_error("pantograph_bilateral", "  engine: mujoco\n",
                          "  engine: mujoco\n  platform_load: {}\n"),
            "plant.platform_load: only on a platform (plant.kind: platform)");
  EXPECT_EQ(shipped_error(name, "observer_space: robot", "observer_space: joint"),
            "observer_space: expected one of: robot, function, got 'joint'");
}

TEST(PlatformScenario, PlatformLoadActsOnTheLegsAsTheirShares) {
  // An upward 3 N on the platform's centre: at the assembly each leg's share
  // is 1 N (f = Aᵀ w), the truth f_ext of every leg (with the file's noise
  // hands of 2e-6 N).
  const std::string text = teleop::test::replaced(
      teleop::test::shipped_text("thesis_three_legged_robot_dob"), "  kind: platform\n",
      "  kind: platform\n  platform_load: {force_z_N: {type: constant, value: 3.0}}\n");
  const scenario::Scenario s = scenario::parse_scenario(
      text, std::string(TELEOP_SOURCE_DIR) + "/scenarios/thesis_three_legged_robot_dob.yaml");
  const std::unique_ptr<control::Plant> plant =
      scenario::make_plant(s, scenario::all_manipulators(s));
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(plant->truth(i, 0.0).f_ext_N, 1.0, 1e-5) << i;
}

// ------------------------------------------------------------ hands on joints

TEST(PantographScenario, AHandIsATorqueOnItsJoint) {
  // A constant 1 mN·m on master1's joint from t = 0: the truth carries it
  // (f_hand, in f_ext), and the undriven mechanism turns the joint the
  // hand's way (its first period from rest: Δθ ≈ ½ (M⁻¹ τ)_1 Ts² > 0 and
  // the same sign for a noise hand's first sample).
  const std::string base = teleop::test::shipped_text("pantograph_bilateral");
  const std::string source =
      std::string(TELEOP_SOURCE_DIR) + "/scenarios/pantograph_bilateral.yaml";
  const std::string with_hand = teleop::test::replaced(
      base, "manipulators:\n",
      "hand:\n  - {on: master1, force: {type: constant, value: 1.0e-3}}\nmanipulators:\n");
  const scenario::Scenario s = scenario::parse_scenario(with_hand, source);
  const scenario::Scenario plain = scenario::parse_scenario(base, source);
  const std::unique_ptr<control::Plant> pushed =
      scenario::make_plant(s, scenario::all_manipulators(s));
  const std::unique_ptr<control::Plant> free =
      scenario::make_plant(plain, scenario::all_manipulators(plain));
  const control::PlantTruthSample t0 = pushed->truth(0, 0.0);
  EXPECT_EQ(t0.f_hand_N, 1.0e-3);
  EXPECT_NEAR(t0.f_ext_N - free->truth(0, 0.0).f_ext_N, 1.0e-3, 1e-15);
  EXPECT_EQ(pushed->truth(1, 0.0).f_hand_N, 0.0);
  const double zero[4] = {0.0, 0.0, 0.0, 0.0};
  pushed->advance(0.0, zero);
  free->advance(0.0, zero);
  EXPECT_GT(pushed->truth(0, s.period_s).x_m - free->truth(0, s.period_s).x_m, 0.0);
  // Hands on a mujoco plant act on manipulators only.
  const std::string on_load = teleop::test::replaced(
      base, "manipulators:\n",
      "hand:\n  - {on: load, force: {type: constant, value: 1.0}}\nmanipulators:\n");
  EXPECT_EQ(teleop::test::after_line(scenario_error(on_load, source), source),
            "hand[0].on: no load in this scenario (add `load:`)");
}

TEST(PlatformScenario, TracePoseFollowsTheLegsAsThePlantsPose) {
  // The trace's platform_z/roll/pitch come from the legs' extensions by the
  // small-angle plane (no MuJoCo in the recorder). With the legs driven by
  // a PD to (+1, −0.5, +0.2) mm they agree with the simulated platform's
  // pose within 5 nm and 2 µrad (the legs' tilt and second-order terms).
  const scenario::Scenario s = teleop::test::load_shipped("thesis_three_legged_robot_dob");
  const record::TraceLayout layout = record::make_trace_layout(s);
  ASSERT_TRUE(layout.platform_pose.has_value());
  const auto& cols = layout.columns;
  for (const char* name : {"platform_z", "platform_roll", "platform_pitch"}) {
    EXPECT_NE(std::find(cols.begin(), cols.end(), name), cols.end()) << name;
  }
  control::MujocoPlatformPlant plant(scenario::platform_config(s));
  const double target[3] = {1.0e-3, -0.5e-3, 0.2e-3};
  double currents[3] = {};
  for (int k = 0; k < 10000; ++k) {  // 1 s at 0.1 ms
    for (std::size_t i = 0; i < 3; ++i) {
      const control::PlantTruthSample t = plant.truth(i, k * s.period_s);
      // ~7.3 N of weight per leg, plus a stiff PD: 2.92 N/A drives.
      currents[i] = (7.3 + 4.0e4 * (target[i] - t.x_m) - 400.0 * t.v_m_s) / 2.92;
    }
    plant.advance(k * s.period_s, currents);
  }
  const std::array<double, 9>& a = *layout.platform_pose;
  double x[3];
  for (std::size_t i = 0; i < 3; ++i) x[i] = plant.truth(i, 1.0).x_m;
  const control::PlatformPose truth = plant.platform_pose();
  const double z = a[0] * x[0] + a[1] * x[1] + a[2] * x[2];
  const double roll = a[3] * x[0] + a[4] * x[1] + a[5] * x[2];
  const double pitch = a[6] * x[0] + a[7] * x[1] + a[8] * x[2];
  EXPECT_NEAR(z, truth.z_m, 5e-9);
  EXPECT_NEAR(roll, truth.roll_rad, 2e-6);
  EXPECT_NEAR(pitch, truth.pitch_rad, 2e-6);
  EXPECT_GT(std::abs(roll) + std::abs(pitch), 1e-3);  // the platform did tilt
}
