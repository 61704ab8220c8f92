#include "teleop/transport/config.hpp"

#include <string>

namespace teleop::transport {

// Must stay identical to deploy/cyclonedds/loopback.xml for domain_id and
// external_domain_id both nullopt (checked by test_transport).
std::string loopback_config_xml(std::optional<std::uint32_t> domain_id,
                                std::optional<std::uint32_t> external_domain_id) {
  const std::string id = domain_id ? std::to_string(*domain_id) : std::string("any");
  std::string xml;
  xml += R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS 0.10 configuration pinned to the loopback interface: all
     processes of a run on this host, nothing on the real network.
     Use: CYCLONEDDS_URI=file:///<absolute path>/loopback.xml
     Identical to teleop::transport::loopback_config_xml() (unit-tested). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id=")";
  xml += id;
  xml += R"(">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <!-- Unicast discovery: SPDP goes to 127.0.0.1 at the ports of
           participant indices 0..MaxAutoParticipantIndex (default 9 is too
           few for a full run plus tools). -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="127.0.0.1"/>
      </Peers>
      <!-- A crashed process is dropped after ~3 s; faster fault detection
           is the heartbeat topic's MANUAL_BY_TOPIC liveliness. -->
      <LeaseDuration>3s</LeaseDuration>
      <SPDPInterval>1s</SPDPInterval>
)";
  if (external_domain_id) {
    xml +=
        "      <ExternalDomainId>" + std::to_string(*external_domain_id) + "</ExternalDomainId>\n";
  }
  xml += R"(    </Discovery>
  </Domain>
</CycloneDDS>
)";
  return xml;
}

}  // namespace teleop::transport
