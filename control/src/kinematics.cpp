#include "teleop/control/kinematics.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <numbers>
#include <string>

#include <Eigen/LU>

#include "teleop/control/text.hpp"
#include <unsupported/Eigen/AutoDiff>

namespace teleop::control {
namespace {

// Below this fraction of a2 + a3 the elbows count as coincident.
constexpr double kCoincidentElbows = 1e-9;

void require_length(double value, const char* name) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw std::invalid_argument(std::string(name) + ": expected a finite number > 0, got " +
                                format_number(value));
  }
}

double wrap_angle(double a) noexcept { return std::remainder(a, 2.0 * std::numbers::pi); }

// The innermost value of a (possibly nested) AutoDiff scalar.
double value_of(double v) noexcept { return v; }
template <typename Der>
double value_of(const Eigen::AutoDiffScalar<Der>& v) noexcept {
  return value_of(v.value());
}

template <typename T>
struct Tip {
  T x;
  T y;
};

// Eq. 49–55 in the scalar type T (double or AutoDiff). False where forward()
// is nullopt. At the closing boundary the height h of eq. 53 is 0 and its
// derivative infinite, which the AutoDiff callers see as a non-finite result.
template <typename T>
bool close_loop(const PantographGeometry& g, const T& theta1, const T& theta5,
                Tip<T>& tip) noexcept {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const double half_a5 = 0.5 * g.a5_m;
  const T x5 = -g.a1_m * cos(theta1) - half_a5;  // eq. 49
  const T y5 = -g.a1_m * sin(theta1);
  const T x3 = g.a4_m * cos(theta5) + half_a5;  // eq. 50
  const T y3 = -g.a4_m * sin(theta5);
  const T dx = x3 - x5;
  const T dy = y3 - y5;
  const T d2 = dx * dx + dy * dy;
  const double d_value = std::sqrt(value_of(d2));
  const double reach = g.a2_m + g.a3_m;
  if (!(d_value <= reach && d_value >= std::abs(g.a2_m - g.a3_m) &&
        d_value > kCoincidentElbows * reach)) {
    return false;
  }
  const T d = sqrt(d2);
  const T l = (g.a2_m * g.a2_m - g.a3_m * g.a3_m + d2) / (2.0 * d);  // eq. 51: |P5 − Ph|
  T h2 = g.a2_m * g.a2_m - l * l;
  if (!(value_of(h2) > 0.0)) h2 = T(0.0);  // rounding on the boundary
  const T h = sqrt(h2);                    // eq. 53: |P4 − Ph|
  const T xh = x5 + (l / d) * dx;          // eq. 52
  const T yh = y5 + (l / d) * dy;
  tip.x = xh + (h / d) * dy;  // eq. 54
  tip.y = yh - (h / d) * dx;  // eq. 55
  return true;
}

bool finite_angles(const PantographAngles& q) noexcept {
  return std::isfinite(q.theta1_rad) && std::isfinite(q.theta5_rad);
}

// The angle at a motor between the line to the tip and its proximal link
// (law of cosines); false outside the chain's annulus.
bool motor_angle(double proximal_m, double distal_m, double r_m, double& alpha_rad) noexcept {
  if (!(r_m <= proximal_m + distal_m && r_m >= std::abs(proximal_m - distal_m) && r_m > 0.0)) {
    return false;
  }
  const double c =
      (proximal_m * proximal_m - distal_m * distal_m + r_m * r_m) / (2.0 * proximal_m * r_m);
  alpha_rad = std::acos(std::clamp(c, -1.0, 1.0));
  return true;
}

}  // namespace

void validate(const PantographGeometry& g) {
  require_length(g.a1_m, "a1_m");
  require_length(g.a2_m, "a2_m");
  require_length(g.a3_m, "a3_m");
  require_length(g.a4_m, "a4_m");
  require_length(g.a5_m, "a5_m");
}

std::optional<PlanarPoint> forward(const PantographGeometry& g,
                                   const PantographAngles& q) noexcept {
  if (!finite_angles(q)) return std::nullopt;
  Tip<double> tip{};
  if (!close_loop(g, q.theta1_rad, q.theta5_rad, tip)) return std::nullopt;
  if (!(std::isfinite(tip.x) && std::isfinite(tip.y))) return std::nullopt;
  return PlanarPoint{tip.x, tip.y};
}

std::optional<PantographPose> pose(const PantographGeometry& g,
                                   const PantographAngles& q) noexcept {
  const std::optional<PlanarPoint> tip = forward(g, q);
  if (!tip) return std::nullopt;
  PantographPose p;
  p.p5 = {-g.a1_m * std::cos(q.theta1_rad) - 0.5 * g.a5_m, -g.a1_m * std::sin(q.theta1_rad)};
  p.p3 = {g.a4_m * std::cos(q.theta5_rad) + 0.5 * g.a5_m, -g.a4_m * std::sin(q.theta5_rad)};
  p.p4 = *tip;
  // Link a2 points along (−cos φ2, −sin φ2) and link a3 along (cos φ3, −sin φ3).
  const double phi2 = std::atan2(p.p5.y_m - p.p4.y_m, p.p5.x_m - p.p4.x_m);
  const double phi3 = std::atan2(p.p3.y_m - p.p4.y_m, p.p4.x_m - p.p3.x_m);
  p.psi2_rad = wrap_angle(phi2 - q.theta1_rad);
  p.psi3_rad = wrap_angle(phi3 - q.theta5_rad);
  return p;
}

std::optional<PantographAngles> inverse(const PantographGeometry& g,
                                        const PlanarPoint& p) noexcept {
  if (!(std::isfinite(p.x_m) && std::isfinite(p.y_m))) return std::nullopt;
  const double half_a5 = 0.5 * g.a5_m;
  const double r1 = std::hypot(p.x_m + half_a5, p.y_m);
  const double r2 = std::hypot(p.x_m - half_a5, p.y_m);
  double alpha1 = 0.0;
  double alpha5 = 0.0;
  if (!motor_angle(g.a1_m, g.a2_m, r1, alpha1) || !motor_angle(g.a4_m, g.a3_m, r2, alpha5)) {
    return std::nullopt;
  }
  const PantographAngles q{
      wrap_angle(std::atan2(p.y_m, p.x_m + half_a5) - alpha1 - std::numbers::pi),
      wrap_angle(-std::atan2(p.y_m, p.x_m - half_a5) - alpha5)};
  // Elbows that leave the tip on the other side of P5 → P3 belong to the
  // assembly branch forward() does not compute; the tolerance keeps a tip on
  // the line (h = 0 in eq. 53) despite rounding.
  const double x5 = -g.a1_m * std::cos(q.theta1_rad) - half_a5;
  const double y5 = -g.a1_m * std::sin(q.theta1_rad);
  const double x3 = g.a4_m * std::cos(q.theta5_rad) + half_a5;
  const double y3 = -g.a4_m * std::sin(q.theta5_rad);
  const double side = (x3 - x5) * (p.y_m - y5) - (y3 - y5) * (p.x_m - x5);
  const double tolerance = 1e-12 * (g.a2_m + g.a3_m) * (g.a2_m + g.a3_m);
  if (side > tolerance || !forward(g, q)) return std::nullopt;
  return q;
}

std::optional<Eigen::Matrix2d> tip_jacobian(const PantographGeometry& g,
                                            const PantographAngles& q) noexcept {
  using Scalar = Eigen::AutoDiffScalar<Eigen::Vector2d>;
  if (!finite_angles(q)) return std::nullopt;
  const Scalar theta1(q.theta1_rad, 2, 0);
  const Scalar theta5(q.theta5_rad, 2, 1);
  Tip<Scalar> tip{};
  if (!close_loop(g, theta1, theta5, tip)) return std::nullopt;
  Eigen::Matrix2d j;
  j.row(0) = tip.x.derivatives().transpose();
  j.row(1) = tip.y.derivatives().transpose();
  if (!j.allFinite()) return std::nullopt;
  return j;
}

double manipulability(const Eigen::Matrix2d& jacobian) noexcept {
  return std::abs(jacobian.determinant());
}

PantographTipMap::PantographTipMap(const PantographGeometry& geometry, TipAxis axis)
    : geometry_(geometry), axis_(axis) {
  validate(geometry);
}

// Nested forward mode: the outer derivatives are ∂/∂q_i, the inner one d/dt
// along q(t) = q + t q̇, so ζ's outer derivative i carries J_i in its value
// and (∇²ζ q̇)_i in its inner derivative.
bool PantographTipMap::evaluate(std::span<const double> q, std::span<const double> qdot,
                                MapEval& out) const noexcept {
  using Inner = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
  using Outer = Eigen::AutoDiffScalar<Eigen::Matrix<Inner, 2, 1>>;
  out = MapEval{};
  if (q.size() != 2 || qdot.size() != 2) return false;
  std::array<Outer, 2> theta;
  for (std::size_t i = 0; i < 2; ++i) {
    if (!(std::isfinite(q[i]) && std::isfinite(qdot[i]))) return false;
    theta[i].value() = Inner(q[i], Eigen::Matrix<double, 1, 1>(qdot[i]));
    theta[i].derivatives().setZero();
    theta[i].derivatives()(static_cast<Eigen::Index>(i)) = Inner(1.0);
  }
  Tip<Outer> tip{};
  if (!close_loop(geometry_, theta[0], theta[1], tip)) return false;
  const Outer& zeta = axis_ == TipAxis::x ? tip.x : tip.y;
  MapEval e;
  e.value = zeta.value().value();
  for (std::size_t i = 0; i < 2; ++i) {
    const Inner& d_i = zeta.derivatives()(static_cast<Eigen::Index>(i));
    e.jacobian[i] = d_i.value();
    e.jdot_qdot += d_i.derivatives()(0) * qdot[i];
  }
  if (!(std::isfinite(e.value) && std::isfinite(e.jacobian[0]) && std::isfinite(e.jacobian[1]) &&
        std::isfinite(e.jdot_qdot))) {
    return false;
  }
  out = e;
  return true;
}

bool PantographTipMap::task_force(std::span<const double> q, std::span<const double> tau,
                                  double& force_N) const noexcept {
  force_N = 0.0;
  if (q.size() != 2 || tau.size() != 2 || !std::isfinite(tau[0]) || !std::isfinite(tau[1])) {
    return false;
  }
  const std::optional<Eigen::Matrix2d> j = tip_jacobian(geometry_, {q[0], q[1]});
  if (!j || !(std::abs(j->determinant()) > 0.0)) return false;
  // Jᵀ F = τ, by Cramer's rule on the 2 × 2 (no pivoting needed, det ≠ 0).
  const Eigen::Matrix2d jt = j->transpose();
  const double det = jt.determinant();
  const double fx = (tau[0] * jt(1, 1) - jt(0, 1) * tau[1]) / det;
  const double fy = (jt(0, 0) * tau[1] - jt(1, 0) * tau[0]) / det;
  force_N = axis_ == TipAxis::x ? fx : fy;
  return std::isfinite(force_N);
}

bool PantographTipMap::manipulability(std::span<const double> q, double& w) const noexcept {
  w = 0.0;
  if (q.size() != 2) return false;
  const std::optional<Eigen::Matrix2d> j = tip_jacobian(geometry_, {q[0], q[1]});
  if (!j) return false;
  w = control::manipulability(*j);
  return true;
}

}  // namespace teleop::control
