// Plant models: manipulator dynamics under RK4 with ZOH current, operator
// and environment impedances, signs (DESIGN.md §1), encoder quantisation.
#include "teleop/control/plant.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "alloc_counter.hpp"

using namespace teleop::control;

namespace {

PlantConfig single(ManipulatorParams p, double x0 = 0.0, double ts = 1e-3, int substeps = 10) {
  PlantConfig c;
  c.manipulators = {{p, x0, 0.0, {}}};
  c.period_s = ts;
  c.substeps = substeps;
  return c;
}

}  // namespace

TEST(Plant, ConstantCurrentWithoutFrictionIsAParabolaExactly) {
  // M ẍ = K I: x = x0 + ½(K I/M) t². RK4 is exact for this polynomial.
  PlantSimulator plant(single({0.4, 2.0, 0.0, 0.0}, 0.01));
  const double i = 0.3, acc = 2.0 * 0.3 / 0.4;
  for (int k = 0; k < 1000; ++k) plant.advance(k * 1e-3, &i);
  EXPECT_NEAR(plant.position(0), 0.01 + 0.5 * acc * 1.0, 1e-12);
  EXPECT_NEAR(plant.velocity(0), acc * 1.0, 1e-12);
}

TEST(Plant, ViscousFrictionGivesTheFirstOrderVelocityResponse) {
  // M v̇ = K I − B v: v(t) = (K I/B)(1 − e^{−B t/M}).
  const double m = 0.5, k = 1.5, b = 2.0, i = 1.0;
  PlantSimulator plant(single({m, k, b, 0.0}));
  for (int n = 0; n < 500; ++n) plant.advance(n * 1e-3, &i);
  EXPECT_NEAR(plant.velocity(0), k * i / b * (1.0 - std::exp(-b * 0.5 / m)), 1e-10);
}

TEST(Plant, CoulombFrictionOpposesMotion) {
  PlantSimulator plant(single({1.0, 1.0, 0.0, 0.5}));
  const double i = 2.0;  // 2 N drive against 0.5 N friction once moving
  for (int n = 0; n < 1000; ++n) plant.advance(n * 1e-3, &i);
  EXPECT_NEAR(plant.velocity(0), 1.5 * 1.0, 1e-3);
}

TEST(OperatorModel, SpringPullsTowardTheIntentAndDamperOpposesRelativeVelocity) {
  OperatorModel op{100.0, 3.0, constant_signal(0.05)};
  const OperatorForce f = operator_force(op, 0.0, 0.03, 0.1);
  EXPECT_DOUBLE_EQ(f.x_h_m, 0.05);
  EXPECT_DOUBLE_EQ(f.f_op_N, 100.0 * 0.02 + 3.0 * (0.0 - 0.1));
  OperatorModel moving{0.0, 2.0, sine_signal(0.0, 0.1, 2.0)};
  EXPECT_NEAR(operator_force(moving, 0.0, 0.0, 0.0).f_op_N, 2.0 * 0.2, 1e-15);
}

TEST(OperatorModel, UndampedHandSpringOscillatesAtSqrtKOverM) {
  const double m = 0.2, k = 80.0, x0 = 0.01;
  PlantConfig c = single({m, 1.0, 0.0, 0.0}, x0, 1e-3, 10);
  c.operator_on = 0;
  c.op = {k, 0.0, constant_signal(0.0)};
  PlantSimulator plant(c);
  const double zero = 0.0;
  const double w = std::sqrt(k / m);
  for (int n = 0; n < 2000; ++n) {
    ASSERT_NEAR(plant.position(0), x0 * std::cos(w * n * 1e-3), 1e-9) << "tick " << n;
    plant.advance(n * 1e-3, &zero);
  }
}

TEST(EnvironmentModel, PushesBackOnlyInContactAndNeverPulls) {
  EnvironmentModel wall{1000.0, 10.0, constant_signal(0.02)};
  const EnvironmentForce free = environment_force(wall, 0.0, 0.019, 1.0);
  EXPECT_FALSE(free.contact);
  EXPECT_FALSE(free.penetration);
  EXPECT_EQ(free.f_env_N, 0.0);
  const EnvironmentForce in = environment_force(wall, 0.0, 0.021, 0.0);
  EXPECT_TRUE(in.contact);
  EXPECT_TRUE(in.penetration);
  EXPECT_NEAR(in.f_env_N, -1000.0 * 0.001, 1e-12);  // pushes toward −x
  // Leaving fast: the damper would pull; the unilateral contact gives 0.
  const EnvironmentForce leaving = environment_force(wall, 0.0, 0.0201, -1.0);
  EXPECT_TRUE(leaving.penetration);
  EXPECT_FALSE(leaving.contact);
  EXPECT_EQ(leaving.f_env_N, 0.0);
  // A moving obstacle's surface velocity enters the damper term.
  EnvironmentModel sine{0.0, 10.0, sine_signal(0.0, 0.01, 1.0)};
  EXPECT_NEAR(environment_force(sine, 0.0, 0.001, 0.0).f_env_N, -std::max(0.0, 10.0 * -0.01),
              1e-15);
}

TEST(EnvironmentModel, ContactIsThePushPenetrationIsXBeyondTheSurface) {
  // C_e = 1000 N/m, D_e = 10 N·s/m, wall at 0: 1 mm in, the push is
  // 1 N + 10 N·s/m · v, which is > 0 for v > −0.1 m/s.
  EnvironmentModel wall{1000.0, 10.0, constant_signal(0.0)};
  // Pressing in (the push 1 N − 0.5 N > 0): contact, the surface pushes.
  const EnvironmentForce pressing = environment_force(wall, 0.0, 0.001, -0.05);
  EXPECT_TRUE(pressing.penetration);
  EXPECT_TRUE(pressing.contact);
  EXPECT_NEAR(pressing.f_env_N, -0.5, 1e-12);
  EXPECT_LT(pressing.f_env_N, 0.0);
  // Moving out at exactly the rate where the push is 0: no force, no contact.
  const EnvironmentForce balanced = environment_force(wall, 0.0, 0.001, -0.1);
  EXPECT_TRUE(balanced.penetration);
  EXPECT_FALSE(balanced.contact);
  EXPECT_EQ(balanced.f_env_N, 0.0);
  // Moving out faster (the push −1 N ≤ 0, clamped): penetration without contact.
  const EnvironmentForce leaving = environment_force(wall, 0.0, 0.001, -0.2);
  EXPECT_TRUE(leaving.penetration);
  EXPECT_FALSE(leaving.contact);
  EXPECT_EQ(leaving.f_env_N, 0.0);
}

TEST(EnvironmentModel, DampedBounceLeavesTheForceBeforeTheSurface) {
  // A mass coasting into a damped wall: on the way out the damper cancels
  // the spring while the mass is still beyond the surface, so the plant's
  // truth shows ticks of penetration without contact (f_env = 0, not in
  // f_ext) between the ticks in contact and the free flight after.
  const double m = 0.3, k = 5000.0, d = 20.0, x_e = 0.001;
  PlantConfig c = single({m, 1.0, 0.0, 0.0}, 0.0, 1e-4, 10);
  c.environment_on = 0;
  c.environment = {k, d, constant_signal(x_e)};
  PlantSimulator plant(c);
  double i = 0.3;  // accelerate toward the wall for 20 ms, then coast
  for (int n = 0; n < 200; ++n) plant.advance(n * 1e-4, &i);
  i = 0.0;
  int in_contact = 0, penetrating_only = 0;
  bool contact_after_penetration_only = false;
  for (int n = 200; n < 4000; ++n) {
    const PlantTruthSample t = plant.truth(0, n * 1e-4);
    ASSERT_EQ(t.env.penetration, t.x_m > x_e) << n;
    ASSERT_EQ(t.env.contact, t.env.f_env_N != 0.0) << n;
    if (t.env.contact) {
      ASSERT_LT(t.env.f_env_N, 0.0) << n;
      ASSERT_TRUE(t.env.penetration) << n;
      contact_after_penetration_only = contact_after_penetration_only || penetrating_only > 0;
      ++in_contact;
    } else if (t.env.penetration) {
      ASSERT_EQ(t.env.f_env_N, 0.0) << n;
      ASSERT_EQ(t.f_ext_N, 0.0) << n;
      ASSERT_LT(t.v_m_s, 0.0) << n;  // only on the way out
      ++penetrating_only;
    }
    plant.advance(n * 1e-4, &i);
  }
  EXPECT_GT(in_contact, 10);
  EXPECT_GT(penetrating_only, 0);
  EXPECT_FALSE(contact_after_penetration_only);  // one bounce: contact, then penetration only
  EXPECT_LT(plant.velocity(0), 0.0);
}

TEST(EnvironmentModel, UndampedBounceConservesEnergy) {
  // A mass coasting into an undamped wall bounces back with the same speed.
  const double m = 0.3, k = 5000.0;
  PlantConfig c = single({m, 1.0, 0.0, 0.0}, 0.0, 1e-3, 20);
  c.environment_on = 0;
  c.environment = {k, 0.0, constant_signal(0.001)};
  PlantSimulator plant(c);
  double i = 0.3;  // accelerate toward the wall for 20 ms, then coast
  for (int n = 0; n < 20; ++n) plant.advance(n * 1e-3, &i);
  const double v_in = plant.velocity(0);
  ASSERT_GT(v_in, 0.0);
  ASSERT_LT(plant.position(0), 0.001);
  i = 0.0;
  double penetration = 0.0;
  for (int n = 20; n < 200; ++n) {
    plant.advance(n * 1e-3, &i);
    penetration = std::max(penetration, plant.position(0) - 0.001);
  }
  EXPECT_LT(plant.velocity(0), 0.0);
  EXPECT_NEAR(plant.velocity(0), -v_in, 1e-3 * v_in);
  // Peak penetration: ½ m v² = ½ k d².
  EXPECT_NEAR(penetration, v_in * std::sqrt(m / k), 0.02 * v_in * std::sqrt(m / k));
  const PlantTruthSample t = plant.truth(0, 0.2);
  EXPECT_FALSE(t.env.contact);
  EXPECT_FALSE(t.env.penetration);
}

TEST(Plant, EncoderQuantisesToTheNearestCount) {
  PlantConfig c = single({1.0, 1.0, 0.0, 0.0}, 0.0123456);
  c.manipulators[0].encoder_resolution_m = 1e-4;
  PlantSimulator plant(c);
  EXPECT_NEAR(plant.measured_position(0), 0.0123, 1e-15);
  EXPECT_EQ(plant.truth(0, 0.0).x_m, 0.0123456);
}

TEST(Plant, RejectsBadParametersAndNonFiniteCurrents) {
  EXPECT_THROW(PlantSimulator(single({0.0, 1.0, 0.0, 0.0})), std::invalid_argument);
  EXPECT_THROW(PlantSimulator(single({1.0, 1.0, -1.0, 0.0})), std::invalid_argument);
  PlantSimulator plant(single({1.0, 1.0, 0.0, 0.0}));
  const double bad = std::nan("");
  plant.advance(0.0, &bad);
  EXPECT_EQ(plant.position(0), 0.0);
  EXPECT_EQ(plant.velocity(0), 0.0);
}

TEST(Plant, AdvanceAllocatesNothing) {
  PlantConfig c;
  c.manipulators = {{{0.2, 1.0, 0.5, 0.1}, 0.0, 0.0, {}}, {{0.2, 1.0, 0.5, 0.1}, 0.0, 0.0, {}}};
  c.operator_on = 0;
  c.op = {200.0, 5.0, sine_signal(0.0, 0.05, 1.0)};
  c.environment_on = 1;
  c.environment = {2000.0, 10.0, sine_signal(0.02, 0.01, 1.0)};
  PlantSimulator plant(c);
  const double currents[2] = {0.1, -0.1};
  const long n = teleop::test::allocations_during([&] {
    for (int k = 0; k < 1000; ++k) {
      plant.advance(k * 1e-3, currents);
      (void)plant.truth(1, k * 1e-3);
    }
  });
  EXPECT_EQ(n, 0);
}

namespace {

// Classic RK4 written out state-vector style, the signals evaluated at
// t_s + j·h/2 through the public force laws: the reference for advance().
struct State {
  double x = 0.0;
  double v = 0.0;
};
State operator+(State a, State b) { return {a.x + b.x, a.v + b.v}; }
State operator*(double s, State a) { return {s * a.x, s * a.v}; }

State reference_period(const PlantConfig& c, std::size_t i, double t_s, double u, State y) {
  const ManipulatorParams& p = c.manipulators[i].params;
  const auto derivative = [&](double t, State s) {
    double f = 0.0;
    if (c.operator_on == i) f += operator_force(c.op, t, s.x, s.v).f_op_N;
    if (c.environment_on == i) f += environment_force(c.environment, t, s.x, s.v).f_env_N;
    const double sign = s.v > 0.0 ? 1.0 : (s.v < 0.0 ? -1.0 : 0.0);
    const double drive = p.force_constant_N_per_A * u - p.viscous_friction_Ns_per_m * s.v;
    return State{s.v, (drive - p.coulomb_friction_N * sign + f) / p.mass_kg};
  };
  const double h = c.period_s / c.substeps;
  for (int s = 0; s < c.substeps; ++s) {
    const double t0 = t_s + (2 * s) * (h / 2);
    const double tm = t_s + (2 * s + 1) * (h / 2);
    const double t1 = t_s + (2 * s + 2) * (h / 2);
    const State k1 = derivative(t0, y);
    const State k2 = derivative(tm, y + 0.5 * h * k1);
    const State k3 = derivative(tm, y + 0.5 * h * k2);
    const State k4 = derivative(t1, y + h * k3);
    y = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return y;
}

// Drives `plant` for `periods` with changing currents and checks every
// period against reference_period() started from the plant's own state.
void expect_matches_reference(PlantSimulator& plant, int periods, double rel_tol) {
  const PlantConfig& c = plant.config();
  std::array<double, kMaxManipulators> u{};
  for (int k = 0; k < periods; ++k) {
    const double t = k * c.period_s;
    std::array<State, kMaxManipulators> expected{};
    for (std::size_t i = 0; i < plant.size(); ++i) {
      u[i] = 0.4 * std::sin(0.01 * k + static_cast<double>(i)) + (i % 2 ? 0.05 : -0.02);
      expected[i] = reference_period(c, i, t, u[i], {plant.position(i), plant.velocity(i)});
    }
    plant.advance(t, u.data());
    for (std::size_t i = 0; i < plant.size(); ++i) {
      const auto close = [&](double got, double want) {
        return std::abs(got - want) <= rel_tol * std::max(std::abs(want), 1e-300);
      };
      ASSERT_TRUE(close(plant.position(i), expected[i].x))
          << "x of " << i << " at period " << k << ": " << plant.position(i) << " vs "
          << expected[i].x;
      ASSERT_TRUE(close(plant.velocity(i), expected[i].v))
          << "v of " << i << " at period " << k << ": " << plant.velocity(i) << " vs "
          << expected[i].v;
    }
  }
}

PlantConfig with_signals() {
  PlantConfig c;
  c.manipulators = {{{0.2, 1.0, 0.5, 0.05}, 0.0, 0.0, {}},
                    {{0.3, 1.2, 0.4, 0.02}, 0.01, 0.0, {}},
                    {{0.25, 0.9, 0.6, 0.0}, -0.01, 0.0, {}}};
  c.operator_on = 0;
  c.op = {200.0, 5.0, sine_signal(0.0, 0.05, 7.0, 0.3)};
  c.environment_on = 1;
  c.environment = {2000.0, 10.0, sine_signal(0.012, 0.01, 11.0)};
  c.period_s = 1e-3;
  c.substeps = 10;
  return c;
}

}  // namespace

TEST(Plant, AdvanceIsClassicRk4WithSignalsAtHalfSubstepTimes) {
  PlantSimulator plant(with_signals());
  expect_matches_reference(plant, 3000, 1e-15);
  // The obstacle was touched: the contact branch was exercised.
  bool contact = false;
  PlantSimulator again(with_signals());
  std::array<double, kMaxManipulators> u{0.3, 0.3, 0.0};
  for (int k = 0; k < 3000 && !contact; ++k) {
    again.advance(k * 1e-3, u.data());
    contact = again.truth(1, (k + 1) * 1e-3).env.contact;
  }
  EXPECT_TRUE(contact);
}

TEST(Plant, OperatorAndEnvironmentOnOneManipulatorMatchTheReference) {
  PlantConfig c = with_signals();
  c.environment_on = 0;
  c.environment.obstacle = ramp_signal(0.02, -0.01, 0.5, 1.5);
  c.substeps = 7;
  c.period_s = 2e-3;
  PlantSimulator plant(c);
  expect_matches_reference(plant, 2000, 1e-15);
}

TEST(Plant, WithoutSignalsAdvanceIsUnchangedBitForBit) {
  // No time-dependent force: the stage times do not enter, and advance() is
  // the classic per-substep RK4 to the last bit.
  PlantConfig c = with_signals();
  c.operator_on.reset();
  c.environment_on.reset();
  PlantSimulator plant(c);
  expect_matches_reference(plant, 2000, 0.0);
}
