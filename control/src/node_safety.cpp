#include "teleop/control/node_safety.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace teleop::control {

const char* to_string(NodeMode mode) noexcept {
  switch (mode) {
    case NodeMode::active: return "active";
    case NodeMode::hold: return "hold";
    case NodeMode::safe: return "safe";
  }
  return "?";
}

NodeSafety::NodeSafety(const NodeSafetyConfig& config) : c_(config) {
  if (!(c_.hold_after_s > 0.0 && c_.safe_after_s > c_.hold_after_s && c_.ramp_s > 0.0 &&
        c_.nominal_mass_kg > 0.0 && c_.workspace_min_m < c_.workspace_max_m &&
        c_.velocity_max_m_per_s > 0.0 && c_.brake_after_s >= 0.0 && c_.brake_rate_rad_s > 0.0 &&
        c_.period_s > 0.0)) {
    throw std::invalid_argument("node safety: inconsistent parameters");
  }
  // brake_after_s in whole ticks (a rounding hair below a whole number counts as it).
  brake_after_ticks_ = static_cast<std::uint64_t>(std::ceil(c_.brake_after_s / c_.period_s - 1e-9));
}

void NodeSafety::reset() noexcept {
  mode_ = NodeMode::active;
  blend_start_ = -1.0;
  last_accel_ = 0.0;
  hold_ticks_ = 0;
  braking_ = false;
}

void NodeSafety::start_in_hold(double x_m) noexcept {
  reset();
  mode_ = NodeMode::hold;
  x_hold_ = x_m;
}

double NodeSafety::target_accel(NodeMode mode, double a_cmd, const NodeEstimate& e) const noexcept {
  switch (mode) {
    case NodeMode::active: return a_cmd;
    case NodeMode::hold:
      if (braking_) {
        const double w = c_.brake_rate_rad_s;
        return w * w * (x_brake_ - e.x_m) - 2.0 * w * e.v_m_s;
      }
      // Master: the operator moves it freely, no force feedback. Slave: damp
      // to rest and hold where HOLD began.
      return c_.master
                 ? e.fhat_ext_N / c_.nominal_mass_kg
                 : c_.hold_stiffness_per_s2 * (x_hold_ - e.x_m) - c_.hold_damping_per_s * e.v_m_s;
    case NodeMode::safe: return 0.0;
  }
  return 0.0;
}

void NodeSafety::count_hold_tick(bool watchdog_hold, const NodeEstimate& e) noexcept {
  if (braking_ || c_.master) return;
  if (!watchdog_hold) {
    hold_ticks_ = 0;  // a HOLD the coordinator asked for: it is alive
    return;
  }
  if (++hold_ticks_ > brake_after_ticks_) {
    // Braking is a step, as a drive's brake is: no blend.
    braking_ = true;
    x_brake_ = e.x_m;
    blend_start_ = -1.0;
  }
}

SafetyDecision NodeSafety::step(double t, double age, bool hold_requested, double a_cmd,
                                const NodeEstimate& e) noexcept {
  NodeMode want = NodeMode::active;
  const bool watchdog_hold = c_.watchdog && !(age <= c_.hold_after_s);
  if (c_.watchdog && !(age <= c_.safe_after_s)) {
    want = NodeMode::safe;
  } else if (watchdog_hold || hold_requested) {
    want = NodeMode::hold;
  }
  if (want != mode_) {
    hold_ticks_ = 0;
    braking_ = false;
    if (want == NodeMode::hold) x_hold_ = e.x_m;
    // Leaving SAFE the manipulator had no current: blend from the hold law.
    blend_from_ = mode_ == NodeMode::safe ? target_accel(NodeMode::hold, a_cmd, e) : last_accel_;
    if (mode_ == NodeMode::safe) x_hold_ = e.x_m;
    blend_start_ = t;
    mode_ = want;
  }
  if (mode_ == NodeMode::hold) count_hold_tick(watchdog_hold, e);

  SafetyDecision d;
  d.mode = mode_;
  if (mode_ == NodeMode::safe) {
    d.zero_current = true;
    last_accel_ = 0.0;
    return d;
  }
  double a = target_accel(mode_, a_cmd, e);
  if (blend_start_ >= 0.0) {
    const double lambda = (t - blend_start_) / c_.ramp_s;
    if (lambda >= 1.0) {
      blend_start_ = -1.0;
    } else {
      a = (1.0 - lambda) * blend_from_ + lambda * a;
    }
  }
  if (c_.limits) {
    // Virtual walls at the workspace ends: push back, never pull outward.
    if (e.x_m > c_.workspace_max_m) {
      const double wall = -c_.wall_stiffness_per_s2 * (e.x_m - c_.workspace_max_m) -
                          c_.wall_damping_per_s * e.v_m_s;
      if (wall < a) a = wall;
      d.limits |= limit_workspace;
    } else if (e.x_m < c_.workspace_min_m) {
      const double wall = -c_.wall_stiffness_per_s2 * (e.x_m - c_.workspace_min_m) -
                          c_.wall_damping_per_s * e.v_m_s;
      if (wall > a) a = wall;
      d.limits |= limit_workspace;
    }
    if (e.v_m_s > c_.velocity_max_m_per_s) {
      a = std::min(a, -c_.wall_damping_per_s * (e.v_m_s - c_.velocity_max_m_per_s));
      d.limits |= limit_velocity;
    } else if (e.v_m_s < -c_.velocity_max_m_per_s) {
      a = std::max(a, -c_.wall_damping_per_s * (e.v_m_s + c_.velocity_max_m_per_s));
      d.limits |= limit_velocity;
    }
  }
  if (!std::isfinite(a)) {
    d.zero_current = true;
    a = 0.0;
  }
  d.accel_m_s2 = a;
  last_accel_ = a;
  return d;
}

}  // namespace teleop::control
