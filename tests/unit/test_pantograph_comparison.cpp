// Classical vs function-based control of the pantograph (thesis §5.5) on the
// same tasks, the figures of docs/control.md's comparison table:
//   - the circle of pantograph_xy_tracking (5 mm at 1 Hz about the centre):
//     function-based (tip functions, SMC), function-based with the classical
//     gains (tip functions, PD), classical (thesis_pantograph_classical: IK
//     to joint PD, table 5-2);
//   - the 5 mm step in x of thesis_pantograph_functional, y held: the same
//     three.
// Each figure is taken from the true motor angles (the tip by eq. 49–55)
// against the tip path itself, so the two formulations are measured alike.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "scenario_error.hpp"
#include "shipped_scenarios.hpp"
#include "teleop/control/kinematics.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/scenario/scenario.hpp"

namespace control = teleop::control;
namespace scenario = teleop::scenario;
namespace process = teleop::process;
namespace record = teleop::record;

namespace {

struct Figures {
  double tip_rms_m = 0.0;  // |p − p_ref| over t ≥ settle_s
  double tip_max_m = 0.0;
  double torque_rms_Nm[2] = {0.0, 0.0};  // K_t i of each motor over t ≥ settle_s
  // The step's x response (from its time): 10–90 % rise, 2 % settling,
  // overshoot; and y's largest departure from its hold.
  double rise_s = 0.0;
  double settle_s = 0.0;
  double overshoot_m = 0.0;
  double y_departure_m = 0.0;
};

struct Step {
  double at_s = 0.0;
  double size_m = 0.0;
};

// The run's figures against the tip path (x_ref, y_ref).
Figures measure(const scenario::Scenario& s, const control::Signal& x_ref,
                const control::Signal& y_ref, const Step* step = nullptr) {
  Figures f;
  double sq = 0.0, tau_sq[2] = {0.0, 0.0};
  std::size_t n = 0;
  std::vector<double> t, x, y;
  const control::PantographGeometry g;
  process::run_inprocess(s, {}, [&](const record::TickRecord& r) {
    const auto tip = control::forward(g, {r.x[0], r.x[1]});
    if (!tip) return;
    t.push_back(r.t_s);
    x.push_back(tip->x_m);
    y.push_back(tip->y_m);
    if (r.t_s < s.settle_s) return;
    const double e = std::hypot(tip->x_m - control::evaluate(x_ref, r.t_s).value,
                                tip->y_m - control::evaluate(y_ref, r.t_s).value);
    sq += e * e;
    f.tip_max_m = std::max(f.tip_max_m, e);
    for (std::size_t i = 0; i < 2; ++i) {
      const double tau = s.manipulators[i].plant.force_constant_N_per_A * r.current[i];
      tau_sq[i] += tau * tau;
    }
    ++n;
  });
  const auto nd = static_cast<double>(n);
  f.tip_rms_m = std::sqrt(sq / nd);
  for (std::size_t i = 0; i < 2; ++i) f.torque_rms_Nm[i] = std::sqrt(tau_sq[i] / nd);
  if (step == nullptr) return f;
  const double x0 = x.front(), y0 = y.front(), target = x0 + step->size_m;
  const auto first = [&](double level) {
    for (std::size_t k = 0; k < t.size(); ++k) {
      if (t[k] >= step->at_s && x[k] >= level) return t[k] - step->at_s;
    }
    return std::numeric_limits<double>::quiet_NaN();
  };
  f.rise_s = first(x0 + 0.9 * step->size_m) - first(x0 + 0.1 * step->size_m);
  for (std::size_t k = t.size(); k-- > 0;) {
    if (std::abs(x[k] - target) > 0.02 * step->size_m) {
      f.settle_s = t[k] + s.period_s - step->at_s;
      break;
    }
  }
  f.overshoot_m = std::max(0.0, *std::max_element(x.begin(), x.end()) - target);
  for (const double v : y) f.y_departure_m = std::max(f.y_departure_m, std::abs(v - y0));
  return f;
}

void print_row(const char* task, const char* control, const Figures& f, bool step) {
  std::printf("| %s | %s | %.2f | %.2f | %.2f | %.2f |", task, control, f.tip_rms_m * 1e6,
              f.tip_max_m * 1e6, f.torque_rms_Nm[0] * 1e3, f.torque_rms_Nm[1] * 1e3);
  if (step) {
    std::printf(" %.0f | %.0f | %.1f | %.1f |", f.rise_s * 1e3, f.settle_s * 1e3,
                f.overshoot_m * 1e6, f.y_departure_m * 1e6);
  }
  std::printf("\n");
}

// The classical gains (table 5-2 read as A/rad, A·s/rad: Kp = 1542.6 1/s²,
// Kd = 77.1 1/s) on a scenario's tip functions, in place of its SMC.
scenario::Scenario with_classical_gains(scenario::Scenario s) {
  const scenario::Scenario classical = teleop::test::load_shipped("thesis_pantograph_classical");
  for (control::FunctionConfig& f : s.functions) f.controller = classical.functions[0].controller;
  return s;
}

TEST(PantographComparison, OnTheCircleTheTipFunctionsTrackBetterThanTheJoints) {
  const scenario::Scenario smc = teleop::test::load_shipped("pantograph_xy_tracking");
  const scenario::Scenario classical = teleop::test::load_shipped("thesis_pantograph_classical");
  const control::Signal& x_ref = smc.functions[0].reference;
  const control::Signal& y_ref = smc.functions[1].reference;
  // The classical file's tip path is the tracking file's circle.
  ASSERT_TRUE(classical.functions[0].tip_path);
  EXPECT_EQ(classical.functions[0].tip_path->x.amplitude, x_ref.amplitude);
  EXPECT_EQ(classical.functions[0].tip_path->y.offset, y_ref.offset);
  const Figures functional = measure(smc, x_ref, y_ref);
  const Figures functional_pd = measure(with_classical_gains(smc), x_ref, y_ref);
  const Figures joints = measure(classical, x_ref, y_ref);
  std::printf(
      "| task | control | tip error rms [µm] | max [µm] | torque rms motor 1 [mN·m] | "
      "motor 2 [mN·m] |\n");
  print_row("circle", "function-based, SMC", functional, false);
  print_row("circle", "function-based, PD of table 5-2", functional_pd, false);
  print_row("circle", "classical, IK + joint PD of table 5-2", joints, false);
  EXPECT_LE(functional.tip_rms_m, 10e-6);
  EXPECT_LT(functional.tip_rms_m, 0.2 * joints.tip_rms_m);
  // With the same gains the two formulations are alike: each makes its own
  // coordinates a double integrator under the node's DOB.
  EXPECT_NEAR(functional_pd.tip_rms_m / joints.tip_rms_m, 1.0, 0.5);
  // The same circle takes about the same torque either way.
  EXPECT_NEAR(functional.torque_rms_Nm[0] / joints.torque_rms_Nm[0], 1.0, 0.2);
}

// On the step the joint PD moves the tip along the image of a straight line
// in joint space, which bows off the x axis; the tip functions with the same
// gains keep y, and with the SMC settle faster.
TEST(PantographComparison, OnTheStepTheTipFunctionsSettleFasterAndHoldY) {
  const scenario::Scenario smc = teleop::test::load_shipped("thesis_pantograph_functional");
  scenario::Scenario classical = teleop::test::load_shipped("thesis_pantograph_classical");
  classical.duration_s = smc.duration_s;
  classical.settle_s = smc.settle_s;
  const control::Signal& x_ref = smc.functions[0].reference;
  const control::Signal& y_ref = smc.functions[1].reference;
  for (control::FunctionConfig& f : classical.functions) {
    f.tip_path->x = x_ref;
    f.tip_path->y = y_ref;
  }
  const Step step{x_ref.at_s, x_ref.value - x_ref.initial};
  const Figures functional = measure(smc, x_ref, y_ref, &step);
  const Figures functional_pd = measure(with_classical_gains(smc), x_ref, y_ref, &step);
  const Figures joints = measure(classical, x_ref, y_ref, &step);
  std::printf(
      "| task | control | tip error rms [µm] | max [µm] | torque rms motor 1 [mN·m] | "
      "motor 2 [mN·m] | rise [ms] | 2 %% settling [ms] | overshoot [µm] | y departure "
      "[µm] |\n");
  print_row("x step", "function-based, SMC", functional, true);
  print_row("x step", "function-based, PD of table 5-2", functional_pd, true);
  print_row("x step", "classical, IK + joint PD of table 5-2", joints, true);
  EXPECT_LT(functional.settle_s, 0.6 * joints.settle_s);
  EXPECT_LT(functional_pd.y_departure_m, 0.5 * joints.y_departure_m);
  EXPECT_NEAR(functional_pd.settle_s, joints.settle_s, 0.01);
  EXPECT_LE(functional.overshoot_m, 0.02 * step.size_m);
}

// θ_ref = IK(p_ref): its rate and acceleration through J are the time
// derivatives of the angle (central differences, 1e-6 relative).
TEST(TipPathReference, RateAndAccelerationAreTheAnglesDerivatives) {
  control::TipPathReference r;
  r.x = control::sine_signal(0.001, 0.005, 6.283185307179586, 0.3);
  r.y = control::sine_signal(-0.07, 0.004, 4.0);
  const double h = 1e-5;
  for (const bool theta5 : {false, true}) {
    r.theta5 = theta5;
    for (const double t : {0.0, 0.13, 0.41, 0.77}) {
      const auto s = control::evaluate(r, t);
      const auto before = control::evaluate(r, t - h), after = control::evaluate(r, t + h);
      ASSERT_TRUE(s && before && after);
      const auto q =
          control::inverse(control::PantographGeometry{},
                           {control::evaluate(r.x, t).value, control::evaluate(r.y, t).value});
      ASSERT_TRUE(q);
      EXPECT_EQ(s->value, theta5 ? q->theta5_rad : q->theta1_rad);
      const double rate = (after->value - before->value) / (2 * h);
      const double accel = (after->rate - before->rate) / (2 * h);
      EXPECT_NEAR(s->rate, rate, 1e-6 * std::max(1.0, std::abs(rate))) << t;
      EXPECT_NEAR(s->accel, accel, 1e-6 * std::max(1.0, std::abs(accel))) << t;
    }
  }
  // Out of reach (0.2 m below the base): no inverse, no sample.
  r.y = control::constant_signal(-0.2);
  EXPECT_FALSE(control::evaluate(r, 0.0));
}

TEST(TipPathReference, BadTipReferencesNameTheKey) {
  const auto error_of = [](const std::string& from, const std::string& to) {
    return teleop::test::shipped_error("thesis_pantograph_classical", from, to);
  };
  EXPECT_EQ(error_of("      motor: theta1\n", "      motor: theta2\n"),
            "functions[0].tip_reference.motor: expected one of: theta1, theta5, got 'theta2'");
  // A 50 mm circle leaves the working mode (the chains cannot reach).
  EXPECT_EQ(error_of("amplitude: 0.005, omega_rad_s: 6.283185307179586,\n",
                     "amplitude: 0.05, omega_rad_s: 6.283185307179586,\n")
                .rfind("functions[0].tip_reference: the path leaves the working mode at t = ", 0),
            0u);
  EXPECT_EQ(
      error_of("    kind: position\n    coefficients: [1.0, 0.0]\n",
               "    kind: position\n    coefficients: [1.0, 0.0]\n    reference: {value: 1}\n"),
      "functions[0].tip_reference: give `reference` or `tip_reference`, not both");
  EXPECT_EQ(error_of("      motor: theta1\n", "      motor: theta1\n      a2_m: 0\n"),
            "functions[0].tip_reference.a2_m: expected a number > 0, got 0");
}

}  // namespace
