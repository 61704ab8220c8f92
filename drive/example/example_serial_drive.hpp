// An example drive for a user's own hardware: a motor controller reached by a
// small framed binary protocol over a byte stream (a serial tty, or one end
// of a socketpair whose other end is a SimulatedDevice). A model for writing
// a CAN, EtherCAT or other drive behind teleop::drive::Drive.
//
// Frames (all integers little-endian, CRC included):
//
//   command, node → device, 9 bytes:
//     [0]     sync 0xA5
//     [1]     sequence number (uint8, +1 per command, wraps)
//     [2]     mode (teleop::drive::Mode: 0 active, 1 brake, 2 off)
//     [3..6]  current in mA (int32; 0 unless active; clamped to ±current_limit_A)
//     [7..8]  CRC-16/CCITT of bytes [0..6]
//
//   reply, device → node, 16 bytes:
//     [0]       sync 0x5A
//     [1]       the command's sequence number, echoed
//     [2..5]    status word (uint32, the status_* bits below)
//     [6..9]    encoder counts (int32) when the command arrived
//     [10..13]  measured current in mA (int32) held up to the command's arrival
//     [14..15]  CRC-16/CCITT of bytes [0..13]
//
// CRC-16/CCITT is the CCITT-FALSE variant (polynomial 0x1021, initial value
// 0xFFFF, no reflection, no final xor; "123456789" → 0x29B1).
//
// Timing: write() drains stale input, sends one command frame and waits for
// its reply with ppoll() until reply_timeout_s (default 20 % of the period)
// has passed since the send; read() returns the newest valid reply without
// touching the fd. The reading used at period k is therefore the device's
// sample at the write of period k−1: one period of transport delay, as with a
// drive that latches its encoder when a command arrives. On the wire a
// transfer is 25 bytes = 250 bit times (8N1), 250 µs at 1 Mbaud: at a 1 kHz
// period a 200 µs timeout needs ≥ 2 Mbaud (the constructor refuses a timeout
// shorter than the wire time). A USB-serial adapter adds its own latency
// (FTDI: the latency_timer, 16 ms by default; set it to 1 ms).
//
// Realtime contract: read() and write() are noexcept, allocate nothing, log
// nothing and take no lock; write() blocks at most reply_timeout_s. A
// timeout, a short, corrupt or out-of-sequence reply, or an I/O error sets
// fault_communication in the next reading and is counted in stats().
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fd_io.hpp"
#include "teleop/drive/drive.hpp"

namespace teleop::drive::example {

namespace protocol {

inline constexpr std::uint8_t command_sync = 0xA5;
inline constexpr std::uint8_t reply_sync = 0x5A;
inline constexpr std::size_t command_size = 9;
inline constexpr std::size_t reply_size = 16;
inline constexpr std::size_t transfer_bytes = command_size + reply_size;

// Status word bits. Bits 1–4 mean what the teleop::drive::Fault bits of the
// same value mean (encoder, overcurrent, overtemperature, undervoltage) and
// pass through; the device's own bits below, and any other bit, read as
// fault_device.
inline constexpr std::uint32_t status_passthrough =
    fault_encoder | fault_overcurrent | fault_overtemperature | fault_undervoltage;
// The device's watchdog cut the current (no command for its watchdog time).
// Latched: the device holds zero current and brakes until a brake or off
// command clears it; an active command meanwhile is not applied.
inline constexpr std::uint32_t status_watchdog = 1u << 8;
// The last command's mode byte was none of Mode's values (applied as brake).
inline constexpr std::uint32_t status_bad_mode = 1u << 9;

struct CommandFrame {
  std::uint8_t sequence = 0;
  std::uint8_t mode = 0;  // a Mode value
  std::int32_t current_mA = 0;
};

struct ReplyFrame {
  std::uint8_t sequence = 0;
  std::uint32_t status = 0;
  std::int32_t counts = 0;
  std::int32_t current_mA = 0;
};

enum class Decode : std::uint8_t { ok, short_frame, bad_sync, bad_crc };

// CRC-16/CCITT-FALSE of `n` bytes.
std::uint16_t crc16_ccitt(const std::uint8_t* bytes, std::size_t n) noexcept;

void encode(const CommandFrame& frame, std::array<std::uint8_t, command_size>& out) noexcept;
void encode(const ReplyFrame& frame, std::array<std::uint8_t, reply_size>& out) noexcept;
// `n` bytes received; short_frame when n is below the frame's size.
Decode decode(const std::uint8_t* bytes, std::size_t n, CommandFrame& out) noexcept;
Decode decode(const std::uint8_t* bytes, std::size_t n, ReplyFrame& out) noexcept;

// The teleop::drive::Fault bits a status word means.
std::uint32_t faults_from_status(std::uint32_t status) noexcept;

}  // namespace protocol

struct ExampleSerialConfig {
  // Where the device is: a tty path (configured raw, 8N1, at `baud`), or,
  // when `device` is empty, the already-open `fd` (the drive owns and closes
  // it, also when the constructor throws).
  std::string device;
  int fd = -1;
  int baud = 1000000;            // a termios rate (B9600 … B4000000); ttys only
  double counts_per_m = 1e6;     // encoder counts per metre (or per rad): x = counts / counts_per_m
  double current_limit_A = 1.0;  // commands are clamped to ±current_limit_A
  double period_s = 0.001;       // the period read/write are called at
  double reply_timeout_s = 0.0;  // 0: 20 % of period_s; must be < period_s
  double start_timeout_s = 1.0;  // start()'s wait for the device's first reply
};

// Counters of the transfers (plain values: read them from the thread that
// calls read/write, or after stop()).
struct ExampleSerialStats {
  std::uint64_t commands = 0;      // command frames sent
  std::uint64_t replies = 0;       // valid replies
  std::uint64_t timeouts = 0;      // no byte of the reply within the timeout
  std::uint64_t short_frames = 0;  // only part of a reply within the timeout
  std::uint64_t bad_sync = 0;      // a reply not starting with reply_sync
  std::uint64_t bad_crc = 0;
  std::uint64_t wrong_sequence = 0;  // a valid reply to another command
  std::uint64_t io_errors = 0;       // a failed write or read, or the device end closed
  std::uint64_t stale_bytes = 0;     // bytes discarded before a command (a late reply's)
  double max_transfer_s = 0.0;       // the longest send-to-reply time of a valid reply
};

class ExampleSerialDrive final : public Drive {
 public:
  // Throws std::invalid_argument naming the field when counts_per_m,
  // current_limit_A (≤ 2147483 A, the int32 mA range), period_s or a timeout
  // is not a positive finite number, reply_timeout_s ≥ period_s, neither a
  // device nor an fd is given, baud is not a termios rate, or a tty's
  // reply_timeout_s is shorter than the transfer's wire time.
  explicit ExampleSerialDrive(ExampleSerialConfig config);

  // Opens and configures the tty (or makes the fd non-blocking), sends an off
  // command and checks a valid fault-free reply comes within start_timeout_s.
  // Throws std::runtime_error with the device, the step and the reason.
  void start() override;
  // The newest valid reply: counts / counts_per_m, the measured current, the
  // status's faults; fault_communication when the last transfer failed (or
  // none succeeded yet). Does not touch the fd.
  Reading read() noexcept override;
  // Sends `command` (a non-finite current as 0 A, an unknown mode as brake)
  // and waits for its reply, at most reply_timeout_s.
  void write(const Command& command) noexcept override;
  // Sends a brake command (and waits for its reply); any number of times,
  // nothing before start().
  void stop() noexcept override;

  const ExampleSerialStats& stats() const noexcept { return stats_; }
  const ExampleSerialConfig& config() const noexcept { return config_; }
  double reply_timeout_s() const noexcept { return timeout_s_; }

 private:
  void open_device();
  // One transfer with `timeout_s`; true on a valid reply to it.
  bool transfer(const protocol::CommandFrame& frame, double timeout_s) noexcept;
  // Reads up to reply_size bytes into rx_ before `deadline_ns` (CLOCK_MONOTONIC);
  // the count, −1 on a read error or the device end closed with nothing read.
  long receive(std::int64_t deadline_ns) noexcept;
  bool accept(std::size_t n, std::uint8_t sequence) noexcept;

  ExampleSerialConfig config_;
  double timeout_s_;
  std::int32_t limit_mA_;
  UniqueFd fd_;
  bool socket_ = false;
  bool started_ = false;
  std::uint8_t sequence_ = 0;
  protocol::ReplyFrame last_;  // the newest valid reply
  bool communication_fault_ = true;
  const char* last_failure_ = "none";  // why the last transfer failed (static text)
  std::array<std::uint8_t, protocol::command_size> tx_{};
  std::array<std::uint8_t, protocol::reply_size> rx_{};
  ExampleSerialStats stats_;
};

// The termios speed constant for `baud`, or 0 when it is not one.
unsigned baud_constant(int baud) noexcept;

}  // namespace teleop::drive::example
