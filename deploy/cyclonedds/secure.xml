<?xml version="1.0" encoding="UTF-8"?>
<!-- two-host.xml plus DDS Security (authentication, access control,
     encryption), for programs that cannot take the security option (the
     teleop processes can: two-host.xml plus that option is the same).
     Keep the two files the same apart from the Security element.

     Cyclone DDS 0.10 configuration for a teleop system on two hosts (the
     master site and the slave site) without multicast: unicast discovery to
     both hosts' addresses, on one chosen interface.

     Nothing to edit: the placeholders are environment variables, which
     Cyclone expands when it reads this file (the systemd units take them
     from /etc/teleop/<instance>.env, see docs/deploy.md):
       TELEOP_DDS_INTERFACE  the interface to use, by name (e.g. enp1s0) ...
       TELEOP_DDS_ADDRESS    ... or by this host's address on it (set one)
       TELEOP_PEER_MASTER    the master site's address
       TELEOP_PEER_SLAVE     the slave site's address
       TELEOP_SECURITY_DIR   the directory make-pki.sh wrote (absolute path)
       TELEOP_IDENTITY       the identity in it: the process name
                             (plant_sim, master_node, slave_node,
                             function_coordinator, recorder)
     A missing peer variable stops participant creation with an error that
     names it. Both hosts use the same two peers (each host lists itself too,
     so its own processes find each other without multicast).
     Every process needs its own TELEOP_IDENTITY, so this file suits
     processes started one by one (a unit, a test); the private key must be
     mode 0600 (Cyclone does not check that, the security option does).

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
    <Security>
      <Authentication>
        <Library path="dds_security_auth" initFunction="init_authentication" finalizeFunction="finalize_authentication"/>
        <IdentityCA>file:${TELEOP_SECURITY_DIR:?set TELEOP_SECURITY_DIR}/identity_ca.pem</IdentityCA>
        <IdentityCertificate>file:${TELEOP_SECURITY_DIR}/identities/${TELEOP_IDENTITY:?set TELEOP_IDENTITY}/cert.pem</IdentityCertificate>
        <PrivateKey>file:${TELEOP_SECURITY_DIR}/identities/${TELEOP_IDENTITY}/key.pem</PrivateKey>
      </Authentication>
      <AccessControl>
        <Library path="dds_security_ac" initFunction="init_access_control" finalizeFunction="finalize_access_control"/>
        <PermissionsCA>file:${TELEOP_SECURITY_DIR}/permissions_ca.pem</PermissionsCA>
        <Governance>file:${TELEOP_SECURITY_DIR}/governance.p7s</Governance>
        <Permissions>file:${TELEOP_SECURITY_DIR}/identities/${TELEOP_IDENTITY}/permissions.p7s</Permissions>
      </AccessControl>
      <Cryptographic>
        <Library path="dds_security_crypto" initFunction="init_crypto" finalizeFunction="finalize_crypto"/>
      </Cryptographic>
    </Security>
  </Domain>
</CycloneDDS>
