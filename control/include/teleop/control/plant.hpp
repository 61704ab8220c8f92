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
// With a load between the manipulators, or hand forces (thesis §3.2.3–3.2.4),
// the plant is one coupled system: every manipulator and the load are
// integrated together, stage by stage (advance_coupled). Without them each
// manipulator is its own lane, as before.
//
// Load geometry: manipulator i's coordinate x_i lies on the common world axis
// at w_i = origin_i + direction_i · x_i. A manipulator with direction +1
// meets the load's lower face (x_L − width/2), one with −1 its upper face.
// Its penetration δ_i = direction_i · (w_i − x_L) + width/2 (δ̇_i = ẋ_i −
// direction_i · ẋ_L); in contact (δ_i > 0) the one-sided spring-damper
// pushes with f_i = max(0, K δ_i + D δ̇_i): −f_i on the manipulator (along its
// own −x) and direction_i · f_i on the load (world axis).
//
// Real-time contract: advance(), truth() and measured_position() are noexcept
// and allocate nothing.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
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

// Environment: where the manipulator penetrates the surface (x > x_e)
// f_env = −max(0, C_e (x − x_e) + D_e (ẋ − ẋ_e)), otherwise 0 (force ON the
// manipulator). It is in contact where the surface pushes (f_env ≠ 0): moving
// out fast, the damper would pull and f_env is 0, penetration without contact.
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
  bool contact = false;      // the surface pushes: f_env_N != 0
  bool penetration = false;  // x > x_e (with or without a push)
};

OperatorForce operator_force(const OperatorModel& model, double t_s, double x_m,
                             double v_m_s) noexcept;
EnvironmentForce environment_force(const EnvironmentModel& model, double t_s, double x_m,
                                   double v_m_s) noexcept;

// Where a manipulator's coordinate lies on the world axis: w = origin + direction · x.
struct Mount {
  double origin_m = 0.0;
  double direction = 1.0;  // +1 or −1
};

// A body on the world axis between manipulators (one-sided contacts).
struct LoadModel {
  double mass_kg = 0.0;
  double width_m = 0.0;
  double stiffness_N_per_m = 0.0;
  double damping_Ns_per_m = 0.0;
  double initial_position_m = 0.0;  // of its centre, world axis
};

// An external force by hand, f(t) for from_s <= t < to_s, 0 otherwise: on a
// manipulator (its own coordinate) or on the load (world axis).
struct HandForce {
  static constexpr int kOnLoad = -1;
  int on = kOnLoad;  // local manipulator index, or kOnLoad
  Signal force;
  double from_s = 0.0;
  double to_s = std::numeric_limits<double>::infinity();
};

// The sum of the hands acting on `on` (a manipulator index or kOnLoad) at t.
double hand_force_on(const std::vector<HandForce>& hands, int on, double t_s) noexcept;

struct PlantManipulator {
  ManipulatorParams params;  // the true parameters
  double initial_position_m = 0.0;
  double encoder_resolution_m = 0.0;  // 0: ideal encoder
  Mount mount;
  // Dynamic braking while the drive is braking (SAFE): the windings
  // shorted, a damping force −b·ẋ (b = K_t²/R at the tip). 0: it coasts.
  double brake_damping_Ns_per_m = 0.0;
};

struct PlantConfig {
  std::vector<PlantManipulator> manipulators;  // the locally simulated ones
  // Index (into `manipulators`) each model acts on, if present.
  std::optional<std::size_t> operator_on;
  OperatorModel op;
  std::optional<std::size_t> environment_on;
  EnvironmentModel environment;
  std::optional<LoadModel> load;  // touches every manipulator in `manipulators`
  std::vector<HandForce> hands;
  double period_s = 0.001;
  int substeps = 10;
};

// What happened at one manipulator at time t (before integrating from t).
struct PlantTruthSample {
  double x_m = 0.0;
  double v_m_s = 0.0;
  double f_ext_N = 0.0;  // f_op + f_env (+ f_hand + f_load) acting on it
  bool has_operator = false;
  OperatorForce op;
  bool has_environment = false;
  EnvironmentForce env;
  double f_hand_N = 0.0;  // the hands' forces on it
  bool has_load = false;
  double f_load_N = 0.0;  // the load's contact force on it (<= 0 along its x)
  double x_load_m = 0.0;  // the load's centre (world axis)
  double v_load_m_s = 0.0;
  double f_hand_load_N = 0.0;  // the hands' forces on the load
};

// What the loops (in-process run, plant_sim) need of a simulated plant:
// manipulators 0 … size() − 1, each with one drive current and one encoder.
// Real-time contract: every method is noexcept and allocates nothing.
class Plant {
 public:
  virtual ~Plant() = default;
  virtual std::size_t size() const noexcept = 0;
  // The encoder reading of manipulator i (m, or rad for a revolute joint).
  virtual double measured_position(std::size_t i) const noexcept = 0;
  // What happened at manipulator i at time t (before integrating from t).
  virtual PlantTruthSample truth(std::size_t i, double t_s) const noexcept = 0;
  // Integrates over [t_s, t_s + Ts] with currents_A[i] held (size() entries;
  // a non-finite current is taken as 0).
  virtual void advance(double t_s, const double* currents_A) noexcept = 0;
  // The drive of manipulator i brakes (SAFE: zero current, windings
  // shorted) from the next advance on, until switched off.
  virtual void set_braking(std::size_t i, bool on) noexcept = 0;

 protected:
  Plant() = default;
  Plant(const Plant&) = default;
  Plant& operator=(const Plant&) = default;
};

class PlantSimulator final : public Plant {
 public:
  // Throws std::invalid_argument naming the bad field.
  explicit PlantSimulator(PlantConfig config);

  std::size_t size() const noexcept override { return config_.manipulators.size(); }

  // The encoder reading of manipulator i: x rounded to the nearest multiple
  // of encoder_resolution_m (or x itself for an ideal encoder).
  double measured_position(std::size_t i) const noexcept override;

  PlantTruthSample truth(std::size_t i, double t_s) const noexcept override;

  // Integrates every manipulator over [t_s, t_s + Ts] with currents_A[i] held
  // (RK4, `substeps` steps, stage times t_s + j·h/2). Non-finite currents are
  // treated as 0.
  void advance(double t_s, const double* currents_A) noexcept override;

  void reset() noexcept;
  void set_braking(std::size_t i, bool on) noexcept override;
  const PlantConfig& config() const noexcept { return config_; }
  double position(std::size_t i) const noexcept { return x_[i]; }
  double velocity(std::size_t i) const noexcept { return v_[i]; }
  bool coupled() const noexcept { return config_.load.has_value() || !config_.hands.empty(); }
  double load_position() const noexcept { return x_[size()]; }
  double load_velocity() const noexcept { return v_[size()]; }
  // The contact force magnitude f_i >= 0 between manipulator i and the load
  // for the given states (0 without a load).
  double load_contact(std::size_t i, double x, double v, double x_load,
                      double v_load) const noexcept;
  // The hands' forces at t on manipulator i (i = size(): on the load).
  double hand_force(std::size_t i, double t_s) const noexcept;

 private:
  void advance_lanes(double t_s, const double* currents_A) noexcept;
  void advance_coupled(double t_s, const double* currents_A) noexcept;

  // B_i plus the brake's damping while manipulator i's drive brakes.
  double viscous(std::size_t i) const noexcept;

  PlantConfig config_;
  std::array<bool, kMaxManipulators> braking_{};
  // Manipulators 0..n−1, then the load (index n) when there is one.
  std::array<double, kMaxManipulators + 1> x_{};
  std::array<double, kMaxManipulators + 1> v_{};
  // The hands' forces at the stage times, (n + 1) per stage (coupled only).
  std::vector<double> hand_at_stage_;
  // x_h and x_e (with their rates) at the stage times t_j of the period being
  // integrated: 2·substeps + 1 entries each when the model is present.
  std::vector<SignalSample> intent_at_stage_;
  std::vector<SignalSample> obstacle_at_stage_;
};

}  // namespace teleop::control
