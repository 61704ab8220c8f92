// Unit tests for teleop::record::RecordingQueue
// (record/include/teleop/record/recording_queue.hpp): order, the drained
// callback, close() and the realtime producer's drops.
#include "teleop/record/recording_queue.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

using teleop::record::RecordingQueue;

namespace {

using namespace std::chrono_literals;

// Polls `done` for up to 10 s.
template <typename Done>
bool eventually(Done done) {
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(100us);
  }
  return true;
}

std::vector<std::uint64_t> iota(std::uint64_t n) {
  std::vector<std::uint64_t> v(n);
  for (std::uint64_t i = 0; i < n; ++i) v[i] = i;
  return v;
}

}  // namespace

TEST(RecordingQueue, SlowWriterGetsEveryPushedSampleInOrder) {
  constexpr std::uint64_t kCount = 20000;
  std::vector<std::uint64_t> seen;
  seen.reserve(kCount);
  {
    RecordingQueue<std::uint64_t> q(64, [&](const std::uint64_t& v) {
      seen.push_back(v);
      if (v % 500 == 0) std::this_thread::sleep_for(200us);  // the producer fills the queue
    });
    for (std::uint64_t i = 0; i < kCount; ++i) q.push(i);
    q.close();
    EXPECT_EQ(q.dropped(), 0u);
  }
  EXPECT_EQ(seen, iota(kCount));
}

TEST(RecordingQueue, IdleWriterIsWokenForEachSampleOrOnceABatchIsQueued) {
  // A slow producer: the writer thread empties the queue and sleeps between
  // pushes. With wake_batch 1 it is woken for every sample; with a batch, at
  // most batch − 1 samples wait for it (until more come, or close()).
  for (const std::uint64_t batch : {std::uint64_t{1}, std::uint64_t{16}}) {
    SCOPED_TRACE("wake_batch " + std::to_string(batch));
    std::atomic<std::uint64_t> written{0};
    std::vector<std::uint64_t> seen;
    RecordingQueue<std::uint64_t> q(
        64,
        [&](const std::uint64_t& v) {
          seen.push_back(v);
          written.fetch_add(1);
        },
        {}, batch);
    for (std::uint64_t i = 0; i < 200; ++i) {
      q.push(i);
      ASSERT_TRUE(eventually([&] { return written.load() + batch - 1 >= i + 1; })) << "at " << i;
      if (i % 7 == 0) std::this_thread::sleep_for(1ms);  // let the writer fall asleep
    }
    q.close();
    EXPECT_EQ(seen, iota(200));
  }
}

TEST(RecordingQueue, DrainedRunsOnceTheQueueIsEmptyAfterWriting) {
  std::atomic<std::uint64_t> written{0};
  std::mutex m;
  std::vector<std::uint64_t> written_at_drained;
  RecordingQueue<std::uint64_t> q(
      128, [&](const std::uint64_t&) { written.fetch_add(1); },
      [&] {
        std::lock_guard<std::mutex> lock(m);
        written_at_drained.push_back(written.load());
      });
  const auto drained_calls = [&] {
    std::lock_guard<std::mutex> lock(m);
    return written_at_drained.size();
  };
  std::this_thread::sleep_for(5ms);
  EXPECT_EQ(drained_calls(), 0u) << "nothing written: nothing to report";
  for (std::uint64_t i = 0; i < 10; ++i) q.push(i);
  ASSERT_TRUE(eventually([&] { return drained_calls() >= 1; }));
  std::this_thread::sleep_for(5ms);
  for (std::uint64_t i = 0; i < 5; ++i) q.push(i);
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(m);
    return !written_at_drained.empty() && written_at_drained.back() == 15;
  }));
  q.close();
  std::lock_guard<std::mutex> lock(m);
  // Each call came after the queue was empty: the last one saw all 15, and
  // the first one at least the first sample.
  EXPECT_GE(written_at_drained.front(), 1u);
  EXPECT_EQ(written_at_drained.back(), 15u);
  for (std::size_t k = 1; k < written_at_drained.size(); ++k) {
    EXPECT_GT(written_at_drained[k], written_at_drained[k - 1]);
  }
}

TEST(RecordingQueue, CloseWritesEverythingQueuedThenDrains) {
  // A slow writer and a wake batch larger than what is pushed: close() alone
  // must get every sample written, and drained() after the last one.
  std::vector<std::uint64_t> seen;
  std::uint64_t drained_after = 0;
  RecordingQueue<std::uint64_t> q(
      256,
      [&](const std::uint64_t& v) {
        std::this_thread::sleep_for(20us);
        seen.push_back(v);
      },
      [&] { drained_after = seen.size(); }, 512);
  for (std::uint64_t i = 0; i < 200; ++i) q.push(i);
  q.close();
  EXPECT_EQ(seen, iota(200));
  EXPECT_EQ(drained_after, 200u);
  q.close();  // a second close is a no-op
}

TEST(RecordingQueue, TryPushDropsAndCountsWhenFull) {
  std::atomic<bool> open{false};
  std::vector<std::uint64_t> seen;
  RecordingQueue<std::uint64_t> q(4, [&](const std::uint64_t& v) {
    open.wait(false);  // the writer holds the first sample until the gate opens
    seen.push_back(v);
  });
  // The slot of the sample being written is freed only after write returns:
  // exactly four fit.
  int accepted = 0;
  for (std::uint64_t i = 0; i < 10; ++i) accepted += q.try_push(i) ? 1 : 0;
  EXPECT_EQ(accepted, 4);
  EXPECT_EQ(q.dropped(), 6u);
  open = true;
  open.notify_all();
  q.close();
  EXPECT_EQ(seen, iota(4));
  EXPECT_EQ(q.dropped(), 6u);
}
