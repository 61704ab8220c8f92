// The model side of teleop_link, the bridge between the coordinator's DDS
// domain (site A) and the far site's (site B): what each sample that
// reaches the bridge becomes, without DDS, clocks or threads (the adapter in
// tools/teleop_link supplies the samples, the time and the writers).
//
// What crosses (control/link.hpp gives every sample's fate from (seed, way,
// stream, tick) alone):
//  - a remote manipulator i's ManipulatorState, B → A, way to_coordinator,
//    stream i; its AccelerationCommand, A → B, way from_coordinator, stream i;
//  - every Heartbeat, both ways (each site's processes see the other's);
//  - PlantTruth, B → A, at once, of every manipulator site B simulates: the
//    observer's recording channel, not the system's, so the link's model
//    never touches it.
// A state or command of a manipulator on the coordinator's site is not the
// link's: counted not_crossing and never forwarded.
//
// Lockstep: deliveries by ticks, exactly as the in-process run's Link
// (process/src/inprocess.cpp). The state of tick k is pushed into its
// stream's LinkQueue with fate(way, i, k) and take(k) says what arrives for
// tick k: one sample goes out per tick per stream, re-stamped with tick k,
// link.delivered and link.sent_tick, the delivered sample's payload or, when
// none arrived, zeros. A sample of a tick other than the stream's next one
// is rejected (it would break the determinism). Heartbeats cross at once.
//
// Realtime: delays on the clock. A sample of tick k (a heartbeat: the count
// of its stream's heartbeats so far) received at t is lost, or released at
// t + fate.delay_s exactly (not rounded to ticks), unchanged. Each stream
// holds its samples in a bounded DelayLine; at release a sample not newer
// than one already forwarded on its stream is dropped as late.
//
// Real-time contract: everything after construction is noexcept and
// allocates nothing (the queues, the heartbeat tables and the histograms
// are sized at construction). Not thread-safe: the adapter serialises the
// calls.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "teleop/control/link.hpp"
#include "teleop/process/common.hpp"
#include "teleop/process/histogram.hpp"
#include "teleop/transport/types.hpp"

namespace teleop::process {

// What happened to a sample at the bridge (one of each per stream in
// BridgeCounters).
struct BridgeCounters {
  std::uint64_t received = 0;
  std::uint64_t lost = 0;          // the link's fate
  std::uint64_t late = 0;          // realtime: released after a newer one of its stream
  std::uint64_t dropped_full = 0;  // realtime: the oldest, when its queue was full
  std::uint64_t forwarded = 0;
  std::uint64_t not_crossing = 0;  // its manipulator is on the coordinator's site
  std::uint64_t rejected = 0;      // lockstep: not the next tick; or no room for the stream
  nlohmann::json to_json() const;
};

// What the adapter does with a sample it handed to the bridge.
enum class Crossing : std::uint8_t {
  forward,       // write it (the sample given back) now
  queued,        // realtime: held until its release (LinkBridge::pop_due)
  lost,          // the link lost it
  not_crossing,  // not the link's: skip
  rejected,      // skip, and say so
};

// Realtime: the samples of one stream on their way, in receipt order, each
// released at receipt + its fate's delay_s. Capacity fixed at construction;
// when full, the oldest is dropped.
template <typename T>
class DelayLine {
 public:
  explicit DelayLine(std::size_t capacity) : slots_(capacity) {}

  // Sample of `tick` received at `now_ns`, with its fate.
  Crossing receive(const T& sample, std::uint64_t tick, const control::LinkFate& fate,
                   std::int64_t now_ns) noexcept;
  // The earliest release planned (max when empty), ns on the caller's clock.
  std::int64_t next_release_ns() const noexcept { return next_release_; }
  // The sample released soonest if its release is due at `now_ns` (the
  // actual write time): true with it in `out`; a due one not newer than
  // what was forwarded is dropped (late) and the next one looked at.
  bool pop(std::int64_t now_ns, T& out) noexcept;
  bool empty() const noexcept { return count_ == 0; }

  BridgeCounters counters;
  Histogram hold_ns;      // release (actual) − receipt of the forwarded samples
  Histogram lateness_ns;  // actual release − planned release

 private:
  struct Slot {
    T sample{};
    std::uint64_t tick = 0;
    std::int64_t received_ns = 0;
    std::int64_t release_ns = 0;
  };
  void erase(std::size_t index) noexcept;
  void rescan() noexcept;

  std::vector<Slot> slots_;  // [0, count_) in receipt order
  std::size_t count_ = 0;
  std::int64_t next_release_ = std::numeric_limits<std::int64_t>::max();
  std::size_t next_index_ = 0;
  std::optional<std::uint64_t> newest_forwarded_;
};

// Lockstep: one remote manipulator's stream (T: msg::ManipulatorState or
// msg::AccelerationCommand), its ticks in order from 0.
template <typename T>
class LockstepStream {
 public:
  LockstepStream(const control::LinkConfig& config, control::LinkWay way, std::uint32_t stream)
      : config_(&config), way_(way), stream_(stream), queue_(control::max_delay_ticks(config)) {}

  // The sample of tick k = in.tick: forward with `out` the sample for tick
  // k (link.delivered, link.sent_tick; the payload of what arrived, or
  // zeros), or rejected when k is not the next tick.
  Crossing on_sample(const T& in, T& out) noexcept;
  std::uint64_t next_tick() const noexcept { return next_; }
  const control::LinkQueue<T>& queue() const noexcept { return queue_; }

  BridgeCounters counters;

 private:
  const control::LinkConfig* config_;
  control::LinkWay way_;
  std::uint32_t stream_;
  control::LinkQueue<T> queue_;
  std::uint64_t next_ = 0;
};

// One released sample (realtime) for the adapter to write.
struct Released {
  enum class Kind : std::uint8_t { state, command, heartbeat, heartbeat_gone };
  Kind kind = Kind::state;
  control::LinkWay way = control::to_coordinator;  // the way it crosses
  msg::ManipulatorState state{};                   // kind state
  msg::AccelerationCommand command{};              // kind command
  msg::Heartbeat heartbeat{};  // kind heartbeat; heartbeat_gone: its key (role, instance)
};

class LinkBridge {
 public:
  // Heartbeat streams per way: one per (role, instance) seen, stream
  // kHeartbeatStream0 + its index (beyond manipulator indices).
  static constexpr std::size_t kHeartbeatStreams = 16;
  static constexpr std::uint32_t kHeartbeatStream0 = 64;
  // Realtime queue capacity beyond max_delay_ticks (in samples): a burst of
  // receipts (a DDS batch, a scheduling hiccup) on top of the delay.
  // 16 at 1 kHz: the forwarding thread may fall 16 ms behind before the
  // queue drops anything.
  static constexpr std::size_t kQueueMargin = 16;
  // The highest heartbeat rate the heartbeat queues are sized for (Hz): the
  // processes beat at 10 Hz running, a little faster while they start.
  static constexpr double kHeartbeatRateHz = 100.0;

  // The link's model (scenario::link_config) and which manipulators are
  // on the far site (LinkSpec::remote); lockstep or realtime.
  LinkBridge(const control::LinkConfig& config, std::vector<bool> remote, Mode mode);

  // B → A: a state. Lockstep: forward `out` or rejected; realtime: queued
  // or lost. Either: not_crossing for a manipulator beside the coordinator,
  // rejected for one not in the scenario.
  Crossing state(const msg::ManipulatorState& in, std::int64_t now_ns,
                 msg::ManipulatorState& out) noexcept;
  // A → B: a command, the same way.
  Crossing command(const msg::AccelerationCommand& in, std::int64_t now_ns,
                   msg::AccelerationCommand& out) noexcept;
  // A heartbeat crossing `way` (to_coordinator: from B). Lockstep: forward
  // (unchanged); realtime: queued or lost; rejected when the way's table
  // of peers is full.
  Crossing heartbeat(control::LinkWay way, const msg::Heartbeat& hb, std::int64_t now_ns) noexcept;
  // The peer (role, instance) on the sending side of `way` is gone (its
  // instance has no writer). Returns true when the adapter is to pass that
  // on now (lockstep); realtime passes it on (pop_due: heartbeat_gone) once
  // the peer's queued heartbeats are out.
  bool heartbeat_gone(control::LinkWay way, std::uint8_t role, std::uint32_t instance) noexcept;
  // B → A: a truth: forward (rejected: a manipulator not in the scenario).
  Crossing truth(const msg::PlantTruth& in) noexcept;

  // Realtime: the earliest planned release of any stream (max: none).
  std::int64_t next_release_ns() const noexcept;
  // Realtime: one sample (or a peer gone) due by `now_ns`, the actual write
  // time; false when none is due.
  bool pop_due(std::int64_t now_ns, Released& out) noexcept;
  // Realtime: a state or command is still on its way (heartbeats aside).
  bool samples_in_flight() const noexcept;

  // Whether a heartbeat has come from the sending side of `way`.
  bool heard(control::LinkWay way) const noexcept { return hb_[way].used > 0; }
  // Every peer heard from (either side) has reported done or failed, or
  // is gone; false before any.
  bool peers_finished() const noexcept;

  Mode mode() const noexcept { return mode_; }
  const control::LinkConfig& config() const noexcept { return config_; }
  bool remote(std::size_t i) const noexcept { return i < remote_.size() && remote_[i]; }
  // Per stream and way: counters, and the hold times (realtime) or the
  // link queue's figures (lockstep).
  nlohmann::json figures() const;
  // The counters summed over every stream of each kind ("state",
  // "command", "heartbeat", "truth").
  nlohmann::json totals() const;
  // What a rejected lockstep sample should have been: the stream's next tick.
  std::uint64_t expected_tick(control::LinkWay way, std::size_t i) const noexcept;

 private:
  // A sample of a manipulator outside the scenario: counted, rejected.
  Crossing unknown(control::LinkWay way) noexcept;
  struct Manipulator {
    std::optional<LockstepStream<msg::ManipulatorState>> lockstep_state;
    std::optional<LockstepStream<msg::AccelerationCommand>> lockstep_command;
    std::optional<DelayLine<msg::ManipulatorState>> realtime_state;
    std::optional<DelayLine<msg::AccelerationCommand>> realtime_command;
    // A manipulator beside the coordinator: what came anyway (not_crossing).
    BridgeCounters state_local;
    BridgeCounters command_local;
    BridgeCounters truth;
  };
  struct Peer {
    std::uint8_t role = 0;
    std::uint32_t instance = 0;
    std::uint8_t state = 0;  // the newest heartbeat's PeerState
    bool gone = false;
    bool gone_pending = false;  // realtime: to pass on once the queue is empty
    std::uint64_t count = 0;    // heartbeats so far: the fate's tick
    std::optional<DelayLine<msg::Heartbeat>> line;
    BridgeCounters counters;  // lockstep (realtime: the line's)
  };
  struct PeerTable {
    std::array<Peer, kHeartbeatStreams> peers;
    std::size_t used = 0;
    BridgeCounters overflow;  // heartbeats of peers beyond the table
  };
  Peer* find_peer(control::LinkWay way, std::uint8_t role, std::uint32_t instance,
                  bool add) noexcept;
  bool pop_heartbeat(std::int64_t now_ns, Released& out) noexcept;

  control::LinkConfig config_;
  std::vector<bool> remote_;
  Mode mode_;
  std::vector<Manipulator> m_;
  std::array<PeerTable, 2> hb_;
  std::array<BridgeCounters, 2> unknown_;  // per way: a manipulator not in the scenario
};

// When a realtime sample received at `received_ns` with this fate is
// released: receipt + fate.delay_s, rounded to the nanosecond (not to ticks).
inline std::int64_t release_ns(std::int64_t received_ns, const control::LinkFate& fate) noexcept {
  return received_ns + static_cast<std::int64_t>(std::llround(fate.delay_s * 1e9));
}

}  // namespace teleop::process
