// Simulated plant (DESIGN.md §1): independent 1-DOF manipulators
//   M ẍ = K_t I − B ẋ − F_c sgn(ẋ) + F_ext
// with the operator's hand on one of them and a unilateral environment
// contact on one of them, integrated with classic RK4 over each control
// period while the current is held (zero-order hold).
//
// The operator's intent and the obstacle depend on time only: advance()
// evaluates them once per distinct RK4 stage time of the period,
// t_j = t_s + j·h/2 (j = 0..2·substeps, h = period_s / substeps; the two
// midpoint stages share t_{2s+1}, and the last stage of one substep is the
// first of the next), into buffers sized at construction.
//
// Real-time contract: advance(), truth() and measured_position() are noexcept
// and allocate nothing.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <vector>

#include "teleop/control/function_space.hpp"
#include "teleop/control/params.hpp"
#include "teleop/control/signal.hpp"

namespace teleop::control {

// Operator's hand: f_op = C_h (x_h − x) + D_h (ẋ_h − ẋ)  (force ON the manipulator).
struct OperatorModel {
  double stiffness_N_per_m = 0.0;
  double damping_Ns_per_m = 0.0;
  Signal intent;  // x_h(t)
};

// Environment: in contact (x > x_e) f_env = −max(0, C_e (x − x_e) + D_e (ẋ − ẋ_e)),
// otherwise 0 (force ON the manipulator).
struct EnvironmentModel {
  double stiffness_N_per_m = 0.0;
  double damping_Ns_per_m = 0.0;
  Signal obstacle;  // x_e(t)
};

struct OperatorForce {
  double x_h_m = 0.0;
  double f_op_N = 0.0;
};
struct EnvironmentForce {
  double x_e_m = 0.0;
  double f_env_N = 0.0;
  bool contact = false;
};

OperatorForce operator_force(const OperatorModel& model, double t_s, double x_m,
                             double v_m_s) noexcept;
EnvironmentForce environment_force(const EnvironmentModel& model, double t_s, double x_m,
                                   double v_m_s) noexcept;

struct PlantManipulator {
  ManipulatorParams params;  // the true parameters
  double initial_position_m = 0.0;
  double encoder_resolution_m = 0.0;  // 0: ideal encoder
};

struct PlantConfig {
  std::vector<PlantManipulator> manipulators;  // the locally simulated ones
  // Index (into `manipulators`) each model acts on, if present.
  std::optional<std::size_t> operator_on;
  OperatorModel op;
  std::optional<std::size_t> environment_on;
  EnvironmentModel environment;
  double period_s = 0.001;
  int substeps = 10;
};

// What happened at one manipulator at time t (before integrating from t).
struct PlantTruthSample {
  double x_m = 0.0;
  double v_m_s = 0.0;
  double f_ext_N = 0.0;  // f_op + f_env acting on it
  bool has_operator = false;
  OperatorForce op;
  bool has_environment = false;
  EnvironmentForce env;
};

class PlantSimulator {
 public:
  // Throws std::invalid_argument naming the bad field.
  explicit PlantSimulator(PlantConfig config);

  std::size_t size() const noexcept { return config_.manipulators.size(); }

  // The encoder reading of manipulator i: x rounded to the nearest multiple
  // of encoder_resolution_m (or x itself for an ideal encoder).
  double measured_position(std::size_t i) const noexcept;

  PlantTruthSample truth(std::size_t i, double t_s) const noexcept;

  // Integrates every manipulator over [t_s, t_s + Ts] with currents_A[i] held
  // (RK4, `substeps` steps, stage times t_s + j·h/2). Non-finite currents are
  // treated as 0.
  void advance(double t_s, const double* currents_A) noexcept;

  void reset() noexcept;
  const PlantConfig& config() const noexcept { return config_; }
  double position(std::size_t i) const noexcept { return x_[i]; }
  double velocity(std::size_t i) const noexcept { return v_[i]; }

 private:
  PlantConfig config_;
  std::array<double, kMaxManipulators> x_{};
  std::array<double, kMaxManipulators> v_{};
  // x_h and x_e (with their rates) at the stage times t_j of the period being
  // integrated: 2·substeps + 1 entries each when the model is present.
  std::vector<SignalSample> intent_at_stage_;
  std::vector<SignalSample> obstacle_at_stage_;
};

}  // namespace teleop::control
