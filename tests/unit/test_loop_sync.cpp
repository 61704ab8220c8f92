// process::LoopSync: the main thread's sleep and the listener's wake-ups.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <thread>

#include "teleop/process/loop_sync.hpp"

namespace tp = teleop::process;
using namespace std::chrono_literals;

namespace {

constexpr std::int64_t kMs = 1'000'000;

// Runs `listener` on another thread `after` into the main thread's sleep
// until now + `sleep_ms`; returns how long the sleep lasted (ns).
template <class Listener>
std::int64_t sleep_with(tp::LoopSync& sync, std::int64_t sleep_ms, std::chrono::milliseconds after,
                        Listener listener) {
  tp::LoopSync::Lock lk = sync.lock();
  std::thread other([&] {
    std::this_thread::sleep_for(after);
    const tp::LoopSync::Lock l = sync.lock();
    listener();
  });
  const std::int64_t start = tp::monotonic_ns();
  sync.sleep_until(lk, start + sleep_ms * kMs);
  const std::int64_t slept = tp::monotonic_ns() - start;
  lk.unlock();
  other.join();
  return slept;
}

}  // namespace

TEST(LoopSync, SleepsUntilTheDeadlineWhenNobodyWakesIt) {
  tp::LoopSync sync;
  tp::LoopSync::Lock lk = sync.lock();
  const std::int64_t start = tp::monotonic_ns();
  sync.sleep_until(lk, start + 30 * kMs);
  EXPECT_GE(tp::monotonic_ns() - start, 30 * kMs);
  // A deadline in the past returns at once.
  const std::int64_t t = tp::monotonic_ns();
  sync.sleep_until(lk, t - kMs);
  EXPECT_LT(tp::monotonic_ns() - t, 20 * kMs);
}

TEST(LoopSync, WakeEndsTheSleep) {
  tp::LoopSync sync;
  const std::int64_t slept = sleep_with(sync, 5000, 20ms, [&] { sync.wake(); });
  EXPECT_GE(slept, 15 * kMs);
  EXPECT_LT(slept, 2000 * kMs);
}

TEST(LoopSync, AnEarlierDeadlineWakesALaterOneDoesNot) {
  tp::LoopSync sync;
  // The main thread sleeps 5 s; a listener needs it within 10 ms: woken.
  std::int64_t slept =
      sleep_with(sync, 5000, 20ms, [&] { sync.need_by(tp::monotonic_ns() + 10 * kMs, 0); });
  EXPECT_LT(slept, 2000 * kMs);
  // The main thread sleeps 300 ms; a listener needs it by 1 s: not woken.
  slept = sleep_with(sync, 300, 20ms, [&] { sync.need_by(tp::monotonic_ns() + 1000 * kMs, 0); });
  EXPECT_GE(slept, 300 * kMs);
  // Earlier, but within the slack the listener allows: not woken either.
  slept =
      sleep_with(sync, 300, 20ms, [&] { sync.need_by(tp::monotonic_ns() + 200 * kMs, 200 * kMs); });
  EXPECT_GE(slept, 300 * kMs);
}

TEST(LoopSync, TheLockedCallbackRunsTheServiceUntilStop) {
  tp::LoopSync sync;
  int runs = 0;
  const auto service = [&] { ++runs; };
  const std::function<void()> callback = sync.locked(service);
  callback();
  EXPECT_EQ(runs, 1);
  tp::LoopSync::Lock lk = sync.lock();
  sync.stop(lk);
  EXPECT_FALSE(lk.owns_lock());
  callback();  // a listener after stop(): takes the lock, does nothing
  EXPECT_EQ(runs, 1);
}

TEST(LoopSync, WithoutADeadlineTheNextIsExpectedOnePeriodAfterTheLast) {
  tp::LoopSync sync;
  tp::LoopSync::Lock lk = sync.lock();
  // No deadline seen yet: the housekeeping interval (50 ms).
  std::int64_t start = tp::monotonic_ns();
  sync.sleep_towards(lk, 0, 20 * kMs);
  EXPECT_GE(tp::monotonic_ns() - start, 50 * kMs);
  // A deadline 10 ms ahead, then none: the next sleep ends one 20 ms period
  // after that deadline, not at the 50 ms housekeeping interval.
  const std::int64_t deadline = tp::monotonic_ns() + 10 * kMs;
  sync.sleep_towards(lk, deadline, 20 * kMs);
  EXPECT_GE(tp::monotonic_ns(), deadline);
  sync.sleep_towards(lk, 0, 20 * kMs);
  const std::int64_t woke = tp::monotonic_ns();
  EXPECT_GE(woke, deadline + 20 * kMs);
  EXPECT_LT(woke, deadline + 45 * kMs);
}
