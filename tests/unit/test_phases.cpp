// Function sets switched while running (thesis §3.2.4): the coordinator's
// phases, their triggers and bumpless transfer, the scenario keys and their
// errors, and switching.yaml's bars.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "scenario_error.hpp"
#include "shipped_scenarios.hpp"
#include "teleop/control/coordinator.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/record/metrics.hpp"
#include "teleop/record/trace.hpp"
#include "teleop/scenario/builders.hpp"
#include "teleop/scenario/scenario.hpp"

namespace control = teleop::control;
namespace scenario = teleop::scenario;
namespace record = teleop::record;
namespace process = teleop::process;
using control::Vec;

namespace {

control::FunctionConfig row(const char* name, control::FunctionKind kind, std::vector<double> c) {
  control::FunctionConfig f;
  f.name = name;
  f.kind = kind;
  f.coefficients = std::move(c);
  if (kind == control::FunctionKind::force) {
    f.controller.type = control::ControllerType::force;
    f.controller.Kf = 5.0;
  } else {
    f.controller.type = control::ControllerType::smc;
    f.controller.C = 40.0;
    f.controller.D = 100.0;
  }
  return f;
}

Vec vec(double a, double b) {
  Vec v(2);
  v << a, b;
  return v;
}

// position_difference, force_sum and sum_position (x1 + x2 → 0); phase one
// the first two, phase two from t = 0.01 s the difference and the sum
// (keeping the sum's offset when keep_offset).
control::FunctionCoordinator two_phases(double ramp_s, bool keep_offset = false) {
  control::PhaseConfig first{"bilateral", {0, 1}, {}, 0.0};
  control::PhaseConfig second{"rigid", {0, 2}, {}, ramp_s, keep_offset};
  second.start = {control::PhaseTrigger::Source::time, 0, true, 0.01};
  control::FunctionCoordinator c({row("difference", control::FunctionKind::position, {1, -1}),
                                  row("force_sum", control::FunctionKind::force, {1, 1}),
                                  row("sum", control::FunctionKind::position, {1, 1})},
                                 2, 1e-3, 0, 1, {first, second});
  c.set_switch_rate(0.05);
  return c;
}

using teleop::test::replaced;
using teleop::test::shipped_text;

std::string error_of(const std::string& text) {
  return teleop::test::scenario_error(text, "switching.yaml");
}

// The largest tick-to-tick change of either commanded acceleration within
// ±50 ms of t_s.
double largest_step_near(const scenario::Scenario& s, double t_s) {
  double worst = 0.0;
  std::array<double, 2> prev{};
  bool have = false;
  process::run_inprocess(s, {}, [&](const record::TickRecord& r) {
    const bool near = std::abs(r.t_s - t_s) <= 0.05 + 1e-9;
    if (near && have) {
      for (int i = 0; i < 2; ++i) worst = std::max(worst, std::abs(r.accel[i] - prev[i]));
    }
    prev = {r.accel[0], r.accel[1]};
    have = near;
  });
  return worst;
}

}  // namespace

TEST(Phases, SwitchAtItsTickAndTheNewPositionRowStartsWhereItIs) {
  control::FunctionCoordinator c = two_phases(0.0);
  control::CoordinatorOutput out = c.make_output();
  ASSERT_EQ(out.eps.size(), 3);  // one value per function, in force or not
  const Vec x = vec(0.03, 0.01), v = vec(0, 0), f = vec(0, 0);
  for (int k = 0; k < 10; ++k) {
    ASSERT_TRUE(c.step(1e-3 * k, x, v, f, out));
    EXPECT_EQ(out.phase, 0);
    EXPECT_FALSE(out.switched);
  }
  EXPECT_DOUBLE_EQ(out.eps(2), 0.04);  // the sum's value while not in force
  EXPECT_EQ(out.v(2), 0.0);
  ASSERT_TRUE(c.step(0.010, x, v, f, out));
  EXPECT_EQ(out.phase, 1);
  EXPECT_TRUE(out.switched);
  EXPECT_EQ(c.space().T(1, 0), 1.0);
  EXPECT_EQ(c.space().T(1, 1), 1.0);
  // Bumpless: the sum row (0.04 from its reference 0) starts with zero
  // error; its reference moves back at 0.05 m/s, so v is the SMC's answer
  // to that rate alone: C·(−0.05) + D·(−0.05).
  EXPECT_NEAR(out.sigma(2), -0.05, 1e-12);
  EXPECT_NEAR(out.v(2), -40.0 * 0.05 - 100.0 * 0.05, 1e-9);
  EXPECT_EQ(out.v(1), 0.0);  // force_sum no longer in force
  // And it gets there: 0.04 m at 0.05 m/s is 800 ticks.
  for (int k = 11; k < 900; ++k) ASSERT_TRUE(c.step(1e-3 * k, x, v, f, out));
  EXPECT_FALSE(out.reengaging);
}

TEST(Phases, AccelerationsBlendFromTheOldSetOverRamp) {
  control::FunctionCoordinator sharp = two_phases(0.0);
  control::FunctionCoordinator blended = two_phases(0.005);  // 5 ticks
  control::CoordinatorOutput a = sharp.make_output(), b = blended.make_output();
  const Vec x = vec(0.0, 0.0), v = vec(0.0, 0.0), f = vec(1.0, 1.0);  // 2 N on the sum row
  std::vector<double> sharp_a, blended_a;
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(sharp.step(1e-3 * k, x, v, f, a));
    ASSERT_TRUE(blended.step(1e-3 * k, x, v, f, b));
    sharp_a.push_back(a.a(0));
    blended_a.push_back(b.a(0));
  }
  // Before: force control of 2 N, a_m = ½(v_x + v_F) = ½·5·2 = 5. After:
  // both rows hold position, a = 0. The blend takes 5 ticks in equal steps.
  EXPECT_DOUBLE_EQ(sharp_a[9], 5.0);
  EXPECT_DOUBLE_EQ(sharp_a[10], 0.0);
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(blended_a[static_cast<std::size_t>(10 + k)], 5.0 * (1.0 - (k + 1) / 5.0), 1e-12)
        << k;
  }
  EXPECT_DOUBLE_EQ(blended_a[15], 0.0);
}

TEST(Phases, WhenFiresOnTheFirstTickTheSignalCrosses) {
  control::PhaseConfig first{"free", {0, 1}, {}, 0.0};
  control::PhaseConfig second{"pressed", {0, 2}, {}, 0.0};
  second.start = {control::PhaseTrigger::Source::fhat, 1, false, -1.0};  // fhat_1 below −1
  control::FunctionCoordinator c({row("difference", control::FunctionKind::position, {1, -1}),
                                  row("force_sum", control::FunctionKind::force, {1, 1}),
                                  row("sum", control::FunctionKind::position, {1, 1})},
                                 2, 1e-3, 0, 1, {first, second});
  control::CoordinatorOutput out = c.make_output();
  ASSERT_TRUE(c.step(0.0, vec(0, 0), vec(0, 0), vec(0, -1.0), out));
  EXPECT_EQ(out.phase, 0);  // −1 is not below −1
  ASSERT_TRUE(c.step(0.001, vec(0, 0), vec(0, 0), vec(0, -1.01), out));
  EXPECT_EQ(out.phase, 1);
  ASSERT_TRUE(c.step(0.002, vec(0, 0), vec(0, 0), vec(0, 0), out));
  EXPECT_EQ(out.phase, 1);  // phases only go forward
}

TEST(Phases, ACoordinatorStartedLateCatchesUpItsTimedPhases) {
  // A restarted coordinator's first tick is at t = 0.5 s: the phase due at
  // 0.01 s is in force at once.
  control::FunctionCoordinator c = two_phases(0.0);
  control::CoordinatorOutput out = c.make_output();
  ASSERT_TRUE(c.step(0.5, vec(0, 0), vec(0, 0), vec(0, 0), out));
  EXPECT_EQ(out.phase, 1);
  EXPECT_TRUE(out.switched);
}

TEST(Phases, EachPhaseMustBeSquareAndFullRank) {
  control::PhaseConfig first{"ok", {0, 1}, {}, 0.0};
  control::PhaseConfig bad{"bad", {0, 2}, {}, 0.0};
  bad.start = {control::PhaseTrigger::Source::time, 0, true, 1.0};
  try {
    control::FunctionCoordinator({row("difference", control::FunctionKind::position, {1, -1}),
                                  row("force_sum", control::FunctionKind::force, {1, 1}),
                                  row("twice", control::FunctionKind::position, {-2, 2})},
                                 2, 1e-3, 0, 1, {first, bad});
    FAIL() << "a rank-deficient phase was accepted";
  } catch (const control::FunctionSpaceError& e) {
    EXPECT_NE(std::string(e.what()).find("phase 'bad'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'twice' is a linear combination"), std::string::npos)
        << e.what();
  }
}

TEST(PhaseScenario, ErrorsNameTheKeyPath) {
  const std::string text = shipped_text("switching");
  ASSERT_EQ(error_of(text), "");
  EXPECT_NE(error_of(replaced(text, "functions: [position_difference, carry]",
                              "functions: [position_difference, cary]"))
                .find("phases[1].functions[1]: no function 'cary'"),
            std::string::npos);
  const std::string rank = error_of(
      replaced(text, "functions: [position_difference, carry]", "functions: [carry, fixture]"));
  EXPECT_NE(rank.find("phases[1].functions: row 2 'fixture' is a linear combination of row 1 "
                      "'carry'"),
            std::string::npos)
      << rank;
  EXPECT_NE(error_of(replaced(text, "functions: [position_difference, carry]",
                              "functions: [position_difference]"))
                .find("phases[1].functions: expected 2 functions"),
            std::string::npos);
  const std::string early =
      error_of(replaced(text, "    when: {signal: fhat_slave, below: -1.0}", "    at_s: 4.0"));
  EXPECT_NE(early.find("phases[2].at_s: expected a time after the phases before (9 s)"),
            std::string::npos)
      << early;
  const std::string unknown = error_of(replaced(text, "signal: fhat_slave", "signal: fhat_slav"));
  EXPECT_NE(unknown.find("phases[2].when.signal: no signal 'fhat_slav' (have: fhat_master, "
                         "fhat_slave, x_master, x_slave, eps_position_difference"),
            std::string::npos)
      << unknown;
  const std::string both = error_of(
      replaced(text, "    at_s: 9.0\n", "    at_s: 9.0\n    when: {signal: x_master, above: 0}\n"));
  EXPECT_NE(both.find("phases[1]: expected exactly one of at_s and when"), std::string::npos)
      << both;
  const std::string off_tick = error_of(replaced(text, "at_s: 9.0", "at_s: 9.0004"));
  EXPECT_NE(off_tick.find("phases[1].at_s: expected a tick boundary"), std::string::npos)
      << off_tick;
}

TEST(PhaseScenario, SwitchesWhereTheScenarioSaysAndReportsThePhases) {
  const scenario::Scenario s = teleop::test::load_shipped("switching");
  const record::TraceLayout layout = record::make_trace_layout(s);
  EXPECT_EQ(layout.columns.back(), "phase");
  record::MetricsAccumulator metrics(s, layout);
  double fhat_at_switch = 0.0;
  std::uint8_t phase = 0;
  process::run_inprocess(s, {}, [&](const record::TickRecord& r) {
    metrics.add(r);
    if (r.phase == 2 && phase == 1) fhat_at_switch = r.fhat[1];
    phase = r.phase;
  });
  const record::Metrics m = metrics.result();
  ASSERT_EQ(m.phases.size(), 3u);
  EXPECT_EQ(m.phases[1].start_tick, 9000u);
  EXPECT_GT(m.phases[2].start_s, 12.0);  // the third touch of the wall
  EXPECT_LT(m.phases[2].start_s, 13.0);
  EXPECT_LT(fhat_at_switch, -1.0);
  const std::string events = record::phase_events(s, m);
  EXPECT_NE(events.find("\"phase\":\"heavy\",\"reason\":\"at_s 9\",\"t_s\":9.0,\"tick\":9000"),
            std::string::npos)
      << events;
  EXPECT_NE(events.find("\"reason\":\"when fhat_slave below -1\""), std::string::npos) << events;
  // Per function, over the ticks it was in force: the force relation of
  // the bilateral phase, and the virtual bodies' laws.
  ASSERT_TRUE(m.force_error_rms_N && m.peak_contact_force_N);
  EXPECT_LE(*m.force_error_rms_N, 0.05 * *m.peak_contact_force_N);
  for (const record::FunctionMetrics& f : m.functions) {
    ASSERT_TRUE(f.error_rms) << f.name;
    if (f.kind == control::FunctionKind::impedance) {
      EXPECT_LE(*f.error_rms, 0.05 * *m.peak_contact_force_N) << f.name;
    }
  }
}

TEST(PhaseScenario, BlendingMakesTheSwitchSmooth) {
  // The largest tick-to-tick change of the commanded accelerations within
  // ±50 ms of the at_s switch: with the 20 ms blend at most 0.2 of the
  // same figure with ramp_s 0.
  const std::string text = shipped_text("switching");
  const scenario::Scenario blended = scenario::parse_scenario(text, "switching.yaml");
  const scenario::Scenario sharp = scenario::parse_scenario(
      replaced(text, "    at_s: 9.0\n    functions: [position_difference, carry]\n    ramp_s: 0.02",
               "    at_s: 9.0\n    functions: [position_difference, carry]\n    ramp_s: 0"),
      "switching.yaml");
  const double smooth = largest_step_near(blended, 9.0);
  const double step = largest_step_near(sharp, 9.0);
  ASSERT_GT(step, 0.0);
  std::printf(
      "largest acceleration step within 50 ms of the switch: %.4f m/s^2 blended over "
      "20 ms, %.4f m/s^2 with ramp_s 0 (ratio %.3f)\n",
      smooth, step, smooth / step);
  EXPECT_LE(smooth, 0.2 * step) << "blended " << smooth << " m/s^2, sharp " << step << " m/s^2";
}

TEST(Phases, KeepOffsetMakesThePresentValueTheNewReference) {
  // Indexing: the sum row comes into force 0.04 from its reference and
  // keeps that offset instead of returning at the switch rate.
  control::FunctionCoordinator c = two_phases(0.0, true);
  control::CoordinatorOutput out = c.make_output();
  const Vec x = vec(0.03, 0.01), v = vec(0, 0), f = vec(0, 0);
  for (int k = 0; k < 2000; ++k) {
    ASSERT_TRUE(c.step(1e-3 * k, x, v, f, out));
    if (k >= 10) {
      EXPECT_EQ(out.sigma(2), 0.0) << k;  // at its kept reference: no error, ever
      EXPECT_EQ(out.v(2), 0.0) << k;
      EXPECT_FALSE(out.reengaging) << k;
    }
  }
}

TEST(PhaseScenario, ClutchIndexesTheSlave) {
  // clutch.yaml: three 3 cm strokes of the master, clutched on the way
  // back. While clutched the slave holds; on release the pair re-engages at
  // the new offset (no jump), and the slave ends 3 strokes up.
  const scenario::Scenario s = teleop::test::load_shipped("clutch");
  const record::TraceLayout layout = record::make_trace_layout(s);
  record::MetricsAccumulator metrics(s, layout);
  double held_from = 0.0, held_worst = 0.0, step_worst = 0.0, a_prev = 0.0;
  double x_m_end = 0.0, x_s_end = 0.0;
  std::uint8_t phase = 0;
  process::run_inprocess(s, {}, [&](const record::TickRecord& r) {
    metrics.add(r);
    const bool clutched = r.phase == 1 || r.phase == 3;
    if (clutched && r.phase != phase) held_from = r.x[1];
    if (clutched) held_worst = std::max(held_worst, std::abs(r.x[1] - held_from));
    for (const double at : {4.0, 8.0}) {
      if (std::abs(r.t_s - at) <= 0.05 && r.tick > 0) {
        step_worst = std::max(step_worst, std::abs(r.accel[1] - a_prev));
      }
    }
    a_prev = r.accel[1];
    phase = r.phase;
    x_m_end = r.x[0];
    x_s_end = r.x[1];
  });
  const record::Metrics m = metrics.result();
  std::printf(
      "clutch: slave held within %.3g m, largest slave acceleration step at release %.4f m/s^2, "
      "position error max %.3g m of %.4f m motion, x_s - x_m at the end %.5f m\n",
      held_worst, step_worst, m.position_error_max_m.value(), m.master_motion_p2p_m.value(),
      x_s_end - x_m_end);
  // It was still settling from the stroke as the clutch began (the 20 ms
  // blend hands it over): a few µm, 0.03 % of the stroke.
  EXPECT_LE(held_worst, 1e-5);
  // Judged from the kept offset while engaged: within 0.5 % of the motion.
  EXPECT_LE(m.position_error_max_m.value(), 0.005 * m.master_motion_p2p_m.value());
  EXPECT_NEAR(x_s_end - x_m_end, 2.0 * m.master_motion_p2p_m.value(), 0.01 * 0.06);
  EXPECT_LE(step_worst, 0.05);  // the slave's smooth stroke, no step
}
