#include "teleop/transport/qos.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "dds_util.hpp"

namespace teleop::transport {

Qos::Qos() : qos_(dds_create_qos()) {}  // dds_create_qos aborts rather than return NULL
Qos::~Qos() {
  if (qos_ != nullptr) dds_delete_qos(qos_);
}
Qos::Qos(const Qos& other) : qos_(dds_create_qos()) { dds_copy_qos(qos_, other.qos_); }
Qos& Qos::operator=(const Qos& other) {
  if (this != &other) {
    Qos tmp(other);
    std::swap(qos_, tmp.qos_);
  }
  return *this;
}
// A moved-from Qos holds an empty QoS (never null), so it stays usable:
// Cyclone's dds_qset_* silently ignore a null QoS, which would hide bugs.
Qos::Qos(Qos&& other) noexcept : qos_(std::exchange(other.qos_, dds_create_qos())) {}
Qos& Qos::operator=(Qos&& other) noexcept {
  std::swap(qos_, other.qos_);
  return *this;
}

Qos& Qos::exclusive_ownership(std::int32_t strength) {
  dds_qset_ownership(qos_, DDS_OWNERSHIP_EXCLUSIVE);
  dds_qset_ownership_strength(qos_, strength);
  return *this;
}

Qos& Qos::keep_last(std::int32_t depth) {
  if (depth <= 0) detail::fail("Qos", "keep_last", DDS_RETCODE_BAD_PARAMETER, "depth must be > 0");
  dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, depth);
  return *this;
}

Qos& Qos::liveliness_manual_by_topic(std::chrono::nanoseconds lease) {
  if (lease.count() <= 0) {
    detail::fail("Qos", "liveliness_manual_by_topic", DDS_RETCODE_BAD_PARAMETER,
                 "lease must be > 0");
  }
  dds_qset_liveliness(qos_, DDS_LIVELINESS_MANUAL_BY_TOPIC, detail::to_dds_duration(lease));
  return *this;
}

Qos& Qos::max_blocking(std::chrono::nanoseconds max_blocking_time) {
  dds_reliability_kind_t kind = DDS_RELIABILITY_RELIABLE;
  dds_duration_t ignored = 0;
  if (!dds_qget_reliability(qos_, &kind, &ignored)) kind = DDS_RELIABILITY_RELIABLE;
  dds_qset_reliability(qos_, kind, detail::to_dds_duration(max_blocking_time));
  return *this;
}

Qos& Qos::ignore_local() {
  dds_qset_ignorelocal(qos_, DDS_IGNORELOCAL_PARTICIPANT);
  return *this;
}

namespace qos {
namespace {

// The policies every profile sets explicitly, so no profile inherits
// Cyclone's mixed reader/writer defaults.
Qos base(dds_reliability_kind_t reliability, dds_duration_t max_blocking,
         dds_history_kind_t history, std::int32_t depth, dds_durability_kind_t durability,
         dds_destination_order_kind_t order) {
  Qos q;
  dds_qset_reliability(q.get(), reliability, max_blocking);
  dds_qset_history(q.get(), history, depth);
  dds_qset_durability(q.get(), durability);
  dds_qset_destination_order(q.get(), order);
  dds_qset_ownership(q.get(), DDS_OWNERSHIP_SHARED);
  dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, DDS_INFINITY);
  dds_qset_deadline(q.get(), DDS_INFINITY);
  // A writer that goes away (deleted, crashed, liveliness lease expired)
  // leaves its instances NOT_ALIVE_NO_WRITERS at the readers, not DISPOSED:
  // Cyclone applies the writer's autodispose also to liveliness loss, which
  // would make "process died" look like "data deliberately withdrawn".
  dds_qset_writer_data_lifecycle(q.get(), false);
  // Latency budget 0: anything else makes Cyclone's writer asynchronous.
  dds_qset_latency_budget(q.get(), 0);
  // Unlimited resource limits: KEEP_ALL must not silently turn into a cap.
  dds_qset_resource_limits(q.get(), DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED,
                           DDS_LENGTH_UNLIMITED);
  return q;
}

constexpr dds_duration_t ms(std::int64_t v) { return v * 1'000'000; }

}  // namespace

Qos lockstep(std::chrono::nanoseconds max_blocking_time) {
  return base(DDS_RELIABILITY_RELIABLE, detail::to_dds_duration(max_blocking_time),
              DDS_HISTORY_KEEP_ALL, 0, DDS_DURABILITY_VOLATILE,
              DDS_DESTINATIONORDER_BY_RECEPTION_TIMESTAMP);
}

Qos realtime_stream(double period_s, std::int32_t deadline_periods) {
  if (!std::isfinite(period_s) || period_s <= 0.0 || deadline_periods <= 0) {
    detail::fail("qos::realtime_stream", "deadline", DDS_RETCODE_BAD_PARAMETER,
                 "period_s must be finite and > 0 and deadline_periods > 0 (got period_s=" +
                     std::to_string(period_s) +
                     ", deadline_periods=" + std::to_string(deadline_periods) + ")");
  }
  const double deadline_ns = std::round(period_s * 1e9 * static_cast<double>(deadline_periods));
  if (deadline_ns >= static_cast<double>(std::numeric_limits<std::int64_t>::max() / 2)) {
    detail::fail("qos::realtime_stream", "deadline", DDS_RETCODE_BAD_PARAMETER,
                 "deadline too long");
  }
  // Never 0 (0.10.2 divides by it): at least 1 ns.
  const dds_duration_t deadline = deadline_ns < 1.0 ? 1 : static_cast<dds_duration_t>(deadline_ns);
  Qos q = base(DDS_RELIABILITY_BEST_EFFORT, 0, DDS_HISTORY_KEEP_LAST, 1, DDS_DURABILITY_VOLATILE,
               DDS_DESTINATIONORDER_BY_RECEPTION_TIMESTAMP);
  dds_qset_deadline(q.get(), deadline);
  return q;
}

Qos command(std::int32_t depth) {
  if (depth <= 0)
    detail::fail("qos::command", "history", DDS_RETCODE_BAD_PARAMETER, "depth must be > 0");
  return base(DDS_RELIABILITY_RELIABLE, ms(100), DDS_HISTORY_KEEP_LAST, depth,
              DDS_DURABILITY_VOLATILE, DDS_DESTINATIONORDER_BY_RECEPTION_TIMESTAMP);
}

Qos heartbeat(std::chrono::nanoseconds lease) {
  if (lease.count() <= 0)
    detail::fail("qos::heartbeat", "liveliness", DDS_RETCODE_BAD_PARAMETER, "lease must be > 0");
  Qos q = base(DDS_RELIABILITY_RELIABLE, ms(100), DDS_HISTORY_KEEP_LAST, 1,
               DDS_DURABILITY_TRANSIENT_LOCAL, DDS_DESTINATIONORDER_BY_RECEPTION_TIMESTAMP);
  dds_qset_liveliness(q.get(), DDS_LIVELINESS_MANUAL_BY_TOPIC, detail::to_dds_duration(lease));
  return q;
}

Qos exclusive_ownership(Qos base_qos, std::int32_t strength) {
  base_qos.exclusive_ownership(strength);
  return base_qos;
}

}  // namespace qos
}  // namespace teleop::transport
