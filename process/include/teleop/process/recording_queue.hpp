// Hands recording samples from a control loop to a writer thread, so that
// a reliable recording stream (which blocks when its reader lags or packets
// are lost) never stalls the loop. Single producer, single consumer, fixed
// capacity, no allocation after construction.
#pragma once

#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <thread>
#include <vector>

namespace teleop::process {

template <typename T>
class RecordingQueue {
 public:
  // `write` runs on the writer thread for every sample, in order.
  RecordingQueue(std::size_t capacity, std::function<void(const T&)> write)
      : slots_(capacity), write_(std::move(write)), thread_([this] { drain_loop(); }) {}
  ~RecordingQueue() { close(); }
  RecordingQueue(const RecordingQueue&) = delete;
  RecordingQueue& operator=(const RecordingQueue&) = delete;

  // Realtime producer: never waits; a full queue drops the sample (counted).
  bool try_push(const T& sample) noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= slots_.size()) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    slots_[head % slots_.size()] = sample;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // Lockstep producer: waits for room (back-pressure, nothing lost).
  void push(const T& sample) noexcept {
    while (!try_push_no_count(sample)) std::this_thread::sleep_for(std::chrono::microseconds(50));
  }

  // Writes out everything queued, then stops the writer thread.
  void close() {
    if (closed_.exchange(true)) return;
    if (thread_.joinable()) thread_.join();
  }

  std::uint64_t dropped() const noexcept { return dropped_.load(); }

 private:
  bool try_push_no_count(const T& sample) noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= slots_.size()) return false;
    slots_[head % slots_.size()] = sample;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  void drain_loop() {
    // Off the control path: normal scheduling even in a SCHED_FIFO process.
    sched_param sp{};
    sp.sched_priority = 0;
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);
    for (;;) {
      const bool closing = closed_.load(std::memory_order_acquire);
      const std::uint64_t head = head_.load(std::memory_order_acquire);
      std::uint64_t tail = tail_.load(std::memory_order_relaxed);
      if (tail == head) {
        if (closing) return;
        std::this_thread::sleep_for(std::chrono::microseconds(500));
        continue;
      }
      while (tail != head) {
        write_(slots_[tail % slots_.size()]);
        ++tail;
        tail_.store(tail, std::memory_order_release);
      }
    }
  }

  std::vector<T> slots_;
  std::function<void(const T&)> write_;
  std::atomic<std::uint64_t> head_{0};
  std::atomic<std::uint64_t> tail_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<bool> closed_{false};
  std::thread thread_;
};

}  // namespace teleop::process
