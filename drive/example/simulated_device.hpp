// The device end of the example serial protocol (example_serial_drive.hpp):
// a motor controller on a 1-DOF mass, simulated, answering command frames on
// a file descriptor from its own thread. For tests, and for running the
// example drive with no hardware (drive arg `device=sim`).
//
// Plant, with i the current held (0 unless the mode is active):
//   m ẍ = K_t i − c ẋ,   c = viscous_Ns_per_m (+ brake_damping_Ns_per_m when braking)
// integrated exactly for constant i over each interval (time constant m/c;
// c = 0: x = x₀ + v₀ t + ½ (K_t i/m) t²). The encoder reports
// counts = ⌊x · counts_per_m⌋ (clamped to int32).
//
// Time: in real-time mode the plant advances by the CLOCK_MONOTONIC time
// elapsed, at each frame and every few milliseconds between frames; in step
// mode (params.step_mode) it advances only by advance(dt), so a test decides
// exactly how much simulated time passes between two frames.
//
// Per command frame, in order: the plant is advanced to the frame's arrival;
// the reply takes the encoder counts and the current held up to then; the
// command is applied (an active current clamped to ±current_limit_A); the
// reply's status word is the injected status bits, status_watchdog while
// the watchdog is latched, and status_bad_mode for an unknown mode byte
// (applied as brake). A frame with a bad CRC is dropped unanswered.
//
// Watchdog: no command frame for watchdog_s (of simulated time) → zero
// current and brake, latched until a brake or off command.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <thread>

#include "example_serial_drive.hpp"
#include "fd_io.hpp"
#include "teleop/drive/drive.hpp"

namespace teleop::drive::example {

struct SimulatedDeviceParams {
  double mass_kg = 1.0;
  double kt_N_per_A = 1.0;
  double viscous_Ns_per_m = 0.0;
  double brake_damping_Ns_per_m = 20.0;
  double counts_per_m = 1e6;
  double current_limit_A = 10.0;
  double watchdog_s = 0.05;
  double initial_position_m = 0.0;
  double initial_velocity_m_s = 0.0;
  bool step_mode = false;  // simulated time advances only by advance(dt)
};

// What the device does with the reply to the next command frame (tests of
// the drive's fault handling). The command itself is applied in every case.
enum class ReplyFault : std::uint8_t {
  none,
  silent,          // no reply (lost on the line)
  bad_crc,         // the CRC's bytes inverted
  wrong_sequence,  // the sequence number + 1
  short_frame,     // only the first half of the reply
};

struct SimulatedDeviceCounters {
  std::uint64_t commands = 0;       // valid command frames received
  std::uint64_t bad_frames = 0;     // command frames dropped for their CRC
  std::uint64_t garbage_bytes = 0;  // bytes skipped looking for a sync byte
  std::uint64_t replies = 0;        // replies sent (whole or, injected, short)
};

struct SimulatedDeviceState {
  double time_s = 0.0;  // simulated time since construction
  double position_m = 0.0;
  double velocity_m_s = 0.0;
  double current_A = 0.0;  // held now
  Mode mode = Mode::off;
  bool watchdog_tripped = false;
  std::int32_t counts = 0;  // what the encoder reads now
  SimulatedDeviceCounters counters;
};

class SimulatedDevice {
 public:
  // Takes ownership of `fd` (closed even when this throws) and starts
  // servicing it. Throws std::invalid_argument naming the field when a mass,
  // force constant, counts_per_m, current limit or watchdog_s is not a
  // positive finite number, a damping is negative, or an initial value is
  // not finite.
  SimulatedDevice(int fd, const SimulatedDeviceParams& params);
  SimulatedDevice(const SimulatedDevice&) = delete;
  SimulatedDevice& operator=(const SimulatedDevice&) = delete;
  ~SimulatedDevice();

  // Step mode: advances the simulated time by dt_s ≥ 0 (the watchdog
  // counts in this time). Throws std::logic_error in real-time mode.
  void advance(double dt_s);
  // A snapshot (in real-time mode, advanced to now first).
  SimulatedDeviceState state();
  void inject_next_reply(ReplyFault fault);
  // Status bits (e.g. fault_encoder) the device reports in every reply until changed.
  void set_status(std::uint32_t bits);

  const SimulatedDeviceParams& params() const noexcept { return params_; }

 private:
  void run() noexcept;
  void receive() noexcept;
  // Applies and answers a command; `garbage` and `bad` are the bytes and
  // frames skipped before it.
  void handle(const protocol::CommandFrame& frame, std::uint64_t garbage,
              std::uint64_t bad) noexcept;
  void reply(const protocol::ReplyFrame& frame, ReplyFault fault) noexcept;
  // The plant over dt_s of simulated time, the watchdog tripping within it.
  void advance_locked(double dt_s) noexcept;
  void advance_to_now_locked() noexcept;
  void integrate(double dt_s) noexcept;
  std::int32_t counts() const noexcept;

  const SimulatedDeviceParams params_;
  UniqueFd fd_;
  UniqueFd stop_;  // an eventfd: written to end the thread
  bool socket_ = false;
  bool peer_closed_ = false;  // the service thread's own
  std::array<std::uint8_t, 64> rx_{};
  std::size_t rx_used_ = 0;

  std::mutex mutex_;  // guards everything below
  double time_s_ = 0.0;
  double x_m_;
  double v_m_s_;
  double current_A_ = 0.0;
  Mode mode_ = Mode::off;
  bool tripped_ = false;
  double last_command_s_ = 0.0;
  std::int64_t wall_ns_ = 0;  // CLOCK_MONOTONIC at time_s_ (real-time mode)
  ReplyFault injection_ = ReplyFault::none;
  std::uint32_t status_ = 0;
  SimulatedDeviceCounters counters_;

  std::thread thread_;  // last: started when everything above is ready
};

}  // namespace teleop::drive::example
