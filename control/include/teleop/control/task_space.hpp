// What acts on a planar mechanism's tip in task space (thesis ch. 5 with the
// chapter-4 models of DESIGN.md §1 carried to the plane): the operator's hand
// as a spring-damper to a moving target, and a wall as a one-sided
// spring-damper on a straight face. Pure functions of time and the tip's
// state; the MuJoCo plant applies them every substep, the recorder evaluates
// them at each tick from the joints' truth, and both get the same numbers.
//
// Every force is the force ON the tip, in the plane's world frame (N).
#pragma once

#include <array>
#include <optional>

#include "teleop/control/kinematics.hpp"
#include "teleop/control/signal.hpp"

namespace teleop::control {

// The hand: F_op = C_h (p_h − p) + D_h (ṗ_h − ṗ), p_h = (x_h(t), y_h(t)).
struct TipOperator {
  double stiffness_N_per_m = 0.0;
  double damping_Ns_per_m = 0.0;
  Signal intent_x;  // x_h(t), m
  Signal intent_y;  // y_h(t), m
};

// A wall whose face is the line through `point` normal to (normal_x,
// normal_y), a unit vector from the wall into free space. The penetration is
// δ = (point − p)·n; where δ > 0 the face pushes along +n with
// max(0, C_e δ + D_e δ̇), δ̇ = −ṗ·n (the 1-DOF environment's law along n:
// moving out fast it does not pull).
struct TipWall {
  double stiffness_N_per_m = 0.0;
  double damping_Ns_per_m = 0.0;
  PlanarPoint point;
  double normal_x = 0.0;
  double normal_y = 1.0;
};

struct TipLoads {
  std::optional<TipOperator> op;
  std::optional<TipWall> wall;
  bool empty() const noexcept { return !op && !wall; }
};

struct PlanarVelocity {
  double x_m_s = 0.0;
  double y_m_s = 0.0;
};

struct PlanarForce {
  double x_N = 0.0;
  double y_N = 0.0;
};

// The tip's position and velocity.
struct TipState {
  PlanarPoint p;
  PlanarVelocity v;
};

struct TipForces {
  PlanarPoint hand;          // p_h(t) (0 without an operator)
  PlanarForce f_op;          // 0 without an operator
  PlanarForce f_env;         // 0 without a wall or out of contact
  bool contact = false;      // the wall pushes: f_env ≠ 0
  bool penetration = false;  // δ > 0, with or without a push
  PlanarForce total() const noexcept { return {f_op.x_N + f_env.x_N, f_op.y_N + f_env.y_N}; }
};

// The loads at time t on a tip in state s. Non-finite inputs give zero forces.
TipForces tip_forces(const TipLoads& loads, double t_s, const TipState& s) noexcept;

// The pantograph's tip from its motor angles and rates: p = forward(q),
// ṗ = J(q) q̇ (q̇ = (θ̇1, θ̇5), rad/s). nullopt where the tip Jacobian is
// undefined (kinematics.hpp).
std::optional<TipState> pantograph_tip_state(const PantographGeometry& g, const PantographAngles& q,
                                             const std::array<double, 2>& qdot) noexcept;

// The torques of the motor joints that balance a tip force: τ = Jᵀ F
// (θ1, θ5 order; N·m). Zeros where the Jacobian is undefined.
std::array<double, 2> pantograph_joint_torques(const PantographGeometry& g,
                                               const PantographAngles& q,
                                               const PlanarForce& force) noexcept;

}  // namespace teleop::control
