// Disturbance observers in function space (observer_space: function, thesis
// §5.6.2.2): the coordinator's DOB per function against its closed form, its
// equivalence with the nodes' DOBs for a linear T at equal cutoffs, what a
// cutoff per function changes, a bumpless HOLD, and the shipped scenarios.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "shipped_scenarios.hpp"
#include "teleop/control/coordinator.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/record/metrics.hpp"
#include "teleop/scenario/builders.hpp"

namespace control = teleop::control;
namespace scenario = teleop::scenario;
namespace record = teleop::record;
namespace process = teleop::process;
using teleop::test::load_shipped;
using teleop::test::replaced;
using teleop::test::shipped_text;

namespace {

constexpr double kTs = 1e-4;

control::FunctionConfig row(const char* name, std::vector<double> c, double dob_cutoff) {
  control::FunctionConfig f;
  f.name = name;
  f.kind = control::FunctionKind::position;
  f.coefficients = std::move(c);
  f.controller.type = control::ControllerType::smc;
  f.controller.C = 30.0;
  f.controller.D = 50.0;
  f.controller.limit = 1e3;
  f.dob_cutoff_rad_s = dob_cutoff;
  return f;
}

// Three legs as exact double integrators ẍ_i = a_i − d_i (a held over each
// period, d constant), under ε = x1 + x2 + x3, x1 − x2, x1 − x3 held at 0,
// each function's DOB at g.
struct Legs {
  control::FunctionCoordinator c;
  control::CoordinatorOutput out;
  control::Vec x, v, f;
  explicit Legs(double g)
      : c({row("translation", {1, 1, 1}, g), row("rotation_12", {1, -1, 0}, g),
           row("rotation_13", {1, 0, -1}, g)},
          3, kTs),
        out(c.make_output()),
        x(control::Vec::Zero(3)),
        v(control::Vec::Zero(3)),
        f(control::Vec::Zero(3)) {}
  void tick(int k, const double (&d)[3]) {
    c.step(k * kTs, x, v, f, out);
    for (int i = 0; i < 3; ++i) {
      const double a = out.a(i) - d[i];
      x(i) += v(i) * kTs + 0.5 * a * kTs * kTs;
      v(i) += a * kTs;
    }
  }
};

}  // namespace

TEST(FunctionDob, EstimatesTheDisturbanceProjectedOnEachFunction) {
  // d = (0.3, −0.2, 0.5) m/s² on the legs: the virtual plants see T d =
  // (0.6, 0.5, −0.2). With g = 500 rad/s (e^{−g t}) and the SMC's own
  // transient the estimate is within 0.05 % of T d after 40 ms, exact after
  // 2 s, and the functions then sit at their references with no steady error
  // (without the DOB the SMC would leave ε_j = −(T d)_j / (C D)).
  Legs legs(500.0);
  const double d[3] = {0.3, -0.2, 0.5};
  const double td[3] = {0.6, 0.5, -0.2};
  for (int k = 0; k < 400; ++k) legs.tick(k, d);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(legs.out.dhat(j), td[j], 5e-4 * std::abs(td[j])) << j;
  for (int k = 400; k < 20000; ++k) legs.tick(k, d);
  for (int j = 0; j < 3; ++j) {
    EXPECT_NEAR(legs.out.dhat(j), td[j], 1e-12) << j;
    EXPECT_NEAR(legs.out.eps(j), 0.0, 1e-12) << j;
  }
}

TEST(FunctionDob, FollowsTheFirstOrderLawTickByTick) {
  // At rest with a = 0 held, one leg pushed by d: the plant's ε̇_j = −(T d)_j t
  // and the filter z_k = z_{k−1} + α (u + g ε̇ − z_{k−1}) give d̂ exactly as
  // the recursion below, computed alongside.
  control::FunctionCoordinator c({row("translation", {1, 1, 1}, 500.0),
                                  row("rotation_12", {1, -1, 0}, 500.0),
                                  row("rotation_13", {1, 0, -1}, 500.0)},
                                 3, kTs);
  control::CoordinatorOutput out = c.make_output();
  const double alpha = control::filter_alpha(500.0, kTs);
  control::Vec x = control::Vec::Zero(3), v = control::Vec::Zero(3), f = control::Vec::Zero(3);
  double z = 0.0, a_prev = 0.0;
  for (int k = 0; k < 50; ++k) {
    v(0) = -1.0 * k * kTs;  // leg 1 under d = 1 m/s², the others still
    c.step(k * kTs, x, v, f, out);
    const double rate = v(0);  // ε̇ of the translation row
    z += alpha * (a_prev + 500.0 * rate - z);
    EXPECT_NEAR(out.dhat(0), z - 500.0 * rate, 1e-12) << k;
    a_prev = out.a(0) + out.a(1) + out.a(2);
  }
}

TEST(FunctionDob, RestartsFromZeroAfterAHold) {
  Legs legs(500.0);
  const double d[3] = {1.0, 1.0, 1.0};
  for (int k = 0; k < 200; ++k) legs.tick(k, d);
  ASSERT_GT(std::abs(legs.out.dhat(0)), 1.0);
  const double u = legs.out.a.sum();  // the translation row's last command, T_1 a
  legs.c.begin_reengage(0.05);
  legs.tick(200, d);
  // The first step after a HOLD: the filter starts at rest (z = g ε̇), so
  // d̂ = α·u exactly, the last command's share only.
  EXPECT_NEAR(legs.out.dhat(0), control::filter_alpha(500.0, kTs) * u, 1e-12 * std::abs(u));
}

TEST(FunctionDob, StepsAllocateNothing) {
  Legs legs(500.0);
  const double d[3] = {0.1, 0.2, 0.3};
  legs.tick(0, d);
  EXPECT_EQ(teleop::test::allocations_during([&] {
              for (int k = 1; k < 100; ++k) legs.tick(k, d);
            }),
            0);
}

TEST(FunctionDob, ADiscreteSmcComingIntoForceTakesOverWithoutItsDhat) {
  // At 0.5 s the translation passes from the continuous SMC to a discrete
  // SMC on the same row (ramp 0). The discrete law starts from the row's
  // share of last tick's command, T_j a − d̂_j; the DOB then adds d̂_j again,
  // so the command goes on without the step of d̂_j = 0.6 m/s² that starting
  // from T_j a would make (0.625 measured so). What is left, 0.025 m/s², is
  // the law's own first increment, Ku·D·σ with σ = the switch's 0.05 m/s
  // return rate.
  control::FunctionConfig discrete = row("translation_d", {1, 1, 1}, 500.0);
  discrete.controller.type = control::ControllerType::smc_discrete;
  discrete.controller.Ku = 0.01;
  control::PhaseConfig first{"continuous", {0, 1, 2}, {}, 0.0};
  control::PhaseConfig second{"discrete", {3, 1, 2}, {}, 0.0};
  second.start = {control::PhaseTrigger::Source::time, 0, true, 0.5};
  control::FunctionCoordinator c({row("translation", {1, 1, 1}, 500.0),
                                  row("rotation_12", {1, -1, 0}, 500.0),
                                  row("rotation_13", {1, 0, -1}, 500.0), discrete},
                                 3, kTs, -1, -1, {first, second});
  control::CoordinatorOutput out = c.make_output();
  control::Vec x = control::Vec::Zero(3), v = control::Vec::Zero(3), f = control::Vec::Zero(3);
  const double d[3] = {0.3, -0.2, 0.5};  // T d: 0.6 on the translation
  double before = 0.0, jump = 0.0;
  for (int k = 0; k <= 5001; ++k) {
    c.step(k * kTs, x, v, f, out);
    const double translation = out.a.sum();
    if (k == 5000) jump = std::abs(translation - before);
    before = translation;
    for (int i = 0; i < 3; ++i) {
      const double a = out.a(i) - d[i];
      x(i) += v(i) * kTs + 0.5 * a * kTs * kTs;
      v(i) += a * kTs;
    }
  }
  EXPECT_NEAR(jump, 0.01 * 50.0 * 0.05, 1e-3);
}

namespace {

std::vector<record::TickRecord> run(const scenario::Scenario& s) {
  std::vector<record::TickRecord> rows;
  process::run_inprocess(s, {}, [&](const record::TickRecord& r) { rows.push_back(r); });
  return rows;
}

scenario::Scenario parsed(const std::string& text) {
  return scenario::parse_scenario(text, "variant.yaml");
}

}  // namespace

TEST(FunctionDob, EqualsTheRobotSpaceObserversForALinearTAtEqualCutoffs) {
  // docs/control.md: the observer is linear and T constant, so T·(the legs'
  // DOBs) is the functions' DOBs; the runs differ by rounding only. The
  // uncoupled legs of thesis_three_legged with noise forces of 0.5 N, 1 s.
  std::string text = replaced(shipped_text("thesis_three_legged"), "duration_s: 10.0",
                              "duration_s: 1.0\nhand:\n"
                              "  - {on: leg1, force: {type: noise, amplitude: 0.5, bandwidth_hz: "
                              "200, seed: 1}}\n"
                              "  - {on: leg2, force: {type: noise, amplitude: 0.5, bandwidth_hz: "
                              "200, seed: 2}}\n"
                              "  - {on: leg3, force: {type: noise, amplitude: 0.5, bandwidth_hz: "
                              "200, seed: 3}}");
  text = replaced(text, "settle_s: 1.0", "settle_s: 0.1");
  const std::vector<record::TickRecord> robot = run(parsed(text));
  const std::vector<record::TickRecord> function = run(
      parsed(replaced(text, "plant_substeps: 1", "plant_substeps: 1\nobserver_space: function")));
  ASSERT_EQ(robot.size(), function.size());
  double dx = 0.0, di = 0.0, peak_x = 0.0, peak_dhat = 0.0;
  for (std::size_t k = 0; k < robot.size(); ++k) {
    for (int i = 0; i < 3; ++i) {
      dx = std::max(dx, std::abs(robot[k].x[i] - function[k].x[i]));
      di = std::max(di, std::abs(robot[k].current[i] - function[k].current[i]));
      peak_x = std::max(peak_x, std::abs(robot[k].x[i]));
      peak_dhat = std::max(peak_dhat, std::abs(function[k].dhat[i]));
      EXPECT_EQ(robot[k].dhat[i], 0.0);
    }
  }
  EXPECT_GT(peak_x, 1e-6);    // the noise moves the legs
  EXPECT_GT(peak_dhat, 0.1);  // and the functions' DOBs see it (m/s²)
  EXPECT_LT(dx, 1e-12 * peak_x + 1e-18);
  EXPECT_LT(di, 1e-9);
}

TEST(FunctionDob, ACutoffPerFunctionChangesTheRunAndHelpsTheForceRow) {
  // bilateral_function_dob.yaml (force sum at 2000 rad/s, position
  // difference at 500) over 10 s against default.yaml: the force error
  // falls, the position error stays within 5 % of default's.
  const auto metrics = [](const scenario::Scenario& s) {
    const record::TraceLayout layout = record::make_trace_layout(s);
    record::MetricsAccumulator m(s, layout);
    process::run_inprocess(s, {}, [&](const record::TickRecord& r) { m.add(r); });
    return m.result();
  };
  const record::Metrics robot =
      metrics(parsed(replaced(shipped_text("default"), "duration_s: 60.0", "duration_s: 10.0")));
  const record::Metrics function = metrics(parsed(
      replaced(shipped_text("bilateral_function_dob"), "duration_s: 60.0", "duration_s: 10.0")));
  ASSERT_TRUE(robot.force_error_rms_N && function.force_error_rms_N);
  ASSERT_TRUE(robot.position_error_rms_m && function.position_error_rms_m);
  EXPECT_LT(*function.force_error_rms_N, 0.9 * *robot.force_error_rms_N);
  EXPECT_LT(*function.position_error_rms_m, 1.05 * *robot.position_error_rms_m);
}

TEST(FunctionDob, EnteringHoldBlendsFromTheCurrentItHad) {
  // With the coordinator compensating, the node's law gets a − F̂_dis/M_n
  // while ACTIVE; on HOLD its own DOB takes over from the same current.
  const scenario::Scenario s = load_shipped("bilateral_function_dob");
  control::NodeController node(scenario::node_config(s, 1));
  control::NodeSafety safety(scenario::node_safety_config(s, 1));
  ASSERT_TRUE(node.config().coordinator_compensates);
  double i_active = 0.0;
  for (int k = 0; k < 200; ++k) {
    const control::NodeEstimate e = node.observe(0.0, k == 0 ? 0.0 : i_active);
    i_active = scenario::actuate_node(node, safety, k * 1e-3, 0.0, false, 4.0, 0, e).current_A;
  }
  // 4 m/s² on a nominal 0.2 kg at 1 N/A: 0.8 A whatever the DOB holds.
  EXPECT_NEAR(i_active, 0.8, 1e-9);
  const control::NodeEstimate e = node.observe(0.0, i_active);
  const double i_hold = scenario::actuate_node(node, safety, 0.2, 0.0, true, 4.0, 0, e).current_A;
  EXPECT_NEAR(i_hold, i_active, 0.05 * i_active);
}

TEST(FunctionDob, ShippedPlatformScenariosTrackTheTranslationAndAgree) {
  // Both placements on the MuJoCo platform (2 s of the files): the
  // translation within 5 % RMS of its 2 µm amplitude, and the two runs
  // equal to rounding (equal cutoffs).
  std::vector<std::vector<record::TickRecord>> runs;
  for (const char* name : {"thesis_three_legged_robot_dob", "thesis_three_legged_function_dob"}) {
    scenario::Scenario s = load_shipped(name);
    s.duration_s = 2.0;
    runs.push_back(run(s));
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (const auto& rows : runs) {
    double sq = 0.0;
    int n = 0;
    for (const record::TickRecord& r : rows) {
      if (r.t_s < 1.0) continue;
      const double e = r.eps[0] - 2e-6 * std::sin(r.t_s);
      sq += e * e;
      ++n;
    }
    EXPECT_LT(std::sqrt(sq / n), 0.05 * 2e-6);
  }
  double dx = 0.0;
  for (std::size_t k = 0; k < runs[0].size(); ++k) {
    for (int i = 0; i < 3; ++i) dx = std::max(dx, std::abs(runs[0][k].x[i] - runs[1][k].x[i]));
  }
  EXPECT_LT(dx, 1e-15);
}
