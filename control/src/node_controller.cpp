#include "teleop/control/node_controller.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace teleop::control {
namespace {

void require_positive(double value, const char* name) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw std::invalid_argument(std::string("node: ") + name +
                                " must be a positive finite number, got " + std::to_string(value));
  }
}

void require_non_negative(double value, const char* name) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    throw std::invalid_argument(std::string("node: ") + name +
                                " must be a finite number >= 0, got " + std::to_string(value));
  }
}

double sgn(double v) noexcept { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

}  // namespace

NodeController::NodeController(const NodeConfig& config) : config_(config) {
  require_positive(config.nominal.mass_kg, "nominal.mass_kg");
  require_positive(config.nominal.force_constant_N_per_A, "nominal.force_constant_N_per_A");
  require_non_negative(config.nominal.viscous_friction_Ns_per_m,
                       "nominal.viscous_friction_Ns_per_m");
  require_non_negative(config.nominal.coulomb_friction_N, "nominal.coulomb_friction_N");
  require_positive(config.cutoffs.velocity_cutoff_rad_s, "observer.velocity_cutoff_rad_s");
  require_positive(config.cutoffs.dob_cutoff_rad_s, "observer.dob_cutoff_rad_s");
  require_positive(config.cutoffs.rfob_cutoff_rad_s, "observer.rfob_cutoff_rad_s");
  require_positive(config.period_s, "period_s");
  require_positive(config.current_limit_A, "current_limit_A");
  if (!std::isfinite(config.initial_position_m)) {
    throw std::invalid_argument("node: initial_position_m must be finite");
  }
  alpha_v_ = filter_alpha(config.cutoffs.velocity_cutoff_rad_s, config.period_s);
  alpha_d_ = filter_alpha(config.cutoffs.dob_cutoff_rad_s, config.period_s);
  alpha_r_ = filter_alpha(config.cutoffs.rfob_cutoff_rad_s, config.period_s);
  reset();
}

void NodeController::reset() noexcept {
  state_ = NodeState{};
  state_.x_prev_m = config_.initial_position_m;
  last_ = NodeEstimate{};
  last_.x_m = config_.initial_position_m;
}

void NodeController::start_at(double x_m, double applied_current_A) noexcept {
  reset();
  const double i = std::isfinite(applied_current_A) ? applied_current_A : 0.0;
  state_.x_prev_m = x_m;
  state_.i_prev_A = i;
  state_.z_dob_N = config_.nominal.force_constant_N_per_A * i;
  state_.w_rfob_N = state_.z_dob_N;
  last_.x_m = x_m;
}

NodeEstimate NodeController::observe(double x_k_m) noexcept {
  return step_observers(x_k_m, config_.period_s, alpha_v_, alpha_d_, alpha_r_);
}

NodeEstimate NodeController::observe(double x_k_m, double applied_current_A,
                                     std::uint64_t elapsed_ticks) noexcept {
  if (elapsed_ticks <= 1) return observe(x_k_m, applied_current_A);
  if (std::isfinite(applied_current_A)) state_.i_prev_A = applied_current_A;
  const double dt = static_cast<double>(elapsed_ticks) * config_.period_s;
  return step_observers(x_k_m, dt, filter_alpha(config_.cutoffs.velocity_cutoff_rad_s, dt),
                        filter_alpha(config_.cutoffs.dob_cutoff_rad_s, dt),
                        filter_alpha(config_.cutoffs.rfob_cutoff_rad_s, dt));
}

NodeEstimate NodeController::step_observers(double x_k_m, double dt, double alpha_v, double alpha_d,
                                            double alpha_r) noexcept {
  const ManipulatorParams& n = config_.nominal;
  NodeState& s = state_;

  s.v_m_s += alpha_v * ((x_k_m - s.x_prev_m) / dt - s.v_m_s);
  s.x_prev_m = x_k_m;
  const double v = s.v_m_s;
  const double drive_N = n.force_constant_N_per_A * s.i_prev_A;

  const double gd_m = config_.cutoffs.dob_cutoff_rad_s * n.mass_kg;
  s.z_dob_N += alpha_d * (drive_N + gd_m * v - s.z_dob_N);

  const double gr_m = config_.cutoffs.rfob_cutoff_rad_s * n.mass_kg;
  s.w_rfob_N += alpha_r * (drive_N + gr_m * v - n.viscous_friction_Ns_per_m * v -
                           n.coulomb_friction_N * sgn(v) - s.w_rfob_N);

  last_.x_m = x_k_m;
  last_.v_m_s = v;
  last_.fhat_dis_N = s.z_dob_N - gd_m * v;
  last_.fhat_ext_N = -(s.w_rfob_N - gr_m * v);
  return last_;
}

NodeEstimate NodeController::observe(double x_k_m, double applied_current_A) noexcept {
  if (std::isfinite(applied_current_A)) state_.i_prev_A = applied_current_A;
  return observe(x_k_m);
}

double NodeController::actuate(double a_ref_m_s2) noexcept {
  const ManipulatorParams& n = config_.nominal;
  double current = 0.0;
  if (std::isfinite(a_ref_m_s2)) {
    current = (n.mass_kg * a_ref_m_s2 + last_.fhat_dis_N) / n.force_constant_N_per_A;
    if (!std::isfinite(current)) current = 0.0;
    current = std::clamp(current, -config_.current_limit_A, config_.current_limit_A);
  }
  state_.i_prev_A = current;
  return current;
}

double NodeController::actuate_zero() noexcept {
  state_.i_prev_A = 0.0;
  return 0.0;
}

}  // namespace teleop::control
