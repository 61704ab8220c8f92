// Function kinds beyond position and force (thesis §3.2): the impedance row
// (inertia manipulation, virtual spring) checked against its law and its
// closed-form response, and scaled bilateral rows judged against the
// relations they set (summary.json's per-function figures).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "shipped_scenarios.hpp"
#include "teleop/control/coordinator.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/record/metrics.hpp"
#include "teleop/scenario/scenario.hpp"
#include "vec.hpp"

namespace control = teleop::control;
namespace scenario = teleop::scenario;
namespace record = teleop::record;
namespace process = teleop::process;
using control::Vec;

namespace {

// x1 − x2 held by a PD (Kp 100, Kd 20).
control::FunctionConfig difference_pd() {
  control::FunctionConfig hold;
  hold.name = "difference";
  hold.coefficients = {1, -1};
  hold.controller.type = control::ControllerType::pd;
  hold.controller.Kp = 100.0;
  hold.controller.Kd = 20.0;
  return hold;
}

control::FunctionConfig impedance_row(std::vector<double> c, double m, double b, double k,
                                      double rest) {
  control::FunctionConfig f;
  f.name = "virtual";
  f.kind = control::FunctionKind::impedance;
  f.coefficients = std::move(c);
  f.controller.type = control::ControllerType::impedance;
  f.controller.virtual_mass_kg = m;
  f.controller.virtual_damping_Ns_per_m = b;
  f.controller.virtual_stiffness_N_per_m = k;
  f.controller.rest = rest;
  return f;
}

// The operator's hand, a spring C_h = 200 N/m and damper D_h = 2 N·s/m,
// pulling towards an intent that moves at 5 cm/s from t = 0.
const std::string kHand =
    "operator:\n"
    "  manipulator: arm\n"
    "  stiffness_N_per_m: 200.0\n"
    "  damping_Ns_per_m: 2.0\n"
    "  intent: {type: ramp, rate_m_per_s: 0.05}\n";

// One manipulator (0.5 kg, 1 N/A, some friction the node knows) starting at
// x0 with one impedance row [1], and `hand` (kHand or nothing).
std::string one_body(double m_v, double b_v, double k_v, double rest, double duration_s, double x0,
                     const std::string& hand) {
  return "name: one_body\n"
         "duration_s: " +
         std::to_string(duration_s) +
         "\n"
         "period_s: 0.0001\n"
         "plant_substeps: 1\n"
         "manipulators:\n"
         "  - id: arm\n"
         "    role: master\n"
         "    mass_kg: 0.5\n"
         "    force_constant_N_per_A: 1.0\n"
         "    viscous_friction_Ns_per_m: 0.5\n"
         "    current_limit_A: 50.0\n"
         "    initial_position_m: " +
         std::to_string(x0) +
         "\n"
         "    nominal: {mass_kg: 0.5, force_constant_N_per_A: 1.0, viscous_friction_Ns_per_m: 0.5}\n"
         "    observer: {velocity_cutoff_rad_s: 2000, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: "
         "500}\n"
         "functions:\n"
         "  - name: virtual\n"
         "    kind: impedance\n"
         "    coefficients: [1]\n"
         "    controller: {type: impedance, virtual_mass_kg: " +
         std::to_string(m_v) + ", virtual_damping_Ns_per_m: " + std::to_string(b_v) +
         ", virtual_stiffness_N_per_m: " + std::to_string(k_v) + ", rest: " + std::to_string(rest) +
         "}\n" + hand;
}

// x(t) of M ẍ + B ẋ + K x = K x_∞ from rest at 0 (underdamped).
double step_response(double m, double b, double k, double x_inf, double t) {
  const double wn = std::sqrt(k / m);
  const double zeta = b / (2.0 * std::sqrt(k * m));
  const double wd = wn * std::sqrt(1.0 - zeta * zeta);
  return x_inf *
         (1.0 - std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta * wn / wd * std::sin(wd * t)));
}

record::Metrics metrics_of(const scenario::Scenario& s) {
  const record::TraceLayout layout = record::make_trace_layout(s);
  record::MetricsAccumulator metrics(s, layout);
  process::run_inprocess(s, {}, [&](const record::TickRecord& r) { metrics.add(r); });
  return metrics.result();
}

}  // namespace

TEST(ImpedanceLaw, VirtualObjectAccelerationFromTheProjectedForce) {
  // v = (T_j F̂ − B_v T_j ẋ − K_v (T_j x − ε_0)) / M_v, here for ε = x1 + x2
  // with M_v 0.5, B_v 3, K_v 40, ε_0 0.01; a second row x1 − x2 held by PD.
  const control::FunctionConfig hold = difference_pd();
  control::FunctionCoordinator c({impedance_row({1, 1}, 0.5, 3.0, 40.0, 0.01), hold}, 2, 1e-3);
  control::CoordinatorOutput out = c.make_output();
  const Vec x = vec({0.02, 0.01});
  const Vec v = vec({0.1, 0.1});
  const Vec fhat = vec({1.5, -0.5});  // forces ON the manipulators: 1 N along +ε
  ASSERT_TRUE(c.step(0.0, x, v, fhat, out));
  const double expected = (1.0 - 3.0 * 0.2 - 40.0 * (0.03 - 0.01)) / 0.5;
  EXPECT_DOUBLE_EQ(out.eps(0), 0.03);
  EXPECT_DOUBLE_EQ(out.v(0), expected);
  const double v1 = -100.0 * 0.01;  // PD on x1 − x2 = 0.01, rate 0
  EXPECT_DOUBLE_EQ(out.v(1), v1);
  // a = T⁻¹ v: a1 = (v0 + v1)/2, a2 = (v0 − v1)/2.
  EXPECT_NEAR(out.a(0), 0.5 * (expected + v1), 1e-12);
  EXPECT_NEAR(out.a(1), 0.5 * (expected - v1), 1e-12);
  // Below its rest, with no force, the spring pulls ε up towards ε_0;
  // at rest a push along +ε accelerates +ε by F / M_v.
  ASSERT_TRUE(c.step(0.0, vec({0.0, 0.0}), vec({0, 0}), vec({0, 0}), out));
  EXPECT_DOUBLE_EQ(out.v(0), 40.0 * 0.01 / 0.5);
  ASSERT_TRUE(c.step(0.0, vec({0.005, 0.005}), vec({0, 0}), vec({0.5, 0.5}), out));
  EXPECT_DOUBLE_EQ(out.v(0), (1.0 - 40.0 * (0.01 - 0.01)) / 0.5);
}

TEST(ImpedanceLaw, RejectsANonPositiveMassAndAForeignController) {
  EXPECT_THROW(control::FunctionCoordinator({impedance_row({1}, 0.0, 1, 1, 0)}, 1, 1e-3),
               std::invalid_argument);
  EXPECT_THROW(control::FunctionCoordinator({impedance_row({1}, 1.0, -1, 1, 0)}, 1, 1e-3),
               std::invalid_argument);
  control::FunctionConfig f = impedance_row({1}, 1.0, 1, 1, 0);
  f.controller.type = control::ControllerType::smc;
  EXPECT_THROW(control::FunctionCoordinator({f}, 1, 1e-3), std::invalid_argument);
}

TEST(ImpedanceClosedLoop, VirtualSpringReleasedFollowsTheClosedForm) {
  // Released 1 cm from its rest with nothing touching it, the row obeys
  //   M_v ẍ + B_v ẋ + K_v (x − ε_0) = 0,
  // a damped oscillation about ε_0 (ω_n = 7.07 rad/s, ζ = 0.14): the node's
  // DOB makes the 0.5 kg arm with friction move as the 2 kg virtual body.
  // At Ts = 0.1 ms and g = 500 rad/s the discrete DOB compensates the
  // fraction g·L = 0.975 of the arm's inertia (docs/control.md), which
  // shifts the frequency by about 1 %: over 3 s (two periods) that is the
  // margin below.
  const double m = 2.0, b = 4.0, k = 100.0, rest = -0.002, x0 = 0.008;
  const scenario::Scenario s =
      scenario::parse_scenario(one_body(m, b, k, rest, 3.0, x0, ""), "one_body.yaml");
  double sq = 0.0, worst = 0.0, undershoot = 0.0;
  std::size_t n = 0;
  process::run_inprocess(s, {}, [&](const record::TickRecord& r) {
    const double expected = rest + step_response(m, b, k, x0 - rest, r.t_s) * -1.0 + (x0 - rest);
    const double e = r.x[0] - expected;
    sq += e * e;
    worst = std::max(worst, std::abs(e));
    undershoot = std::min(undershoot, r.x[0] - rest);
    ++n;
  });
  ASSERT_EQ(n, 30000u);
  EXPECT_LT(undershoot, -0.5 * (x0 - rest));  // it swings through, as the closed form says
  EXPECT_LE(std::sqrt(sq / static_cast<double>(n)), 0.02 * (x0 - rest));
  EXPECT_LE(worst, 0.04 * (x0 - rest));
}

TEST(ImpedanceClosedLoop, InertiaManipulationChangesRateByTheImpulseOverTheVirtualMass) {
  // K_v = 0, B_v = 0: M_v Δε̇ = ∫ F dt over any interval; the hand's pull
  // over the first 0.3 s (the trapezoidal rule on the true force), a force
  // that ramps in, as a hand's does.
  const double m = 1.5;
  const scenario::Scenario s =
      scenario::parse_scenario(one_body(m, 0.0, 0.0, 0.0, 0.3, 0.0, kHand), "inertia.yaml");
  double impulse = 0.0, f_prev = 0.0, v_first = 0.0, v_last = 0.0, t_prev = 0.0;
  bool first = true;
  process::run_inprocess(s, {}, [&](const record::TickRecord& r) {
    if (first) {
      v_first = r.v[0];
      first = false;
    } else {
      impulse += 0.5 * (f_prev + r.f_op) * (r.t_s - t_prev);
    }
    f_prev = r.f_op;
    t_prev = r.t_s;
    v_last = r.v[0];
  });
  ASSERT_GT(impulse, 0.05);
  EXPECT_NEAR(v_last - v_first, impulse / m, 0.05 * impulse / m);
}

TEST(ImpedanceMetrics, ResidualOfAnExactVirtualMotionIsZero) {
  // ε = F t² / (2 M_v) under a constant force F: the residual
  // M_v ε̈ + B_v ε̇ + K_v (ε − ε_0) − F is 0 (ε̇ linear: its central
  // difference is exact).
  const scenario::Scenario s =
      scenario::parse_scenario(one_body(2.0, 0.0, 0.0, 0.0, 1.0, 0.0, kHand), "exact.yaml");
  record::MetricsAccumulator metrics(s, record::make_trace_layout(s));
  const double force = 3.0;
  for (int k = 0; k < 100; ++k) {
    record::TickRecord r;
    r.t_s = 1e-4 * k;
    r.x[0] = force * r.t_s * r.t_s / 4.0;
    r.v[0] = force * r.t_s / 2.0;
    r.has_operator = true;
    r.f_op = force;
    metrics.add(r);
  }
  const record::Metrics m = metrics.result();
  ASSERT_EQ(m.functions.size(), 1u);
  EXPECT_EQ(m.functions[0].kind, control::FunctionKind::impedance);
  ASSERT_TRUE(m.functions[0].error_rms && m.functions[0].error_max);
  EXPECT_LT(*m.functions[0].error_max, 1e-9);
  // and a 10 % heavier motion shows as a residual of 10 % of F.
  record::MetricsAccumulator heavy(s, record::make_trace_layout(s));
  for (int k = 0; k < 100; ++k) {
    record::TickRecord r;
    r.t_s = 1e-4 * k;
    r.v[0] = 1.1 * force * r.t_s / 2.0;
    r.x[0] = 1.1 * force * r.t_s * r.t_s / 4.0;
    r.has_operator = true;
    r.f_op = force;
    heavy.add(r);
  }
  EXPECT_NEAR(*heavy.result().functions[0].error_rms, 0.1 * force, 1e-9);
}

TEST(VirtualSpring, PairRigidlyCoupledAndTheSumRowObeysItsLaw) {
  const record::Metrics m = metrics_of(teleop::test::load_shipped("virtual_spring"));
  ASSERT_TRUE(m.finite);
  ASSERT_TRUE(m.position_error_rms_m && m.master_motion_p2p_m);
  EXPECT_LE(*m.position_error_rms_m, 0.005 * *m.master_motion_p2p_m);
  // No force row: f_op + f_env = 0 is no relation of this control.
  EXPECT_FALSE(m.force_error_rms_N);
  ASSERT_EQ(m.functions.size(), 2u);
  const record::FunctionMetrics& spring = m.functions[1];
  ASSERT_EQ(spring.name, "virtual_spring");
  ASSERT_TRUE(spring.error_rms && m.peak_contact_force_N);
  // The law's residual against the largest force on the row (the spring at
  // 2 K_v · the master's amplitude, or the contact).
  const double row_force =
      std::max(50.0 * 2.0 * 0.5 * *m.master_motion_p2p_m, *m.peak_contact_force_N);
  EXPECT_LE(*spring.error_rms, 0.05 * row_force);
}

TEST(ScaledPair, JudgedAgainstTheScaledRelations) {
  // α = 0.1, β = 10: x_s = 0.1 x_m and f_op = −10 f_env.
  const scenario::Scenario s = teleop::test::load_shipped("scaled_micro");
  double xm_min = 1, xm_max = -1, xs_min = 1, xs_max = -1;
  const record::TraceLayout layout = record::make_trace_layout(s);
  record::MetricsAccumulator metrics(s, layout);
  process::run_inprocess(s, {}, [&](const record::TickRecord& r) {
    metrics.add(r);
    if (r.t_s < s.settle_s) return;
    xm_min = std::min(xm_min, r.x[layout.master]);
    xm_max = std::max(xm_max, r.x[layout.master]);
    xs_min = std::min(xs_min, r.x[layout.slave]);
    xs_max = std::max(xs_max, r.x[layout.slave]);
  });
  const record::Metrics m = metrics.result();
  ASSERT_TRUE(m.position_error_rms_m && m.master_motion_p2p_m && m.force_error_rms_N &&
              m.peak_contact_force_N && m.contact_fraction);
  EXPECT_GT(*m.contact_fraction, 0.1);
  EXPECT_NEAR(xs_max - xs_min, 0.1 * (xm_max - xm_min), 0.005 * (xm_max - xm_min));
  EXPECT_LE(*m.position_error_rms_m, 0.005 * *m.master_motion_p2p_m);
  EXPECT_LE(*m.force_error_rms_N, 0.05 * *m.peak_contact_force_N);
  // The pair's position error is the row's own error in master units.
  ASSERT_EQ(m.functions.size(), 2u);
  ASSERT_TRUE(m.functions[0].error_rms);
  EXPECT_NEAR(*m.functions[0].error_rms, 0.1 * *m.position_error_rms_m,
              1e-9 * *m.position_error_rms_m);
}

namespace {

// A force row F = F̂_1 + F̂_2 under force_pd, and a PD holding x1 − x2.
control::FunctionCoordinator force_pd_pair(double kf, double kd, double cutoff) {
  const control::FunctionConfig hold = difference_pd();
  control::FunctionConfig force;
  force.name = "force_sum";
  force.kind = control::FunctionKind::force;
  force.coefficients = {1, 1};
  force.controller.type = control::ControllerType::force_pd;
  force.controller.Kf = kf;
  force.controller.Kd = kd;
  force.controller.derivative_cutoff_rad_s = cutoff;
  return control::FunctionCoordinator({hold, force}, 2, 1e-3);
}

}  // namespace

TEST(ForcePdLaw, RateTermFollowsTheBackwardEulerFilterOnARamp) {
  // e_k = r k Ts: the filtered rate from rest is r (1 − (1 + g Ts)^−k), the
  // first tick's 0; v = Kf e_k + Kd ė_k.
  const double kf = 2.0, kd = 0.04, g = 500.0, ts = 1e-3, r = 3.0;  // r in N/s
  control::FunctionCoordinator c = force_pd_pair(kf, kd, g);
  control::CoordinatorOutput out = c.make_output();
  const Vec z = vec({0, 0});
  for (int k = 0; k < 50; ++k) {
    const double e = r * k * ts;
    ASSERT_TRUE(c.step(k * ts, z, z, vec({0.25 * e, 0.75 * e}), out));
    const double rate = r * (1.0 - std::pow(1.0 + g * ts, -k));
    EXPECT_NEAR(out.v(1), kf * e + kd * rate, 1e-12) << k;
  }
}

TEST(ForcePdLaw, WithoutRateGainItIsTheForceControllerBitForBit) {
  control::FunctionCoordinator pd = force_pd_pair(1.5, 0.0, 300.0);
  std::vector<control::FunctionConfig> f = pd.functions();
  f[1].controller.type = control::ControllerType::force;
  control::FunctionCoordinator plain(f, 2, 1e-3);
  control::CoordinatorOutput a = pd.make_output(), b = plain.make_output();
  for (int k = 0; k < 20; ++k) {
    const Vec fhat = vec({std::sin(0.3 * k), 0.1 * k});
    ASSERT_TRUE(pd.step(k * 1e-3, vec({0.001 * k, 0}), vec({0.1, 0}), fhat, a));
    ASSERT_TRUE(plain.step(k * 1e-3, vec({0.001 * k, 0}), vec({0.1, 0}), fhat, b));
    EXPECT_EQ(a.a(0), b.a(0));
    EXPECT_EQ(a.a(1), b.a(1));
  }
}

TEST(ForcePdLaw, RateStartsAfreshAfterAHold) {
  // A step in the error gives a rate on the tick after it, none on the
  // first tick after begin_reengage.
  control::FunctionCoordinator c = force_pd_pair(1.0, 0.1, 1000.0);
  control::CoordinatorOutput out = c.make_output();
  const Vec z = vec({0, 0});
  ASSERT_TRUE(c.step(0.0, z, z, z, out));
  ASSERT_TRUE(c.step(1e-3, z, z, vec({1.0, 0.0}), out));
  EXPECT_NEAR(out.v(1), 1.0 + 0.1 * 1000.0 * 1.0 / 2.0, 1e-12);  // ė = g Δe / (1 + g Ts)
  c.begin_reengage(0.05);
  ASSERT_TRUE(c.step(2e-3, z, z, vec({2.0, 0.0}), out));
  EXPECT_DOUBLE_EQ(out.v(1), 2.0);
}

TEST(ForcePdLaw, RejectsANegativeRateGainNoCutoffAndAPositionRow) {
  EXPECT_THROW(force_pd_pair(1.0, -0.1, 100.0), std::invalid_argument);
  EXPECT_THROW(force_pd_pair(1.0, 0.1, 0.0), std::invalid_argument);
  control::FunctionCoordinator ok = force_pd_pair(1.0, 0.1, 100.0);
  std::vector<control::FunctionConfig> f = ok.functions();
  f[0].controller = f[1].controller;  // force_pd on the position row
  EXPECT_THROW(control::FunctionCoordinator(f, 2, 1e-3), std::invalid_argument);
}
