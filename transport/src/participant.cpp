#include "teleop/transport/participant.hpp"

#include <map>
#include <mutex>
#include <string>

#include "dds_util.hpp"
#include "teleop/transport/qos.hpp"

namespace teleop::transport {
namespace {

// Domains this process created explicitly (Participant with a config), so
// several Participants on one domain id share it and the domain outlives all
// of them. The deleter runs dds_delete(domain) under the registry lock, so a
// concurrent creator never sees "expired in the registry but still alive in
// Cyclone".
struct DomainEntry {
  std::string config;
  std::weak_ptr<const detail::Node> node;
};
// Recursive: the deleter may run on a thread that already holds it (a
// NodePtr released while acquire_domain unwinds).
std::recursive_mutex g_domains_mu;
std::map<std::uint32_t, DomainEntry> g_domains;  // guarded by g_domains_mu

std::string participant_name(std::uint32_t domain_id) {
  return domain_id == default_domain ? std::string("Participant(default domain)")
                                     : "Participant(domain " + std::to_string(domain_id) + ")";
}

// With g_domains_mu held: the live explicitly-created domain, if any.
detail::NodePtr find_domain_locked(std::uint32_t domain_id) {
  const auto it = g_domains.find(domain_id);
  return it == g_domains.end() ? nullptr : it->second.node.lock();
}

detail::NodePtr acquire_domain(std::uint32_t domain_id, const std::string& config,
                               const std::string& who) {
  std::lock_guard lock(g_domains_mu);
  if (detail::NodePtr live = find_domain_locked(domain_id)) {
    if (g_domains[domain_id].config == config) return live;
    detail::fail(who, "dds_create_domain", DDS_RETCODE_PRECONDITION_NOT_MET,
                 "domain already created in this process with a different config");
  }
  if (domain_id == default_domain) {
    detail::fail(who, "dds_create_domain", DDS_RETCODE_BAD_PARAMETER,
                 "an explicit config needs an explicit domain id");
  }
  dds_entity_t domain = 0;
  std::string logged;
  {
    detail::LogCapture capture;
    domain = dds_create_domain(domain_id, config.c_str());
    logged = capture.text();
  }
  if (domain < 0) {
    if (domain == DDS_RETCODE_PRECONDITION_NOT_MET && logged.empty()) {
      logged =
          "domain already exists in this process (created implicitly by a Participant without config?)";
    }
    detail::fail(who, "dds_create_domain", domain, logged);
  }
  auto* raw =
      new detail::Node(Entity{domain}, nullptr, nullptr, "Domain " + std::to_string(domain_id));
  detail::NodePtr node(raw, [](const detail::Node* n) {
    std::lock_guard deleting(g_domains_mu);
    delete n;
  });
  g_domains[domain_id] = DomainEntry{config, node};
  return node;
}

void validate_system_id(std::string_view system_id) {
  bool ok = !system_id.empty();
  for (const char c : system_id) {
    const bool alnum = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
    ok = ok && (alnum || c == '_' || c == '-');
  }
  if (!ok) {
    detail::fail("system id '" + std::string(system_id) + "'", "partition_for",
                 DDS_RETCODE_BAD_PARAMETER,
                 "a system id must be non-empty and use only [A-Za-z0-9_-]");
  }
}

Qos partition_qos(const std::vector<std::string>& partitions) {
  Qos q;
  std::vector<const char*> names;
  names.reserve(partitions.size());
  for (const auto& p : partitions) names.push_back(p.c_str());
  dds_qset_partition(q.get(), static_cast<uint32_t>(names.size()), names.data());
  return q;
}

std::string joined(const std::vector<std::string>& partitions) {
  std::string out;
  for (const auto& p : partitions) out += (out.empty() ? "" : ",") + p;
  return out;
}

}  // namespace

std::string partition_for(std::string_view system_id) {
  validate_system_id(system_id);
  return "teleop." + std::string(system_id);
}

std::string partition_for(std::string_view system_id, std::size_t manipulator) {
  return partition_for(system_id) + ".m" + std::to_string(manipulator);
}

Participant::Participant(std::uint32_t domain_id, std::optional<std::string> config)
    : domain_id_(domain_id) {
  const std::string who = participant_name(domain_id);
  detail::NodePtr domain;
  if (config) {
    domain = acquire_domain(domain_id, *config, who);
  } else {
    // Joining a domain this process created with a config: keep it alive.
    std::lock_guard lock(g_domains_mu);
    domain = find_domain_locked(domain_id);
  }
  dds_entity_t pp = 0;
  std::string logged;
  {
    detail::LogCapture capture;  // CYCLONEDDS_URI errors surface here
    pp = dds_create_participant(domain_id, nullptr, nullptr);
    logged = capture.text();
  }
  if (pp < 0) {
    // DDS Security plugins put newlines inside their messages ("...: Verify
    // error: ...\n(code: 127)"): keep the error one line.
    for (char& c : logged) c = c == '\n' ? ' ' : c;
    detail::fail(who, "dds_create_participant", pp, logged);
  }
  node_ = detail::make_node(pp, std::move(domain), nullptr, who);
}

void enable_write_batching() noexcept { dds_write_set_batch(true); }

Status Participant::set_deafmute(bool deaf, bool mute,
                                 std::chrono::nanoseconds duration) const noexcept {
  return Status{dds_domain_set_deafmute(handle(), deaf, mute, detail::to_dds_duration(duration))};
}

detail::PartitionedEntity::PartitionedEntity(Kind kind, const Participant& participant,
                                             const std::vector<std::string>& partitions)
    : partition_(joined(partitions)) {
  const bool pub = kind == Kind::publisher;
  const std::string who = (pub ? "Publisher(" : "Subscriber(") + partition_ + ")";
  const char* const call = pub ? "dds_create_publisher" : "dds_create_subscriber";
  if (partitions.empty()) detail::fail(who, call, DDS_RETCODE_BAD_PARAMETER, "no partition");
  const Qos q = partition_qos(partitions);
  const dds_entity_t e = pub ? dds_create_publisher(participant.handle(), q.get(), nullptr)
                             : dds_create_subscriber(participant.handle(), q.get(), nullptr);
  node_ = detail::make_node(detail::check(e, who, call), participant.node(), nullptr, who);
}

Publisher::Publisher(const Participant& participant, std::string_view system_id)
    : Publisher(participant, std::vector<std::string>{partition_for(system_id)}) {}

Publisher::Publisher(const Participant& participant, const std::vector<std::string>& partitions)
    : PartitionedEntity(Kind::publisher, participant, partitions) {}

Subscriber::Subscriber(const Participant& participant, std::string_view system_id)
    : Subscriber(participant, std::vector<std::string>{partition_for(system_id)}) {}

Subscriber::Subscriber(const Participant& participant, const std::vector<std::string>& partitions)
    : PartitionedEntity(Kind::subscriber, participant, partitions) {}

}  // namespace teleop::transport
