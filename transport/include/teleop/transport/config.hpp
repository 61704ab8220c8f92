#pragma once
// Cyclone DDS configuration for single-host runs and tests.

#include <cstdint>
#include <optional>
#include <string>

namespace teleop::transport {

/// The loopback-pinned configuration: NetworkInterface "lo", no multicast,
/// unicast discovery to Peer 127.0.0.1 with ParticipantIndex auto and
/// MaxAutoParticipantIndex 100 (the default 9 runs out with a handful of
/// processes), a 3 s participant lease with a 1 s SPDP interval (a crashed
/// process is dropped in ~3 s; fast fault detection uses the heartbeat QoS).
///
/// domain_id: the <Domain id="...">; nullopt gives id="any", which is
/// byte-for-byte the content of deploy/cyclonedds/loopback.xml (a unit test
/// checks this).
/// external_domain_id: sets Discovery/ExternalDomainId, i.e. the domain id
/// used on the wire. Two local domains with different ids and the same
/// external id talk over the loopback network stack inside one process,
/// instead of through Cyclone's in-process shortcut.
[[nodiscard]] std::string loopback_config_xml(
    std::optional<std::uint32_t> domain_id = std::nullopt,
    std::optional<std::uint32_t> external_domain_id = std::nullopt);

}  // namespace teleop::transport
