// Function space: the matrix T whose rows are the controlled functions
// ε = T x of the n manipulators (thesis ch. 3), its inverse, and the
// per-function controllers (DESIGN.md §2).
#pragma once

#include <Eigen/Dense>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleop/control/kinematics.hpp"
#include "teleop/control/signal.hpp"

namespace teleop::control {

// Upper bound on n. Vectors and matrices below are fixed-capacity Eigen
// objects (stack storage), so nothing on the per-tick path allocates.
inline constexpr int kMaxManipulators = 8;

using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxManipulators, 1>;
using Mat =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxManipulators, kMaxManipulators>;

// position: ε_j = T_j x follows a reference; force: F_j = T_j F̂ follows a
// reference; impedance: ε_j behaves as a virtual object (mass, damper,
// spring) under the force projected on the row (thesis §3.2: inertia
// manipulation, virtual spring).
enum class FunctionKind { position, force, impedance };

// The kind as a scenario file spells it.
constexpr const char* kind_name(FunctionKind kind) noexcept {
  switch (kind) {
    case FunctionKind::position: return "position";
    case FunctionKind::force: return "force";
    case FunctionKind::impedance: return "impedance";
  }
  return "?";
}

enum class ControllerType {
  smc,           // continuous SMC σ̇ + Dσ = 0 (a PD with Kp = D·C, Kd = C + D)
  pd,            // explicit Kp, Kd on the function error
  force,         // v = Kf (F − F_ref)
  smc_discrete,  // chattering-free discrete SMC with increment gain Ku
  impedance,     // v = (T_j F̂ − B_v ε̇ − K_v (ε − ε_0)) / M_v
  force_pd,      // v = Kf e_F + Kd ė_F, e_F = F − F_ref, ė_F filtered (docs/control.md)
};

struct ControllerConfig {
  ControllerType type = ControllerType::smc;
  double C = 0.0;   // 1/s, sliding-surface slope (smc, smc_discrete)
  double D = 0.0;   // 1/s, reaching rate (smc, smc_discrete)
  double Kp = 0.0;  // 1/s² (pd)
  double Kd = 0.0;  // 1/s (pd); m/(s·N) on the force error's rate (force_pd)
  double Kf = 0.0;  // m/(s²·N) (force, force_pd)
  // force_pd: cutoff g_d of the derivative filter g_d s / (s + g_d), backward
  // Euler: ė_k = (ė_{k−1} + g_d (e_k − e_{k−1})) / (1 + g_d Ts).
  double derivative_cutoff_rad_s = 0.0;
  double Ku = 0.0;       // dimensionless increment gain, 0 < Ku ≤ 1 (smc_discrete)
  double limit = 1.0e4;  // |v| ≤ limit, function-space acceleration (m/s²)
  // impedance: M_v ε̈ + B_v ε̇ + K_v (ε − ε_0) = T_j F̂
  double virtual_mass_kg = 0.0;            // M_v > 0
  double virtual_damping_Ns_per_m = 0.0;   // B_v ≥ 0
  double virtual_stiffness_N_per_m = 0.0;  // K_v ≥ 0 (0: inertia manipulation)
  double rest = 0.0;                       // ε_0 (m), where the virtual spring is relaxed
};

// A nonlinear term c·ζ(q) of a function (thesis ch. 5): a kinematic map of
// some of the manipulators' coordinates (joints[k] is the manipulator whose
// coordinate is the map's q_k). On a force function the term is c·F, F the
// force along the map's coordinate that the joints' estimated torques
// balance (F = J⁻ᵀ τ̂, KinematicMap::task_force).
struct MapTerm {
  std::shared_ptr<const KinematicMap> map;
  std::vector<std::size_t> joints;
  double coefficient = 1.0;
  // Singularity guard: below this manipulability (KinematicMap::
  // manipulability, e.g. |det J| of the pantograph's tip, m²/rad²) the
  // coordinator HOLDs. 0: only an undefined map holds.
  double min_manipulability = 0.0;
};

// A motor angle's reference from a tip path (thesis §5.5.1, classical
// control): θ_ref(t) = IK(p_ref(t)) for motor 1 or 2 of a pantograph,
// p_ref = (x(t), y(t)), with θ̇_ref = J⁻¹ ṗ_ref and
// θ̈_ref = J⁻¹ (p̈_ref − J̇ θ̇_ref), J the tip Jacobian at θ_ref.
struct TipPathReference {
  PantographGeometry geometry;
  Signal x;             // m
  Signal y;             // m
  bool theta5 = false;  // motor 2's angle (else motor 1's)
};

// The sample at t; nullopt where the path leaves the working mode
// (inverse() undefined) or J is singular there.
std::optional<SignalSample> evaluate(const TipPathReference& reference, double t_s) noexcept;

struct FunctionConfig {
  std::string name;
  FunctionKind kind = FunctionKind::position;
  std::vector<double> coefficients;  // row of T, one entry per manipulator
  Signal reference;                  // ε_ref (m) or F_ref (N)
  ControllerConfig controller;
  // ε_j = T_j x + Σ c_k ζ_k(q): with maps the row of T is J_j(q), built
  // every tick, and the accelerations are a = J⁻¹ (v − J̇ q̇).
  std::vector<MapTerm> maps;
  // When set, the reference instead of `reference` (a position function's
  // value in rad, a motor angle).
  std::optional<TipPathReference> tip_path;
  // > 0: a disturbance observer on the function's virtual plant
  // ε̈_j = u_j − d_j in the coordinator (thesis §5.6.2.2, Fig 5-22; the
  // coordinator's header has the law), its low-pass cutoff g_j (rad/s).
  // 0: none (the nodes' robot-space DOBs compensate).
  double dob_cutoff_rad_s = 0.0;
};

// The function's reference at t: its tip path's, or `reference`'s (always
// defined). nullopt where a tip path is (scenario validation checks the
// path at every tick of the run; the coordinator holds the last defined
// sample, at rest, should it meet one).
std::optional<SignalSample> reference_at(const FunctionConfig& function, double t_s) noexcept;

// What starts a phase other than the first: a time, or a signal the
// coordinator sees crossing a value.
struct PhaseTrigger {
  enum class Source : std::uint8_t { time, fhat, x, eps };
  Source source = Source::time;
  std::size_t index = 0;  // manipulator (fhat, x) or function (eps)
  bool above = true;      // fires when the signal is > value (above) or < value (below)
  double value = 0.0;     // the time (s) for Source::time
};

// A set of functions in force together: their indices into the function
// list, in priority order (the row order of T), from its trigger on. The
// accelerations are blended from the previous set to this one over ramp_s.
struct PhaseConfig {
  std::string name;
  std::vector<std::size_t> functions;
  PhaseTrigger start;
  double ramp_s = 0.02;
  // Position functions coming into force keep the offset to where they
  // are (indexing, as after a clutch) instead of returning to their
  // reference at the switch rate.
  bool keep_offset = false;
};

// Thrown when the function rows do not form a square, full-rank T. The
// message names the offending rows.
class FunctionSpaceError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// T (rows = functions, columns = manipulators) and T⁻¹, built and checked once.
struct FunctionSpace {
  Mat T;
  Mat T_inv;
  std::size_t size() const noexcept { return static_cast<std::size_t>(T.rows()); }
};

// Builds T from the function rows for n manipulators. Throws
// FunctionSpaceError when the count of rows differs from n, a row has the
// wrong length or a non-finite entry, or a row is a linear combination of the
// rows before it (the message names that row and the earlier ones).
FunctionSpace build_function_space(const std::vector<FunctionConfig>& functions,
                                   std::size_t n_manipulators);

}  // namespace teleop::control
