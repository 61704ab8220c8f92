// Run metrics for summary.json (DESIGN.md §4), accumulated tick by tick so a
// run of any length needs O(1) memory.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "teleop/control/function_space.hpp"

#include "teleop/record/link_metrics.hpp"
#include "teleop/record/trace.hpp"

namespace teleop::record {

// One function's error in its own units over t ≥ settle_s, from the true
// plant values of the trace:
//   position   |T_j x − ε_ref(t)|  (m)
//   force      |T_j F − F_ref(t)|  (N), F the true external forces
//   impedance  |M_v ε̈ + B_v ε̇ + K_v (ε − ε_0) − T_j F|  (N), the residual of
//              the virtual object's law, with ε = T_j x, ε̇ = T_j ẋ and ε̈ the
//              central difference of ε̇ over two periods
struct FunctionMetrics {
  std::string name;
  control::FunctionKind kind = control::FunctionKind::position;
  std::optional<double> error_rms;
  std::optional<double> error_max;
  // RMS of T_j i, the function's share of the drive currents (A), over the
  // ticks its error is taken on; a function with maps has none.
  std::optional<double> control_rms;
};

// m or N, in rad or N·m for a function in joint units (a row on revolute
// joints only, without maps).
std::string_view error_unit(control::FunctionKind kind, bool revolute = false) noexcept;

// When a phase was in force (a scenario with phases).
struct PhaseSpan {
  std::size_t phase = 0;  // index into the scenario's phases
  std::uint64_t start_tick = 0;
  double start_s = 0.0;
  double end_s = 0.0;  // the start of the next span, or the end of the run
};

struct Metrics {
  std::uint64_t ticks = 0;
  bool finite = true;
  std::uint64_t singular_ticks = 0;  // ticks the coordinator held for a singular J(q)
  // Bilateral figures over t ≥ settle_s (nullopt when not bilateral / no contact).
  // The force figures are over the contact ticks: TickRecord::contact, the
  // environment pushing (f_env ≠ 0), not penetration alone.
  std::optional<double> position_error_rms_m;
  std::optional<double> position_error_max_m;
  std::optional<double> master_motion_p2p_m;
  std::optional<double> force_error_rms_N;
  std::optional<double> peak_contact_force_N;
  std::optional<double> contact_fraction;
  std::optional<double> rfob_error_rms_N;
  std::vector<FunctionMetrics> functions;  // in the order of the scenario's functions
  std::vector<PhaseSpan> phases;           // in the order they came into force
  nlohmann::json link;                     // with a link: LinkMetrics::result(); else null
};

// The bilateral figures judge the pair against the relation its functions
// set. With one position row [c_m, c_s] on both of them (c_m, c_s != 0),
// judged while it is in force and from the offset a keep_offset phase gave
// it, and one force row [d_m, d_s], the
// position error is (c_m x_m + c_s x_s − ε_ref)/c_m (master units: x_m − x_s
// for the default row [1, −1]) and the force error (d_m F_m + d_s F_s −
// F_ref)/d_s (environment units: f_op + f_env for [1, 1]); a scaled pair
// [α, −1] / [1, β] is judged against x_s = α x_m and f_op = −β f_env.
// Otherwise the default relation x_m − x_s, f_op + f_env is used; with no
// force row at all (a virtual object in its place) there is no force
// relation to judge, and force_error_rms_N is null. With a load and no
// single position row there is no position relation: position_error_* null.
//
// Two mechanisms on a mujoco plant, one with an operator (the master) and
// one with a wall (the slave), are a pair in task space: the same figures
// are of their tips (docs/control.md, "Two pantographs"): the position error
// |p_m − p_s| (m), the master's motion the diagonal of its tip path's
// bounding box, the force error |F_op + F_env| over the ticks the wall
// pushes, the peak contact force max |F_env|, and the RFOB error
// |J_s⁻ᵀ τ̂_s − F_env|. A force function's maps add c·F of their joints'
// true torques (F = J⁻ᵀ τ, the loads' own force).
class MetricsAccumulator {
 public:
  MetricsAccumulator(const Scenario& scenario, const TraceLayout& layout);
  void add(const TickRecord& r) noexcept;
  Metrics result() const;

 private:
  using Row = std::array<double, kMaxManipulators>;
  struct FunctionState {
    control::FunctionConfig config;
    Row coefficients{};
    std::uint64_t count = 0;
    double sq = 0.0;
    double max = 0.0;
    double control_sq = 0.0;  // Σ (T_j i)²
    // position: the offset a phase with keep_offset gave its reference
    double offset = 0.0;
    // impedance: the last two ticks' t, ε, ε̇ and T_j F (index 0 the newer)
    int seen = 0;
    std::array<double, 2> t{}, eps{}, rate{}, force{};
  };
  // The true external force on each manipulator at this tick.
  Row external_forces(const TickRecord& r) const noexcept;
  void add_function(FunctionState& f, const TickRecord& r, const Row& force,
                    bool judged) const noexcept;
  void add_bilateral(const TickRecord& r, const Row& force,
                     const std::array<bool, kMaxManipulators>& in_force) noexcept;
  void add_task_pair(const TickRecord& r, const MechanismTick& master,
                     const MechanismTick& slave) noexcept;

  // The task-space pair: indices into layout_.mechanisms.
  struct TaskPair {
    std::size_t master = 0;
    std::size_t slave = 0;
  };
  std::optional<TaskPair> task_pair_;
  std::optional<LinkMetrics> link_;
  double tip_min_[2] = {0.0, 0.0};  // the master tip's bounding box
  double tip_max_[2] = {0.0, 0.0};

  TraceLayout layout_;
  double settle_s_;
  double period_s_;
  // in_phase_[p][j]: function j is in force in phase p (one phase of every
  // function without phases).
  std::vector<std::array<bool, kMaxManipulators>> in_phase_;
  std::vector<bool> keeps_offset_;  // per phase: its position functions keep their offset
  // Gives the position functions that come into force with phase `to` the
  // offset they keep (or none), as the coordinator does.
  void enter_phase(std::size_t from, std::size_t to, const TickRecord& r) noexcept;
  std::vector<PhaseSpan> spans_;
  double last_t_ = 0.0;
  std::optional<std::size_t> operator_on_;
  std::optional<std::size_t> environment_on_;
  std::vector<FunctionState> functions_;
  // The bilateral relation's rows (see above); empty when the default is used.
  std::optional<std::size_t> position_row_;
  std::optional<std::size_t> force_row_;
  bool judge_force_ = true;
  bool judge_position_ = true;
  std::uint64_t ticks_ = 0;
  std::uint64_t singular_ticks_ = 0;
  bool finite_ = true;
  std::uint64_t settled_ = 0;
  std::uint64_t position_ticks_ = 0;  // settled ticks with the position relation in force
  std::uint64_t contact_ = 0;         // settled ticks with f_env ≠ 0 (TickRecord::contact)
  std::uint64_t force_ticks_ = 0;     // contact ticks with the force row in force
  double pos_sq_ = 0.0;
  double pos_max_ = 0.0;
  double xm_min_ = 0.0;
  double xm_max_ = 0.0;
  double force_sq_ = 0.0;
  double rfob_sq_ = 0.0;
  double peak_force_ = 0.0;
};

// Builds the summary object: the §4 keys, plus ratios of the errors to the
// motion / peak force they are judged against, plus `extra` merged in.
nlohmann::json make_summary(const Scenario& scenario, const std::string& mode,
                            const Metrics& metrics, double wall_time_s,
                            const nlohmann::json& extra = nlohmann::json::object());

// An operator request the coordinator accepted (teleop_ctl), at its tick.
struct AppliedRequest {
  std::uint64_t tick = 0;
  std::string text;  // 'phase NAME', 'clutch on|off', 'set FUNCTION.KEY VALUE'
};

// events.jsonl: one line per phase switch (the first phase's start
// included): tick, t_s, event "phase", phase, from, reason; and one per
// applied operator request: tick, t_s, event "request", request (before the
// phase line it causes). In tick order.
std::string phase_events(const Scenario& scenario, const Metrics& metrics,
                         const std::vector<AppliedRequest>& requests = {});

// The operator requests of an events.jsonl (its "request" lines, in order),
// for replaying a run (teleop_sim --events). Throws std::runtime_error
// naming the file and line of a line it cannot read.
std::vector<AppliedRequest> read_request_events(const std::filesystem::path& path);

// Writes text atomically (temporary file in the same directory, then rename).
void write_text_atomic(const std::filesystem::path& path, const std::string& text);

// Writes JSON atomically (temporary file in the same directory, then rename).
void write_json_atomic(const std::filesystem::path& path, const nlohmann::json& value);

}  // namespace teleop::record
