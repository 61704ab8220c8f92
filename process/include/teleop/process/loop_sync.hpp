// How a process loop splits its work between two threads.
//
// The per-sample work (take, step, write) runs in DataListeners on the DDS
// receive thread, so a hop between processes costs one thread hand-off.
// The timed work (heartbeats, stall checks, the realtime fallbacks when an
// input does not come in time, Ctrl-C) runs on the main thread, which
// sleeps between deadlines. One mutex serialises the two; the main thread
// holds it whenever it is not asleep.
//
// The listener wakes the main thread only when it has set a deadline
// earlier than the one the main thread sleeps towards (by more than the
// slack the caller allows), or when the run is over. In a steady realtime
// run the main thread predicts the next deadline and wakes once per tick,
// off the sensor-to-actuation path.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <limits>
#include <mutex>

#include "teleop/process/common.hpp"

namespace teleop::process {

class LoopSync {
 public:
  using Lock = std::unique_lock<std::mutex>;

  [[nodiscard]] Lock lock() { return Lock(mutex_); }

  // Main thread, holding `lk`: sleeps until `until_ns` (CLOCK_MONOTONIC),
  // or until a listener calls wake() / need_by() with an earlier deadline.
  void sleep_until(Lock& lk, std::int64_t until_ns) {
    woken_ = false;
    sleeping_until_ = until_ns;
    const auto deadline =
        std::chrono::steady_clock::time_point(std::chrono::nanoseconds(until_ns));
    while (!woken_ && monotonic_ns() < until_ns) cv_.wait_until(lk, deadline);
    sleeping_until_ = kAwake;
  }

  // Listener, holding the lock: the main thread must act by `deadline_ns`;
  // waking it up to `slack_ns` late is acceptable.
  void need_by(std::int64_t deadline_ns, std::int64_t slack_ns) noexcept {
    if (sleeping_until_ != kAwake && deadline_ns + slack_ns < sleeping_until_) wake();
  }

  // Listener, holding the lock: wake the main thread now.
  void wake() noexcept {
    woken_ = true;
    cv_.notify_one();
  }

 private:
  static constexpr std::int64_t kAwake = std::numeric_limits<std::int64_t>::min();
  std::mutex mutex_;
  std::condition_variable cv_;
  std::int64_t sleeping_until_ = kAwake;
  bool woken_ = false;
};

}  // namespace teleop::process
