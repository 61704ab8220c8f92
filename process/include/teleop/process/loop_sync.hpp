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
#include <algorithm>
#include <cstdint>
#include <functional>
#include <limits>
#include <mutex>

#include "teleop/process/common.hpp"

namespace teleop::process {

class LoopSync {
 public:
  using Lock = std::unique_lock<std::mutex>;

  [[nodiscard]] Lock lock() { return Lock(mutex_); }

  // The listener callback for `service` (the per-sample work): takes the
  // lock and runs it, unless stop() was called.
  template <typename Service>
  [[nodiscard]] std::function<void()> locked(Service& service) {
    return [this, &service] {
      const Lock lk = lock();
      if (!stopped_) service();
    };
  }

  // Main thread, holding `lk`: no listener runs `service` any more; unlocks
  // (so that the listeners can then be removed without a deadlock).
  void stop(Lock& lk) {
    stopped_ = true;
    lk.unlock();
  }

  // Main thread, holding `lk`: sleeps until `deadline_ns` when there is one
  // (> 0: a realtime fallback is due then), else, given the run's period
  // (realtime), until one period after the last deadline — the next one is
  // expected at the same phase — and in any case at most 50 ms (the
  // housekeeping interval).
  void sleep_towards(Lock& lk, std::int64_t deadline_ns, std::int64_t period_ns) {
    const std::int64_t now = monotonic_ns();
    std::int64_t until = now + kHousekeepingNs;
    if (deadline_ns > 0) {
      until = deadline_ns;
      expected_ = deadline_ns;
    } else if (period_ns > 0 && expected_ > 0) {
      while (expected_ <= now) expected_ += period_ns;
      until = std::min(until, expected_);
    }
    sleep_until(lk, until);
  }

  // Main thread, holding `lk`: sleeps until `until_ns` (CLOCK_MONOTONIC),
  // or until a listener calls wake() / need_by() with an earlier deadline.
  void sleep_until(Lock& lk, std::int64_t until_ns) {
    woken_ = false;
    sleeping_until_ = until_ns;
    const auto deadline = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(until_ns));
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
  static constexpr std::int64_t kHousekeepingNs = 50'000'000;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::int64_t sleeping_until_ = kAwake;
  bool woken_ = false;
  bool stopped_ = false;
  std::int64_t expected_ = 0;  // the predicted next deadline (sleep_towards)
};

}  // namespace teleop::process
