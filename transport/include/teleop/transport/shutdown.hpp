#pragma once
// Signal-driven shutdown that wakes waitsets immediately.
//
// Design (self-pipe): dds_set_guardcondition is not async-signal-safe, so the
// signal handler only (1) sets a lock-free atomic flag and (2) write()s one
// byte to a non-blocking pipe; both are async-signal-safe. A watcher thread
// blocks in read() on the pipe and triggers the GuardCondition from normal
// thread context, which wakes every WaitSet the guard is attached to. A loop
// can also just poll ShutdownSignal::requested() between waits.

#include <csignal>
#include <initializer_list>
#include <memory>

#include "teleop/transport/waitset.hpp"

namespace teleop::transport {

class ShutdownSignal {
 public:
  /// Installs handlers for `signals` (sigaction, SA_RESTART) that trigger
  /// `guard`, and starts the watcher thread. At most one instance may exist
  /// at a time (throws TransportError otherwise). Construction clears the
  /// requested() flag. The destructor restores the previous handlers and
  /// joins the thread.
  explicit ShutdownSignal(GuardCondition guard, std::initializer_list<int> signals = {SIGINT, SIGTERM});
  ~ShutdownSignal();
  ShutdownSignal(const ShutdownSignal&) = delete;
  ShutdownSignal& operator=(const ShutdownSignal&) = delete;

  /// True once a handled signal arrived or request() was called.
  /// Async-signal-safe.
  [[nodiscard]] static bool requested() noexcept;
  /// Same effect as receiving a handled signal (sets the flag; triggers the
  /// guard via the watcher when an instance exists). Async-signal-safe, so it
  /// may be called from the caller's own signal handlers too.
  static void request() noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace teleop::transport
