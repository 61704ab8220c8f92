// Kinematics of the planar five-bar pantograph (thesis §5.4, eq. 49–62) and
// the interface of a scalar function of joint coordinates ζ(q), the building
// block of function-based control of a multi-DOF mechanism.
//
// Frame, links and angles (lengths in m, angles in rad):
// - A right-handed planar frame with its origin midway between the motors:
//   motor 1 (P1) at (−a5/2, 0), motor 2 (P2) at (+a5/2, 0). Links a1 = P1P5,
//   a2 = P5P4, a3 = P3P4, a4 = P2P3, a5 = P1P2; P5 and P3 are the passive
//   elbows, P4 the tip.
// - θ1 is link a1's angle from the −x axis and θ5 link a4's angle from the
//   +x axis, each positive turning its link toward −y (eq. 49–50):
//     P5 = (−a1 cos θ1 − a5/2, −a1 sin θ1),  P3 = (a4 cos θ5 + a5/2, −a4 sin θ5).
//   The convention is the mirror image of itself in x = 0: θ1 turns
//   counterclockwise, θ5 clockwise, and θ1 = θ5 puts the tip on x = 0. The
//   tip works at y < 0, and θ1 = θ5 = 0 points both links outward along the
//   base line.
// - Assembly branch (the one eq. 54–55 pick): P4 lies clockwise of the
//   directed line P5 → P3 (below the elbows while P5 is left of P3).
// - Working mode of the inverse: elbows out, each elbow on the outer side of
//   the line from its motor to the tip. In the passive angles of
//   PantographPose this is ψ2, ψ3 ∈ [0, π].
// inverse() returns the elbows-out angles, and only when forward() assembles
// them on the branch above, so forward(inverse(p)) = p wherever inverse is
// defined and inverse(forward(θ)) = θ (θ in (−π, π]) wherever ψ2, ψ3 ∈ [0, π].
// Both hold to rounding, which grows to √ε as a chain stretches or folds
// (ψ → 0 or π, where acos loses half its digits).
//
// The thesis's eq. 56–60 build the inverse from the same two triangles but
// put θ1's motor at +a5/2 (eq. 57's β1 = atan2(y4, a5/2 − x4), as in eq.
// 65–66), and eq. 61–62 add offsets for a 63° initial angle. inverse() here
// is derived in the angles of eq. 49–50 and needs no offset.
//
// Dexterous workspace of the thesis geometry (fig. 5-2's 20 × 20 mm square):
// centred on x = 0 at the isotropic configuration, where the tip Jacobian's
// columns are orthogonal and of equal norm (condition number 1):
// θ1 = θ5 = 61.736°, P4 = (0, −69.172) mm (the thesis's initial 63° lies
// 1.3° away). The whole square centre ± 10 mm is reachable in the working
// mode, with σ_min/σ_max ≥ 0.57 and |det J| between 0.61 and 1.16 times its
// value at the centre (1.467e-3 m²/rad²). |det J| alone cannot place the
// square: it vanishes where a chain stretches or folds (serial singularity)
// but grows without bound toward the singularity where a2 and a3 align
// (y → −22.6 mm on x = 0), where the mechanism loses stiffness.
//
// Real-time contract: forward, inverse, pose, tip_jacobian and every
// KinematicMap::evaluate are noexcept and allocate nothing. validate() and
// the map constructors throw on bad input.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <stdexcept>

#include <Eigen/Core>

namespace teleop::control {

// Link lengths (m); the defaults are the thesis's pantograph (fig. 5-2).
struct PantographGeometry {
  double a1_m = 0.040;  // motor 1 to elbow P5
  double a2_m = 0.048;  // elbow P5 to tip P4
  double a3_m = 0.048;  // elbow P3 to tip P4
  double a4_m = 0.040;  // motor 2 to elbow P3
  double a5_m = 0.030;  // motor 1 to motor 2 (the base)
};

// Throws std::invalid_argument naming the field, e.g.
// "a2_m: expected a finite number > 0, got -1", when a length is not a
// positive finite number. The free functions below expect a geometry that
// passed it.
void validate(const PantographGeometry& g);

struct PantographAngles {
  double theta1_rad = 0.0;  // motor 1, from −x, positive toward −y
  double theta5_rad = 0.0;  // motor 2, from +x, positive toward −y
};

struct PlanarPoint {
  double x_m = 0.0;
  double y_m = 0.0;
};

// The assembled linkage at given motor angles. The passive angles are the
// distal links' angles relative to their proximal links, in the sense of
// that side's motor angle (the form of eq. 65–68):
//   P4 = P5 + a2 (−cos(θ1 + ψ2), −sin(θ1 + ψ2)) = P3 + a3 (cos(θ5 + ψ3), −sin(θ5 + ψ3)),
// so ψ2 turns counterclockwise and ψ3 clockwise, both in (−π, π].
struct PantographPose {
  PlanarPoint p5;  // elbow of link a1
  PlanarPoint p3;  // elbow of link a4
  PlanarPoint p4;  // tip
  double psi2_rad = 0.0;
  double psi3_rad = 0.0;
};

// Eq. 49–55: P4 from (θ1, θ5). nullopt when the loop cannot close
// (|P3 − P5| > a2 + a3 or < |a2 − a3|), when the elbows coincide
// (|P3 − P5| ≤ 1e-9 (a2 + a3), where eq. 52's direction is undefined) or an
// input is not finite. On the boundary |P3 − P5| = a2 + a3 the point exists
// but its Jacobian does not.
std::optional<PlanarPoint> forward(const PantographGeometry& g, const PantographAngles& q) noexcept;

// forward() with the elbows and the passive angles; nullopt where it is.
std::optional<PantographPose> pose(const PantographGeometry& g, const PantographAngles& q) noexcept;

// Eq. 56–60 in the angles of eq. 49–50, elbows out (ψ2, ψ3 ∈ [0, π]):
//   θ1 = atan2(y, x + a5/2) − α1 − π,   cos α1 = (a1² − a2² + r1²)/(2 a1 r1),  r1 = |P4 − P1|
//   θ5 = −atan2(y, x − a5/2) − α5,      cos α5 = (a4² − a3² + r2²)/(2 a4 r2),  r2 = |P4 − P2|
// both wrapped to (−π, π]. nullopt outside either chain's annulus
// |a1 − a2| ≤ r1 ≤ a1 + a2, |a4 − a3| ≤ r2 ≤ a4 + a3, where forward() of the
// result is undefined or falls on the other assembly branch, or for a
// non-finite point.
std::optional<PantographAngles> inverse(const PantographGeometry& g, const PlanarPoint& p) noexcept;

// The tip Jacobian J = ∂(x4, y4)/∂(θ1, θ5) (m/rad), by automatic
// differentiation of eq. 49–55. nullopt where forward() is, and where J is
// not finite (a2 and a3 aligned, |P3 − P5| = a2 + a3).
std::optional<Eigen::Matrix2d> tip_jacobian(const PantographGeometry& g,
                                            const PantographAngles& q) noexcept;

// Yoshikawa's manipulability √det(J Jᵀ), for a square J equal to |det J|
// (m²/rad² for the tip Jacobian).
double manipulability(const Eigen::Matrix2d& jacobian) noexcept;

// One evaluation of a scalar map ζ(q) at joint positions q and velocities q̇:
//   ε = ζ(q),  ε̇ = J(q) q̇,  ε̈ = J(q) q̈ + J̇(q, q̇) q̇,  J̇ q̇ = q̇ᵀ ∇²ζ(q) q̇.
// Units: value in the map's unit, jacobian[i] per unit of q_i, jdot_qdot per
// second² (m/s² for a tip coordinate with q in rad, q̇ in rad/s).
struct MapEval {
  static constexpr std::size_t kMaxJoints = 8;
  double value = 0.0;
  std::array<double, kMaxJoints> jacobian{};  // entries [0, joints()) used, the rest 0
  double jdot_qdot = 0.0;
};

// A scalar function of a mechanism's joint coordinates. Implementations hold
// only constant parameters, checked in their constructor.
class KinematicMap {
 public:
  virtual ~KinematicMap() = default;

  // The number of joint coordinates, 1 … MapEval::kMaxJoints.
  virtual std::size_t joints() const noexcept = 0;

  // Fills `out` at (q, q̇) and returns true; where the map or its
  // derivatives are undefined, or q, q̇ are not finite or not joints() long,
  // sets `out` to zeros and returns false (it never writes a NaN).
  // Real-time: noexcept, allocates nothing, no locks.
  virtual bool evaluate(std::span<const double> q, std::span<const double> qdot,
                        MapEval& out) const noexcept = 0;

  // Where the map is one coordinate of a square task space of its joints
  // (the pantograph's tip x or y): the force along it that joint torques τ
  // (N·m) balance, F = J⁻ᵀ τ (N), and the manipulability of that task
  // space. False by default (no such dual), and where J is singular.
  virtual bool task_force(std::span<const double> q, std::span<const double> tau,
                          double& force_N) const noexcept {
    (void)q;
    (void)tau;
    force_N = 0.0;
    return false;
  }
  virtual bool manipulability(std::span<const double> q, double& w) const noexcept {
    (void)q;
    w = 0.0;
    return false;
  }

 protected:
  KinematicMap() = default;
  KinematicMap(const KinematicMap&) = default;
  KinematicMap& operator=(const KinematicMap&) = default;
};

enum class TipAxis { x, y };

// ζ(θ1, θ5) = x4 or y4 of eq. 54–55 (m), q = (θ1, θ5). J and J̇q̇ come from
// nested forward-mode automatic differentiation (fixed-size, no heap), exact
// to rounding. evaluate() returns false where tip_jacobian() is nullopt.
class PantographTipMap final : public KinematicMap {
 public:
  // Throws std::invalid_argument as validate() does.
  PantographTipMap(const PantographGeometry& geometry, TipAxis axis);

  std::size_t joints() const noexcept override { return 2; }
  bool evaluate(std::span<const double> q, std::span<const double> qdot,
                MapEval& out) const noexcept override;
  // F = J⁻ᵀ τ along the axis, J the tip Jacobian; |det J| (m²/rad²).
  bool task_force(std::span<const double> q, std::span<const double> tau,
                  double& force_N) const noexcept override;
  bool manipulability(std::span<const double> q, double& w) const noexcept override;

  const PantographGeometry& geometry() const noexcept { return geometry_; }
  TipAxis axis() const noexcept { return axis_; }

 private:
  PantographGeometry geometry_;
  TipAxis axis_;
};

}  // namespace teleop::control
