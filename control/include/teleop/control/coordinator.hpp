// The function coordinator (DESIGN.md §2): from every node's estimates it
// computes the functions ε = T x (position and impedance rows) or F = T F̂
// (force rows), runs one controller per function in function space, and maps the
// function-space accelerations back to the manipulators, a = T⁻¹ v.
//
// Real-time contract: step() is noexcept and allocates nothing.
#pragma once

#include <array>
#include <cstdint>
#include <cstddef>
#include <limits>
#include <vector>

#include "teleop/control/function_space.hpp"
#include "teleop/control/kinematics.hpp"
#include "teleop/control/node_safety.hpp"

namespace teleop::control {

struct CoordinatorOutput {
  Vec a;               // robot-space acceleration references (m/s²), one per manipulator
  Vec eps;             // T_j x for position and impedance rows (m), T_j F̂ for force rows (N)
  Vec eps_rate;        // T_j v (m/s)
  Vec v;               // function-space control outputs after saturation (m/s²)
  Vec sigma;           // sliding variable of smc/smc_discrete rows (m/s), else 0
  Vec dhat;            // function-space disturbance estimate d̂_j (m/s²), 0 without its DOB
  double eps_x = 0.0;  // x_m − x_s (bilateral indices set), else 0
  double eps_f = 0.0;  // F̂_m + F̂_s (bilateral indices set), else 0
  bool force_limited = false;  // a force function's error was clamped this tick
  bool reengaging = false;     // position references are still ramping back
  std::uint8_t phase = 0;      // the phase in force (index into the phases)
  bool switched = false;       // the phase began at this tick
  // A kinematic map of a function in force is undefined at q, below its
  // min_manipulability, or J(q) is singular: a = 0, and the nodes are to
  // HOLD (step returns false).
  bool singular = false;
  // A tip workspace's wall set the accelerations of a mechanism's joints
  // (set_tip_workspaces); per manipulator, LimitFlag's limit_workspace bit
  // (node_safety.hpp) is theirs.
  std::array<bool, kMaxManipulators> workspace_limited{};
  // The coordinator's limit functions active for manipulator i this tick:
  // LimitFlag bits (limit_force, limit_workspace).
  std::uint32_t limit_flags(std::size_t i) const noexcept {
    return (force_limited ? static_cast<std::uint32_t>(limit_force) : 0u) |
           (i < workspace_limited.size() && workspace_limited[i]
                ? static_cast<std::uint32_t>(limit_workspace)
                : 0u);
  }
};

// The task-space position limit of a pantograph's tip (thesis eq. 70: the
// position-limit function ahead of the others in priority): outside its
// rectangle, the tip's acceleration along the crossed axis is that of a
// one-sided virtual wall, p̈ = −K (p − edge) − B ṗ, wherever the functions
// ask for more outward, and the mechanism's joints get
// a = J⁻¹ (p̈ − J̇ q̇) for the limited p̈ (the other axis as the functions
// asked). The 1-DOF node walls' law (node_safety.hpp), on the tip.
struct TipWorkspace {
  PantographGeometry geometry;
  std::size_t theta1 = 0;  // manipulator indices of its motors
  std::size_t theta5 = 1;
  double x_min_m = 0.0;
  double x_max_m = 0.0;
  double y_min_m = 0.0;
  double y_max_m = 0.0;
  double stiffness_per_s2 = 2500.0;
  double damping_per_s = 100.0;
};

// A function's disturbance observer (FunctionConfig::dob_cutoff_rad_s > 0),
// the node DOB's law on the virtual plant ε̈_j = u_j − d_j with unit
// nominal gain: u_j is the function-space acceleration commanded the tick
// before, u_j = J_j a_{k−1} + J̇_j q̇ (T_j a_{k−1} for a linear row), and
//   z_k = z_{k−1} + α_j (u_j + g_j ε̇_j − z_{k−1}),  d̂_j = z_k − g_j ε̇_j,
// α_j = 1 − exp(−g_j Ts), ε̇_j = J_j v from the nodes' velocity estimates.
// The row's controller output v_j is then compensated, v_j + d̂_j, before
// the back-transform a = T⁻¹ (v + d̂) (or J⁻¹ (v + d̂ − J̇ q̇)); d̂_j is
// clamped to ± the controller's limit. A row's DOB runs every tick, in force
// or not; reset() and begin_reengage() restart it from d̂ = 0.
//
// An operator's request while running (teleop_ctl), already validated
// against the scenario (scenario::parse_request). Applied by the coordinator
// at the tick boundary of the tick it is scheduled for.
struct OperatorRequest {
  enum class Kind : std::uint8_t { phase, clutch_on, clutch_off, set, coefficient };
  Kind kind = Kind::phase;
  std::size_t phase = 0;     // phase: the phase to go to; clutch_on: the clutch phase
  std::size_t function = 0;  // set: the function
  // set: the controller key (nullptr: the function's constant reference value)
  double ControllerConfig::*key = nullptr;
  std::size_t column = 0;  // coefficient: which manipulator's entry of the row
  double value = 0.0;      // set, coefficient: the new value
};

class FunctionCoordinator {
 public:
  // Builds and checks T (throws FunctionSpaceError) and each controller's
  // gains (throws std::invalid_argument naming the function). master/slave
  // are the column indices used for the bilateral ε_x−, ε_F+ outputs, or −1.
  // Without phases the functions are the rows of T, as many as
  // manipulators. With phases each phase names n of them (checked: a
  // square, full-rank T per phase, FunctionSpaceError naming the phase);
  // the first is in force from t = 0 and each next one from its trigger.
  FunctionCoordinator(std::vector<FunctionConfig> functions, std::size_t n_manipulators,
                      double period_s, int master_index = -1, int slave_index = -1,
                      std::vector<PhaseConfig> phases = {});

  // One tick at time t_s with the nodes' estimates (each of length n).
  // Non-finite inputs give a zero-acceleration output and return false; so
  // does a singular configuration (out.singular).
  bool step(double t_s, const Vec& x, const Vec& v, const Vec& fhat,
            CoordinatorOutput& out) noexcept;

  void reset() noexcept;

  // Force limit function: each force function's error F_j − F_ref is
  // clamped to ±limit (N) before its controller (infinity: off).
  void set_force_limit(double limit_N) noexcept { force_limit_N_ = limit_N; }

  // The tips' workspace limits, applied after every step's back-transform.
  // Throws std::invalid_argument naming the field (a motor index out of
  // range or shared, an empty rectangle, a gain not finite and > 0, a bad
  // geometry).
  void set_tip_workspaces(std::vector<TipWorkspace> workspaces);

  // Re-engagement after a HOLD: from the next step on, every position
  // function's reference is offset so that its error starts at zero, and
  // the offset returns to zero at `rate_m_per_s` (ε̇_ref carries the ramp),
  // the last kReengageTailS of it exponentially (rate |offset|/kReengageTailS),
  // so the functions converge back without a step, at the start or the end.
  // Controller memories are reset.
  void begin_reengage(double rate_m_per_s) noexcept;
  // The rate at which a position function that comes into force at a phase
  // switch is brought from where it is to its reference (bumpless).
  void set_switch_rate(double rate_m_per_s) noexcept { switch_rate_ = std::abs(rate_m_per_s); }
  // The number of functions (all phases'), and of manipulators.
  std::size_t size() const noexcept { return functions_.size(); }

  // How this tick's a_i depends on manipulator i's own state: ∂a_i/∂x_i,
  // ∂a_i/∂ẋ_i and ∂a_i/∂F̂_i = Σ_r T⁻¹_ir (∂v_r/∂ε_r, ∂v_r/∂ε̇_r, ∂v_r/∂F_r) T_ri
  // over the rows of the phase in force (the blend of a switch left out),
  // each controller's slope (smc: −DC, −(C + D); pd: −Kp, −Kd; force: Kf;
  // impedance: −K_v/M_v, −B_v/M_v, 1/M_v), 0 for a row at its limit or a
  // force row clamped by the force limit. A link's remote node uses them to
  // correct the command for its own newer state (docs/control.md, "Delay");
  // rows with maps and the controllers with a memory of past values
  // (smc_discrete, force_pd) have no such slope: scenario validation refuses
  // them with a link. For linear rows of memoryless controllers the
  // acceleration is affine in the own state, and the gains are exact.
  struct OwnGains {
    double x = 0.0;  // 1/s²
    double v = 0.0;  // 1/s
    double f = 0.0;  // m/(s²·N)
  };
  OwnGains own_gains(std::size_t i, const CoordinatorOutput& out) const noexcept;
  std::size_t manipulators() const noexcept { return static_cast<std::size_t>(rows_.cols()); }
  // The function space of the phase in force.
  const FunctionSpace& space() const noexcept { return phases_[phase_].space; }
  const std::vector<PhaseConfig>& phases() const noexcept { return configs_; }
  const std::vector<FunctionConfig>& functions() const noexcept { return functions_; }
  // A zero-sized output of the right dimension, for preallocation.
  CoordinatorOutput make_output() const;

  // Schedules an operator request for the step at `tick` (or the first
  // step after it): false when kMaxScheduled are already waiting.
  //   phase       switch to the phase (bumpless, blended over its ramp_s, with
  //               its keep_offset); from then on the phases' own triggers no
  //               longer fire: the operator is in charge;
  //   clutch_on   switch to the clutch phase, remembering the phase left;
  //   clutch_off  back to that phase, its position functions keeping their
  //               offset (indexing);
  //   set         the value is reached linearly over the ramp_s of the phase
  //               in force (at once when it is 0);
  //   coefficient an entry of a function's row (a scale) changes at once: T
  //               and T⁻¹ of every phase holding the row are rebuilt in place
  //               (no allocation), and a position row re-engages from where
  //               it is, as after a switch (parse_request checked the rank).
  static constexpr std::size_t kMaxScheduled = 16;
  bool schedule(const OperatorRequest& request, std::uint64_t tick) noexcept;
  bool can_schedule() const noexcept { return scheduled_count_ < kMaxScheduled; }
  bool manual() const noexcept { return manual_; }
  bool clutched() const noexcept { return clutched_; }

 private:
  // One row's function-space output v_j: a force row's force control, or a
  // position row's controller (with the re-engagement offset), from the
  // row's value eps (written to out) and its rate.
  double force_row(int j, const SignalSample& ref, CoordinatorOutput& out) noexcept;
  double position_row(int j, SignalSample ref, CoordinatorOutput& out) noexcept;
  // An impedance row's v_j = (T_j F̂ − B_v ε̇_j − K_v (ε_j − ε_0)) / M_v.
  double impedance_row(int j, const Vec& fhat, const CoordinatorOutput& out) const noexcept;

  // A row's controller memory: the discrete SMC's v and σ of the tick
  // before; force_pd's error of the tick before and its filtered rate.
  void limit_tips(const Vec& x, const Vec& v, CoordinatorOutput& out) const noexcept;
  struct TipLimit {
    TipWorkspace w;
    PantographTipMap x_map;
    PantographTipMap y_map;
  };
  std::vector<TipLimit> tip_limits_;

  struct RowMemory {
    double v_prev = 0.0;
    double sigma_prev = 0.0;
    bool started = false;
    double error_prev = 0.0;
    double error_rate = 0.0;
  };
  struct Phase {
    FunctionSpace space;
    std::array<int, kMaxManipulators> rows{};  // function index of each row of T
    std::array<bool, kMaxManipulators> has{};  // which functions are in force
    int ramp_ticks = 0;
    bool nonlinear = false;  // a function with maps: J(q) every tick
  };
  bool triggered(const PhaseTrigger& trigger, double t_s, const Vec& x, const Vec& fhat,
                 const Vec& eps) const noexcept;
  void build_phases(std::size_t n);
  void begin_phase(std::size_t next, bool keep_offset) noexcept;
  // Applies the requests scheduled for ticks up to `tick`; moves the retunes.
  bool apply_requests(std::uint64_t tick) noexcept;
  void apply(const OperatorRequest& r) noexcept;
  void advance_retunes() noexcept;
  double* tunable(std::size_t function, double ControllerConfig::*key) noexcept;
  void set_coefficient(std::size_t function, std::size_t column, double value) noexcept;
  // Puts `value` in the row and rebuilds T⁻¹ of every phase holding it;
  // false when one of them is singular.
  bool rebuild_phases(std::size_t function, std::size_t column, double value) noexcept;
  // Each function's value and rate (written to out); for a function with
  // maps also its row J_j(q) and J̇_j q̇. False where a map is undefined or
  // below its manipulability bound.
  bool values(const Vec& x, const Vec& v, const Vec& fhat, CoordinatorOutput& out) noexcept;
  bool map_row(int j, const Vec& x, const Vec& v, const Vec& fhat, CoordinatorOutput& out) noexcept;
  // v_j of function j (saturated), from its controller.
  double control(int j, double t_s, const Vec& fhat, CoordinatorOutput& out) noexcept;
  // a = T⁻¹ v of a phase from the functions' v; with maps a = J⁻¹ (v − J̇ q̇),
  // false when J is singular.
  bool accelerations(const Phase& p, const Vec& v, Vec& a) noexcept;

  std::vector<FunctionConfig> functions_;
  Mat rows_;  // every function's coefficients, one row each
  std::vector<PhaseConfig> configs_;
  bool implicit_phase_ = false;  // no phases given: one phase of every function
  std::vector<Phase> phases_;
  double period_s_;
  int master_;
  int slave_;
  std::size_t phase_ = 0;
  std::size_t previous_ = 0;  // the phase blended from
  int blend_tick_ = 0;        // ticks into the blend; the blend is over at ramp_ticks
  Vec a_prev_;                // the acceleration commanded on the tick before
  Vec a_old_;                 // scratch: the previous phase's acceleration
  Vec v_row_;                 // scratch: v in a phase's row order
  Mat augmented_;             // scratch: [T | I] for inverting a T in place
  // Every function's row of J at this tick (= its row of T without maps),
  // J̇_j q̇, and a nonlinear phase's J and J⁻¹.
  Mat jac_;
  Vec jdq_;
  Mat j_phase_;
  Mat j_inv_;
  std::array<RowMemory, kMaxManipulators> memory_{};
  // The function-space DOBs: each row's filter state z_j and gain α_j (0: none).
  void observe_functions(CoordinatorOutput& out) noexcept;
  std::array<double, kMaxManipulators> dob_z_{};
  std::array<double, kMaxManipulators> dhat_prev_{};  // each row's d̂ of the tick before
  std::array<double, kMaxManipulators> dob_alpha_{};
  bool observing_ = false;    // some function has a DOB
  bool restart_dob_ = false;  // after a HOLD: the filters start from d̂ = 0
  Vec v_cmd_;                 // scratch: v + d̂
  double force_limit_N_ = std::numeric_limits<double>::infinity();
  std::array<bool, kMaxManipulators> offset_pending_{};
  std::array<double, kMaxManipulators> offset_rate_{};  // per function: its reference's return rate
  // Per function: the return is after a HOLD (begin_reengage), whose end
  // tapers over kReengageTailS; a phase switch's returns at its rate throughout.
  std::array<bool, kMaxManipulators> offset_tail_{};
  static constexpr double kReengageTailS = 0.05;
  double switch_rate_ = 0.05;
  std::array<double, kMaxManipulators> ref_offset_{};
  // Each row's last defined reference (a tip path outside the working mode
  // holds it, at rest).
  std::array<SignalSample, kMaxManipulators> last_ref_{};
  // Operator requests waiting for their tick, and retunes under way.
  struct Scheduled {
    OperatorRequest request;
    std::uint64_t tick = 0;
  };
  std::array<Scheduled, kMaxScheduled> scheduled_{};
  std::size_t scheduled_count_ = 0;
  struct Retune {
    std::size_t function = 0;
    double ControllerConfig::*key = nullptr;
    double step = 0.0;
    double target = 0.0;
    int ticks_left = 0;
  };
  std::array<Retune, kMaxScheduled> retunes_{};
  std::size_t retune_count_ = 0;
  bool manual_ = false;
  bool clutched_ = false;
  std::size_t clutched_from_ = 0;
};

}  // namespace teleop::control
