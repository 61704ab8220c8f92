// Planar bilateral teleoperation with two pantographs end to end:
// scenarios/pantograph_bilateral.yaml on the MuJoCo plant. Its keys
// (plant.mechanisms, a manipulator's mechanism, the tip's operator, wall and
// workspace) and their errors, the trace columns and summary block they add,
// the chapter-4 bars in task space in process, and the loop closure.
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
#include "teleop/process/inprocess.hpp"
#include "teleop/record/metrics.hpp"
#include "teleop/scenario/builders.hpp"
#include "teleop/scenario/scenario.hpp"

namespace control = teleop::control;
namespace scenario = teleop::scenario;
namespace record = teleop::record;
namespace process = teleop::process;

namespace {

const std::string kName = "pantograph_bilateral";

std::string error_of(const std::string& from, const std::string& to) {
  return teleop::test::shipped_error(kName, from, to);
}

struct RunResult {
  record::Metrics metrics;
  process::InProcessResult result;
  std::vector<std::array<double, 4>> x;        // true joint angles per tick
  std::vector<std::array<double, 4>> current;  // applied currents per tick
  bool all_active = true;
};

RunResult run(const scenario::Scenario& s, std::uint64_t ticks = 0) {
  RunResult out;
  record::MetricsAccumulator metrics(s, record::make_trace_layout(s));
  process::InProcessOptions options;
  options.ticks = ticks;
  out.result = process::run_inprocess(s, options, [&](const record::TickRecord& r) {
    metrics.add(r);
    out.x.push_back({r.x[0], r.x[1], r.x[2], r.x[3]});
    out.current.push_back({r.current[0], r.current[1], r.current[2], r.current[3]});
    for (std::size_t i = 0; i < 4; ++i) {
      out.all_active = out.all_active && r.mode[i] == 0;
    }
  });
  out.metrics = metrics.result();
  return out;
}

// The whole shipped run (6 s, about 2 s of wall time), shared by the tests.
const RunResult& shipped_run() {
  static const RunResult r = run(teleop::test::load_shipped(kName));
  return r;
}

TEST(PantographBilateral, LoadsTheMechanisms) {
  const scenario::Scenario s = teleop::test::load_shipped(kName);
  ASSERT_EQ(s.plant.mechanisms.size(), 2u);
  const scenario::MechanismSpec& master = s.plant.mechanisms[0];
  const scenario::MechanismSpec& slave = s.plant.mechanisms[1];
  EXPECT_EQ(master.name, "master");
  EXPECT_EQ(slave.model_path,
            std::string(TELEOP_SOURCE_DIR) + "/scenarios/../models/pantograph.xml");
  ASSERT_TRUE(master.op && !master.wall && slave.wall && !slave.op);
  EXPECT_DOUBLE_EQ(master.op->stiffness_N_per_m, 200.0);
  EXPECT_DOUBLE_EQ(master.op->intent_y.phase_rad, 1.5707963267948966);
  EXPECT_DOUBLE_EQ(slave.wall->y_m, -0.075);
  ASSERT_TRUE(slave.workspace);
  EXPECT_DOUBLE_EQ(slave.workspace->x_max_m, 0.010);
  const std::vector<std::size_t> mechanism = {
      s.manipulators[0].mechanism, s.manipulators[1].mechanism, s.manipulators[2].mechanism,
      s.manipulators[3].mechanism};
  EXPECT_EQ(mechanism, (std::vector<std::size_t>{0, 0, 1, 1}));
  // Which manipulator drives which motor comes from the models.
  const std::vector<scenario::MechanismModel> models = scenario::mechanism_models(s);
  ASSERT_EQ(models.size(), 2u);
  EXPECT_EQ(models[1].theta1, 2u);
  EXPECT_EQ(models[1].theta5, 3u);
  ASSERT_TRUE(models[1].loads.wall);
  EXPECT_DOUBLE_EQ(models[1].loads.wall->normal_y, 1.0);
}

TEST(PantographBilateral, TheTraceAndSummaryCarryTheTips) {
  const scenario::Scenario s = teleop::test::load_shipped(kName);
  const record::TraceLayout layout = record::make_trace_layout(s);
  const std::vector<std::string>& c = layout.columns;
  const auto at = [&](const std::string& name) {
    return std::find(c.begin(), c.end(), name) - c.begin();
  };
  for (const char* name :
       {"tip_x_master", "tip_y_master", "hand_x_master", "hand_y_master", "fop_x_master",
        "fop_y_master", "tip_x_slave", "tip_y_slave", "fenv_x_slave", "fenv_y_slave"}) {
    EXPECT_LT(at(name), static_cast<long>(c.size())) << name;
  }
  // No tip path is tracked (the functions are differences and sums), and
  // the master has no wall, the slave no hand.
  for (const char* name : {"ref_x_master", "fenv_x_master", "hand_x_slave"}) {
    EXPECT_EQ(at(name), static_cast<long>(c.size())) << name;
  }
  EXPECT_LT(at("tip_x_master"), at("tip_x_slave"));
  const nlohmann::json j = record::make_summary(s, "inprocess", record::Metrics{}, 0.0);
  ASSERT_TRUE(j.contains("mechanisms"));
  EXPECT_EQ(j["mechanisms"]["slave"]["wall"]["normal"], nlohmann::json({0.0, 1.0}));
  EXPECT_EQ(j["mechanisms"]["slave"]["wall"]["point_m"], nlohmann::json({0.0, -0.075}));
  EXPECT_EQ(j["mechanisms"]["master"]["wall"], nullptr);
  EXPECT_EQ(j["mechanisms"]["master"]["workspace_m"][0], -0.010);
}

TEST(PantographBilateral, BadMechanismKeysNameTheKey) {
  const std::string s = std::string(TELEOP_SOURCE_DIR) + "/scenarios/../models/";
  // {text in the file, replaced by, the message after file:line}
  const std::array<std::array<std::string, 3>, 9> cases = {{
      {"mechanism: slave\n    joint: revolute\n    actuator: motor2",
       "mechanism: slav\n    joint: revolute\n    actuator: motor2",
       "manipulators[3].mechanism: no mechanism named 'slav' (have: master, slave)"},
      {"    mechanism: master\n", "",
       "manipulators[0].mechanism: missing required key (the plant has 2 mechanisms: master, "
       "slave)"},
      {"- name: slave\n", "- name: master\n",
       "plant.mechanisms[1].name: mechanism 'master' is named twice"},
      {"normal_x: 0.0, normal_y: 1.0", "normal_x: 0.0, normal_y: 0.0",
       "plant.mechanisms[1].wall.normal_x: the normal (normal_x, normal_y) must not be (0, 0)"},
      {"y_m: -0.075,", "y_m: -0.06,",
       "plant.mechanisms[1].wall: the tip starts inside the wall (the tip starts at (0.000, "
       "-69.172) mm)"},
      {"x_min_m: -0.010, x_max_m: 0.010", "x_min_m: 0.010, x_max_m: 0.010",
       "plant.mechanisms[0].workspace.x_max_m: expected a number above x_min_m, got 0.010"},
      {"stiffness_N_per_m: 2000.0", "stiffness_N_per_m: -1",
       "plant.mechanisms[1].wall.stiffness_N_per_m: expected a number >= 0, got -1"},
      {"    mechanism: slave\n    joint: revolute\n    actuator: motor1",
       "    mechanism: master\n    joint: revolute\n    actuator: motor1",
       "manipulators[2].actuator: actuator 'motor1' drives manipulators[0] already"},
      {"- name: slave\n      model: ../models/pantograph.xml",
       "- name: slave\n      model: ../models/none.xml",
       "plant.mechanisms[1].model: no such file: " + s + "none.xml"},
  }};
  for (const auto& [from, to, message] : cases) {
    EXPECT_EQ(error_of(from, to), message) << to;
  }
  // `model` and `mechanisms` at once; a mechanism no manipulator drives.
  EXPECT_EQ(error_of("  engine: mujoco\n", "  engine: mujoco\n  model: x.xml\n"),
            "plant.mechanisms: give `model` (one mechanism) or `mechanisms`, not both");
  const std::string idle = error_of(
      "manipulators:", "    - {name: spare, model: ../models/pantograph.xml}\nmanipulators:");
  EXPECT_EQ(idle, "plant.mechanisms[2]: no joint drives mechanism \"spare\"");
  const std::string missing_intent = error_of(
      "        intent_x: {type: sine, offset_m: 0.0, amplitude_m: 0.005, omega_rad_s: "
      "3.141592653589793}\n",
      "");
  EXPECT_EQ(missing_intent,
            "plant.mechanisms[0].operator.intent_x: missing required key (expected a map with a "
            "type)");
}

// The bars of chapter 4 in task space (summary.json's keys, tips'
// figures): position error rms ≤ 0.5 % of the master tip's motion, force
// error rms ≤ 5 % of the peak contact force; no singular tick, no node out
// of ACTIVE.
TEST(PantographBilateral, MeetsTheChapter4BarsInTaskSpace) {
  const RunResult& r = shipped_run();
  const record::Metrics& m = r.metrics;
  ASSERT_TRUE(m.position_error_rms_m && m.master_motion_p2p_m && m.force_error_rms_N &&
              m.peak_contact_force_N && m.contact_fraction && m.rfob_error_rms_N);
  std::printf(
      "position error rms %.3f um of master motion %.3f mm (%.3f %%); force error rms %.2f mN "
      "of peak %.3f N (%.2f %%); RFOB error %.2f mN; contact %.1f %%\n",
      *m.position_error_rms_m * 1e6, *m.master_motion_p2p_m * 1e3,
      100 * *m.position_error_rms_m / *m.master_motion_p2p_m, *m.force_error_rms_N * 1e3,
      *m.peak_contact_force_N, 100 * *m.force_error_rms_N / *m.peak_contact_force_N,
      *m.rfob_error_rms_N * 1e3, 100 * *m.contact_fraction);
  EXPECT_LE(*m.position_error_rms_m, 0.005 * *m.master_motion_p2p_m);
  EXPECT_LE(*m.force_error_rms_N, 0.05 * *m.peak_contact_force_N);
  // The hand's circle: 10 mm across in x, from the start down to the wall
  // in y (the tips stop at it): the box's diagonal √(10² + 5.8²) ≈ 11.6 mm.
  EXPECT_NEAR(*m.master_motion_p2p_m, 11.8e-3, 0.5e-3);
  // Pressing 4.17 mm past the face at 200 N/m, in series with the wall.
  EXPECT_NEAR(*m.peak_contact_force_N, 200.0 * 2000.0 / 2200.0 * 4.172e-3, 0.03);
  EXPECT_GT(*m.contact_fraction, 0.3);
  EXPECT_EQ(m.singular_ticks, 0u);
  EXPECT_TRUE(m.finite);
  EXPECT_TRUE(r.all_active);
}

// The recorded currents, applied to a plant of the scenario's own, give the
// recorded angles bit for bit (the run's plant is the one simulated), and
// both loops stay closed within 1 µm all along.
TEST(PantographBilateral, ReplayedCurrentsRepeatTheRunWithTheLoopsClosed) {
  const scenario::Scenario s = teleop::test::load_shipped(kName);
  const RunResult& r = shipped_run();
  control::MujocoJointPlant plant(scenario::mujoco_config(s));
  double worst[2] = {0.0, 0.0};
  for (std::size_t k = 0; k < r.x.size(); ++k) {
    for (std::size_t i = 0; i < 4; ++i) {
      ASSERT_EQ(plant.truth(i, 0.0).x_m, r.x[k][i]) << "tick " << k << " joint " << i;
    }
    for (std::size_t m = 0; m < 2; ++m) {
      worst[m] = std::max(worst[m], plant.mechanism(m).loop_closure_violation_m());
    }
    plant.advance(static_cast<double>(k) * s.period_s, r.current[k].data());
  }
  std::printf("loop closure: master %.1f nm, slave %.1f nm at worst\n", worst[0] * 1e9,
              worst[1] * 1e9);
  EXPECT_LE(worst[0], 1e-6);
  EXPECT_LE(worst[1], 1e-6);
  EXPECT_EQ(plant.diverged_periods(), 0u);
}

// Each site's plant_sim may simulate its own pantograph (--manipulators of
// whole mechanisms): the slave's alone moves as it does beside the master,
// bit for bit, under the run's currents; a subset that splits a mechanism is
// refused.
TEST(PantographBilateral, APlantSimulatesWholeMechanisms) {
  const scenario::Scenario s = teleop::test::load_shipped(kName);
  const RunResult& r = shipped_run();
  const std::unique_ptr<control::Plant> slave = scenario::make_plant(s, {2, 3});
  ASSERT_EQ(slave->size(), 2u);
  for (std::size_t k = 0; k < 1000; ++k) {
    ASSERT_EQ(slave->truth(0, 0.0).x_m, r.x[k][2]) << "tick " << k;
    ASSERT_EQ(slave->truth(1, 0.0).x_m, r.x[k][3]) << "tick " << k;
    const double currents[2] = {r.current[k][2], r.current[k][3]};
    slave->advance(static_cast<double>(k) * s.period_s, currents);
  }
  EXPECT_THROW((void)scenario::make_plant(s, {0, 2}), std::invalid_argument);
  EXPECT_THROW((void)scenario::make_plant(s, {3}), std::invalid_argument);
  EXPECT_EQ(scenario::make_plant(s, {0, 1})->size(), 2u);
}

TEST(PantographBilateral, TwoRunsAreIdentical) {
  const scenario::Scenario s = teleop::test::load_shipped(kName);
  const RunResult a = run(s, 800);  // into the first contact (from 0.55 s)
  ASSERT_EQ(a.x.size(), 800u);
  for (std::size_t k = 0; k < a.x.size(); ++k) {
    ASSERT_EQ(a.x[k], shipped_run().x[k]) << "tick " << k;
  }
}

}  // namespace
