#include "teleop/process/peers.hpp"

#include "teleop/scenario/link_ends.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace teleop::process {

Peers::Peers(Context& ctx, Role self, std::uint32_t instance)
    : ctx_(ctx),
      self_(self),
      instance_(instance),
      topic_(ctx.participant, transport::qos::heartbeat(std::chrono::seconds(2))),
      writer_(ctx.publisher, topic_),
      reader_(ctx.subscriber, topic_) {
  listener_.emplace(reader_.node(), [this] {
    const std::lock_guard<std::mutex> lock(inbox_mutex_);
    take_into_inbox();
    arrived_.store(true, std::memory_order_release);
  });
}

void Peers::take_into_inbox() {
  while (inbox_count_ < kInbox) {
    Inbound& in = inbox_[inbox_count_];
    if (reader_.take(in.hb, in.info) <= 0) return;
    in.taken_ns = static_cast<std::uint64_t>(monotonic_ns());
    ++inbox_count_;
  }
}

void Peers::announce(PeerState state, std::uint64_t tick, std::uint64_t rejected) {
  msg::Heartbeat hb{};
  hb.role = static_cast<std::uint8_t>(self_);
  hb.instance = instance_;
  hb.scenario_hash = ctx_.scenario.content_hash;
  hb.state = static_cast<std::uint8_t>(state);
  hb.tick = tick;
  hb.total_ticks = ctx_.ticks;
  hb.rejected_samples = rejected;
  hb.manipulators = manipulators_;
  hb.release0_ns = release0_ns_;
  // The peers heard from, in turns from echo_turn_ when they outnumber the
  // echoes.
  const std::size_t n = clocks_.size();
  const std::size_t count = std::min<std::size_t>(n, msg::max_heartbeat_echoes);
  for (std::size_t i = 0; i < n && hb.echo_count < count; ++i) {
    const ClockOffsets::Peer& p = clocks_[(echo_turn_ + i) % n];
    if (!p.heard) continue;
    msg::HeartbeatEcho& e = hb.echoes[hb.echo_count++];
    e.role = p.role;
    e.instance = p.instance;
    e.peer_send_ns = p.peer_send_ns;
    e.local_recv_ns = p.local_recv_ns;
  }
  if (n > count) echo_turn_ = (echo_turn_ + count) % n;
  hb.send_ns = static_cast<std::uint64_t>(monotonic_ns());
  clocks_.sent(hb.send_ns);
  (void)writer_.write(hb);
}

void Peers::take_echoes(const msg::Heartbeat& hb, std::uint64_t taken_ns) {
  ClockOffsets::Peer* from = clocks_.heard(hb.role, hb.instance, hb.send_ns, taken_ns);
  if (!from) return;
  if (hb.echo_count > msg::max_heartbeat_echoes) {
    ++from->offset.implausible;  // the echoes are ignored, the rest of the beat is not
    return;
  }
  for (std::size_t i = 0; i < hb.echo_count; ++i) {
    const msg::HeartbeatEcho& e = hb.echoes[i];
    if (e.role != static_cast<std::uint8_t>(self_) || e.instance != instance_) continue;
    (void)clocks_.echo(*from, e.peer_send_ns, e.local_recv_ns, hb.send_ns, taken_ns);
  }
}

nlohmann::json Peers::clock_offsets_json() const {
  nlohmann::json out = nlohmann::json::object();
  const std::int64_t now = monotonic_ns();
  for (std::size_t i = 0; i < clocks_.size(); ++i) {
    const ClockOffsets::Peer& p = clocks_[i];
    std::string name = to_string(static_cast<Role>(p.role));
    for (std::size_t j = 0; j < clocks_.size(); ++j) {
      if (j != i && clocks_[j].role == p.role) {
        name += "." + std::to_string(p.instance);
        break;
      }
    }
    const ClockOffset& c = p.offset;
    nlohmann::json r{{"samples", c.samples()},
                     {"rejected",
                      {{"negative_round_trip", c.negative_round_trip},
                       {"stale", c.stale},
                       {"implausible", c.implausible}}}};
    if (const ClockOffset::Estimate e = c.estimate(); e.valid) {
      r["offset_us"] = static_cast<double>(e.offset_ns) * 1e-3;
      r["uncertainty_us"] = static_cast<double>(e.uncertainty_ns) * 1e-3;
      r["round_trip_min_us"] = static_cast<double>(e.round_trip_min_ns) * 1e-3;
      r["round_trip_median_us"] = static_cast<double>(e.round_trip_median_ns) * 1e-3;
      r["drift_bound_us"] = static_cast<double>(e.drift_bound_ns) * 1e-3;
      r["age_s"] = static_cast<double>(now - e.taken_at_ns) * 1e-9;
    }
    out[name] = std::move(r);
  }
  return out;
}

std::string Peers::poll() {
  std::string mismatch;
  {
    // The loops poll every iteration, under their own lock: with nothing
    // arrived since the last poll, no lock and no DDS call; and never a wait
    // on the listener (its heartbeats are then taken on a later iteration).
    if (!arrived_.exchange(false, std::memory_order_acquire)) return mismatch;
    const std::unique_lock<std::mutex> lock(inbox_mutex_, std::try_to_lock);
    if (!lock.owns_lock()) {
      arrived_.store(true, std::memory_order_release);  // the next poll takes them
      return mismatch;
    }
    for (;;) {
      take_into_inbox();  // what the listener left in the reader, or that came before it
      if (inbox_count_ == 0) break;
      for (std::size_t i = 0; i < inbox_count_; ++i) {
        apply(inbox_[i].hb, inbox_[i].info, inbox_[i].taken_ns, mismatch);
      }
      inbox_count_ = 0;
    }
  }
  return mismatch;
}

void Peers::apply(const msg::Heartbeat& hb, const transport::SampleInfo& info,
                  std::uint64_t taken_ns, std::string& mismatch) {
  if (hb.role == static_cast<std::uint8_t>(self_) && hb.instance == instance_) return;
  PeerInfo& p = peers_[{hb.role, hb.instance}];
  if (!info.valid_data) {
    p.alive = info.instance_state == transport::InstanceState::alive;
    return;
  }
  p.role = static_cast<Role>(hb.role);
  p.instance = hb.instance;
  p.scenario_hash = hb.scenario_hash;
  p.total_ticks = hb.total_ticks;
  p.state = static_cast<PeerState>(hb.state);
  p.tick = hb.tick;
  p.rejected_samples = hb.rejected_samples;
  p.manipulators = hb.manipulators;
  p.release0_ns = hb.release0_ns;
  p.alive = true;
  take_echoes(hb, taken_ns);
  if (hb.scenario_hash != ctx_.scenario.content_hash && mismatch.empty()) {
    mismatch = fmt::format(
        "{} runs a different scenario: its hash is {:016x}, ours ({}) is {:016x}; start every "
        "process with the same scenario file",
        to_string(p.role), hb.scenario_hash, ctx_.options.scenario_path,
        ctx_.scenario.content_hash);
  } else if (hb.total_ticks != ctx_.ticks && mismatch.empty()) {
    mismatch = fmt::format("{} runs {} ticks, we run {}: give every process the same --duration",
                           to_string(p.role), hb.total_ticks, ctx_.ticks);
  }
}

RunWatch::Verdict RunWatch::check(std::uint64_t tick, std::uint64_t rejected, bool started) {
  const std::int64_t now = monotonic_ns();
  // Every call (most often nothing to apply): the heartbeat inbox never
  // fills.
  (void)peers_.poll();
  if (now >= next_beat_) {
    peers_.announce(PeerState::running, tick, rejected);
    next_beat_ = now + 100'000'000;
    // In realtime the last samples may be lost: the plants end the run.
    if (ctx_.options.mode == Mode::realtime && peers_.all_plants_finished()) {
      return Verdict::plants_finished;
    }
  }
  if (now - last_progress_ > static_cast<std::int64_t>(stall_limit_s(started) * 1e9)) {
    return Verdict::stalled;
  }
  return Verdict::go;
}

bool Peers::all_plants_finished() const {
  bool any = false;
  for (const auto& [key, p] : peers_) {
    if (!p.owns_clock()) continue;
    any = true;
    if (p.alive && p.state != PeerState::done && p.state != PeerState::failed) return false;
  }
  return any;
}

std::size_t Peers::count(Role role, PeerState at_least) const {
  std::size_t n = 0;
  for (const auto& [key, p] : peers_) {
    if (p.role == role && p.alive && static_cast<int>(p.state) >= static_cast<int>(at_least) &&
        p.state != PeerState::failed && p.state != PeerState::done) {
      ++n;
    }
  }
  return n;
}

}  // namespace teleop::process

namespace teleop::process {

std::optional<std::int64_t> Peers::local_time(Role role, std::uint32_t instance,
                                              std::int64_t peer_ns) const noexcept {
  for (std::size_t i = 0; i < clocks_.size(); ++i) {
    const ClockOffsets::Peer& p = clocks_[i];
    if (p.role != static_cast<std::uint8_t>(role) || p.instance != instance) continue;
    const ClockOffset::Estimate e = p.offset.estimate();
    if (!e.valid) return std::nullopt;
    return peer_ns - e.offset_ns;  // offset: the peer's clock minus ours
  }
  return std::nullopt;
}

void announce_start(Peers& peers, std::int64_t release0_ns) {
  peers.set_release0(release0_ns);
  peers.announce(PeerState::running);
  for (std::int64_t at = monotonic_ns() + 5'000'000; at < release0_ns - 5'000'000;
       at += 5'000'000) {
    sleep_until_ns(at);
    peers.announce(PeerState::running);
  }
}

std::int64_t start_lead_ns(const Context& ctx) {
  std::int64_t lead = 40'000'000;
  if (ctx.scenario.link) {
    const control::LinkConfig c = scenario::link_config(ctx.scenario);
    lead += static_cast<std::int64_t>(control::max_delay_ticks(c)) * ctx.period_ns;
  }
  return lead;
}

namespace {

// The leader's tick 0 on our clock, when it can be trusted: an estimate of
// its clock, and an instant ahead of now but not beyond the lead.
std::optional<std::int64_t> leader_release0(Context& ctx, const Peers& peers,
                                            std::int64_t lead_ns) {
  for (const auto& [key, p] : peers.all()) {
    if (!(p.owns_clock() && p.alive && p.state == PeerState::running && (p.manipulators & 1u))) {
      continue;
    }
    if (p.release0_ns == 0) return std::nullopt;
    const auto t0 = peers.local_time(p.role, p.instance, p.release0_ns);
    const std::int64_t now = monotonic_ns();
    if (!t0) {
      ctx.log->warn("no clock offset estimate of {} yet: tick 0 {} ms from now, not at its tick 0",
                    to_string(p.role), lead_ns / 1'000'000);
      return std::nullopt;
    }
    if (*t0 <= now || *t0 > now + lead_ns) {
      ctx.log->warn("{}'s tick 0 is {:.1f} ms from now on our clock: tick 0 {} ms from now instead",
                    to_string(p.role), static_cast<double>(*t0 - now) * 1e-6, lead_ns / 1'000'000);
      return std::nullopt;
    }
    return t0;
  }
  return std::nullopt;
}

}  // namespace

StartupResult wait_at_start_barrier(Context& ctx, Peers& peers, std::uint32_t local_mask,
                                    std::int64_t lead_ns, std::int64_t& release0_ns) {
  const std::size_t n = ctx.scenario.manipulators.size();
  const bool leader = (local_mask & 1u) != 0;
  const std::uint32_t all_mask = (1u << n) - 1u;
  const auto clocks_ready = [&] {
    std::uint32_t seen = local_mask;
    for (const auto& [key, p] : peers.all()) {
      if (p.owns_clock() && p.alive &&
          (p.state == PeerState::ready || p.state == PeerState::running)) {
        seen |= p.manipulators;
      }
    }
    return seen == all_mask;
  };
  const auto leader_running = [&] {
    for (const auto& [key, p] : peers.all()) {
      if (p.owns_clock() && p.alive && p.state == PeerState::running && (p.manipulators & 1u)) {
        return true;
      }
    }
    return false;
  };
  peers.announce(PeerState::ready);
  const StartupResult r = wait_for(
      ctx, peers, ctx.options.startup_timeout_s,
      [&] { return leader ? clocks_ready() : leader_running(); },
      [&] {
        return leader ? std::string("the other sites' clocks (plant_sim or a node's drive)")
                      : "the clock of " + ctx.scenario.manipulators[0].id + " to start";
      },
      PeerState::ready);
  const std::optional<std::int64_t> t0 =
      leader || !r.ready() ? std::nullopt : leader_release0(ctx, peers, lead_ns);
  release0_ns = t0 ? *t0 : monotonic_ns() + lead_ns;
  return r;
}

}  // namespace teleop::process
