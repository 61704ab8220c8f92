// Functions with kinematic maps in the coordinator (thesis ch. 5): ε_j =
// T_j x + Σ c ζ(q), J(q) every tick, a = J⁻¹ (v − J̇ q̇), force rows along
// the map's task coordinate (F = J⁻ᵀ τ̂), and the singularity guard.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

#include "alloc_counter.hpp"
#include "teleop/control/coordinator.hpp"
#include "teleop/control/kinematics.hpp"
#include "vec.hpp"

using namespace teleop::control;

namespace {

const PantographGeometry kThesis{};
// The dexterous centre (kinematics.hpp): θ1 = θ5 = 61.736°, tip (0, −69.172) mm.
const double kCentreRad = 61.736 * std::numbers::pi / 180.0;

std::shared_ptr<const KinematicMap> tip(TipAxis axis) {
  return std::make_shared<PantographTipMap>(kThesis, axis);
}

ControllerConfig smc(double c, double d) {
  ControllerConfig k;
  k.type = ControllerType::smc;
  k.C = c;
  k.D = d;
  k.limit = 1e9;
  return k;
}

FunctionConfig tip_function(const char* name, TipAxis axis, std::vector<std::size_t> joints,
                            Signal ref, std::size_t n = 2) {
  FunctionConfig f;
  f.name = name;
  f.kind = FunctionKind::position;
  f.coefficients.assign(n, 0.0);
  f.reference = ref;
  f.controller = smc(40.0, 100.0);
  f.maps.push_back({tip(axis), std::move(joints), 1.0, 0.0});
  return f;
}

double tip_of(TipAxis axis, double th1, double th5) {
  const auto p = forward(kThesis, {th1, th5});
  return axis == TipAxis::x ? p->x_m : p->y_m;
}

}  // namespace

TEST(MapFunctions, TheJointAccelerationsGiveTheFunctionSpaceAccelerationsVAsAFiniteDifference) {
  // ε̈ = J q̈ + J̇ q̇ must equal v: the coordinator's q̈ applied along
  // q(t) = q + q̇ t + q̈ t²/2, and ε̈ by central differences of the closed-form
  // tip (eq. 49–55), independent of the Jacobian code.
  const auto p0 = forward(kThesis, {kCentreRad, kCentreRad});
  std::vector<FunctionConfig> fs = {
      tip_function("tip_x", TipAxis::x, {0, 1}, constant_signal(p0->x_m + 2e-3)),
      tip_function("tip_y", TipAxis::y, {0, 1}, constant_signal(p0->y_m - 1e-3))};
  FunctionCoordinator c(fs, 2, 1e-3);
  const Vec q = vec({kCentreRad + 0.05, kCentreRad - 0.03});
  const Vec qd = vec({0.8, -1.3});
  CoordinatorOutput out = c.make_output();
  ASSERT_TRUE(c.step(0.0, q, qd, vec({0.0, 0.0}), out));
  EXPECT_FALSE(out.singular);
  const double h = 1e-4;
  for (const TipAxis axis : {TipAxis::x, TipAxis::y}) {
    auto at = [&](double t) {
      const Vec qt = q + qd * t + 0.5 * out.a * t * t;
      return tip_of(axis, qt(0), qt(1));
    };
    const double eps_ddot = (at(h) - 2.0 * at(0.0) + at(-h)) / (h * h);
    const double v = out.v(axis == TipAxis::x ? 0 : 1);
    EXPECT_NEAR(eps_ddot, v, 1e-6 * std::abs(v) + 1e-6);
    EXPECT_NEAR(out.eps(axis == TipAxis::x ? 0 : 1), at(0.0), 1e-15);
  }
}

TEST(MapFunctions, TwoJointsTrackATipCircleOfFiveMillimetresAtOneHertz) {
  // An ideal joint plant (q̈ = a, held over each 1 ms period, integrated
  // exactly) under the tip functions x and y with SMC C = 40, D = 100: the
  // tip follows a 5 mm circle at 1 Hz about the dexterous centre.
  const auto p0 = forward(kThesis, {kCentreRad, kCentreRad});
  const double r = 5e-3, w = 2.0 * std::numbers::pi;
  std::vector<FunctionConfig> fs = {
      tip_function("tip_x", TipAxis::x, {0, 1}, sine_signal(p0->x_m, r, w, std::numbers::pi / 2)),
      tip_function("tip_y", TipAxis::y, {0, 1}, sine_signal(p0->y_m, r, w))};
  const double ts = 1e-3;
  FunctionCoordinator c(fs, 2, ts);
  CoordinatorOutput out = c.make_output();
  const auto q_start = inverse(kThesis, {p0->x_m + r, p0->y_m});
  ASSERT_TRUE(q_start);
  Vec q = vec({q_start->theta1_rad, q_start->theta5_rad}), qd = vec({0.0, 0.0});
  double sum2 = 0.0, worst = 0.0;
  int samples = 0;
  for (int k = 0; k < 3000; ++k) {
    const double t = k * ts;
    ASSERT_TRUE(c.step(t, q, qd, vec({0.0, 0.0}), out)) << k;
    if (t >= 1.0) {
      const double ex = out.eps(0) - (p0->x_m + r * std::cos(w * t));
      const double ey = out.eps(1) - (p0->y_m + r * std::sin(w * t));
      sum2 += ex * ex + ey * ey;
      worst = std::max(worst, std::hypot(ex, ey));
      ++samples;
    }
    q += qd * ts + 0.5 * out.a * ts * ts;
    qd += out.a * ts;
  }
  const double rms = std::sqrt(sum2 / samples);
  std::printf("tip circle, ideal joints: error rms %.3f um, max %.3f um\n", rms * 1e6, worst * 1e6);
  EXPECT_LT(rms, 10e-6);
}

TEST(MapFunctions, AForceFunctionReadsTheTaskForceThatTheJointTorquesBalance) {
  // τ̂ = Jᵀ F for a known tip force F: the force functions' values are F.
  const Vec q = vec({kCentreRad + 0.1, kCentreRad - 0.05});
  const auto j = tip_jacobian(kThesis, {q(0), q(1)});
  ASSERT_TRUE(j);
  const Eigen::Vector2d f_tip(1.5, -0.7);
  const Eigen::Vector2d tau = j->transpose() * f_tip;
  std::vector<FunctionConfig> fs;
  for (const TipAxis axis : {TipAxis::x, TipAxis::y}) {
    FunctionConfig f;
    f.name = axis == TipAxis::x ? "force_x" : "force_y";
    f.kind = FunctionKind::force;
    f.coefficients = {0.0, 0.0};
    f.controller.type = ControllerType::force;
    f.controller.Kf = 1.0;
    f.maps.push_back({tip(axis), {0, 1}, 1.0, 0.0});
    fs.push_back(f);
  }
  FunctionCoordinator c(fs, 2, 1e-3);
  CoordinatorOutput out = c.make_output();
  ASSERT_TRUE(c.step(0.0, q, vec({0.0, 0.0}), vec({tau(0), tau(1)}), out));
  EXPECT_NEAR(out.eps(0), 1.5, 1e-12);
  EXPECT_NEAR(out.eps(1), -0.7, 1e-12);
}

TEST(MapFunctions, TwoPantographsDifferTipByTipWithACoefficientOfMinusOne) {
  // ε = x_m(q_m) − x_s(q_s) over four joints (master 0, 1; slave 2, 3).
  std::vector<FunctionConfig> fs;
  for (const TipAxis axis : {TipAxis::x, TipAxis::y}) {
    FunctionConfig f =
        tip_function(axis == TipAxis::x ? "dx" : "dy", axis, {0, 1}, constant_signal(0.0), 4);
    f.maps.push_back({tip(axis), {2, 3}, -1.0, 0.0});
    fs.push_back(f);
  }
  for (const TipAxis axis : {TipAxis::x, TipAxis::y}) {
    fs.push_back(tip_function(axis == TipAxis::x ? "sx" : "sy", axis, {2, 3},
                              constant_signal(tip_of(axis, kCentreRad, kCentreRad)), 4));
  }
  FunctionCoordinator c(fs, 4, 1e-3);
  CoordinatorOutput out = c.make_output();
  const Vec q = vec({kCentreRad + 0.02, kCentreRad, kCentreRad - 0.01, kCentreRad + 0.03});
  ASSERT_TRUE(c.step(0.0, q, Vec::Zero(4), Vec::Zero(4), out));
  EXPECT_NEAR(out.eps(0), tip_of(TipAxis::x, q(0), q(1)) - tip_of(TipAxis::x, q(2), q(3)), 1e-15);
  EXPECT_NEAR(out.eps(1), tip_of(TipAxis::y, q(0), q(1)) - tip_of(TipAxis::y, q(2), q(3)), 1e-15);
  EXPECT_TRUE(out.a.allFinite());
}

TEST(MapFunctions, ASingularOrUndefinedConfigurationHoldsWithNoNaN) {
  const auto p0 = forward(kThesis, {kCentreRad, kCentreRad});
  std::vector<FunctionConfig> fs = {
      tip_function("tip_x", TipAxis::x, {0, 1}, constant_signal(p0->x_m)),
      tip_function("tip_y", TipAxis::y, {0, 1}, constant_signal(p0->y_m))};
  double w_centre = 0.0;
  ASSERT_TRUE(
      fs[0].maps[0].map->manipulability(std::vector<double>{kCentreRad, kCentreRad}, w_centre));
  // A bound at half the centre's manipulability: the centre passes, a
  // configuration with a chain almost stretched does not.
  for (FunctionConfig& f : fs) f.maps[0].min_manipulability = 0.5 * w_centre;
  FunctionCoordinator c(fs, 2, 1e-3);
  CoordinatorOutput out = c.make_output();
  EXPECT_TRUE(c.step(0.0, vec({kCentreRad, kCentreRad}), vec({0.0, 0.0}), vec({0.0, 0.0}), out));
  EXPECT_FALSE(out.singular);
  const auto stretched = inverse(kThesis, {0.0, -0.0855});
  ASSERT_TRUE(stretched);
  double w_stretched = 0.0;
  ASSERT_TRUE(fs[0].maps[0].map->manipulability(
      std::vector<double>{stretched->theta1_rad, stretched->theta5_rad}, w_stretched));
  EXPECT_LT(w_stretched, 0.5 * w_centre);
  EXPECT_FALSE(c.step(1e-3, vec({stretched->theta1_rad, stretched->theta5_rad}), vec({0.1, 0.1}),
                      vec({0.0, 0.0}), out));
  EXPECT_TRUE(out.singular);
  EXPECT_TRUE(out.a.allFinite());
  EXPECT_EQ(out.a.cwiseAbs().maxCoeff(), 0.0);
  // Out of reach (the loop cannot close): held, finite.
  EXPECT_FALSE(c.step(2e-3, vec({-1.2, -1.2}), vec({0.0, 0.0}), vec({0.0, 0.0}), out));
  EXPECT_TRUE(out.singular);
  EXPECT_TRUE(out.a.allFinite() && out.eps.allFinite());
  // Back in the workspace: control resumes.
  EXPECT_TRUE(c.step(3e-3, vec({kCentreRad, kCentreRad}), vec({0.0, 0.0}), vec({0.0, 0.0}), out));
}

TEST(MapFunctions, ABadMapIsRefusedNamingTheFunction) {
  FunctionConfig f = tip_function("tip_x", TipAxis::x, {0, 1}, constant_signal(0.0));
  f.maps[0].joints = {0};
  try {
    FunctionCoordinator c({f, tip_function("tip_y", TipAxis::y, {0, 1}, constant_signal(0.0))}, 2,
                          1e-3);
    FAIL() << "accepted a map with one joint for two coordinates";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "function 'tip_x': a map needs one joint per coordinate");
  }
  f.maps[0].joints = {0, 5};
  EXPECT_THROW(FunctionCoordinator(
                   {f, tip_function("tip_y", TipAxis::y, {0, 1}, constant_signal(0.0))}, 2, 1e-3),
               std::invalid_argument);
}

TEST(MapFunctions, AStepWithMapsAllocatesNothing) {
  const auto p0 = forward(kThesis, {kCentreRad, kCentreRad});
  std::vector<FunctionConfig> fs = {
      tip_function("tip_x", TipAxis::x, {0, 1}, constant_signal(p0->x_m + 1e-3)),
      tip_function("tip_y", TipAxis::y, {0, 1}, constant_signal(p0->y_m))};
  FunctionCoordinator c(fs, 2, 1e-3);
  CoordinatorOutput out = c.make_output();
  const Vec q = vec({kCentreRad, kCentreRad}), qd = vec({0.1, 0.2}), f = vec({0.0, 0.0});
  const long n = teleop::test::allocations_during([&] {
    for (int k = 0; k < 100; ++k) (void)c.step(k * 1e-3, q, qd, f, out);
  });
  EXPECT_EQ(n, 0);
}
