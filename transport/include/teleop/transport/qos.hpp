#pragma once
// Named QoS profiles. Each builds a complete, explicit QoS (Cyclone's defaults
// are mixed: readers/topics best-effort, writers reliable), so pass the SAME
// Qos to the topic, its readers and its writers: Topic remembers its Qos and
// Reader/Writer use it unless given another one.
//
// Request-vs-offered rules that matter here: reliability, durability,
// deadline, liveliness, destination order and ownership KIND must be
// compatible between writer and reader, or they never match (no error, just
// no data). Ownership STRENGTH only matters on writers.

#include <chrono>
#include <cstdint>

struct dds_qos;  // = dds_qos_t, see dds/ddsc/dds_public_qosdefs.h

namespace teleop::transport {

/// RAII owner of a dds_qos_t. Copyable (deep copy), movable.
class Qos {
 public:
  Qos();  // empty QoS: everything at Cyclone's defaults
  ~Qos();
  Qos(const Qos& other);
  Qos& operator=(const Qos& other);
  Qos(Qos&& other) noexcept;
  Qos& operator=(Qos&& other) noexcept;

  [[nodiscard]] const dds_qos* get() const noexcept { return qos_; }
  [[nodiscard]] dds_qos* get() noexcept { return qos_; }

  /// EXCLUSIVE ownership with this writer strength: a reader with exclusive
  /// ownership accepts an instance's samples only from its strongest alive
  /// writer (hot standby). Readers must carry EXCLUSIVE too (kind is
  /// request-vs-offered); their strength is ignored.
  Qos& exclusive_ownership(std::int32_t strength);
  /// KEEP_LAST with this depth (> 0).
  Qos& keep_last(std::int32_t depth);
  /// MANUAL_BY_TOPIC liveliness with this lease: every write() renews it; a
  /// writer silent for longer is NOT_ALIVE at its readers (with exclusive
  /// ownership, the next strongest writer takes over). Readers must request
  /// a lease at least this long (request-vs-offered).
  Qos& liveliness_manual_by_topic(std::chrono::nanoseconds lease);
  /// Reliable writers block in write() at most this long when their history
  /// is full, then write() returns DDS_RETCODE_TIMEOUT.
  Qos& max_blocking(std::chrono::nanoseconds max_blocking_time);
  /// A reader ignores what writers of its own participant write (a local
  /// policy, no effect on matching): a bridge that reads and writes one
  /// topic on one participant then never reads back its own samples.
  Qos& ignore_local();

 private:
  dds_qos* qos_;
};

namespace qos {

/// Lockstep streams: RELIABLE, KEEP_ALL, VOLATILE, destination order
/// BY_RECEPTION, max blocking 1 s (a stalled peer shows up as a TIMEOUT from
/// write() instead of a hang).
///
/// Why not BY_SOURCE_TIMESTAMP: a Cyclone reader then DROPS every sample
/// stamped older than the newest it accepted for the instance, so one sample
/// stamped in the future (a skewed clock, or a hostile writer) silences the
/// real writer of that instance — a lockstep deadlock. The application
/// orders by tick number and rejects stale ticks itself. Lockstep writers
/// still stamp samples with the simulated time of their tick
/// (Writer::write(s, t_ns)), so stamps are identical across runs.
[[nodiscard]] Qos lockstep(std::chrono::nanoseconds max_blocking_time = std::chrono::seconds(1));

/// Realtime streams: BEST_EFFORT, KEEP_LAST 1, VOLATILE, BY_RECEPTION (see
/// lockstep() for why; the tick number in the samples orders them),
/// deadline = deadline_periods * period_s (Cyclone 0.10.2 divides by zero on
/// a 0 deadline, so period_s must be finite and > 0 and deadline_periods > 0;
/// otherwise throws TransportError). Deadline-miss status counting is buggy
/// in 0.10.2: use it as a hint, count tick gaps for the real figure.
[[nodiscard]] Qos realtime_stream(double period_s, std::int32_t deadline_periods = 5);

/// Commands: RELIABLE, KEEP_LAST depth, VOLATILE, destination order
/// BY_RECEPTION (with hot-standby writers on hosts with skewed clocks,
/// by-source ordering would drop the standby's first samples after a
/// failover), max blocking 100 ms.
[[nodiscard]] Qos command(std::int32_t depth = 16);

/// Heartbeats: RELIABLE, KEEP_LAST 1, TRANSIENT_LOCAL (late joiners get the
/// latest beat), liveliness MANUAL_BY_TOPIC with this lease: a writer that
/// neither writes nor asserts liveliness within the lease is declared dead
/// and its instances go NOT_ALIVE_NO_WRITERS at the readers (delivered as an
/// invalid sample with InstanceState::no_writers).
[[nodiscard]] Qos heartbeat(std::chrono::nanoseconds lease = std::chrono::milliseconds(500));

/// `base` with EXCLUSIVE ownership and this strength (see Qos::exclusive_ownership).
[[nodiscard]] Qos exclusive_ownership(Qos base, std::int32_t strength);

}  // namespace qos
}  // namespace teleop::transport
