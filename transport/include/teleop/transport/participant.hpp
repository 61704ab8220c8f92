#pragma once
// Domain participant and the partition-scoped publisher/subscriber.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "teleop/transport/entity.hpp"
#include "teleop/transport/error.hpp"

namespace teleop::transport {

/// DDS_DOMAIN_DEFAULT: the domain id taken from the configuration.
inline constexpr std::uint32_t default_domain = 0xFFFFFFFFu;

/// The partition of a system: "teleop.<system_id>". system_id must be
/// non-empty and made of [A-Za-z0-9_-] only, so it can never act as a
/// partition wildcard pattern ('*', '?') or collide via '.'; throws
/// TransportError otherwise.
[[nodiscard]] std::string partition_for(std::string_view system_id);
/// The partition of one manipulator's control streams within a system:
/// "teleop.<system_id>.m<manipulator>".
[[nodiscard]] std::string partition_for(std::string_view system_id, std::size_t manipulator);

/// Write batching for every writer of every domain in this process, now and
/// later (Cyclone's Internal/WriteBatch, global in this version): a sample
/// written with Writer::write_deferred() waits in its writer's packet until
/// Writer::flush(), so several samples for the same readers go out as one
/// message. Writer::write() still sends at once. Call after the first
/// Participant exists (domains created later need the call again).
void enable_write_batching() noexcept;

class Participant : public detail::Wrapper {
 public:
  /// Without config: dds_create_participant on `domain_id` with the
  /// configuration from CYCLONEDDS_URI (the processes' normal case).
  ///
  /// With config (inline XML, "file://..." URI, or a comma-separated list,
  /// exactly what CYCLONEDDS_URI accepts): the domain is created explicitly
  /// with dds_create_domain(domain_id, config), so one process can hold
  /// several domains each with its own configuration (tests, in-process
  /// peers via Discovery/ExternalDomainId). Participants created in this
  /// process with the same domain id and the same config string share that
  /// domain; a different config for a live domain, or a config for a domain
  /// Cyclone already created implicitly, throws. The domain is deleted with
  /// its last Participant. domain_id must not be default_domain then.
  ///
  /// Throws TransportError; its detail() holds the errors Cyclone logged
  /// (e.g. "config: //CycloneDDS/Domain/General: Bogus: unknown element").
  explicit Participant(std::uint32_t domain_id, std::optional<std::string> config = std::nullopt);

  [[nodiscard]] std::uint32_t domain_id() const noexcept { return domain_id_; }

  /// Fault injection (dds_domain_set_deafmute): stop receiving (deaf) and/or
  /// sending (mute) on this participant's whole domain, for `duration`
  /// (negative or std::chrono::nanoseconds::max() = until called again).
  [[nodiscard]] Status set_deafmute(bool deaf, bool mute,
                                    std::chrono::nanoseconds duration) const noexcept;

 private:
  std::uint32_t domain_id_;
};

namespace detail {

/// What Publisher and Subscriber share: a child of the participant whose
/// readers or writers live in the given partitions (at least one).
class PartitionedEntity : public Wrapper {
 public:
  /// The partitions, comma-separated.
  [[nodiscard]] const std::string& partition() const noexcept { return partition_; }

 protected:
  enum class Kind : std::uint8_t { publisher, subscriber };
  PartitionedEntity(Kind kind, const Participant& participant,
                    const std::vector<std::string>& partitions);

 private:
  std::string partition_;
};

}  // namespace detail

/// A publisher in partition partition_for(system_id): writers of two systems
/// on one domain never match the other system's readers.
class Publisher : public detail::PartitionedEntity {
 public:
  Publisher(const Participant& participant, std::string_view system_id);
  /// In these partitions (at least one; full names, e.g. from partition_for).
  Publisher(const Participant& participant, const std::vector<std::string>& partitions);
};

/// A subscriber in partition partition_for(system_id).
class Subscriber : public detail::PartitionedEntity {
 public:
  Subscriber(const Participant& participant, std::string_view system_id);
  Subscriber(const Participant& participant, const std::vector<std::string>& partitions);
};

}  // namespace teleop::transport
