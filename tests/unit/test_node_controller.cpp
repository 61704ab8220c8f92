// Node controller: velocity estimator, DOB, RFOB, acceleration control.
#include "teleop/control/node_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "alloc_counter.hpp"
#include "teleop/control/plant.hpp"

using namespace teleop::control;

namespace {

NodeConfig make_config(double ts = 1e-3) {
  NodeConfig c;
  c.nominal = {0.5, 2.0, 0.0, 0.0};
  c.cutoffs = {500.0, 400.0, 300.0};
  c.period_s = ts;
  c.current_limit_A = 100.0;
  c.initial_position_m = 0.0;
  return c;
}

}  // namespace

TEST(VelocityEstimator, ConvergesToTheSlopeOfARampWithFirstOrderLag) {
  // x_k = r·k·Ts with x_{−1} = x_0 = 0: the backward difference is 0 at k = 0
  // and exactly r after, so v_k = r (1 − (1 − α_v)^k) = r (1 − e^{−g_v k Ts}).
  NodeConfig cfg = make_config();
  NodeController node(cfg);
  const double r = 0.25;
  for (int k = 0; k < 40; ++k) {
    const NodeEstimate e = node.observe(r * k * cfg.period_s);
    const double expected =
        r * (1.0 - std::exp(-cfg.cutoffs.velocity_cutoff_rad_s * k * cfg.period_s));
    ASSERT_NEAR(e.v_m_s, expected, 1e-12) << "tick " << k;
    node.actuate(0.0);
  }
}

TEST(DisturbanceObserver, ConvergesToAConstantDisturbanceAsOneMinusExponential) {
  // A clamped manipulator (x constant, ẍ = 0) held at current I0: the lumped
  // disturbance K_tn I − M_n ẍ equals K_tn I0, and the observer's estimate at
  // t_k = k·Ts is K_tn I0 (1 − e^{−g_d t_k}) (its input I_{k−1} = I0 from k = 1).
  NodeConfig cfg = make_config();
  NodeController node(cfg);
  const double i0 = 1.5;
  const double fd = cfg.nominal.force_constant_N_per_A * i0;
  const double g = cfg.cutoffs.dob_cutoff_rad_s;
  node.observe(0.0);
  // Command I0 exactly: a = (K I0 − F̂_dis)/M.
  node.actuate((fd - node.last_estimate().fhat_dis_N) / cfg.nominal.mass_kg);
  for (int k = 1; k <= 30; ++k) {
    const NodeEstimate e = node.observe(0.0);
    const double expected = fd * (1.0 - std::exp(-g * (k * cfg.period_s)));
    ASSERT_NEAR(e.fhat_dis_N, expected, 1e-9 * fd) << "tick " << k;
    const double i = node.actuate((fd - e.fhat_dis_N) / cfg.nominal.mass_kg);
    ASSERT_NEAR(i, i0, 1e-12);
  }
}

TEST(DisturbanceObserver, AccelerationControlRejectsMassMismatchAndLoad) {
  // True mass 50 % above nominal, viscous friction the node does not model and
  // a steady 2 N push, under a position-holding acceleration reference
  // a = −Kp x − Kd v. With the DOB the steady-state error is zero (the
  // estimate of a constant disturbance converges exactly); without it the
  // push would leave x = F/(M_n Kp) = 2/(0.5·400) = 10 mm.
  PlantConfig pc;
  pc.manipulators = {{{0.75, 2.0, 0.8, 0.0}, 0.0, 0.0, {}}};
  pc.operator_on = 0;
  pc.op = {0.0, 4.0, ramp_signal(0.0, 0.5, 0.0)};  // f ≈ 2 N push
  pc.period_s = 1e-3;
  pc.substeps = 10;
  PlantSimulator plant(pc);
  NodeController node(make_config());
  double i = 0.0;
  double peak = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const NodeEstimate e = node.observe(plant.measured_position(0));
    i = node.actuate(-400.0 * e.x_m - 40.0 * e.v_m_s);
    plant.advance(k * 1e-3, &i);
    peak = std::max(peak, std::abs(plant.position(0)));
  }
  EXPECT_LT(peak, 1e-3);  // the transient before the DOB converges
  EXPECT_LT(std::abs(plant.position(0)), 1e-6);
  EXPECT_NEAR(2.0 * i, -2.0, 1e-3);  // K_t I cancels the +2 N push
}

TEST(ReactionForceObserver, RecoversAKnownExternalForceWithModelledFriction) {
  // The plant has viscous and Coulomb friction that the node models; the
  // operator spring pushes with a known force. After the observer settles,
  // F̂_ext tracks the true F_ext within the filter lag.
  PlantConfig pc;
  pc.manipulators = {{{0.5, 2.0, 0.6, 0.2}, 0.0, 0.0, {}}};
  pc.operator_on = 0;
  pc.op = {50.0, 1.0, sine_signal(0.0, 0.05, 2.0)};
  pc.period_s = 1e-3;
  pc.substeps = 10;
  PlantSimulator plant(pc);
  NodeConfig cfg = make_config();
  cfg.nominal.viscous_friction_Ns_per_m = 0.6;
  cfg.nominal.coulomb_friction_N = 0.2;
  NodeController node(cfg);
  double max_err = 0.0, max_force = 0.0;
  for (int k = 0; k < 4000; ++k) {
    const double t = k * 1e-3;
    const PlantTruthSample truth = plant.truth(0, t);
    const NodeEstimate e = node.observe(plant.measured_position(0));
    // A gentle oscillating motion so that velocity (and friction) change sign.
    double i = node.actuate(-20.0 * e.x_m - 2.0 * e.v_m_s + 0.5 * std::sin(3.0 * t));
    if (t > 0.5) {
      max_err = std::max(max_err, std::abs(e.fhat_ext_N - truth.f_ext_N));
      max_force = std::max(max_force, std::abs(truth.f_ext_N));
    }
    plant.advance(t, &i);
  }
  ASSERT_GT(max_force, 1.0);
  // Lag of a 300 rad/s filter on a force of a few N changing at a few rad/s,
  // plus the Coulomb step at velocity reversals (smoothed by the filter).
  EXPECT_LT(max_err, 0.25 * 1.0 + 0.05 * max_force);
}

TEST(ReactionForceObserver, FrictionMismatchBiasesTheEstimateByTheUnmodelledFriction) {
  // The node models no friction; the plant has viscous B. Held at constant
  // velocity by the loop, F̂_ext settles at F_ext − B v (friction is seen as
  // an external force pushing against the motion).
  PlantConfig pc;
  pc.manipulators = {{{0.5, 2.0, 1.0, 0.0}, 0.0, 0.0, {}}};
  pc.period_s = 1e-3;
  pc.substeps = 4;
  PlantSimulator plant(pc);
  NodeController node(make_config());
  const double v_target = 0.1;
  NodeEstimate e;
  for (int k = 0; k < 3000; ++k) {
    e = node.observe(plant.measured_position(0));
    double i = node.actuate(40.0 * (v_target - e.v_m_s));
    plant.advance(k * 1e-3, &i);
  }
  EXPECT_NEAR(e.v_m_s, v_target, 1e-3);
  EXPECT_NEAR(e.fhat_ext_N, -1.0 * e.v_m_s, 2e-3);
}

TEST(NodeController, SaturatesCurrentAndRejectsNonFiniteCommands) {
  NodeConfig cfg = make_config();
  cfg.current_limit_A = 3.0;
  NodeController node(cfg);
  node.observe(0.0);
  EXPECT_DOUBLE_EQ(node.actuate(1e6), 3.0);
  node.observe(0.0);
  EXPECT_DOUBLE_EQ(node.actuate(-1e6), -3.0);
  node.observe(0.0);
  EXPECT_DOUBLE_EQ(node.actuate(std::nan("")), 0.0);
  EXPECT_DOUBLE_EQ(node.state().i_prev_A, 0.0);
}

TEST(NodeController, RejectsNonPositiveParametersNamingThem) {
  NodeConfig cfg = make_config();
  cfg.nominal.mass_kg = 0.0;
  try {
    NodeController node(cfg);
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("nominal.mass_kg"), std::string::npos);
  }
  cfg = make_config();
  cfg.cutoffs.rfob_cutoff_rad_s = -1.0;
  EXPECT_THROW(NodeController{cfg}, std::invalid_argument);
  cfg = make_config();
  cfg.period_s = 0.0;
  EXPECT_THROW(NodeController{cfg}, std::invalid_argument);
}

TEST(NodeController, StepAllocatesNothing) {
  NodeController node(make_config());
  const long n = teleop::test::allocations_during([&] {
    for (int k = 0; k < 1000; ++k) {
      node.observe(1e-4 * k);
      node.actuate(0.3);
    }
  });
  EXPECT_EQ(n, 0);
}

TEST(VelocityEstimator, AGapInTheSamplesDoesNotFakeAVelocityJump) {
  // A ramp observed every tick vs the same ramp with every 5th sample lost:
  // with the elapsed ticks given, the estimates agree closely after the
  // filter settles (a plain one-period quotient would double across a gap).
  NodeConfig cfg = make_config();
  NodeController every(cfg), gappy(cfg);
  const double r = 0.2, ts = cfg.period_s;
  std::uint64_t last = 0;
  double worst = 0.0;
  for (std::uint64_t k = 1; k <= 200; ++k) {
    const double x = r * static_cast<double>(k) * ts;
    const NodeEstimate a = every.observe(x, 0.0, 1);
    if (k % 5 == 0) continue;  // lost sample
    const NodeEstimate b = gappy.observe(x, 0.0, k - last);
    last = k;
    if (k > 50) worst = std::max(worst, std::abs(b.v_m_s - a.v_m_s));
  }
  EXPECT_LT(worst, 1e-9 * r + 1e-12);
}
