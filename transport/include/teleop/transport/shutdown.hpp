#pragma once
// Signal-driven shutdown that wakes waitsets immediately.
//
// The signal handling itself (handler, flag, the signal's number, the
// self-pipe) is the project's one stop-signal path, launch::StopSignals
// (launch/stop_signals.hpp, no DDS). This adds the DDS wake-up on top:
// dds_set_guardcondition is not async-signal-safe, so a watcher thread blocks
// on the stop self-pipe and triggers the GuardCondition from normal thread
// context, which wakes every WaitSet the guard is attached to. A loop can
// also just poll ShutdownSignal::requested() between waits.

#include <csignal>
#include <initializer_list>
#include <memory>

#include "teleop/transport/waitset.hpp"

namespace teleop::transport {

class ShutdownSignal {
 public:
  /// Installs the stop handlers for `signals` (launch::StopSignals,
  /// SA_RESTART) and starts the watcher thread that triggers `guard`. At most
  /// one instance (and no other launch::StopSignals) may exist at a time
  /// (throws TransportError otherwise). Construction clears the requested()
  /// flag. The destructor joins the thread and restores the previous handlers.
  explicit ShutdownSignal(GuardCondition guard,
                          std::initializer_list<int> signals = {SIGINT, SIGTERM});
  ~ShutdownSignal();
  ShutdownSignal(const ShutdownSignal&) = delete;
  ShutdownSignal& operator=(const ShutdownSignal&) = delete;

  /// True once a handled signal arrived or request() was called
  /// (launch::stop_requested()). Async-signal-safe.
  [[nodiscard]] static bool requested() noexcept;
  /// Same effect as receiving a handled signal (launch::request_stop(): sets
  /// the flag; triggers the guard via the watcher when an instance exists).
  /// Async-signal-safe, so it may be called from the caller's own signal
  /// handlers too.
  static void request() noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace teleop::transport
