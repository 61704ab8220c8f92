// The manipulator node's local loop (DESIGN.md §2): velocity estimate,
// disturbance observer (DOB), reaction force observer (RFOB) and the
// DOB-based acceleration controller with current saturation.
//
// Real-time contract: observe() and actuate() are noexcept, allocate
// nothing, take no locks and touch no clock. All parameters are checked once
// in the constructor.
#pragma once

#include <cstdint>
#include <stdexcept>

#include "teleop/control/params.hpp"

namespace teleop::control {

struct NodeConfig {
  ManipulatorParams nominal;  // M_n, K_tn, B_n, F_cn
  ObserverCutoffs cutoffs;    // g_v, g_d, g_r (rad/s)
  double period_s = 0.001;    // Ts
  double current_limit_A = 1.0;
  double initial_position_m = 0.0;  // x_{−1}
  // The DOBs are in function space (scenario observer_space: function): the
  // coordinator's acceleration already compensates the disturbance, and the
  // node's own F̂_dis compensates only outside ACTIVE (scenario::actuate_node).
  // The observers run the same either way.
  bool coordinator_compensates = false;
};

// Observer memory. Initial state: x_{−1} = initial position, v = z = w = 0,
// I_{−1} = 0.
struct NodeState {
  double x_prev_m = 0.0;
  double v_m_s = 0.0;
  double z_dob_N = 0.0;
  double w_rfob_N = 0.0;
  double i_prev_A = 0.0;
};

struct NodeEstimate {
  double x_m = 0.0;         // encoder position x_k
  double v_m_s = 0.0;       // v_k
  double fhat_ext_N = 0.0;  // F̂_ext,k ≈ F_ext (same sign as F_ext, §1)
  double fhat_dis_N = 0.0;  // F̂_dis,k ≈ K_tn I − M_n ẍ
};

class NodeController {
 public:
  // Throws std::invalid_argument naming the bad field when a mass, force
  // constant, period, cutoff or current limit is not a positive finite number
  // or a friction is negative.
  explicit NodeController(const NodeConfig& config);

  // One tick's estimation from the encoder position x_k, using I_{k−1}:
  //   v_k = v_{k−1} + α_v ((x_k − x_{k−1})/Ts − v_{k−1})
  //   z_k = z_{k−1} + α_d (K_tn I_{k−1} + g_d M_n v_k − z_{k−1}),  F̂_dis = z_k − g_d M_n v_k
  //   w_k = w_{k−1} + α_r (K_tn I_{k−1} + g_r M_n v_k − B_n v_k − F_cn sgn v_k − w_{k−1}),
  //   F̂_ext = −(w_k − g_r M_n v_k)
  NodeEstimate observe(double x_k_m) noexcept;

  // The same with the current the drive reports as actually applied over
  // the last period (replaces the commanded I_{k−1}; equal to it when every
  // command arrived in time). A non-finite value is ignored.
  NodeEstimate observe(double x_k_m, double applied_current_A) noexcept;

  // The same after `elapsed_ticks` ≥ 1 periods since the last observation
  // (realtime: a lost sensor sample): the difference quotient and the filter
  // gains use elapsed_ticks·Ts, so a gap does not fake a velocity jump.
  NodeEstimate observe(double x_k_m, double applied_current_A,
                       std::uint64_t elapsed_ticks) noexcept;

  // The current for the acceleration reference a_k (m/s²) using the F̂_dis of
  // the last observe():  I_k = sat((M_n a_k + F̂_dis,k)/K_tn, ±I_max).
  // A non-finite a_k commands zero current. I_k becomes I_{k−1} of the next tick.
  double actuate(double a_ref_m_s2) noexcept;

  // Holds the current at zero for this tick (used by safe states); the
  // observers see I_k = 0.
  double actuate_zero() noexcept;

  void reset() noexcept;

  // Starts the observers mid-run (a restarted node): at rest at x with the
  // drive holding `applied_current_A`, the DOB and RFOB start from the force
  // that current makes instead of from zero.
  void start_at(double x_m, double applied_current_A) noexcept;
  const NodeState& state() const noexcept { return state_; }
  const NodeConfig& config() const noexcept { return config_; }
  const NodeEstimate& last_estimate() const noexcept { return last_; }

 private:
  NodeEstimate step_observers(double x_k_m, double dt, double alpha_v, double alpha_d,
                              double alpha_r) noexcept;

  NodeConfig config_;
  double alpha_v_;
  double alpha_d_;
  double alpha_r_;
  NodeState state_;
  NodeEstimate last_;
};

}  // namespace teleop::control
