#pragma once
// Typed topics, writers and readers over the idlc-generated wire types.
//
// The templates are thin: each forwards to a type-erased function in
// endpoint.cpp (the only place that calls dds_write/dds_take), passing the
// topic descriptor from TopicTraits<T>. Hot-path calls are noexcept, do not
// allocate on our side, and report DDS return codes instead of throwing.

#include <chrono>
#include <cstdint>
#include <string>
#include <utility>

#include "teleop/transport/entity.hpp"
#include "teleop/transport/error.hpp"
#include "teleop/transport/participant.hpp"
#include "teleop/transport/qos.hpp"
#include "teleop/transport/types.hpp"
#include "teleop/transport/waitset.hpp"

namespace teleop::transport {

enum class InstanceState : std::uint8_t {
  alive,       // the instance has live writers
  disposed,    // a writer disposed it
  no_writers,  // all its writers are gone (deleted, or liveliness lease expired)
};

/// The part of dds_sample_info_t the system uses.
struct SampleInfo {
  /// False for a sample that only reports an instance state change (then
  /// only the key fields of the sample are meaningful).
  bool valid_data = false;
  InstanceState instance_state = InstanceState::alive;
  std::int64_t source_timestamp_ns = 0;  // writer's stamp (dds_write: wall clock)
  std::uint64_t publication_handle = 0;  // == Writer<T>::instance_handle() of the sender
  std::uint64_t instance_handle = 0;
};

/// Publication- or subscription-matched status.
struct MatchedStatus {
  std::uint32_t current_count = 0;  // peers matched now
  std::uint32_t total_count = 0;    // peers ever matched
};

/// Liveliness-changed status of a reader: writers alive / not alive.
struct LivelinessStatus {
  std::uint32_t alive_count = 0;
  std::uint32_t not_alive_count = 0;
};

namespace detail {
NodePtr create_topic(const Participant& participant, const dds_topic_descriptor_t* descriptor,
                     const std::string& name, const Qos& qos);
NodePtr create_writer(const Publisher& publisher, const NodePtr& topic, const Qos& qos);
NodePtr create_reader(const Subscriber& subscriber, const NodePtr& topic, const Qos& qos);
std::int32_t write(EntityHandle writer, const void* sample, bool flush) noexcept;
std::int32_t write_ts(EntityHandle writer, const void* sample, std::int64_t timestamp_ns,
                      bool flush) noexcept;
void flush(EntityHandle writer) noexcept;
std::int32_t unregister_instance(EntityHandle writer, const void* key_sample) noexcept;
std::int32_t take_one(EntityHandle reader, void* sample, SampleInfo& info) noexcept;
std::uint64_t instance_handle(EntityHandle entity) noexcept;
std::int32_t assert_liveliness(EntityHandle writer) noexcept;
std::int32_t wait_for_acks(EntityHandle writer, std::chrono::nanoseconds timeout) noexcept;
MatchedStatus publication_matched(const Node& writer);
MatchedStatus subscription_matched(const Node& reader);
LivelinessStatus liveliness_changed(const Node& reader);
bool wait_matched(const Node& endpoint, bool is_writer, std::uint32_t min_count,
                  std::chrono::nanoseconds timeout);
}  // namespace detail

/// A topic of wire type T on a participant. Create one per (participant,
/// name) and share it between that participant's readers and writers; it
/// remembers its Qos so they default to the same one.
template <WireType T>
class Topic : public detail::Wrapper {
 public:
  Topic(const Participant& participant, Qos qos, std::string name = TopicTraits<T>::default_name)
      : Wrapper(detail::create_topic(participant, TopicTraits<T>::descriptor(), name, qos)),
        qos_(std::move(qos)),
        name_(std::move(name)) {}

  [[nodiscard]] const Qos& qos() const noexcept { return qos_; }
  [[nodiscard]] const std::string& name() const noexcept { return name_; }

 private:
  Qos qos_;
  std::string name_;
};

template <WireType T>
class Writer : public detail::Wrapper {
 public:
  /// Uses the topic's Qos (the normal case).
  Writer(const Publisher& publisher, const Topic<T>& topic)
      : Writer(publisher, topic, topic.qos()) {}
  /// A different Qos, e.g. qos::exclusive_ownership(topic.qos(), strength).
  Writer(const Publisher& publisher, const Topic<T>& topic, const Qos& qos)
      : Wrapper(detail::create_writer(publisher, topic.node(), qos)) {}

  /// Publishes with Cyclone's wall-clock source timestamp, and sends it now
  /// (also when write batching is on). Never throws; a reliable writer may
  /// block up to its max blocking time (then TIMEOUT).
  Status write(const T& sample) const noexcept {
    return Status{detail::write(handle(), &sample, true)};
  }
  /// Publishes with an explicit source timestamp (ns; >= 0).
  Status write(const T& sample, std::int64_t source_timestamp_ns) const noexcept {
    return Status{detail::write_ts(handle(), &sample, source_timestamp_ns, true)};
  }
  /// With write batching on (enable_write_batching()), queues the sample in
  /// the writer's packet until flush() or the packet is full: samples to the
  /// same readers then travel in one message. Without batching, as write().
  Status write_deferred(const T& sample) const noexcept {
    return Status{detail::write(handle(), &sample, false)};
  }
  Status write_deferred(const T& sample, std::int64_t source_timestamp_ns) const noexcept {
    return Status{detail::write_ts(handle(), &sample, source_timestamp_ns, false)};
  }
  /// Sends what write_deferred() queued.
  void flush() const noexcept { detail::flush(handle()); }
  /// This writer stops writing the instance whose key fields `key_sample`
  /// holds: its readers see the instance NOT_ALIVE_NO_WRITERS once no other
  /// writer has it (a forwarder passing on that the original writer is gone).
  Status unregister_instance(const T& key_sample) const noexcept {
    return Status{detail::unregister_instance(handle(), &key_sample)};
  }
  /// MANUAL_BY_TOPIC liveliness without writing a sample.
  Status assert_liveliness() const noexcept { return Status{detail::assert_liveliness(handle())}; }
  /// Blocks until every matched reliable reader acknowledged all data.
  Status wait_for_acks(std::chrono::nanoseconds timeout) const noexcept {
    return Status{detail::wait_for_acks(handle(), timeout)};
  }

  /// Readers matched now / ever. Throws TransportError.
  [[nodiscard]] MatchedStatus matched() const { return detail::publication_matched(*node_); }
  /// Waits (on a waitset, no polling) until at least min_readers readers
  /// match; false on timeout. Throws TransportError on DDS errors.
  [[nodiscard]] bool wait_for_readers(std::uint32_t min_readers,
                                      std::chrono::nanoseconds timeout) const {
    return detail::wait_matched(*node_, true, min_readers, timeout);
  }

  /// The handle readers see as SampleInfo::publication_handle.
  [[nodiscard]] std::uint64_t instance_handle() const noexcept {
    return detail::instance_handle(handle());
  }
};

template <WireType T>
class Reader : public detail::Wrapper {
 public:
  Reader(const Subscriber& subscriber, const Topic<T>& topic)
      : Reader(subscriber, topic, topic.qos()) {}
  Reader(const Subscriber& subscriber, const Topic<T>& topic, const Qos& qos)
      : Wrapper(detail::create_reader(subscriber, topic.node(), qos)) {}

  /// Takes (removes) one sample into the caller's `sample` (deserialised in
  /// place: no loan, no allocation for these fixed-size types). Returns 1 if
  /// a sample was taken (check info.valid_data), 0 if none was available, or
  /// a negative DDS return code.
  ///
  /// ORDER: samples come instance by instance (all of manipulator 0's, then
  /// manipulator 1's, ...); write order is preserved within an instance
  /// only. Code that needs "all inputs of tick k" must collect per
  /// manipulator and key on the tick, not rely on arrival order.
  [[nodiscard]] std::int32_t take(T& sample, SampleInfo& info) const noexcept {
    return detail::take_one(handle(), &sample, info);
  }

  /// Takes every available sample, calling cb(const T&, const SampleInfo&)
  /// for each (invalid ones included: check info.valid_data). Uses one
  /// stack sample; no allocation. Returns the number taken or a negative
  /// DDS return code. cb runs between takes, never inside Cyclone, so
  /// it may throw (which ends the loop).
  template <class F>
  std::int32_t take_all(F&& cb) const {
    T sample{};
    SampleInfo info{};
    std::int32_t n = 0;
    for (;;) {
      const std::int32_t rc = take(sample, info);
      if (rc < 0) return rc;
      if (rc == 0) return n;
      ++n;
      cb(std::as_const(sample), std::as_const(info));
    }
  }

  /// A read condition (ANY sample/view/instance state) for a WaitSet.
  [[nodiscard]] ReadCondition read_condition() const { return ReadCondition{node_}; }

  [[nodiscard]] MatchedStatus matched() const { return detail::subscription_matched(*node_); }
  [[nodiscard]] bool wait_for_writers(std::uint32_t min_writers,
                                      std::chrono::nanoseconds timeout) const {
    return detail::wait_matched(*node_, false, min_writers, timeout);
  }
  [[nodiscard]] LivelinessStatus liveliness() const { return detail::liveliness_changed(*node_); }
};

}  // namespace teleop::transport
