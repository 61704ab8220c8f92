// Fail-safe layer of a manipulator node: the graded watchdog on command age
// (ACTIVE → HOLD → SAFE), the HOLD behaviour, blending between modes so no
// acceleration step reaches the manipulator, and the robot-space
// performance-limit functions (workspace walls, velocity limit) that
// override the task functions while active (thesis §3.2: limit functions
// take priority over task functions).
//
// Real-time contract: step() is noexcept, allocates nothing, no clocks (the
// caller passes the command age and the tick time).
#pragma once

#include <cstdint>

#include "teleop/control/node_controller.hpp"

namespace teleop::control {

enum class NodeMode : std::uint8_t { active = 0, hold = 1, safe = 2 };
const char* to_string(NodeMode mode) noexcept;

// Bits of the limit flags: which limit functions were active this tick.
enum LimitFlag : std::uint32_t {
  limit_workspace = 1u << 0,
  limit_velocity = 1u << 1,
  limit_current = 1u << 2,  // set by the caller when the current saturated
  limit_force = 1u << 3,    // set by the coordinator on a force function
};

// The fail-safe settings every node of a system shares. The names are the
// scenario's `safety:` keys (docs/scenarios.md), so a scenario holds them as
// they are.
struct NodeSafetySettings {
  // Graded watchdog on the age of the newest command: HOLD after
  // hold_after_s, SAFE (zero current) after safe_after_s > hold_after_s.
  bool watchdog = true;
  double hold_after_s = 0.003;
  double safe_after_s = 0.05;
  // HOLD of a slave: a = Kp (x_hold − x) − Kd v, Kp = hold_stiffness_per_s2
  // (1/s²), Kd = hold_damping_per_s (1/s). Every mode change blends the
  // acceleration over ramp_s.
  double hold_stiffness_per_s2 = 400.0;
  double hold_damping_per_s = 40.0;
  double ramp_s = 0.05;
  // Limit functions: a virtual wall at each workspace end (stiffness 1/s²,
  // damping 1/s; the damping also brakes beyond ±velocity_max_m_per_s).
  bool limits = true;
  double workspace_min_m = -1.0;
  double workspace_max_m = 1.0;
  double velocity_max_m_per_s = 2.0;
  double wall_stiffness_per_s2 = 2500.0;
  double wall_damping_per_s = 100.0;
};

// One node's: the shared settings (its workspace may be narrowed) and what
// only this node knows.
struct NodeSafetyConfig : NodeSafetySettings {
  bool master = false;  // HOLD: master moves freely, slave holds position
  double nominal_mass_kg = 1.0;
};

struct SafetyDecision {
  NodeMode mode = NodeMode::active;
  double accel_m_s2 = 0.0;  // to apply unless zero_current
  bool zero_current = false;
  std::uint32_t limits = 0;
};

class NodeSafety {
 public:
  explicit NodeSafety(const NodeSafetyConfig& config);

  // t_s: tick time; command_age_s: age of the newest command (0 when fresh);
  // hold_requested: the coordinator asked for HOLD; a_cmd: its acceleration.
  SafetyDecision step(double t_s, double command_age_s, bool hold_requested, double a_cmd,
                      const NodeEstimate& estimate) noexcept;

  NodeMode mode() const noexcept { return mode_; }
  void reset() noexcept;
  // Starts in HOLD at x (a node joining a running system): the first fresh
  // commands are blended in over ramp_s.
  void start_in_hold(double x_m) noexcept;

 private:
  double target_accel(NodeMode mode, double a_cmd, const NodeEstimate& e) const noexcept;

  NodeSafetyConfig c_;
  NodeMode mode_ = NodeMode::active;
  double x_hold_ = 0.0;
  double blend_from_ = 0.0;    // acceleration applied when the mode changed
  double blend_start_ = -1.0;  // tick time of the change (< 0: no blend)
  double last_accel_ = 0.0;
};

}  // namespace teleop::control
