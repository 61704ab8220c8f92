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
  // Brake stage of a slave's watchdog HOLD: once the node has run
  // brake_after_s of its own ticks in HOLD with no fresh command, the
  // coordinator is taken for dead and the slave stops at once (no blend):
  // a = ω_b² (x_b − x) − 2 ω_b v around the position x_b where braking
  // began, critically damped at ω_b = brake_rate_rad_s (it goes on at most
  // v/(e ω_b) beyond x_b). Counted in ticks the node ran, not by the clock, so
  // a stall of the whole machine, which the node sleeps through too, does not
  // count; a short gap (a few lost commands, a host stall of the
  // coordinator) only ever sees the blend.
  double brake_after_s = 0.005;
  double brake_rate_rad_s = 60.0;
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
  double period_s = 0.001;  // of the node's ticks (brake_after_s counts them)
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
  // A slave's watchdog HOLD has reached its brake stage.
  bool braking() const noexcept { return braking_; }
  void reset() noexcept;
  // Starts in HOLD at x (a node joining a running system): the first fresh
  // commands are blended in over ramp_s.
  void start_in_hold(double x_m) noexcept;

 private:
  double target_accel(NodeMode mode, double a_cmd, const NodeEstimate& e) const noexcept;
  void count_hold_tick(bool watchdog_hold, const NodeEstimate& e) noexcept;

  NodeSafetyConfig c_;
  NodeMode mode_ = NodeMode::active;
  double x_hold_ = 0.0;
  double blend_from_ = 0.0;    // acceleration applied when the mode changed
  double blend_start_ = -1.0;  // tick time of the change (< 0: no blend)
  double last_accel_ = 0.0;
  // The brake stage: ticks run in watchdog HOLD, and where braking began.
  std::uint64_t hold_ticks_ = 0;
  std::uint64_t brake_after_ticks_ = 0;
  bool braking_ = false;
  double x_brake_ = 0.0;
};

}  // namespace teleop::control
