#include "simulated_device.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

namespace teleop::drive::example {

namespace {

constexpr const char* prefix = "simulated device: ";

std::int64_t now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

void require(bool ok, const char* field, double value, const char* expected) {
  if (!ok) {
    throw std::invalid_argument(std::string(prefix) + field + ": expected " + expected + ", got " +
                                std::to_string(value));
  }
}

void validate(const SimulatedDeviceParams& p) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  const auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  constexpr const char* pos = "a positive finite number";
  constexpr const char* nonneg = "a non-negative finite number";
  require(positive(p.mass_kg), "mass_kg", p.mass_kg, pos);
  require(positive(p.kt_N_per_A), "kt_N_per_A", p.kt_N_per_A, pos);
  require(non_negative(p.viscous_Ns_per_m), "viscous_Ns_per_m", p.viscous_Ns_per_m, nonneg);
  require(non_negative(p.brake_damping_Ns_per_m), "brake_damping_Ns_per_m",
          p.brake_damping_Ns_per_m, nonneg);
  require(positive(p.counts_per_m), "counts_per_m", p.counts_per_m, pos);
  require(positive(p.current_limit_A), "current_limit_A", p.current_limit_A, pos);
  require(positive(p.watchdog_s), "watchdog_s", p.watchdog_s, pos);
  require(std::isfinite(p.initial_position_m), "initial_position_m", p.initial_position_m,
          "a finite number");
  require(std::isfinite(p.initial_velocity_m_s), "initial_velocity_m_s", p.initial_velocity_m_s,
          "a finite number");
}

// ∫₀ᵗ e^{−a s} ds and ∫₀ᵗ (1 − e^{−a s})/a ds for a ≥ 0 (series where a·t is
// small, so that a → 0 gives t and t²/2 without cancellation).
void exponential_integrals(double a, double t, double& phi1, double& phi2) noexcept {
  const double u = a * t;
  if (u < 1e-3) {
    phi1 = t * (1.0 - u / 2.0 + u * u / 6.0 - u * u * u / 24.0);
    phi2 = t * t * (0.5 - u / 6.0 + u * u / 24.0 - u * u * u / 120.0);
  } else {
    phi1 = -std::expm1(-u) / a;
    phi2 = (t - phi1) / a;
  }
}

}  // namespace

SimulatedDevice::SimulatedDevice(int fd, const SimulatedDeviceParams& params)
    : params_(params),
      fd_(fd),
      x_m_(params.initial_position_m),
      v_m_s_(params.initial_velocity_m_s) {
  validate(params_);
  if (!fd_) throw std::invalid_argument(std::string(prefix) + "fd: not an open file descriptor");
  if (!set_nonblocking(fd_.get())) {
    throw std::runtime_error(std::string(prefix) +
                             "cannot make the fd non-blocking: " + std::strerror(errno));
  }
  socket_ = is_socket(fd_.get());
  stop_.reset(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  if (!stop_) throw std::runtime_error(std::string(prefix) + "eventfd: " + std::strerror(errno));
  wall_ns_ = now_ns();
  thread_ = std::thread([this] { run(); });
}

SimulatedDevice::~SimulatedDevice() {
  const std::uint64_t one = 1;
  if (::write(stop_.get(), &one, sizeof one) < 0) {
    // The eventfd cannot fail a write of 1 short of overflow; nothing to do.
  }
  if (thread_.joinable()) thread_.join();
}

void SimulatedDevice::advance(double dt_s) {
  if (!params_.step_mode) {
    throw std::logic_error(std::string(prefix) + "advance() is for step mode (params.step_mode)");
  }
  if (!(std::isfinite(dt_s) && dt_s >= 0.0)) {
    throw std::invalid_argument(std::string(prefix) + "advance: dt_s must be ≥ 0 and finite, got " +
                                std::to_string(dt_s));
  }
  const std::lock_guard lock(mutex_);
  advance_locked(dt_s);
}

SimulatedDeviceState SimulatedDevice::state() {
  const std::lock_guard lock(mutex_);
  advance_to_now_locked();
  SimulatedDeviceState s;
  s.counters = counters_;
  s.time_s = time_s_;
  s.position_m = x_m_;
  s.velocity_m_s = v_m_s_;
  s.current_A = current_A_;
  s.mode = mode_;
  s.watchdog_tripped = tripped_;
  s.counts = counts();
  return s;
}

void SimulatedDevice::inject_next_reply(ReplyFault fault) {
  const std::lock_guard lock(mutex_);
  injection_ = fault;
}

void SimulatedDevice::set_status(std::uint32_t bits) {
  const std::lock_guard lock(mutex_);
  status_ = bits;
}

void SimulatedDevice::run() noexcept {
  // Between frames the thread wakes often enough for the watchdog to act on
  // time in real-time mode; in step mode only frames and the stop wake it.
  const int wake_ms =
      params_.step_mode ? -1 : std::clamp(static_cast<int>(params_.watchdog_s * 250.0), 1, 10);
  pollfd fds[2] = {{fd_.get(), POLLIN, 0}, {stop_.get(), POLLIN, 0}};
  for (;;) {
    fds[0].fd = peer_closed_ ? -1 : fd_.get();  // a negative fd is not polled
    const int ready = ::poll(fds, 2, wake_ms);
    if (ready < 0 && errno != EINTR) return;
    if (ready > 0 && (fds[1].revents & POLLIN) != 0) return;
    if (ready > 0 && fds[0].revents != 0) receive();
    if (!params_.step_mode) {
      const std::lock_guard lock(mutex_);
      advance_to_now_locked();
    }
  }
}

void SimulatedDevice::receive() noexcept {
  const ssize_t got = ::read(fd_.get(), rx_.data() + rx_used_, rx_.size() - rx_used_);
  if (got == 0 || (got < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
    peer_closed_ = true;  // the node's end is gone: the watchdog will brake
    return;
  }
  if (got < 0) return;
  rx_used_ += static_cast<std::size_t>(got);
  std::size_t begin = 0;
  std::uint64_t garbage = 0, bad = 0;
  while (begin < rx_used_) {
    if (rx_[begin] != protocol::command_sync) {
      ++begin;
      ++garbage;
      continue;
    }
    if (rx_used_ - begin < protocol::command_size) break;  // the rest of the frame is to come
    protocol::CommandFrame frame;
    if (protocol::decode(rx_.data() + begin, protocol::command_size, frame) !=
        protocol::Decode::ok) {
      ++begin;  // not a frame after all: look for the next sync byte
      ++bad;
      continue;
    }
    handle(frame, garbage, bad);  // counted before its reply goes out
    garbage = bad = 0;
    begin += protocol::command_size;
  }
  std::memmove(rx_.data(), rx_.data() + begin, rx_used_ - begin);
  rx_used_ -= begin;
  const std::lock_guard lock(mutex_);
  counters_.garbage_bytes += garbage;
  counters_.bad_frames += bad;
}

void SimulatedDevice::handle(const protocol::CommandFrame& frame, std::uint64_t garbage,
                             std::uint64_t bad) noexcept {
  const std::lock_guard lock(mutex_);
  advance_to_now_locked();
  counters_.garbage_bytes += garbage;
  counters_.bad_frames += bad;
  ++counters_.commands;
  last_command_s_ = time_s_;
  protocol::ReplyFrame out;
  out.sequence = frame.sequence;
  out.counts = counts();
  out.current_mA = static_cast<std::int32_t>(std::lround(current_A_ * 1000.0));
  bool bad_mode = false;
  switch (frame.mode) {
    case static_cast<std::uint8_t>(Mode::active):
      if (!tripped_) {
        mode_ = Mode::active;
        current_A_ = std::clamp(frame.current_mA / 1000.0, -params_.current_limit_A,
                                params_.current_limit_A);
      }
      break;
    case static_cast<std::uint8_t>(Mode::off):
      tripped_ = false;
      mode_ = Mode::off;
      current_A_ = 0.0;
      break;
    default:
      bad_mode = frame.mode != static_cast<std::uint8_t>(Mode::brake);
      tripped_ = false;
      mode_ = Mode::brake;
      current_A_ = 0.0;
      break;
  }
  out.status = status_ | (tripped_ ? protocol::status_watchdog : 0u) |
               (bad_mode ? protocol::status_bad_mode : 0u);
  reply(out, std::exchange(injection_, ReplyFault::none));
}

void SimulatedDevice::reply(const protocol::ReplyFrame& frame, ReplyFault fault) noexcept {
  if (fault == ReplyFault::silent) return;
  protocol::ReplyFrame sent = frame;
  if (fault == ReplyFault::wrong_sequence) ++sent.sequence;
  std::array<std::uint8_t, protocol::reply_size> bytes;
  protocol::encode(sent, bytes);
  if (fault == ReplyFault::bad_crc) {
    bytes[protocol::reply_size - 2] ^= 0xFF;
    bytes[protocol::reply_size - 1] ^= 0xFF;
  }
  const std::size_t n = fault == ReplyFault::short_frame ? protocol::reply_size / 2 : bytes.size();
  // A reply the node's end cannot take (gone, or its buffer full) is lost,
  // as on a serial line.
  if (send_all(fd_.get(), socket_, bytes.data(), n)) ++counters_.replies;
}

void SimulatedDevice::advance_to_now_locked() noexcept {
  if (params_.step_mode) return;
  const std::int64_t now = now_ns();
  advance_locked(1e-9 * static_cast<double>(now - wall_ns_));
  wall_ns_ = now;
}

void SimulatedDevice::advance_locked(double dt_s) noexcept {
  if (!tripped_) {
    const double until_s = std::max(0.0, last_command_s_ + params_.watchdog_s - time_s_);
    if (until_s < dt_s) {
      integrate(until_s);
      time_s_ += until_s;
      dt_s -= until_s;
      tripped_ = true;
      mode_ = Mode::brake;
      current_A_ = 0.0;
    }
  }
  integrate(dt_s);
  time_s_ += dt_s;
}

void SimulatedDevice::integrate(double dt_s) noexcept {
  if (dt_s <= 0.0) return;
  // m v̇ = F − c v with F, c constant: v(t) = v₀ e^{−at} + (F/m) φ₁,
  // x(t) = x₀ + v₀ φ₁ + (F/m) φ₂, a = c/m.
  const double force_N = mode_ == Mode::active ? params_.kt_N_per_A * current_A_ : 0.0;
  const double c =
      params_.viscous_Ns_per_m + (mode_ == Mode::brake ? params_.brake_damping_Ns_per_m : 0.0);
  const double a = c / params_.mass_kg;
  double phi1 = 0.0, phi2 = 0.0;
  exponential_integrals(a, dt_s, phi1, phi2);
  const double acc = force_N / params_.mass_kg;
  x_m_ += v_m_s_ * phi1 + acc * phi2;
  v_m_s_ = v_m_s_ * std::exp(-a * dt_s) + acc * phi1;
}

std::int32_t SimulatedDevice::counts() const noexcept {
  constexpr double lo = std::numeric_limits<std::int32_t>::min();
  constexpr double hi = std::numeric_limits<std::int32_t>::max();
  return static_cast<std::int32_t>(std::clamp(std::floor(x_m_ * params_.counts_per_m), lo, hi));
}

}  // namespace teleop::drive::example
