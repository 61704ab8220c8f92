// Type-erased implementation of Topic<T>, Writer<T>, Reader<T>.
#include <algorithm>
#include <chrono>
#include <string>

#include "dds_util.hpp"
#include "teleop/transport/topic.hpp"

namespace teleop::transport::detail {

NodePtr create_topic(const Participant& participant, const dds_topic_descriptor_t* descriptor,
                     const std::string& name, const Qos& qos) {
  const std::string who = "Topic<" + name + ">";
  const dds_entity_t t =
      check(dds_create_topic(participant.handle(), descriptor, name.c_str(), qos.get(), nullptr),
            who, "dds_create_topic");
  return make_node(t, participant.node(), nullptr, who);
}

namespace {

using CreateEndpoint = dds_entity_t (*)(dds_entity_t, dds_entity_t, const dds_qos_t*,
                                        const dds_listener_t*);

// A writer (on a publisher) or reader (on a subscriber) of `topic`, named
// "Writer<teleop/sensor@teleop.lab>" after the topic ("Topic<teleop/sensor>")
// and the partitions.
NodePtr create_endpoint(const char* kind, CreateEndpoint create, const char* call,
                        const PartitionedEntity& parent, const NodePtr& topic, const Qos& qos) {
  const std::string& t = topic->name;
  const std::size_t first = t.find('<') + 1;  // the topic's name runs from there to the closing '>'
  const std::string name = std::string(kind) + "<" + t.substr(first, t.size() - first - 1) + "@" +
                           parent.partition() + ">";
  const dds_entity_t e =
      check(create(parent.handle(), topic->entity.get(), qos.get(), nullptr), name, call);
  return make_node(e, parent.node(), topic, name);
}

}  // namespace

NodePtr create_writer(const Publisher& publisher, const NodePtr& topic, const Qos& qos) {
  return create_endpoint("Writer", dds_create_writer, "dds_create_writer", publisher, topic, qos);
}

NodePtr create_reader(const Subscriber& subscriber, const NodePtr& topic, const Qos& qos) {
  return create_endpoint("Reader", dds_create_reader, "dds_create_reader", subscriber, topic, qos);
}

std::int32_t write(EntityHandle writer, const void* sample, bool flush) noexcept {
  const dds_return_t rc = dds_write(writer, sample);
  if (flush) dds_write_flush(writer);
  return rc;
}

std::int32_t write_ts(EntityHandle writer, const void* sample, std::int64_t timestamp_ns,
                      bool flush) noexcept {
  const dds_return_t rc = dds_write_ts(writer, sample, timestamp_ns);
  if (flush) dds_write_flush(writer);
  return rc;
}

void flush(EntityHandle writer) noexcept { dds_write_flush(writer); }

std::int32_t unregister_instance(EntityHandle writer, const void* key_sample) noexcept {
  return dds_unregister_instance(writer, key_sample);
}

std::int32_t take_one(EntityHandle reader, void* sample, SampleInfo& info) noexcept {
  // buf[0] != NULL: Cyclone deserialises into the caller's sample instead of
  // lending a buffer (nothing to return, nothing allocated).
  void* buf[1] = {sample};
  dds_sample_info_t si;
  const dds_return_t n = dds_take(reader, buf, &si, 1, 1);
  if (n <= 0) return n;
  info.valid_data = si.valid_data;
  switch (si.instance_state) {
    case DDS_IST_NOT_ALIVE_DISPOSED: info.instance_state = InstanceState::disposed; break;
    case DDS_IST_NOT_ALIVE_NO_WRITERS: info.instance_state = InstanceState::no_writers; break;
    case DDS_IST_ALIVE:
    default: info.instance_state = InstanceState::alive; break;
  }
  info.source_timestamp_ns = si.source_timestamp;
  info.publication_handle = si.publication_handle;
  info.instance_handle = si.instance_handle;
  return n;
}

std::uint64_t instance_handle(EntityHandle entity) noexcept {
  dds_instance_handle_t ih = 0;
  return dds_get_instance_handle(entity, &ih) == DDS_RETCODE_OK ? ih : 0;
}

std::int32_t assert_liveliness(EntityHandle writer) noexcept {
  return dds_assert_liveliness(writer);
}

std::int32_t wait_for_acks(EntityHandle writer, std::chrono::nanoseconds timeout) noexcept {
  return dds_wait_for_acks(writer, to_dds_timeout(timeout));
}

MatchedStatus publication_matched(const Node& writer) {
  dds_publication_matched_status_t st;
  check(dds_get_publication_matched_status(writer.entity.get(), &st), writer.name,
        "dds_get_publication_matched_status");
  return MatchedStatus{st.current_count, st.total_count};
}

MatchedStatus subscription_matched(const Node& reader) {
  dds_subscription_matched_status_t st;
  check(dds_get_subscription_matched_status(reader.entity.get(), &st), reader.name,
        "dds_get_subscription_matched_status");
  return MatchedStatus{st.current_count, st.total_count};
}

LivelinessStatus liveliness_changed(const Node& reader) {
  dds_liveliness_changed_status_t st;
  check(dds_get_liveliness_changed_status(reader.entity.get(), &st), reader.name,
        "dds_get_liveliness_changed_status");
  return LivelinessStatus{st.alive_count, st.not_alive_count};
}

bool wait_matched(const Node& endpoint, bool is_writer, std::uint32_t min_count,
                  std::chrono::nanoseconds timeout) {
  using clock = std::chrono::steady_clock;
  const dds_entity_t h = endpoint.entity.get();
  const std::string& who = endpoint.name;
  const clock::time_point deadline =
      timeout >= std::chrono::hours(24 * 365) ? clock::time_point::max() : clock::now() + timeout;

  // Wake on exactly the matched status: with other statuses enabled (an
  // unread deadline-missed, say) the waitset would trigger at once and the
  // loop would spin. The previous mask is restored afterwards; Cyclone keeps
  // recording statuses while they are masked, so nothing is lost.
  const uint32_t status =
      is_writer ? DDS_PUBLICATION_MATCHED_STATUS : DDS_SUBSCRIPTION_MATCHED_STATUS;
  uint32_t old_mask = 0;
  check(dds_get_status_mask(h, &old_mask), who, "dds_get_status_mask");
  check(dds_set_status_mask(h, status), who, "dds_set_status_mask");
  struct RestoreMask {
    dds_entity_t h;
    uint32_t mask;
    ~RestoreMask() { (void)dds_set_status_mask(h, mask); }
  } restore{h, old_mask};

  const Entity ws{check(dds_create_waitset(DDS_CYCLONEDDS_HANDLE), who, "dds_create_waitset")};
  check(dds_waitset_attach(ws.get(), h, 0), who, "dds_waitset_attach");
  struct Detach {
    dds_entity_t ws, h;
    ~Detach() { (void)dds_waitset_detach(ws, h); }
  } detach{ws.get(), h};

  for (;;) {
    // Reading the status also resets its "changed" flag, so a change after
    // this read re-triggers the waitset: no lost wake-up.
    const MatchedStatus st =
        is_writer ? publication_matched(endpoint) : subscription_matched(endpoint);
    if (st.current_count >= min_count) return true;
    const clock::time_point now = clock::now();
    if (now >= deadline) return false;
    const std::chrono::nanoseconds left =
        deadline == clock::time_point::max()
            ? std::chrono::nanoseconds::max()
            : std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - now);
    check(dds_waitset_wait(ws.get(), nullptr, 0, to_dds_timeout(left)), who, "dds_waitset_wait");
  }
}

}  // namespace teleop::transport::detail
