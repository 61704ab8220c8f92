#include "teleop/control/task_space.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::control {
namespace {

bool finite_state(double t_s, const TipState& s) noexcept {
  return std::isfinite(t_s) && std::isfinite(s.p.x_m) && std::isfinite(s.p.y_m) &&
         std::isfinite(s.v.x_m_s) && std::isfinite(s.v.y_m_s);
}

void add_operator(const TipOperator& op, double t_s, const TipState& s, TipForces& out) noexcept {
  const SignalSample hx = evaluate(op.intent_x, t_s);
  const SignalSample hy = evaluate(op.intent_y, t_s);
  out.hand = {hx.value, hy.value};
  out.f_op = {
      op.stiffness_N_per_m * (hx.value - s.p.x_m) + op.damping_Ns_per_m * (hx.rate - s.v.x_m_s),
      op.stiffness_N_per_m * (hy.value - s.p.y_m) + op.damping_Ns_per_m * (hy.rate - s.v.y_m_s)};
}

void add_wall(const TipWall& w, const TipState& s, TipForces& out) noexcept {
  const double depth = (w.point.x_m - s.p.x_m) * w.normal_x + (w.point.y_m - s.p.y_m) * w.normal_y;
  if (!(depth > 0.0)) return;
  out.penetration = true;
  const double rate = -(s.v.x_m_s * w.normal_x + s.v.y_m_s * w.normal_y);
  const double push = std::max(0.0, w.stiffness_N_per_m * depth + w.damping_Ns_per_m * rate);
  if (!(push > 0.0)) return;
  out.contact = true;
  out.f_env = {push * w.normal_x, push * w.normal_y};
}

}  // namespace

TipForces tip_forces(const TipLoads& loads, double t_s, const TipState& s) noexcept {
  TipForces out;
  if (!finite_state(t_s, s)) return out;
  if (loads.op) add_operator(*loads.op, t_s, s, out);
  if (loads.wall) add_wall(*loads.wall, s, out);
  return out;
}

std::optional<TipState> pantograph_tip_state(const PantographGeometry& g, const PantographAngles& q,
                                             const std::array<double, 2>& qdot) noexcept {
  const std::optional<PlanarPoint> p = forward(g, q);
  const std::optional<Eigen::Matrix2d> j = tip_jacobian(g, q);
  if (!p || !j) return std::nullopt;
  const Eigen::Vector2d v = *j * Eigen::Vector2d(qdot[0], qdot[1]);
  return TipState{*p, {v.x(), v.y()}};
}

std::array<double, 2> pantograph_joint_torques(const PantographGeometry& g,
                                               const PantographAngles& q,
                                               const PlanarForce& force) noexcept {
  const std::optional<Eigen::Matrix2d> j = tip_jacobian(g, q);
  if (!j || !std::isfinite(force.x_N) || !std::isfinite(force.y_N)) return {};
  const Eigen::Vector2d tau = j->transpose() * Eigen::Vector2d(force.x_N, force.y_N);
  return {tau.x(), tau.y()};
}

}  // namespace teleop::control
