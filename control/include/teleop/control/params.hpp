// Parameter records shared by the plant models and the node controllers.
#pragma once

namespace teleop::control {

// A 1-DOF manipulator  M ẍ = K_t I − B ẋ − F_c sgn(ẋ) + F_ext   (SI units).
struct ManipulatorParams {
  double mass_kg = 1.0;
  double force_constant_N_per_A = 1.0;
  double viscous_friction_Ns_per_m = 0.0;
  double coulomb_friction_N = 0.0;
};

// First-order filter cutoffs g (rad/s) of the node's observers; each filter
// uses α_g = 1 − exp(−g·Ts).
struct ObserverCutoffs {
  double velocity_cutoff_rad_s = 500.0;
  double dob_cutoff_rad_s = 500.0;
  double rfob_cutoff_rad_s = 500.0;
};

// Returns 1 − exp(−g·Ts): the discrete gain of a first-order low-pass with
// cutoff g sampled at period Ts.
double filter_alpha(double cutoff_rad_s, double period_s) noexcept;

}  // namespace teleop::control
