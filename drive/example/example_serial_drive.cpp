#include "example_serial_drive.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <utility>

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

namespace teleop::drive::example {

namespace protocol {

std::uint16_t crc16_ccitt(const std::uint8_t* bytes, std::size_t n) noexcept {
  std::uint16_t crc = 0xFFFF;
  for (std::size_t i = 0; i < n; ++i) {
    crc = static_cast<std::uint16_t>(crc ^ (bytes[i] << 8));
    for (int bit = 0; bit < 8; ++bit) {
      crc = static_cast<std::uint16_t>((crc & 0x8000) ? (crc << 1) ^ 0x1021 : crc << 1);
    }
  }
  return crc;
}

namespace {

void put_u16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint16_t get_u16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}

// The frame's sync, size and CRC (the last two bytes) checked.
Decode check(const std::uint8_t* bytes, std::size_t n, std::size_t size,
             std::uint8_t sync) noexcept {
  if (n < size) return Decode::short_frame;
  if (bytes[0] != sync) return Decode::bad_sync;
  if (crc16_ccitt(bytes, size - 2) != get_u16(bytes + size - 2)) return Decode::bad_crc;
  return Decode::ok;
}

}  // namespace

void encode(const CommandFrame& frame, std::array<std::uint8_t, command_size>& out) noexcept {
  out[0] = command_sync;
  out[1] = frame.sequence;
  out[2] = frame.mode;
  put_u32(&out[3], static_cast<std::uint32_t>(frame.current_mA));
  put_u16(&out[7], crc16_ccitt(out.data(), 7));
}

void encode(const ReplyFrame& frame, std::array<std::uint8_t, reply_size>& out) noexcept {
  out[0] = reply_sync;
  out[1] = frame.sequence;
  put_u32(&out[2], frame.status);
  put_u32(&out[6], static_cast<std::uint32_t>(frame.counts));
  put_u32(&out[10], static_cast<std::uint32_t>(frame.current_mA));
  put_u16(&out[14], crc16_ccitt(out.data(), 14));
}

Decode decode(const std::uint8_t* bytes, std::size_t n, CommandFrame& out) noexcept {
  const Decode d = check(bytes, n, command_size, command_sync);
  if (d != Decode::ok) return d;
  out.sequence = bytes[1];
  out.mode = bytes[2];
  out.current_mA = static_cast<std::int32_t>(get_u32(bytes + 3));
  return Decode::ok;
}

Decode decode(const std::uint8_t* bytes, std::size_t n, ReplyFrame& out) noexcept {
  const Decode d = check(bytes, n, reply_size, reply_sync);
  if (d != Decode::ok) return d;
  out.sequence = bytes[1];
  out.status = get_u32(bytes + 2);
  out.counts = static_cast<std::int32_t>(get_u32(bytes + 6));
  out.current_mA = static_cast<std::int32_t>(get_u32(bytes + 10));
  return Decode::ok;
}

std::uint32_t faults_from_status(std::uint32_t status) noexcept {
  const std::uint32_t other = status & ~status_passthrough;
  return (status & status_passthrough) | (other != 0 ? fault_device : 0u);
}

}  // namespace protocol

unsigned baud_constant(int baud) noexcept {
  static constexpr std::pair<int, speed_t> rates[] = {
      {9600, B9600},       {19200, B19200},     {38400, B38400},     {57600, B57600},
      {115200, B115200},   {230400, B230400},   {460800, B460800},   {500000, B500000},
      {576000, B576000},   {921600, B921600},   {1000000, B1000000}, {1152000, B1152000},
      {1500000, B1500000}, {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000},
      {3500000, B3500000}, {4000000, B4000000},
  };
  for (const auto& [rate, constant] : rates) {
    if (rate == baud) return constant;
  }
  return 0;
}

namespace {

constexpr const char* prefix = "example drive: ";
constexpr double max_current_A = 2147483.0;  // int32 mA

std::int64_t now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

void require_positive(double value, const char* field) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw std::invalid_argument(std::string(prefix) + field +
                                ": expected a positive finite number, got " +
                                std::to_string(value));
  }
}

double default_timeout(const ExampleSerialConfig& c) {
  return c.reply_timeout_s == 0.0 ? 0.2 * c.period_s : c.reply_timeout_s;
}

void validate(const ExampleSerialConfig& c, double timeout_s) {
  require_positive(c.counts_per_m, "counts_per_m");
  require_positive(c.current_limit_A, "current_limit_A");
  if (c.current_limit_A > max_current_A) {
    throw std::invalid_argument(std::string(prefix) + "current_limit_A: at most " +
                                std::to_string(max_current_A) + " A (int32 mA), got " +
                                std::to_string(c.current_limit_A));
  }
  require_positive(c.period_s, "period_s");
  require_positive(timeout_s, "reply_timeout_s");
  require_positive(c.start_timeout_s, "start_timeout_s");
  if (timeout_s >= c.period_s) {
    throw std::invalid_argument(
        std::string(prefix) + "reply_timeout_s: " + std::to_string(timeout_s) +
        " s must be shorter than period_s (" + std::to_string(c.period_s) + " s)");
  }
  if (c.device.empty() && c.fd < 0) {
    throw std::invalid_argument(std::string(prefix) +
                                "device: neither a tty path nor an open fd given");
  }
  if (!c.device.empty() && c.fd >= 0) {
    throw std::invalid_argument(std::string(prefix) + "device: both a tty path (" + c.device +
                                ") and an open fd given");
  }
  if (c.device.empty()) return;
  if (baud_constant(c.baud) == 0) {
    throw std::invalid_argument(std::string(prefix) + "baud: " + std::to_string(c.baud) +
                                " is not a termios rate (9600 … 4000000)");
  }
  const double wire_s = 10.0 * protocol::transfer_bytes / c.baud;  // 8N1: 10 bit times a byte
  if (timeout_s < wire_s) {
    throw std::invalid_argument(
        std::string(prefix) + "reply_timeout_s: " + std::to_string(timeout_s) +
        " s is shorter than a transfer's wire time (" + std::to_string(wire_s) + " s at " +
        std::to_string(c.baud) + " baud): raise the baud rate or the timeout");
  }
}

const char* describe(protocol::Decode d) noexcept {
  switch (d) {
    case protocol::Decode::ok: return "ok";
    case protocol::Decode::short_frame: return "short frame";
    case protocol::Decode::bad_sync: return "bad sync byte";
    case protocol::Decode::bad_crc: return "bad CRC";
  }
  return "unknown";
}

}  // namespace

ExampleSerialDrive::ExampleSerialDrive(ExampleSerialConfig config)
    : config_(std::move(config)),
      timeout_s_(default_timeout(config_)),
      limit_mA_(0),
      fd_(config_.fd) {
  validate(config_, timeout_s_);
  limit_mA_ = static_cast<std::int32_t>(std::floor(config_.current_limit_A * 1000.0));
}

void ExampleSerialDrive::open_device() {
  const std::string& path = config_.device;
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0)
    throw std::runtime_error(prefix + std::string("cannot open ") + path + ": " +
                             std::strerror(errno));
  fd_.reset(fd);
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    throw std::runtime_error(prefix + path + " is not a tty (tcgetattr: " + std::strerror(errno) +
                             ")");
  }
  // Raw 8N1, no flow control; VMIN 1 so that a read with nothing waiting
  // says EAGAIN rather than end of file.
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS);
  tio.c_cc[VMIN] = 1;
  tio.c_cc[VTIME] = 0;
  const auto speed = static_cast<speed_t>(baud_constant(config_.baud));
  if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0 ||
      ::tcsetattr(fd, TCSANOW, &tio) != 0) {
    throw std::runtime_error(prefix + path + ": cannot set raw mode at " +
                             std::to_string(config_.baud) + " baud: " + std::strerror(errno));
  }
  ::tcflush(fd, TCIOFLUSH);
}

void ExampleSerialDrive::start() {
  if (!fd_) open_device();
  if (!set_nonblocking(fd_.get())) {
    throw std::runtime_error(prefix + std::string("cannot make the fd non-blocking: ") +
                             std::strerror(errno));
  }
  socket_ = is_socket(fd_.get());
  const std::string where =
      config_.device.empty() ? "the device on fd " + std::to_string(fd_.get()) : config_.device;
  const protocol::CommandFrame off{++sequence_, static_cast<std::uint8_t>(Mode::off), 0};
  if (!transfer(off, config_.start_timeout_s)) {
    throw std::runtime_error(prefix + std::string("no valid reply from ") + where +
                             " to the start (off) command within " +
                             std::to_string(config_.start_timeout_s) + " s: " + last_failure_);
  }
  const std::uint32_t faults = protocol::faults_from_status(last_.status);
  if (faults != 0) {
    throw std::runtime_error(prefix + where +
                             " reports faults at start: " + describe_faults(faults) +
                             " (status word " + std::to_string(last_.status) + ")");
  }
  started_ = true;
}

Reading ExampleSerialDrive::read() noexcept {
  Reading r;
  r.position_m = static_cast<double>(last_.counts) / config_.counts_per_m;
  r.applied_current_A = static_cast<double>(last_.current_mA) / 1000.0;
  r.faults = protocol::faults_from_status(last_.status) |
             (communication_fault_ ? static_cast<std::uint32_t>(fault_communication) : 0u);
  return r;
}

void ExampleSerialDrive::write(const Command& command) noexcept {
  protocol::CommandFrame frame;
  frame.sequence = ++sequence_;
  switch (command.mode) {
    case Mode::active:
    case Mode::brake:
    case Mode::off: frame.mode = static_cast<std::uint8_t>(command.mode); break;
    default: frame.mode = static_cast<std::uint8_t>(Mode::brake); break;
  }
  if (command.mode == Mode::active && std::isfinite(command.current_A)) {
    const double mA = std::clamp(std::round(command.current_A * 1000.0),
                                 -static_cast<double>(limit_mA_), static_cast<double>(limit_mA_));
    frame.current_mA = static_cast<std::int32_t>(mA);
  }
  transfer(frame, timeout_s_);
}

void ExampleSerialDrive::stop() noexcept {
  if (!started_) return;
  const protocol::CommandFrame brake{++sequence_, static_cast<std::uint8_t>(Mode::brake), 0};
  transfer(brake, timeout_s_);
}

bool ExampleSerialDrive::transfer(const protocol::CommandFrame& frame, double timeout_s) noexcept {
  communication_fault_ = true;
  if (!fd_) {
    last_failure_ = "not open";
    return false;
  }
  const long stale = drain(fd_.get());
  if (stale < 0) {
    ++stats_.io_errors;
    last_failure_ = "the device end is closed or unreadable";
    return false;
  }
  stats_.stale_bytes += static_cast<std::uint64_t>(stale);
  protocol::encode(frame, tx_);
  const std::int64_t sent_ns = now_ns();
  if (!send_all(fd_.get(), socket_, tx_.data(), tx_.size())) {
    ++stats_.io_errors;
    last_failure_ = "the command could not be written";
    return false;
  }
  ++stats_.commands;
  const long n = receive(sent_ns + static_cast<std::int64_t>(timeout_s * 1e9));
  if (n < 0) {
    ++stats_.io_errors;
    last_failure_ = "the device end is closed or unreadable";
    return false;
  }
  if (!accept(static_cast<std::size_t>(n), frame.sequence)) return false;
  stats_.max_transfer_s =
      std::max(stats_.max_transfer_s, 1e-9 * static_cast<double>(now_ns() - sent_ns));
  return true;
}

long ExampleSerialDrive::receive(std::int64_t deadline_ns) noexcept {
  std::size_t got = 0;
  while (got < rx_.size()) {
    const std::int64_t left_ns = deadline_ns - now_ns();
    if (left_ns <= 0) break;
    const timespec wait{static_cast<time_t>(left_ns / 1'000'000'000),
                        static_cast<long>(left_ns % 1'000'000'000)};
    pollfd p{fd_.get(), POLLIN, 0};
    const int ready = ::ppoll(&p, 1, &wait, nullptr);
    if (ready < 0 && errno == EINTR) continue;
    if (ready < 0) return -1;
    if (ready == 0) break;
    const ssize_t k = ::read(fd_.get(), rx_.data() + got, rx_.size() - got);
    if (k > 0) {
      got += static_cast<std::size_t>(k);
    } else if (k == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
      return got > 0 ? static_cast<long>(got) : -1;  // end of file: what came is judged
    }
  }
  return static_cast<long>(got);
}

bool ExampleSerialDrive::accept(std::size_t n, std::uint8_t sequence) noexcept {
  if (n == 0) {
    ++stats_.timeouts;
    last_failure_ = "timeout";
    return false;
  }
  protocol::ReplyFrame reply;
  const protocol::Decode d = protocol::decode(rx_.data(), n, reply);
  switch (d) {
    case protocol::Decode::ok: break;
    case protocol::Decode::short_frame: ++stats_.short_frames; break;
    case protocol::Decode::bad_sync: ++stats_.bad_sync; break;
    case protocol::Decode::bad_crc: ++stats_.bad_crc; break;
  }
  if (d != protocol::Decode::ok) {
    last_failure_ = describe(d);
    return false;
  }
  if (reply.sequence != sequence) {
    ++stats_.wrong_sequence;
    last_failure_ = "wrong sequence number";
    return false;
  }
  last_ = reply;
  communication_fault_ = false;
  ++stats_.replies;
  last_failure_ = "none";
  return true;
}

}  // namespace teleop::drive::example
