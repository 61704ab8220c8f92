// Discovery and agreement between the processes: each publishes a Heartbeat
// (role, instance, scenario hash, run length, state) and reads everyone
// else's. A peer running a different scenario or run length is a fatal
// mismatch, reported with both hashes; the tick owner waits until every
// expected peer is READY before the first tick.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "teleop/process/common.hpp"

namespace teleop::process {

struct PeerInfo {
  Role role = Role::plant_sim;
  std::uint32_t instance = 0;
  std::uint64_t scenario_hash = 0;
  std::uint64_t total_ticks = 0;
  PeerState state = PeerState::starting;
  std::uint64_t tick = 0;
  std::uint64_t rejected_samples = 0;
  bool alive = true;
};

class Peers {
 public:
  Peers(Context& ctx, Role self, std::uint32_t instance);

  // Publishes our heartbeat (keeps our liveliness lease).
  void announce(PeerState state, std::uint64_t tick = 0, std::uint64_t rejected = 0);

  // Takes pending heartbeats. Returns a mismatch message when a peer runs a
  // different scenario or run length (empty otherwise).
  std::string poll();

  // Count of distinct peers (not us) of this role in at least `state`.
  std::size_t count(Role role, PeerState at_least) const;

  // True once every plant_sim seen has ended (done, failed or gone) — with
  // one plant per site, the run is over only when all sites are.
  bool all_plants_finished() const;

  const std::map<std::pair<std::uint8_t, std::uint32_t>, PeerInfo>& all() const { return peers_; }
  transport::ReadCondition read_condition() const { return reader_.read_condition(); }

 private:
  Context& ctx_;
  Role self_;
  std::uint32_t instance_;
  transport::Topic<msg::Heartbeat> topic_;
  transport::Writer<msg::Heartbeat> writer_;
  transport::Reader<msg::Heartbeat> reader_;
  std::map<std::pair<std::uint8_t, std::uint32_t>, PeerInfo> peers_;
};

// Waits (polling heartbeats on a waitset, bounded by `timeout_s`) until
// `ready()` returns true. Returns "" on success or the reason it gave up
// (timeout naming what was missing, scenario mismatch, shutdown).
template <typename Ready, typename Missing>
std::string wait_for(Context& ctx, Peers& peers, double timeout_s, Ready ready, Missing missing);

}  // namespace teleop::process

#include "teleop/process/peers_inl.hpp"
