#include "teleop/launch/stop_signals.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <stdexcept>
#include <string>
#include <system_error>

namespace teleop::launch {
namespace {

// Touched from the signal handler: lock-free atomics only.
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
std::atomic<int> g_write_fd{-1};
std::atomic<bool> g_installed{false};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "signal-handler state must be lock-free");

// Async-signal-safe: write(2) to the non-blocking pipe, errno preserved. A
// full pipe already holds a wake-up.
void write_wake_byte(int fd) noexcept {
  if (fd < 0) return;
  const int saved = errno;
  const char byte = 1;
  (void)!::write(fd, &byte, 1);
  errno = saved;
}

void notify(int sig) noexcept {
  if (sig != 0) g_signal.store(sig);
  g_stop.store(true);
  write_wake_byte(g_write_fd.load());
}

extern "C" void teleop_on_stop_signal(int sig) { notify(sig); }

[[noreturn]] void fail(const std::string& call) {
  throw std::system_error(errno, std::generic_category(), "stop signals: " + call);
}

}  // namespace

StopSignals::StopSignals(std::initializer_list<int> signals) {
  if (g_installed.exchange(true)) {
    throw std::logic_error("stop signals: only one StopSignals may exist at a time");
  }
  try {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) fail("pipe2");
    read_fd_ = fds[0];
    write_fd_ = fds[1];
    if (::fcntl(write_fd_, F_SETFL, O_NONBLOCK) != 0) fail("fcntl");
    g_signal.store(0);
    g_stop.store(false);
    g_write_fd.store(write_fd_);
    for (const int sig : signals) {
      struct sigaction sa {};
      sa.sa_handler = teleop_on_stop_signal;
      sigemptyset(&sa.sa_mask);
      sa.sa_flags = SA_RESTART;
      struct sigaction old {};
      if (::sigaction(sig, &sa, &old) != 0) fail("sigaction(" + std::to_string(sig) + ")");
      previous_.emplace_back(sig, old);
    }
  } catch (...) {
    restore();
    throw;
  }
}

StopSignals::~StopSignals() { restore(); }

void StopSignals::restore() noexcept {
  for (auto& [sig, old] : previous_) (void)::sigaction(sig, &old, nullptr);
  previous_.clear();
  g_write_fd.store(-1);
  if (read_fd_ >= 0) ::close(read_fd_);
  if (write_fd_ >= 0) ::close(write_fd_);
  read_fd_ = write_fd_ = -1;
  g_installed.store(false);
}

void StopSignals::wake() const noexcept { write_wake_byte(write_fd_); }

bool stop_requested() noexcept { return g_stop.load(); }
void request_stop() noexcept { notify(0); }
int stop_signal() noexcept { return g_signal.load(); }
const std::atomic<bool>& stop_flag() noexcept { return g_stop; }

const std::atomic<bool>& install_stop_signals() {
  static const StopSignals signals;
  return g_stop;
}

}  // namespace teleop::launch
