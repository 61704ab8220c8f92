// Pantograph kinematics (thesis eq. 49–62) and the tip maps' derivatives.
#include "teleop/control/kinematics.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/SVD>

#include "alloc_counter.hpp"

using namespace teleop::control;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// The thesis's pantograph and one with every link different, so that a
// swapped a1/a4 or a2/a3 shows.
std::vector<PantographGeometry> geometries() {
  return {PantographGeometry{}, PantographGeometry{0.035, 0.050, 0.045, 0.040, 0.025}};
}

// An exactly representable linkage whose distal links align at θ1 = θ5 = 0:
// |P3 − P5| = a1 + a4 + a5 = 1 = a2 + a3, so eq. 53's h is 0 in floating point.
PantographGeometry aligned_at_zero() { return {0.25, 0.5, 0.5, 0.25, 0.5}; }

double inverse_condition(const Eigen::Matrix2d& j) {
  const Eigen::Vector2d s = Eigen::JacobiSVD<Eigen::Matrix2d>(j).singularValues();
  return s(1) / s(0);
}

// Joint configurations of the working mode (elbows out, ψ2, ψ3 at least
// `margin_rad` inside [0, π]) whose tip Jacobian has σ_min/σ_max ≥ `min_isotropy`:
// a grid of the reachable workspace, 1 mm apart, kept away from both kinds
// of singularity.
std::vector<PantographAngles> working_grid(const PantographGeometry& g, double margin_rad,
                                           double min_isotropy) {
  std::vector<PantographAngles> out;
  for (int ix = -60; ix <= 60; ++ix) {
    for (int iy = -100; iy <= 0; ++iy) {
      const std::optional<PantographAngles> q = inverse(g, {ix * 1e-3, iy * 1e-3});
      if (!q) continue;
      const std::optional<PantographPose> p = pose(g, *q);
      const std::optional<Eigen::Matrix2d> j = tip_jacobian(g, *q);
      if (!p || !j) continue;
      const auto inside = [&](double psi) { return psi >= margin_rad && psi <= kPi - margin_rad; };
      if (inside(p->psi2_rad) && inside(p->psi3_rad) && inverse_condition(*j) >= min_isotropy) {
        out.push_back(*q);
      }
    }
  }
  return out;
}

bool evaluate_tip(const PantographTipMap& map, const PantographAngles& q,
                  const std::array<double, 2>& qdot, MapEval& out) {
  const std::array<double, 2> qa{q.theta1_rad, q.theta5_rad};
  return map.evaluate(qa, qdot, out);
}

bool is_all_zero(const MapEval& e) {
  if (e.value != 0.0 || e.jdot_qdot != 0.0) return false;
  return std::all_of(e.jacobian.begin(), e.jacobian.end(), [](double v) { return v == 0.0; });
}

MapEval garbage_eval() {
  MapEval e;
  e.value = std::numeric_limits<double>::quiet_NaN();
  e.jacobian.fill(std::numeric_limits<double>::quiet_NaN());
  e.jdot_qdot = std::numeric_limits<double>::quiet_NaN();
  return e;
}

}  // namespace

// ------------------------------------------------------------ closed-form points

TEST(PantographForward, EqualAnglesPutTheTipOnTheMidline) {
  // The convention of eq. 49–50 is its own mirror image in x = 0.
  const PantographGeometry g;
  for (int deg = 36; deg <= 110; deg += 2) {
    const std::optional<PlanarPoint> p = forward(g, {deg * kDeg, deg * kDeg});
    ASSERT_TRUE(p) << deg << "°";
    EXPECT_NEAR(p->x_m, 0.0, 1e-16) << deg << "°";
    EXPECT_LT(p->y_m, 0.0) << deg << "°";
  }
}

TEST(PantographForward, RightAnglesHangTheTipBelowTheElbows) {
  // θ1 = θ5 = 90°: P5 = (−a5/2, −a1), P3 = (a5/2, −a1), and the tip is the
  // apex of the isosceles triangle on P5P3: (0, −a1 − √(a2² − (a5/2)²)).
  const PantographGeometry g;
  const std::optional<PlanarPoint> p = forward(g, {kPi / 2, kPi / 2});
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x_m, 0.0, 1e-16);
  EXPECT_NEAR(p->y_m, -0.040 - std::sqrt(0.048 * 0.048 - 0.015 * 0.015), 1e-16);
}

TEST(PantographForward, ParallelProximalLinksHangTheTipBelowTheElbowMidpoint) {
  // θ5 = π − θ1 turns both proximal links the same way: P1P2P3P5 is a
  // parallelogram, P5P3 is the base moved by a1 (−cos θ1, −sin θ1), and the
  // tip lies √(a2² − (a5/2)²) below its midpoint. The right elbow points
  // inward there (ψ3 < 0), so inverse() returns the other, elbows-out,
  // angles for the same tip.
  const PantographGeometry g;
  const double t = 60.0 * kDeg;
  const std::optional<PantographPose> p = pose(g, {t, kPi - t});
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->p4.x_m, -0.040 * std::cos(t), 1e-16);
  EXPECT_NEAR(p->p4.y_m, -0.040 * std::sin(t) - std::sqrt(0.048 * 0.048 - 0.015 * 0.015), 1e-16);
  EXPECT_GT(p->psi2_rad, 0.0);
  EXPECT_LT(p->psi3_rad, 0.0);

  const std::optional<PantographAngles> q = inverse(g, p->p4);
  ASSERT_TRUE(q);
  EXPECT_NEAR(q->theta1_rad, t, 1e-12);
  EXPECT_GT(std::abs(q->theta5_rad - (kPi - t)), 0.1);
  const std::optional<PlanarPoint> back = forward(g, *q);
  ASSERT_TRUE(back);
  EXPECT_NEAR(back->x_m, p->p4.x_m, 1e-15);
  EXPECT_NEAR(back->y_m, p->p4.y_m, 1e-15);
}

TEST(PantographForward, AlignedDistalLinksPutTheTipOnTheElbowLine) {
  // |P3 − P5| = a2 + a3: h = 0 in eq. 53, the tip is P5 + a2 (P3 − P5)/|P3 − P5|.
  const std::optional<PlanarPoint> p = forward(aligned_at_zero(), {0.0, 0.0});
  ASSERT_TRUE(p);
  EXPECT_EQ(p->x_m, 0.0);
  EXPECT_EQ(p->y_m, 0.0);
}

TEST(PantographPose, PassiveAnglesReassembleTheTipFromEitherElbow) {
  // The form of eq. 65–68: P4 = P5 + a2 (−cos(θ1 + ψ2), −sin(θ1 + ψ2))
  //                           = P3 + a3 (cos(θ5 + ψ3), −sin(θ5 + ψ3)).
  for (const PantographGeometry& g : geometries()) {
    for (int d1 = 20; d1 <= 130; d1 += 10) {
      for (int d5 = 20; d5 <= 130; d5 += 10) {
        const PantographAngles q{d1 * kDeg, d5 * kDeg};
        const std::optional<PantographPose> p = pose(g, q);
        if (!p) continue;
        const double s2 = q.theta1_rad + p->psi2_rad;
        const double s3 = q.theta5_rad + p->psi3_rad;
        EXPECT_NEAR(p->p5.x_m - g.a2_m * std::cos(s2), p->p4.x_m, 1e-15) << d1 << ", " << d5;
        EXPECT_NEAR(p->p5.y_m - g.a2_m * std::sin(s2), p->p4.y_m, 1e-15) << d1 << ", " << d5;
        EXPECT_NEAR(p->p3.x_m + g.a3_m * std::cos(s3), p->p4.x_m, 1e-15) << d1 << ", " << d5;
        EXPECT_NEAR(p->p3.y_m - g.a3_m * std::sin(s3), p->p4.y_m, 1e-15) << d1 << ", " << d5;
      }
    }
  }
}

// ------------------------------------------------------------ inverse kinematics

TEST(PantographInverse, RecoversTheAnglesOfEveryElbowsOutConfiguration) {
  // IK∘FK = identity on a grid of motor angles 2.5° apart wherever both
  // passive angles lie in [0.05, π − 0.05] rad (away from the stretched and
  // folded chains, where acos loses half the digits).
  for (const PantographGeometry& g : geometries()) {
    int checked = 0;
    double worst = 0.0;
    for (int i1 = 0; i1 <= 60; ++i1) {
      for (int i5 = 0; i5 <= 60; ++i5) {
        const PantographAngles q{(i1 * 2.5 - 10.0) * kDeg, (i5 * 2.5 - 10.0) * kDeg};
        const std::optional<PantographPose> p = pose(g, q);
        if (!p || std::min(p->psi2_rad, p->psi3_rad) < 0.05 ||
            std::max(p->psi2_rad, p->psi3_rad) > kPi - 0.05) {
          continue;
        }
        const std::optional<PantographAngles> back = inverse(g, p->p4);
        ASSERT_TRUE(back) << i1 << ", " << i5;
        worst = std::max({worst, std::abs(back->theta1_rad - q.theta1_rad),
                          std::abs(back->theta5_rad - q.theta5_rad)});
        ++checked;
      }
    }
    EXPECT_GT(checked, 300);
    EXPECT_LT(worst, 1e-12);
  }
}

TEST(PantographInverse, ForwardOfTheInverseReturnsEveryReachablePoint) {
  // FK∘IK = identity on a 0.5 mm grid of the plane below the base wherever
  // inverse() is defined.
  for (const PantographGeometry& g : geometries()) {
    int checked = 0;
    double worst = 0.0;
    for (int ix = -200; ix <= 200; ++ix) {
      for (int iy = -200; iy <= 10; ++iy) {
        const PlanarPoint p{ix * 0.5e-3, iy * 0.5e-3};
        const std::optional<PantographAngles> q = inverse(g, p);
        if (!q) continue;
        const std::optional<PlanarPoint> back = forward(g, *q);
        ASSERT_TRUE(back) << p.x_m << ", " << p.y_m;
        worst = std::max({worst, std::abs(back->x_m - p.x_m), std::abs(back->y_m - p.y_m)});
        ++checked;
      }
    }
    EXPECT_GT(checked, 5000);
    EXPECT_LT(worst, 1e-12);
  }
}

// ------------------------------------------------------------ outside the mechanism

TEST(PantographForward, LoopsThatCannotCloseHaveNoTip) {
  const PantographGeometry g;
  // Both links along the base line: |P3 − P5| = 110 mm > a2 + a3 = 96 mm.
  EXPECT_FALSE(forward(g, {0.0, 0.0}));
  // Coincident elbows, cos θ = −a5/(2 a1): the tip could be anywhere on a circle.
  const double meet = std::acos(-0.015 / 0.040);
  EXPECT_FALSE(forward(g, {meet, meet}));
  // |P3 − P5| = 10 mm < |a2 − a3| = 28 mm with a3 = 20 mm (cos θ = −1/4).
  PantographGeometry short_a3;
  short_a3.a3_m = 0.020;
  const double close = std::acos(-0.25);
  EXPECT_FALSE(forward(short_a3, {close, close}));
  EXPECT_TRUE(forward(short_a3, {kPi / 2, kPi / 2}));
  EXPECT_FALSE(forward(g, {std::numeric_limits<double>::quiet_NaN(), 1.0}));
  EXPECT_FALSE(forward(g, {1.0, std::numeric_limits<double>::infinity()}));
  EXPECT_FALSE(pose(g, {0.0, 0.0}));
  EXPECT_FALSE(tip_jacobian(g, {0.0, 0.0}));
}

TEST(PantographInverse, PointsOutsideTheWorkingModesReachHaveNoAngles) {
  const PantographGeometry g;
  // Beyond a1 + a2 = 88 mm of both motors.
  EXPECT_FALSE(inverse(g, {0.0, -0.100}));
  // Within 8 … 88 mm of both motors, but above the aligned-distal-link
  // boundary (y ≈ −22.6 mm on x = 0): only the other assembly branch reaches it.
  EXPECT_FALSE(inverse(g, {0.0, -0.010}));
  EXPECT_FALSE(inverse(g, {0.0, 0.010}));
  // Inside a1 − a2 = 8 mm of motor 1.
  EXPECT_FALSE(inverse(g, {-0.015, -0.005}));
  EXPECT_FALSE(inverse(g, {std::numeric_limits<double>::quiet_NaN(), -0.06}));
  EXPECT_TRUE(inverse(g, {0.0, -0.060}));
}

TEST(PantographTipMap, SingularOrUnreachableConfigurationsReturnFalseAndWriteNoNaN) {
  const PantographGeometry g;
  const double meet = std::acos(-0.015 / 0.040);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    const char* what;
    PantographGeometry geometry;
    std::array<double, 2> q;
    std::array<double, 2> qdot;
  };
  const std::array<Case, 5> cases{{
      {"distal links aligned (J infinite)", aligned_at_zero(), {0.0, 0.0}, {0.3, -0.2}},
      {"elbows coincide", g, {meet, meet}, {0.3, -0.2}},
      {"loop cannot close", g, {0.0, 0.0}, {0.3, -0.2}},
      {"angle not finite", g, {nan, 1.0}, {0.3, -0.2}},
      {"velocity not finite", g, {1.0, 1.0}, {0.3, nan}},
  }};
  for (const Case& c : cases) {
    for (TipAxis axis : {TipAxis::x, TipAxis::y}) {
      const PantographTipMap map(c.geometry, axis);
      MapEval e = garbage_eval();
      EXPECT_FALSE(map.evaluate(c.q, c.qdot, e)) << c.what;
      EXPECT_TRUE(is_all_zero(e)) << c.what;
    }
  }
  EXPECT_FALSE(tip_jacobian(aligned_at_zero(), {0.0, 0.0}));

  const PantographTipMap map(g, TipAxis::x);
  const std::array<double, 3> three{1.0, 1.0, 1.0};
  const std::array<double, 2> two{1.0, 1.0};
  MapEval e = garbage_eval();
  EXPECT_FALSE(map.evaluate(three, two, e));
  EXPECT_TRUE(is_all_zero(e));
  EXPECT_FALSE(map.evaluate(two, std::span<const double>(three).first(1), e));
  EXPECT_TRUE(is_all_zero(e));
}

TEST(PantographTipMap, StretchedChainsAreDefinedWithZeroJacobian) {
  // Both chains straight (ψ2 = ψ3 = 0), tip (0, −√((a1 + a2)² − (a5/2)²)):
  // |P4 − P1| and |P4 − P2| are at their maxima, so to first order the tip
  // moves neither along P1P4 nor along P2P4 and J = 0. The map is defined.
  const PantographGeometry g;
  const double t = std::acos(-0.015 / 0.088);
  const std::optional<PantographPose> p = pose(g, {t, t});
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->p4.y_m, -std::sqrt(0.088 * 0.088 - 0.015 * 0.015), 1e-15);
  EXPECT_NEAR(p->psi2_rad, 0.0, 1e-7);
  EXPECT_NEAR(p->psi3_rad, 0.0, 1e-7);
  const std::optional<Eigen::Matrix2d> j = tip_jacobian(g, {t, t});
  ASSERT_TRUE(j);
  // Against ≈ 0.04 m/rad per entry and |det J| ≈ 1.5e-3 m²/rad² in the square.
  EXPECT_LT(j->cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(manipulability(*j), 1e-20);
  const PantographTipMap map(g, TipAxis::y);
  MapEval e;
  EXPECT_TRUE(evaluate_tip(map, {t, t}, {0.5, 0.5}, e));
}

// ------------------------------------------------------------ derivatives

TEST(PantographTipMap, ValueAndJacobianAreForwardAndTipJacobian) {
  for (const PantographGeometry& g : geometries()) {
    const PantographTipMap mx(g, TipAxis::x);
    const PantographTipMap my(g, TipAxis::y);
    EXPECT_EQ(mx.joints(), 2u);
    for (const PantographAngles& q : working_grid(g, 0.05, 0.05)) {
      const PlanarPoint p = *forward(g, q);
      const Eigen::Matrix2d j = *tip_jacobian(g, q);
      MapEval ex, ey;
      ASSERT_TRUE(evaluate_tip(mx, q, {0.7, -1.1}, ex));
      ASSERT_TRUE(evaluate_tip(my, q, {0.7, -1.1}, ey));
      EXPECT_NEAR(ex.value, p.x_m, 1e-16);
      EXPECT_NEAR(ey.value, p.y_m, 1e-16);
      EXPECT_NEAR(ex.jacobian[0], j(0, 0), 1e-15);
      EXPECT_NEAR(ex.jacobian[1], j(0, 1), 1e-15);
      EXPECT_NEAR(ey.jacobian[0], j(1, 0), 1e-15);
      EXPECT_NEAR(ey.jacobian[1], j(1, 1), 1e-15);
      for (std::size_t i = 2; i < MapEval::kMaxJoints; ++i) EXPECT_EQ(ex.jacobian[i], 0.0);
    }
  }
}

TEST(PantographTipMap, JacobianMatchesCentralDifferencesOfForward) {
  // Working-mode grid 1 mm apart with σ_min/σ_max ≥ 0.05. Error relative to
  // max(|J_i|, a1), a1 being the tip speed per rad of a proximal link alone.
  // Step 1e-6 rad: the truncation h² |ζ'''|/6 dominates at the grid's edge
  // near the aligned-distal-link boundary (≈ 4e-9 there, 4e-7 with 1e-5 rad),
  // the rounding ε |ζ|/h stays near 5e-10.
  const double h = 1e-6;
  double worst = 0.0;
  for (const PantographGeometry& g : geometries()) {
    const std::vector<PantographAngles> grid = working_grid(g, 0.05, 0.05);
    ASSERT_GT(grid.size(), 1000u);
    for (TipAxis axis : {TipAxis::x, TipAxis::y}) {
      const PantographTipMap map(g, axis);
      const auto zeta = [&](double t1, double t5) {
        const PlanarPoint p = *forward(g, {t1, t5});
        return axis == TipAxis::x ? p.x_m : p.y_m;
      };
      for (const PantographAngles& q : grid) {
        MapEval e;
        ASSERT_TRUE(evaluate_tip(map, q, {0.0, 0.0}, e));
        const double t1 = q.theta1_rad, t5 = q.theta5_rad;
        const double fd0 = (zeta(t1 + h, t5) - zeta(t1 - h, t5)) / (2 * h);
        const double fd1 = (zeta(t1, t5 + h) - zeta(t1, t5 - h)) / (2 * h);
        worst = std::max(worst, std::abs(e.jacobian[0] - fd0) / std::max(std::abs(fd0), g.a1_m));
        worst = std::max(worst, std::abs(e.jacobian[1] - fd1) / std::max(std::abs(fd1), g.a1_m));
      }
    }
  }
  std::cout << "Jacobian vs central differences: max relative error " << worst << "\n";
  RecordProperty("jacobian_max_relative_error", std::to_string(worst));
  EXPECT_LT(worst, 1e-7);
}

TEST(PantographTipMap, CurvatureMatchesTheDifferencedJacobianAlongTheVelocity) {
  // J̇q̇ = d/ds [J(q + s q̇) q̇] at s = 0, by central differences of the
  // map's own J, the step s |q̇| = 1e-6 rad as in the Jacobian's test. Error
  // relative to max(|J̇q̇|, a1 |q̇|²), the centripetal acceleration of a
  // proximal link's end.
  const std::array<std::array<double, 2>, 3> velocities{{{1.0, 0.0}, {0.7, -1.3}, {-2.0, -0.4}}};
  double worst = 0.0;
  for (const PantographGeometry& g : geometries()) {
    const std::vector<PantographAngles> grid = working_grid(g, 0.05, 0.05);
    for (TipAxis axis : {TipAxis::x, TipAxis::y}) {
      const PantographTipMap map(g, axis);
      for (const PantographAngles& q : grid) {
        for (const std::array<double, 2>& v : velocities) {
          const double s = 1e-6 / std::hypot(v[0], v[1]);
          MapEval e, plus, minus;
          ASSERT_TRUE(evaluate_tip(map, q, v, e));
          const PantographAngles qp{q.theta1_rad + s * v[0], q.theta5_rad + s * v[1]};
          const PantographAngles qm{q.theta1_rad - s * v[0], q.theta5_rad - s * v[1]};
          ASSERT_TRUE(evaluate_tip(map, qp, v, plus));
          ASSERT_TRUE(evaluate_tip(map, qm, v, minus));
          const double jv_plus = plus.jacobian[0] * v[0] + plus.jacobian[1] * v[1];
          const double jv_minus = minus.jacobian[0] * v[0] + minus.jacobian[1] * v[1];
          const double fd = (jv_plus - jv_minus) / (2 * s);
          const double scale = std::max(std::abs(fd), g.a1_m * (v[0] * v[0] + v[1] * v[1]));
          worst = std::max(worst, std::abs(e.jdot_qdot - fd) / scale);
        }
      }
    }
  }
  std::cout << "J̇q̇ vs differenced Jacobian: max relative error " << worst << "\n";
  RecordProperty("jdot_qdot_max_relative_error", std::to_string(worst));
  EXPECT_LT(worst, 1e-7);
}

TEST(PantographTipMap, EvaluateAllocatesNothing) {
  const PantographGeometry g;
  const PantographTipMap mx(g, TipAxis::x);
  const PantographTipMap my(g, TipAxis::y);
  const KinematicMap& base = my;
  std::array<double, 2> q{1.0, 1.1};
  const std::array<double, 2> qdot{0.4, -0.3};
  MapEval e;
  double sum = 0.0;
  const long n = teleop::test::allocations_during([&] {
    for (int k = 0; k < 1000; ++k) {
      q[0] = 1.0 + 1e-4 * k;
      if (mx.evaluate(q, qdot, e)) sum += e.jdot_qdot;
      if (base.evaluate(q, qdot, e)) sum += e.jacobian[1];
      const std::optional<Eigen::Matrix2d> j = tip_jacobian(g, {q[0], q[1]});
      if (j) sum += manipulability(*j);
      const std::optional<PantographPose> p = pose(g, {q[0], q[1]});
      if (p) sum += p->psi2_rad;
      const std::optional<PantographAngles> back = inverse(g, *forward(g, {q[0], q[1]}));
      if (back) sum += back->theta5_rad;
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(sum));
}

// ------------------------------------------------------------ validation

TEST(PantographGeometry, ValidationNamesTheBadField) {
  struct Case {
    PantographGeometry geometry;
    const char* message;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::array<Case, 6> cases{{
      {{0.0, 0.048, 0.048, 0.04, 0.03}, "a1_m: expected a finite number > 0, got 0"},
      {{0.04, -1.0, 0.048, 0.04, 0.03}, "a2_m: expected a finite number > 0, got -1"},
      {{0.04, 0.048, nan, 0.04, 0.03}, "a3_m: expected a finite number > 0, got nan"},
      {{0.04, 0.048, 0.048, inf, 0.03}, "a4_m: expected a finite number > 0, got inf"},
      {{0.04, 0.048, 0.048, 0.04, -0.03}, "a5_m: expected a finite number > 0, got -0.03"},
      {{-0.04, -0.048, 0.048, 0.04, 0.03}, "a1_m: expected a finite number > 0, got -0.04"},
  }};
  for (const Case& c : cases) {
    try {
      const PantographTipMap map(c.geometry, TipAxis::x);
      ADD_FAILURE() << "accepted: " << c.message;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), c.message);
    }
    EXPECT_THROW(validate(c.geometry), std::invalid_argument);
  }
  EXPECT_NO_THROW(validate(PantographGeometry{}));
}

// ------------------------------------------------------------ dexterous workspace

namespace {

// Along x = 0 the tip Jacobian's columns are mirror images, so J is
// isotropic where they are orthogonal: c1 · c5 = 0.
double column_product(const PantographGeometry& g, double y_m) {
  const Eigen::Matrix2d j = *tip_jacobian(g, *inverse(g, {0.0, y_m}));
  return j.col(0).dot(j.col(1));
}

double isotropic_depth(const PantographGeometry& g, double lo_m, double hi_m) {
  const bool lo_sign = column_product(g, lo_m) > 0.0;
  for (int k = 0; k < 200 && hi_m - lo_m > 1e-15; ++k) {
    const double mid = 0.5 * (lo_m + hi_m);
    if ((column_product(g, mid) > 0.0) == lo_sign) {
      lo_m = mid;
    } else {
      hi_m = mid;
    }
  }
  return 0.5 * (lo_m + hi_m);
}

}  // namespace

TEST(PantographWorkspace, TheDexterousSquareSurroundsTheIsotropicConfiguration) {
  // The 20 × 20 mm square of the header: centred on x = 0 where J is
  // isotropic, every point of a 0.5 mm grid of it reachable in the working
  // mode with σ_min/σ_max ≥ 0.5 and |det J| within [0.5, 1.25] of the centre's.
  const PantographGeometry g;
  const double yc = isotropic_depth(g, -0.080, -0.060);
  const PantographAngles qc = *inverse(g, {0.0, yc});
  const Eigen::Matrix2d jc = *tip_jacobian(g, qc);
  EXPECT_NEAR(inverse_condition(jc), 1.0, 1e-9);
  EXPECT_NEAR(yc, -69.172e-3, 0.5e-6);
  EXPECT_NEAR(qc.theta1_rad / kDeg, 61.736, 0.5e-3);
  EXPECT_NEAR(qc.theta1_rad, qc.theta5_rad, 1e-15);

  const double det_c = manipulability(jc);
  double min_iso = 1.0, min_det = det_c, max_det = det_c;
  for (int ix = -20; ix <= 20; ++ix) {
    for (int iy = -20; iy <= 20; ++iy) {
      const PlanarPoint p{ix * 0.5e-3, yc + iy * 0.5e-3};
      const std::optional<PantographAngles> q = inverse(g, p);
      ASSERT_TRUE(q) << p.x_m << ", " << p.y_m;
      const Eigen::Matrix2d j = *tip_jacobian(g, *q);
      min_iso = std::min(min_iso, inverse_condition(j));
      min_det = std::min(min_det, manipulability(j));
      max_det = std::max(max_det, manipulability(j));
    }
  }
  std::cout << "dexterous square: centre (0, " << yc * 1e3
            << ") mm at θ1 = θ5 = " << qc.theta1_rad / kDeg << "°, x ∈ [−10, 10] mm, y ∈ ["
            << yc * 1e3 - 10 << ", " << yc * 1e3 + 10 << "] mm; |det J| centre " << det_c
            << " m²/rad², range [" << min_det / det_c << ", " << max_det / det_c
            << "] of it; min σ_min/σ_max " << min_iso << "\n";
  RecordProperty("centre_y_m", std::to_string(yc));
  RecordProperty("centre_theta_deg", std::to_string(qc.theta1_rad / kDeg));
  EXPECT_GE(min_iso, 0.5);
  EXPECT_GE(min_det, 0.5 * det_c);
  EXPECT_LE(max_det, 1.25 * det_c);

  // |det J| is no guide here: it grows toward the aligned-distal-link
  // boundary above the square (y ≈ −22.6 mm), where J's σ_max diverges.
  const Eigen::Matrix2d j_top = *tip_jacobian(g, *inverse(g, {0.0, -0.024}));
  EXPECT_GT(manipulability(j_top), 5.0 * det_c);
  EXPECT_LT(inverse_condition(j_top), 0.05);
}
