<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS 0.10 configuration for a teleop system on two hosts (the
     master site and the slave site) without multicast: unicast discovery to
     both hosts' addresses, on one chosen interface.

     Nothing to edit: the placeholders are environment variables, which
     Cyclone expands when it reads this file (the systemd units take them
     from /etc/teleop/<instance>.env, see docs/deploy.md):
       TELEOP_DDS_INTERFACE  the interface to use, by name (e.g. enp1s0) ...
       TELEOP_DDS_ADDRESS    ... or by this host's address on it (set one)
       TELEOP_PEER_MASTER    the master site's address
       TELEOP_PEER_SLAVE     the slave site's address
     A missing peer variable stops participant creation with an error that
     names it. Both hosts use the same two peers (each host lists itself too,
     so its own processes find each other without multicast).
     Use: give this file as every process's dds-config option; for DDS
     Security add the security option (or use secure.xml instead).

     Ports (firewall, UDP, both directions between the two hosts):
       7400 + 250·domain + 10 + 2·i  discovery, participant index i
       7400 + 250·domain + 11 + 2·i  data, participant index i
     with i = 0..MaxAutoParticipantIndex (20): domain 0 → UDP 7410-7451. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${TELEOP_DDS_INTERFACE:-}" address="${TELEOP_DDS_ADDRESS:-}"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <!-- Each participant takes the lowest free index on its host; 21
           participants per host (a site's processes, the recorder, tools)
           before creation fails. SPDP goes to every index's port on each
           peer, so keep this small. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="${TELEOP_PEER_MASTER:?set TELEOP_PEER_MASTER to the master site's address}"/>
        <Peer Address="${TELEOP_PEER_SLAVE:?set TELEOP_PEER_SLAVE to the slave site's address}"/>
      </Peers>
      <!-- A crashed process is dropped after ~3 s; faster fault detection
           is the heartbeat topic's MANUAL_BY_TOPIC liveliness. -->
      <LeaseDuration>3s</LeaseDuration>
      <SPDPInterval>1s</SPDPInterval>
    </Discovery>
  </Domain>
</CycloneDDS>
