// Discovery and agreement between the processes: each publishes a Heartbeat
// (role, instance, scenario hash, run length, state) and reads everyone
// else's. A peer running a different scenario or run length is a fatal
// mismatch, reported with both hashes; the tick owner waits until every
// expected peer is READY before the first tick. The heartbeats also carry
// each process's send time and echoes of the peers' heartbeats, from which
// every process estimates each peer's clock offset (clock_offset.hpp).
#pragma once

#include <cstdint>
#include <array>
#include <atomic>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "teleop/process/clock_offset.hpp"
#include "teleop/process/common.hpp"
#include "teleop/transport/listener.hpp"

namespace teleop::process {

struct PeerInfo {
  Role role = Role::plant_sim;
  std::uint32_t instance = 0;
  std::uint64_t scenario_hash = 0;
  std::uint64_t total_ticks = 0;
  PeerState state = PeerState::starting;
  std::uint64_t tick = 0;
  std::uint64_t rejected_samples = 0;
  // A site's clock owner (plant_sim, or a node with a polled drive): the
  // manipulators whose ticks it releases (bit per index); 0 for the others.
  std::uint32_t manipulators = 0;
  std::int64_t release0_ns = 0;  // a running clock owner's tick 0 (its clock; 0: none)
  bool alive = true;
  bool owns_clock() const noexcept { return manipulators != 0; }
};

class Peers {
 public:
  Peers(Context& ctx, Role self, std::uint32_t instance);

  // Publishes our heartbeat (keeps our liveliness lease), stamped with our
  // clock and echoing the newest heartbeat of each peer (at most
  // msg::max_heartbeat_echoes of them, in turns when there are more).
  void announce(PeerState state, std::uint64_t tick = 0, std::uint64_t rejected = 0);
  // A clock owner: the manipulators whose ticks it releases, carried by
  // every heartbeat.
  void set_manipulators(std::uint32_t mask) noexcept { manipulators_ = mask; }
  // A clock owner: its tick 0's release on our clock, carried by every
  // heartbeat from then on.
  void set_release0(std::int64_t ns) noexcept { release0_ns_ = ns; }
  // A peer's CLOCK_MONOTONIC instant on ours, by its clock offset estimate
  // (nullopt: no estimate of that peer yet).
  std::optional<std::int64_t> local_time(Role role, std::uint32_t instance,
                                         std::int64_t peer_ns) const noexcept;

  // Takes pending heartbeats. Returns a mismatch message when a peer runs a
  // different scenario or run length (empty otherwise). Heartbeats are
  // taken and stamped on arrival by a listener and applied here: the loops
  // call it every iteration, so the listener's inbox never fills (else
  // heartbeats wait in the reader and are stamped only when taken here,
  // loosening the clock offsets). Never blocks on the listener; allocates
  // nothing once every peer was seen, unless it reports a mismatch.
  std::string poll();

  // Each peer's clock offset estimate (ClockOffsets).
  const ClockOffsets& clock_offsets() const noexcept { return clocks_; }
  // {"<peer>": {"offset_us", "uncertainty_us", "round_trip_min_us",
  // "round_trip_median_us", "drift_bound_us", "age_s", "samples",
  // "rejected": {"negative_round_trip", "stale", "implausible"}}}, the peer
  // named by its role (plant_sim, master_node, ...), with ".<instance>"
  // when several peers have that role. Peers without an accepted sample
  // have only samples and rejected.
  nlohmann::json clock_offsets_json() const;

  // Count of distinct peers (not us) of this role in at least `state`.
  std::size_t count(Role role, PeerState at_least) const;

  // True once every clock owner seen (plant_sim, a node with a polled
  // drive) has ended (done, failed or gone) — with one clock per site, the
  // run is over only when all sites are.
  bool all_plants_finished() const;

  const std::map<std::pair<std::uint8_t, std::uint32_t>, PeerInfo>& all() const { return peers_; }
  transport::ReadCondition read_condition() const { return reader_.read_condition(); }

 private:
  Context& ctx_;
  Role self_;
  std::uint32_t instance_;
  std::uint32_t manipulators_ = 0;
  std::int64_t release0_ns_ = 0;
  transport::Topic<msg::Heartbeat> topic_;
  transport::Writer<msg::Heartbeat> writer_;
  transport::Reader<msg::Heartbeat> reader_;
  std::map<std::pair<std::uint8_t, std::uint32_t>, PeerInfo> peers_;
  ClockOffsets clocks_;
  std::size_t echo_turn_ = 0;

  // Heartbeats taken by the data-available listener (DDS's receive thread)
  // the moment they arrive, stamped then, until poll() applies them: the
  // clock offsets' receive times are then arrival times, not the loop's
  // next poll. When the inbox is full the listener leaves them in the
  // reader, and poll() takes them itself (stamped when it does).
  struct Inbound {
    msg::Heartbeat hb;
    transport::SampleInfo info;
    std::uint64_t taken_ns;
  };
  static constexpr std::size_t kInbox = 64;
  std::mutex inbox_mutex_;
  std::array<Inbound, kInbox> inbox_{};
  std::size_t inbox_count_ = 0;
  // Set by the listener when it took heartbeats; true at first, for those
  // that came before it was attached.
  std::atomic<bool> arrived_{true};
  std::optional<transport::DataListener> listener_;  // last: removed first

  void take_into_inbox();  // with inbox_mutex_ held
  void apply(const msg::Heartbeat& hb, const transport::SampleInfo& info, std::uint64_t taken_ns,
             std::string& mismatch);
  void take_echoes(const msg::Heartbeat& hb, std::uint64_t taken_ns);
};

// How waiting for the peers ended: exit_code is 0 when ready, else what the
// process should exit with (2 scenario mismatch, 130 interrupted, 1 timeout).
struct StartupResult {
  int exit_code = 0;
  std::string message;
  bool ready() const noexcept { return exit_code == 0; }
};

// Waits (polling heartbeats on a waitset, bounded by `timeout_s`) until
// `ready()` returns true, announcing `state` meanwhile. On failure the
// message names what was missing or the mismatch; the failure is logged and
// announced.
template <typename Ready, typename Missing>
StartupResult wait_for(Context& ctx, Peers& peers, double timeout_s, Ready ready, Missing missing,
                       PeerState state = PeerState::starting);

// Realtime with one clock per site (a plant_sim or a node with a polled
// drive each): a start barrier. Each waits READY until every manipulator's
// clock owner is; the one that owns manipulator 0's clock then starts the
// run, and the others start when they see it running, so tick k of every
// site is released within about a one-way heartbeat latency of the others'
// (before each clock's own phase and drift), and the trace's rows, which
// join the sites by tick, are of nearly the same instant. `local_mask`: the
// manipulators this process owns the clock of.
//
// The one that starts the run sets its tick 0 `lead_ns` ahead and says so
// in its heartbeats (Peers::set_release0); each other one maps that instant
// to its own clock by the clock offset estimate and releases its tick 0
// then, so that a heartbeat's latency (across a link, tens of ms) does not
// put the sites' ticks apart. Returns, in `release0_ns`, tick 0's release
// on our clock: the leader's mapped, or now + lead_ns when it cannot be
// (no estimate yet, or an instant already past or implausibly far: said
// in the log).
StartupResult wait_at_start_barrier(Context& ctx, Peers& peers, std::uint32_t local_mask,
                                    std::int64_t lead_ns, std::int64_t& release0_ns);
// How far ahead the leader puts tick 0: 40 ms, plus with a link its
// largest one-way delay (so that the other sites hear of it in time).
std::int64_t start_lead_ns(const Context& ctx);
// A clock owner starts: announces running with its tick 0 at `release0_ns`
// (our clock), and says it again every 5 ms until 5 ms before it, so that
// a lost heartbeat (a link's loss) does not leave the other sites to start
// without it.
void announce_start(Peers& peers, std::int64_t release0_ns);

// The housekeeping every process loop does each iteration: a heartbeat at
// 10 Hz (with the tick and rejected count), the end of the run when every
// plant has finished (realtime), and the stall check (the startup timeout is
// added until the first input arrived, since the plant may still be waiting
// for a late peer).
class RunWatch {
 public:
  RunWatch(Context& ctx, Peers& peers) : ctx_(ctx), peers_(peers), last_progress_(monotonic_ns()) {}
  enum class Verdict { go, plants_finished, stalled };
  Verdict check(std::uint64_t tick, std::uint64_t rejected, bool started);
  void progress() noexcept { last_progress_ = monotonic_ns(); }
  double stall_limit_s(bool started) const noexcept {
    return ctx_.options.stall_timeout_s + (started ? 0.0 : ctx_.options.startup_timeout_s);
  }

 private:
  Context& ctx_;
  Peers& peers_;
  std::int64_t last_progress_;
  std::int64_t next_beat_ = 0;
};

}  // namespace teleop::process

#include "teleop/process/peers_inl.hpp"
