// Function coordinator: SMC, PD, force and discrete-SMC laws in function
// space and the back-transform a = T⁻¹ v.
#include "teleop/control/coordinator.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "alloc_counter.hpp"
#include "vec.hpp"

using namespace teleop::control;

namespace {

FunctionConfig position_row(const char* name, std::vector<double> c, ControllerConfig ctl,
                            Signal ref = constant_signal(0.0)) {
  FunctionConfig f;
  f.name = name;
  f.kind = FunctionKind::position;
  f.coefficients = std::move(c);
  f.reference = ref;
  f.controller = ctl;
  return f;
}

FunctionConfig force_row(const char* name, std::vector<double> c, double kf) {
  FunctionConfig f;
  f.name = name;
  f.kind = FunctionKind::force;
  f.coefficients = std::move(c);
  f.controller.type = ControllerType::force;
  f.controller.Kf = kf;
  return f;
}

ControllerConfig smc(double c, double d, double limit = 1e9) {
  ControllerConfig k;
  k.type = ControllerType::smc;
  k.C = c;
  k.D = d;
  k.limit = limit;
  return k;
}

// The bilateral pair, master column 0 and slave column 1: ε_x− = x_m − x_s
// under SMC (C 40, D 100) and ε_F+ = F_m + F_s under force control (Kf 5),
// Ts = 1 ms.
FunctionCoordinator bilateral() {
  return FunctionCoordinator({position_row("position_difference", {1, -1}, smc(40, 100)),
                              force_row("force_sum", {1, 1}, 5.0)},
                             2, 1e-3, 0, 1);
}

// Integrates the double integrator ε̈ = v exactly over one period with v held.
void integrate(double& x, double& v, double a, double ts) {
  x += v * ts + 0.5 * a * ts * ts;
  v += a * ts;
}

}  // namespace

TEST(SlidingModeControl, SigmaDecaysAtRateDOnADoubleIntegrator) {
  // σ = C(ε_ref − ε) + (ε̇_ref − ε̇); enforcing σ̇ + Dσ = 0 gives σ(t) = σ(0) e^{−Dt}.
  const double c = 30.0, d = 80.0, ts = 1e-5;
  FunctionCoordinator coord({position_row("p", {1.0}, smc(c, d), constant_signal(0.1))}, 1, ts);
  CoordinatorOutput out = coord.make_output();
  double x = 0.0, v = 0.0;
  coord.step(0.0, vec({x}), vec({v}), vec({0.0}), out);
  const double sigma0 = out.sigma(0);
  ASSERT_DOUBLE_EQ(sigma0, c * 0.1);
  for (int k = 0; k < 5000; ++k) {
    coord.step(k * ts, vec({x}), vec({v}), vec({0.0}), out);
    const double expected = sigma0 * std::exp(-d * k * ts);
    // Held-input discretisation error is O(D·Ts) relative.
    ASSERT_NEAR(out.sigma(0), expected, 2e-3 * sigma0) << "tick " << k;
    integrate(x, v, out.a(0), ts);
  }
  // On the surface the error decays at rate C: ε(t) → ε_ref.
  EXPECT_NEAR(x, 0.1, 0.1 * std::exp(-c * 5000 * ts) * 2.0);
}

TEST(SlidingModeControl, IsAPdWithKpDCAndKdCPlusD) {
  const double c = 40.0, d = 100.0;
  FunctionCoordinator a({position_row("p", {1.0}, smc(c, d))}, 1, 1e-3);
  ControllerConfig pd;
  pd.type = ControllerType::pd;
  pd.Kp = d * c;
  pd.Kd = c + d;
  pd.limit = 1e9;
  FunctionCoordinator b({position_row("p", {1.0}, pd)}, 1, 1e-3);
  CoordinatorOutput oa = a.make_output(), ob = b.make_output();
  a.step(0.0, vec({0.01}), vec({-0.2}), vec({0.0}), oa);
  b.step(0.0, vec({0.01}), vec({-0.2}), vec({0.0}), ob);
  EXPECT_NEAR(oa.v(0), ob.v(0), 1e-12);
  EXPECT_NEAR(oa.v(0), -(d * c) * 0.01 + (c + d) * 0.2, 1e-12);
}

TEST(Coordinator, BilateralBackTransformSplitsPositionAndForceChannels) {
  FunctionCoordinator coord = bilateral();
  CoordinatorOutput out = coord.make_output();
  const Vec x = vec({0.012, 0.010}), v = vec({0.1, 0.05}), f = vec({3.0, -1.0});
  ASSERT_TRUE(coord.step(0.0, x, v, f, out));
  const double ex = 0.002, ev = 0.05;
  const double vx = 40.0 * (-ev) + 100.0 * (40.0 * (-ex) - ev);
  const double vf = 5.0 * (3.0 - 1.0);
  EXPECT_NEAR(out.v(0), vx, 1e-12);
  EXPECT_NEAR(out.v(1), vf, 1e-12);
  EXPECT_NEAR(out.a(0), 0.5 * (vx + vf), 1e-12);
  EXPECT_NEAR(out.a(1), 0.5 * (vf - vx), 1e-12);
  EXPECT_DOUBLE_EQ(out.eps_x, 0.012 - 0.010);
  EXPECT_DOUBLE_EQ(out.eps_f, 2.0);
  // The operator pushing +x with no reaction accelerates both arms along +x.
  ASSERT_TRUE(coord.step(0.0, vec({0, 0}), vec({0, 0}), vec({1.0, 0.0}), out));
  EXPECT_GT(out.a(0), 0.0);
  EXPECT_DOUBLE_EQ(out.a(0), out.a(1));
}

TEST(Coordinator, SaturatesEachFunctionAndRejectsNonFiniteInputs) {
  FunctionCoordinator coord({position_row("p", {1.0}, smc(40, 100, 5.0))}, 1, 1e-3);
  CoordinatorOutput out = coord.make_output();
  ASSERT_TRUE(coord.step(0.0, vec({1.0}), vec({0.0}), vec({0.0}), out));
  EXPECT_DOUBLE_EQ(out.v(0), -5.0);
  EXPECT_FALSE(coord.step(0.0, vec({std::nan("")}), vec({0.0}), vec({0.0}), out));
  EXPECT_DOUBLE_EQ(out.a(0), 0.0);
  EXPECT_FALSE(coord.step(0.0, vec({0.0}), vec({INFINITY}), vec({0.0}), out));
}

TEST(Coordinator, ForceRowRequiresForceControllerAndGainsArePositive) {
  FunctionConfig bad = force_row("f", {1.0}, 5.0);
  bad.controller.type = ControllerType::smc;
  EXPECT_THROW(FunctionCoordinator({bad}, 1, 1e-3), std::invalid_argument);
  EXPECT_THROW(FunctionCoordinator({position_row("p", {1.0}, smc(0.0, 10))}, 1, 1e-3),
               std::invalid_argument);
  ControllerConfig dsmc = smc(30, 50);
  dsmc.type = ControllerType::smc_discrete;
  dsmc.Ku = 1.5;
  EXPECT_THROW(FunctionCoordinator({position_row("p", {1.0}, dsmc)}, 1, 1e-3),
               std::invalid_argument);
}

TEST(DiscreteSlidingModeControl, ReachesTheSurfaceAndTracksWithoutChattering) {
  // v_k = v_{k−1} + Ku[(σ_k − σ_{k−1})/Ts + Dσ_k] on ε̈ = v − d with an
  // unknown constant disturbance d: the integral action absorbs d, σ → 0 and
  // ε → ε_ref with no sign switching of v once on the surface.
  const double ts = 1e-4, c = 30.0, d = 50.0, dist = 3.0;
  ControllerConfig k = smc(c, d, 1e4);
  k.type = ControllerType::smc_discrete;
  k.Ku = 0.2;
  FunctionCoordinator coord({position_row("p", {1.0}, k, constant_signal(0.05))}, 1, ts);
  CoordinatorOutput out = coord.make_output();
  double x = 0.0, v = 0.0;
  int sign_changes = 0;
  double last_dv = 0.0, last_a = 0.0;
  for (int i = 0; i < 20000; ++i) {
    coord.step(i * ts, vec({x}), vec({v}), vec({0.0}), out);
    const double dv = out.a(0) - last_a;
    if (i > 10000 && dv * last_dv < 0.0 && std::abs(dv) > 1e-6) ++sign_changes;
    last_dv = dv;
    last_a = out.a(0);
    integrate(x, v, out.a(0) - dist, ts);
  }
  EXPECT_NEAR(x, 0.05, 1e-4);
  EXPECT_NEAR(out.a(0), dist, 1e-2);
  EXPECT_LT(std::abs(out.sigma(0)), 1e-3);
  EXPECT_EQ(sign_changes, 0);
}

TEST(Coordinator, StepAllocatesNothing) {
  FunctionCoordinator coord = bilateral();
  CoordinatorOutput out = coord.make_output();
  const Vec x = vec({0.01, 0.0}), v = vec({0.0, 0.0}), f = vec({1.0, -0.5});
  const long n = teleop::test::allocations_during([&] {
    for (int k = 0; k < 1000; ++k) coord.step(k * 1e-3, x, v, f, out);
  });
  EXPECT_EQ(n, 0);
}
