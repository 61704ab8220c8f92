// Hands recording samples from a control loop to a writer thread, so that
// writing them out (a reliable DDS stream that blocks when its reader lags or
// packets are lost, or formatting and writing trace.csv) never stalls the
// loop. Single producer, single consumer, fixed capacity, no allocation after
// construction.
//
// Neither side takes a lock. A side with nothing to do announces that it is
// going to sleep, checks once more, and sleeps on a futex (std::atomic
// wait); the other side calls notify only when it sees that announcement. A
// push to a busy writer thus costs a slot copy, one seq_cst store and two
// loads; a push to a sleeping one adds a futex wake (a system call that does
// not block).
#pragma once

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <thread>
#include <vector>

namespace teleop::record {

template <typename T>
class RecordingQueue {
 public:
  using Write = std::function<void(const T&)>;
  using Drained = std::function<void()>;

  // `write` runs on the writer thread for every sample, in order. `drained`
  // (optional) runs there each time the thread has emptied the queue after
  // writing at least one sample, before it waits for more (e.g. to flush).
  // `wake_batch`: an idle writer thread is woken once this many samples are
  // queued (1: at the first; more: fewer wake-ups for a fast producer, at the
  // price of samples waiting until the batch is full or close()).
  RecordingQueue(std::size_t capacity, Write write, Drained drained = {},
                 std::size_t wake_batch = 1)
      : slots_(std::max<std::size_t>(capacity, 1)),
        write_(std::move(write)),
        drained_(std::move(drained)),
        wake_batch_(std::clamp<std::size_t>(wake_batch, 1, slots_.size())),
        resume_level_(slots_.size() - std::max<std::size_t>(slots_.size() / 2, 1)),
        thread_([this] { drain_loop(); }) {}
  ~RecordingQueue() { close(); }
  RecordingQueue(const RecordingQueue&) = delete;
  RecordingQueue& operator=(const RecordingQueue&) = delete;

  // Realtime producer: never waits; a full queue drops the sample (counted).
  bool try_push(const T& sample) noexcept {
    if (put(sample)) return true;
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }

  // Lockstep producer: waits for room (back-pressure, nothing lost). A full
  // queue puts the producer to sleep until half of it is free again.
  void push(const T& sample) noexcept {
    while (!put(sample)) {
      producer_idle_.sleep_unless([this] {
        return head_.load(std::memory_order_relaxed) - tail_.load(std::memory_order_seq_cst) <
               slots_.size();
      });
    }
  }

  // Writes out everything queued, then stops the writer thread. Called by the
  // producer (or after it has stopped pushing).
  void close() {
    if (closed_.exchange(true, std::memory_order_seq_cst)) return;
    writer_idle_.wake();
    if (thread_.joinable()) thread_.join();
  }

  std::uint64_t dropped() const noexcept { return dropped_.load(); }

 private:
  // One side's announcement that it sleeps until the other side wakes it.
  class Sleeper {
   public:
    // Announces, then sleeps unless `ready()` (which must read the other
    // side's index with seq_cst) already holds. Returns after wake() or when
    // ready; callers re-check their own condition.
    template <typename Ready>
    void sleep_unless(Ready ready) noexcept {
      asleep_.store(1, std::memory_order_seq_cst);
      if (ready()) {
        asleep_.store(0, std::memory_order_relaxed);
        return;
      }
      asleep_.wait(1, std::memory_order_seq_cst);
    }
    bool announced() const noexcept { return asleep_.load(std::memory_order_seq_cst) != 0; }
    void wake() noexcept {
      if (asleep_.exchange(0, std::memory_order_seq_cst) != 0) asleep_.notify_one();
    }

   private:
    std::atomic<std::uint32_t> asleep_{0};
  };

  bool put(const T& sample) noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= slots_.size()) return false;
    slots_[head % slots_.size()] = sample;
    head_.store(head + 1, std::memory_order_seq_cst);
    if (writer_idle_.announced() &&
        head + 1 - tail_.load(std::memory_order_relaxed) >= wake_batch_) {
      writer_idle_.wake();
    }
    return true;
  }

  void drain_loop() {
    // Off the control path: normal scheduling even in a SCHED_FIFO process.
    sched_param sp{};
    sp.sched_priority = 0;
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);
    std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    bool wrote = false;
    for (;;) {
      const bool closing = closed_.load(std::memory_order_seq_cst);
      const std::uint64_t head = head_.load(std::memory_order_seq_cst);
      if (tail == head) {
        if (wrote) {
          wrote = false;
          if (drained_) drained_();
          continue;  // more may have come in meanwhile
        }
        if (closing) return;
        writer_idle_.sleep_unless([&] {
          return head_.load(std::memory_order_seq_cst) != tail ||
                 closed_.load(std::memory_order_seq_cst);
        });
        continue;
      }
      while (tail != head) {
        write_(slots_[tail % slots_.size()]);
        ++tail;
        tail_.store(tail, std::memory_order_seq_cst);
        if (producer_idle_.announced() &&
            head_.load(std::memory_order_relaxed) - tail <= resume_level_) {
          producer_idle_.wake();
        }
      }
      wrote = true;
    }
  }

  // What each side writes sits on its own cache line.
  static constexpr std::size_t kLine = 64;

  std::vector<T> slots_;
  Write write_;
  Drained drained_;
  const std::size_t wake_batch_;
  const std::size_t resume_level_;  // a full producer is woken at this many queued
  alignas(kLine) std::atomic<std::uint64_t> head_{0};  // producer
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<bool> closed_{false};
  alignas(kLine) std::atomic<std::uint64_t> tail_{0};  // writer thread
  alignas(kLine) Sleeper writer_idle_;
  alignas(kLine) Sleeper producer_idle_;
  alignas(kLine) std::thread thread_;
};

}  // namespace teleop::record
