// The project's one stop-signal path (SIGINT, SIGTERM): every program that
// stops on a signal — the tools, and the processes through
// transport::ShutdownSignal, which adds the DDS wake-up — installs its
// handlers here. No DDS, no threads.
//
// The handler only does what is async-signal-safe: it stores the signal's
// number and the stop flag (lock-free atomics) and write()s one byte to a
// non-blocking self-pipe. A loop polls stop_requested() (or the flag) between
// waits; a thread that must wake at once blocks on StopSignals::wake_fd().
// Handlers are installed with SA_RESTART, so a signal does not make other
// threads' blocking reads and writes fail with EINTR; poll(2) and the like
// are interrupted all the same (they are never restarted).
#pragma once

#include <atomic>
#include <csignal>
#include <initializer_list>
#include <utility>
#include <vector>

namespace teleop::launch {

// Installs the stop handler for `signals` while it lives. At most one may
// exist at a time (the constructor throws std::logic_error otherwise);
// construction clears the stop flag and the signal number, the destructor
// restores the handlers that were there before. Throws std::system_error
// when the pipe or a handler cannot be set up (nothing stays installed).
class StopSignals {
 public:
  explicit StopSignals(std::initializer_list<int> signals = {SIGINT, SIGTERM});
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  // The self-pipe's read end (blocking): one byte arrives for every stop
  // request, and for every wake(). Valid while this object lives.
  int wake_fd() const noexcept { return read_fd_; }
  // Makes wake_fd() readable without requesting a stop: ends the wait of a
  // thread blocked on it. Async-signal-safe.
  void wake() const noexcept;

 private:
  void restore() noexcept;

  int read_fd_ = -1;
  int write_fd_ = -1;
  std::vector<std::pair<int, struct sigaction>> previous_;
};

// True once a handled signal arrived or request_stop() was called.
// Async-signal-safe.
bool stop_requested() noexcept;
// Same effect as a handled signal (the signal number stays 0).
// Async-signal-safe, so the caller's own handlers may call it too.
void request_stop() noexcept;
// The signal that requested the stop (0 if none, or request_stop()).
int stop_signal() noexcept;
// The flag itself, for code that takes a const std::atomic<bool>* to watch.
const std::atomic<bool>& stop_flag() noexcept;

// The tools' entry: a StopSignals for SIGINT and SIGTERM kept for the rest
// of the program (installed on the first call; later calls return the same
// flag). Returns stop_flag().
const std::atomic<bool>& install_stop_signals();

}  // namespace teleop::launch
