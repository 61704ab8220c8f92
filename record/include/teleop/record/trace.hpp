// trace.csv (DESIGN.md §4): one row per tick, streamed as the run goes.
// TraceWriter either hands each row to the kernel with its own write(2)
// (TraceBuffering::per_row, the default: what the distributed recorder uses,
// so a crash leaves every completed tick on disk), or collects rows into
// blocks of about 64 KiB, written when full and on flush() and close()
// (TraceBuffering::blocks: teleop_sim, which formats and writes the rows on a
// writer thread behind a RecordingQueue; at the normal end, on an error and
// on Ctrl-C every simulated tick is written, and a hard kill loses at most
// the rows still queued or not yet written out of the current block).
//
// Column layout. Bilateral scenarios (n = 2, one master and one slave) start
// with the fixed contract columns
//   t,x_m,v_m,x_s,v_s,x_h,x_e,f_op,f_env,fhat_m,fhat_s,i_m,i_s,eps_x,eps_f,contact
// followed by  penetration,a_m,a_s,fdis_m,fdis_s  (acceleration references,
// DOB estimates), eps_<function>..., then mode_m,mode_s (active / hold / safe)
// and limit_m,limit_s (bits of the active limit functions: 1 workspace,
// 2 velocity, 4 current, 8 force), act_age_m,act_age_s and cmd_age_m,cmd_age_s
// (ticks since the applied actuation / the command it used was made).
// Other scenarios use the manipulator ids as suffixes:
//   t, x_<id>,v_<id> (each), x_h,x_e,f_op,f_env, fhat_<id>..., i_<id>...,
//   eps_<function>..., contact, penetration, a_<id>..., fdis_<id>...,
//   mode_<id>..., limit_<id>..., act_age_<id>..., cmd_age_<id>...
// `contact` (0/1) is the environment pushing (f_env != 0): the summary's
// force figures are taken over these ticks. `penetration` (0/1) is x > x_e,
// also where the one-sided force is 0 (moving out faster than the
// spring-damper pushes). A scenario with a load adds
// x_load,v_load,f_load_<suffix>... (the load's centre on the world axis and
// its contact force on each manipulator), one with hands f_hand_<suffix>...
// (and f_hand_load with a load). A scenario with phases ends each row
// with `phase`, the name of the phase in force. A mujoco plant adds, per
// mechanism M whose two motors are manipulators (in the plant's order),
// tip_x_M,tip_y_M (the tip from the true motor angles, m), ref_x_M,ref_y_M
// when two position functions track its tip's x and y (or its motor 1's
// angle follows a tip path, tip_reference), hand_x_M,hand_y_M,
// fop_x_M,fop_y_M with an operator (its target, m, and force on the tip, N)
// and fenv_x_M,fenv_y_M with a wall (its force on the tip, N), before
// `phase`; its walls set `contact` and `penetration`. A platform adds
// platform_z,platform_roll,platform_pitch (m, rad: the small-angle plane
// through its attachment points, each risen by its leg's true extension)
// after those. With observer_space
// function, dhat_<function>... (each function's DOB estimate d̂_j, m/s² in
// its units) come after those and before `phase`. With a link, for each
// manipulator whose node is across it state_age_<s> (ticks), then
// rx_delay_state_<s>, rx_delay_cmd_<s> (s; empty when none arrived that
// tick), then for every manipulator energy_<s> (J) and damping_<s>
// (N·s/m), then energy_link (J) and delay_hold (0/1), before `phase`. Absent
// operator/environment values are empty fields. Numbers are written in the
// shortest form that round-trips the double exactly (std::to_chars), so equal
// runs give equal bytes.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "teleop/control/function_space.hpp"
#include "teleop/control/task_space.hpp"
#include "teleop/scenario/builders.hpp"
#include "teleop/scenario/scenario.hpp"

namespace teleop::record {

using scenario::Role;
using scenario::Scenario;

using control::kMaxManipulators;

// Everything recorded for one tick k (values at t_k; currents held over
// [t_k, t_k+1)).
struct TickRecord {
  std::uint64_t tick = 0;
  double t_s = 0.0;
  std::array<double, kMaxManipulators> x{};        // true positions (m)
  std::array<double, kMaxManipulators> v{};        // true velocities (m/s)
  std::array<double, kMaxManipulators> fhat{};     // RFOB estimates (N)
  std::array<double, kMaxManipulators> fdis{};     // DOB estimates (N)
  std::array<double, kMaxManipulators> current{};  // applied currents (A)
  std::array<double, kMaxManipulators> accel{};    // acceleration references (m/s²)
  std::array<double, kMaxManipulators> eps{};      // function values as the coordinator saw them
  std::array<double, kMaxManipulators> dhat{};     // function-space DOB estimates (m/s²)
  bool has_operator = false;
  double x_h = 0.0;
  double f_op = 0.0;
  bool has_environment = false;
  double x_e = 0.0;
  double f_env = 0.0;
  bool contact = false;                                  // the environment pushes (f_env != 0)
  bool penetration = false;                              // x > x_e, with or without a push
  std::array<std::uint8_t, kMaxManipulators> mode{};     // control::NodeMode
  std::array<std::uint32_t, kMaxManipulators> limits{};  // control::LimitFlag bits
  // Realtime staleness, in ticks: of the actuation the plant applied and of
  // the command the node used for it (0 in lockstep and in process).
  std::array<std::uint64_t, kMaxManipulators> actuation_age{};
  std::array<std::uint64_t, kMaxManipulators> command_age{};
  std::array<double, kMaxManipulators> f_hand{};  // hands' forces on each (N)
  std::array<double, kMaxManipulators> f_load{};  // the load's contact force on each (N)
  bool has_load = false;
  double x_load = 0.0;  // the load's centre, world axis (m)
  double v_load = 0.0;
  double f_hand_load = 0.0;  // hands' forces on the load (N)
  double eps_x = 0.0;        // x_m − x_s as the coordinator saw it (bilateral)
  double eps_f = 0.0;        // fhat_m + fhat_s as the coordinator saw it (bilateral)
  std::uint8_t phase = 0;    // the phase in force (index into the scenario's phases)
  // The coordinator found J(q) singular (or a map undefined): a = 0 and the
  // nodes HOLD. Counted in summary.json's singular_ticks; no trace column.
  bool singular = false;
  // With a link: for a manipulator whose node is remote, the ticks since
  // the state the coordinator used was made and the one-way delay of the
  // newest state / command received this tick (s; NaN: none); for every
  // manipulator its TDPA port's observed energy W (J) and the damping its
  // passivity controller put in this tick (α, N·s/m); energy_link the
  // coupling network's Σ E_in − Σ E_out (J).
  std::array<std::uint64_t, kMaxManipulators> state_age{};
  std::array<double, kMaxManipulators> rx_state_delay{};
  std::array<double, kMaxManipulators> rx_command_delay{};
  std::array<double, kMaxManipulators> energy_node{};
  std::array<double, kMaxManipulators> damping_node{};
  double energy_link = 0.0;
  bool delay_hold = false;  // the coordinator's DelayGuard holds the system
};

// A mechanism's columns: its model, and the references of the position
// functions that are its tip's x and y (ref_x_M, ref_y_M), when both are.
struct MechanismColumns {
  scenario::MechanismModel model;
  std::optional<control::Signal> ref_x;
  std::optional<control::Signal> ref_y;
};

// A mechanism's tip at one tick, from the record's true joint angles and
// rates: valid where its Jacobian is defined.
struct MechanismTick {
  bool valid = false;
  control::TipState tip;
  control::TipForces forces;
  std::array<double, 2> tau{};  // Jᵀ F of the loads at (θ1, θ5), N·m
};
MechanismTick mechanism_tick(const scenario::MechanismModel& model, const TickRecord& r) noexcept;

struct TraceLayout {
  std::size_t n = 0;
  bool bilateral = false;
  std::size_t master = 0;  // column indices when bilateral
  std::size_t slave = 1;
  std::vector<std::string> suffix;          // per manipulator
  std::vector<std::string> function_names;  // per function
  std::vector<std::string> phase_names;     // per phase; none: no `phase` column
  bool load = false;                        // x_load, v_load, f_load_<suffix>... columns
  bool hands = false;                       // f_hand_<suffix>... (and f_hand_load) columns
  bool function_dob = false;                // dhat_<function>... columns (observer_space function)
  bool link = false;                        // the link's columns
  std::vector<std::size_t> remote;          // with a link: the manipulators across it
  // A platform: platform_z, platform_roll, platform_pitch from the legs'
  // extensions (scenario::platform_pose_map, row-major).
  std::optional<std::array<double, 9>> platform_pose;
  std::vector<MechanismColumns> mechanisms;  // tip_x_M ... columns
  std::vector<std::string> columns;          // header, in order
};

// Bilateral when there are exactly two manipulators, one master and one slave.
TraceLayout make_trace_layout(const Scenario& scenario);

enum class TraceBuffering {
  per_row,  // one write(2) per row
  blocks,   // one write(2) per ~64 KiB of rows, and on flush() / close()
};

class TraceWriter {
 public:
  // Size from which a block is written out (TraceBuffering::blocks).
  static constexpr std::size_t kBlockBytes = 64 * 1024;

  TraceWriter() = default;
  // Creates (truncates) `path` and writes the header. Throws std::runtime_error
  // naming the path and errno text.
  TraceWriter(const std::filesystem::path& path, TraceLayout layout,
              TraceBuffering buffering = TraceBuffering::per_row);
  TraceWriter(const TraceWriter&) = delete;
  TraceWriter& operator=(const TraceWriter&) = delete;
  TraceWriter(TraceWriter&& other) noexcept;
  TraceWriter& operator=(TraceWriter&& other) noexcept;
  ~TraceWriter();

  // Formats the row into a preallocated buffer; per_row writes it at once,
  // blocks once the block is full. Partial writes are completed and EINTR
  // retried. Returns false (and remembers the error) when a write fails.
  bool write(const TickRecord& record) noexcept;
  // Hands the rows collected so far to the kernel (nothing to do per_row).
  bool flush() noexcept;
  bool ok() const noexcept { return error_ == 0; }
  int error() const noexcept { return error_; }
  // Flushes, then closes the file; a failed flush shows in ok() / error().
  void close() noexcept;
  const TraceLayout& layout() const noexcept { return layout_; }

 private:
  // Formats one row, '\n' included, into [out, end); returns its length.
  std::size_t format_row(const TickRecord& record, char* out, char* end) const noexcept;
  bool write_out(const char* data, std::size_t len) noexcept;

  int fd_ = -1;
  int error_ = 0;
  TraceLayout layout_;
  bool blocks_ = false;
  std::size_t row_capacity_ = 0;  // bound on one row's text
  std::size_t pending_ = 0;       // bytes collected and not yet written (blocks)
  std::vector<char> buffer_;
};

// Appends the shortest round-trip text of `value` to `out` (no allocation).
char* format_double(char* out, char* end, double value) noexcept;

}  // namespace teleop::record
