// What happened on the per-sample path, for the main thread to log.
//
// The loops run their per-sample work on the DDS receive thread, where a log
// line (a formatted write to stderr) would sit on the tick's path. They
// record an Event here instead: a fixed-size ring, no allocation, filled and
// drained under the loop's lock (LoopSync). The main thread drains it every
// wake-up and logs each kind at most a few times per second (EventLogger in
// service.hpp), with the count of what it left out.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace teleop::process {

enum class EventKind : std::uint8_t {
  mode_change,  // node: `from` → `to` (NodeMode), value = command age (s), flag = HOLD requested
  joined_in_hold,     // node: its first sensor sample was of tick > 0 (a restart): HOLD
  joined_reengaging,  // coordinator: its first states were of tick > 0: re-engaging
  hold_began,         // coordinator: `who`'s state is `value` seconds old: system HOLD
  reengaged,          // coordinator: every node fresh again
  went_safe,          // plant: manipulator `who`'s node sent SAFE: zero current
  write_failed,       // any: a write of stream `who` (StreamId) failed with DDS code `code`
  request,   // coordinator: operator request `who` (low bits of its id) accepted (flag) for `tick`
  braking,   // node: a slave's silent HOLD reached its brake stage; value = command age (s)
  singular,  // coordinator: J(q) singular or a map undefined from `tick` on: HOLD (once per
             // episode)
  drive_fault,  // node with a polled drive: the reading carried fault bits `code`: braking
};
inline constexpr std::size_t kEventKinds = 11;

// The streams a write_failed event names.
enum class StreamId : std::uint32_t { sensor, state, command, actuation };
const char* to_string(StreamId stream) noexcept;

struct Event {
  EventKind kind = EventKind::mode_change;
  std::uint64_t tick = 0;
  std::uint32_t who = 0;  // manipulator index, or StreamId for write_failed
  std::uint8_t from = 0;
  std::uint8_t to = 0;
  bool flag = false;
  std::int32_t code = 0;
  double value = 0.0;
};

class EventLog {
 public:
  static constexpr std::size_t kCapacity = 64;

  // Keeps the event, or counts it as lost when kCapacity are waiting.
  void push(const Event& e) noexcept {
    ++counts_[static_cast<std::size_t>(e.kind)];
    if (size_ == kCapacity) {
      ++lost_;
      return;
    }
    ring_[(head_ + size_) % kCapacity] = e;
    ++size_;
  }

  // Calls f(event) for each waiting event, oldest first, and empties the log.
  template <typename F>
  void drain(F&& f) {
    while (size_ > 0) {
      const Event e = ring_[head_];
      head_ = (head_ + 1) % kCapacity;
      --size_;
      f(e);
    }
  }

  std::size_t waiting() const noexcept { return size_; }
  std::uint64_t lost() const noexcept { return lost_; }
  // Every event of this kind pushed so far (lost ones included).
  std::uint64_t count(EventKind kind) const noexcept {
    return counts_[static_cast<std::size_t>(kind)];
  }

 private:
  std::array<Event, kCapacity> ring_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  std::uint64_t lost_ = 0;
  std::array<std::uint64_t, kEventKinds> counts_{};
};

}  // namespace teleop::process
