#include "teleop/process/link_bridge.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace teleop::process {

nlohmann::json BridgeCounters::to_json() const {
  return {{"received", received},         {"lost", lost},           {"late", late},
          {"dropped_full", dropped_full}, {"forwarded", forwarded}, {"not_crossing", not_crossing},
          {"rejected", rejected}};
}

namespace {

BridgeCounters& operator+=(BridgeCounters& a, const BridgeCounters& b) noexcept {
  a.received += b.received;
  a.lost += b.lost;
  a.late += b.late;
  a.dropped_full += b.dropped_full;
  a.forwarded += b.forwarded;
  a.not_crossing += b.not_crossing;
  a.rejected += b.rejected;
  return a;
}

std::uint64_t non_negative(std::int64_t ns) noexcept {
  return ns > 0 ? static_cast<std::uint64_t>(ns) : 0;
}

nlohmann::json percentiles_us(const Histogram& h) {
  return {{"count", h.count()},
          {"p50_us", h.percentile(0.50) * 1e-3},
          {"p99_us", h.percentile(0.99) * 1e-3},
          {"max_us", static_cast<double>(h.max()) * 1e-3}};
}

const char* way_name(control::LinkWay way) noexcept {
  return way == control::to_coordinator ? "to_coordinator" : "from_coordinator";
}

template <typename T>
nlohmann::json queue_json(const control::LinkQueue<T>& q) {
  const auto& c = q.counters();
  return {{"sent", c.sent},           {"lost", c.lost},
          {"late", c.late},           {"superseded", c.superseded},
          {"delivered", c.delivered}, {"arrivals", q.arrivals()}};
}

template <typename T>
nlohmann::json line_json(const DelayLine<T>& line) {
  nlohmann::json j = line.counters.to_json();
  j["hold_us"] = percentiles_us(line.hold_ns);
  j["lateness_us"] = percentiles_us(line.lateness_ns);
  return j;
}

}  // namespace

// --- DelayLine -------------------------------------------------------------

template <typename T>
Crossing DelayLine<T>::receive(const T& sample, std::uint64_t tick, const control::LinkFate& fate,
                               std::int64_t now_ns) noexcept {
  ++counters.received;
  if (fate.lost) {
    ++counters.lost;
    return Crossing::lost;
  }
  if (newest_forwarded_ && tick <= *newest_forwarded_) {
    ++counters.late;  // a newer one has gone already
    return Crossing::lost;
  }
  if (count_ == slots_.size()) {
    erase(0);
    ++counters.dropped_full;
  }
  const std::int64_t release = release_ns(now_ns, fate);
  slots_[count_] = Slot{sample, tick, now_ns, release};
  // Ties keep receipt order: only a strictly earlier release moves ahead.
  if (release < next_release_) {
    next_release_ = release;
    next_index_ = count_;
  }
  ++count_;
  return Crossing::queued;
}

template <typename T>
bool DelayLine<T>::pop(std::int64_t now_ns, T& out) noexcept {
  while (count_ > 0 && next_release_ <= now_ns) {
    const Slot& s = slots_[next_index_];
    // Reordered by the jitter: the receivers keep only newer ticks, so an
    // older one would only be rejected there.
    if (newest_forwarded_ && s.tick <= *newest_forwarded_) {
      ++counters.late;
      erase(next_index_);
      continue;
    }
    out = s.sample;
    hold_ns.add(non_negative(now_ns - s.received_ns));
    lateness_ns.add(non_negative(now_ns - s.release_ns));
    newest_forwarded_ = s.tick;
    ++counters.forwarded;
    // The one forwarded goes, and with it every older one still queued:
    // each would be dropped as late at its release anyway, and waking the
    // forwarder for it costs a context switch for nothing (about half the
    // samples under a jitter of a tenth of the delay).
    std::size_t kept = 0;
    for (std::size_t n = 0; n < count_; ++n) {
      if (n == next_index_) continue;
      if (slots_[n].tick <= *newest_forwarded_) {
        ++counters.late;
        continue;
      }
      slots_[kept++] = slots_[n];
    }
    count_ = kept;
    rescan();
    return true;
  }
  return false;
}

template <typename T>
void DelayLine<T>::erase(std::size_t index) noexcept {
  // At most capacity slots move: a few dozen copies, no allocation.
  for (std::size_t n = index + 1; n < count_; ++n) slots_[n - 1] = slots_[n];
  --count_;
  rescan();
}

template <typename T>
void DelayLine<T>::rescan() noexcept {
  next_release_ = std::numeric_limits<std::int64_t>::max();
  next_index_ = 0;
  for (std::size_t n = 0; n < count_; ++n) {
    if (slots_[n].release_ns < next_release_) {
      next_release_ = slots_[n].release_ns;
      next_index_ = n;
    }
  }
}

template class DelayLine<msg::ManipulatorState>;
template class DelayLine<msg::AccelerationCommand>;
template class DelayLine<msg::Heartbeat>;

// --- LockstepStream --------------------------------------------------------

template <typename T>
Crossing LockstepStream<T>::on_sample(const T& in, T& out) noexcept {
  ++counters.received;
  if (in.tick != next_) {
    ++counters.rejected;
    return Crossing::rejected;
  }
  // As the in-process run's Link: push tick k's sample with its fate, take
  // what arrives for tick k.
  const control::LinkFate fate = control::link_fate(*config_, way_, stream_, in.tick);
  if (fate.lost) ++counters.lost;
  queue_.push(in, in.tick, fate);
  const auto d = queue_.take(in.tick);
  out = d ? d->sample : T{};
  out.manipulator = in.manipulator;
  out.tick = in.tick;
  out.link.delivered = d.has_value();
  out.link.sent_tick = d ? d->sent_tick : 0;
  ++next_;
  ++counters.forwarded;
  return Crossing::forward;
}

template class LockstepStream<msg::ManipulatorState>;
template class LockstepStream<msg::AccelerationCommand>;

// --- LinkBridge ------------------------------------------------------------

LinkBridge::LinkBridge(const control::LinkConfig& config, std::vector<bool> remote, Mode mode)
    : config_(config), remote_(std::move(remote)), mode_(mode), m_(remote_.size()) {
  const std::uint64_t depth = control::max_delay_ticks(config_);
  const std::size_t capacity = static_cast<std::size_t>(depth) + kQueueMargin;
  for (std::size_t i = 0; i < m_.size(); ++i) {
    if (!remote_[i]) continue;
    const auto stream = static_cast<std::uint32_t>(i);
    if (mode_ == Mode::lockstep) {
      m_[i].lockstep_state.emplace(config_, control::to_coordinator, stream);
      m_[i].lockstep_command.emplace(config_, control::from_coordinator, stream);
    } else {
      m_[i].realtime_state.emplace(capacity);
      m_[i].realtime_command.emplace(capacity);
    }
  }
  if (mode_ == Mode::realtime) {
    // Heartbeats come at most kHeartbeatRateHz: this many are on the way at once.
    const double in_flight =
        std::ceil(static_cast<double>(depth) * config_.period_s * kHeartbeatRateHz);
    const std::size_t hb_capacity = static_cast<std::size_t>(in_flight) + kQueueMargin;
    for (PeerTable& t : hb_) {
      for (Peer& p : t.peers) p.line.emplace(hb_capacity);
    }
  }
}

namespace {

// A state or a command of manipulator `in.manipulator` at the bridge: not
// the link's (beside the coordinator), through its lockstep stream, or
// into its delay line with its fate.
template <typename T>
Crossing cross(const control::LinkConfig& config, control::LinkWay way, Mode mode,
               BridgeCounters& beside, std::optional<LockstepStream<T>>& lockstep,
               std::optional<DelayLine<T>>& realtime, bool remote, const T& in, std::int64_t now_ns,
               T& out) noexcept {
  if (!remote) {
    ++beside.received;
    ++beside.not_crossing;
    return Crossing::not_crossing;
  }
  if (mode == Mode::lockstep) return lockstep->on_sample(in, out);
  const control::LinkFate fate =
      control::link_fate(config, way, static_cast<std::uint32_t>(in.manipulator), in.tick);
  return realtime->receive(in, in.tick, fate, now_ns);
}

}  // namespace

Crossing LinkBridge::state(const msg::ManipulatorState& in, std::int64_t now_ns,
                           msg::ManipulatorState& out) noexcept {
  const std::size_t i = in.manipulator;
  if (i >= m_.size()) return unknown(control::to_coordinator);
  Manipulator& m = m_[i];
  return cross(config_, control::to_coordinator, mode_, m.state_local, m.lockstep_state,
               m.realtime_state, remote_[i], in, now_ns, out);
}

Crossing LinkBridge::command(const msg::AccelerationCommand& in, std::int64_t now_ns,
                             msg::AccelerationCommand& out) noexcept {
  const std::size_t i = in.manipulator;
  if (i >= m_.size()) return unknown(control::from_coordinator);
  Manipulator& m = m_[i];
  return cross(config_, control::from_coordinator, mode_, m.command_local, m.lockstep_command,
               m.realtime_command, remote_[i], in, now_ns, out);
}

Crossing LinkBridge::unknown(control::LinkWay way) noexcept {
  ++unknown_[way].received;
  ++unknown_[way].rejected;
  return Crossing::rejected;
}

LinkBridge::Peer* LinkBridge::find_peer(control::LinkWay way, std::uint8_t role,
                                        std::uint32_t instance, bool add) noexcept {
  PeerTable& t = hb_[way];
  for (std::size_t n = 0; n < t.used; ++n) {
    if (t.peers[n].role == role && t.peers[n].instance == instance) return &t.peers[n];
  }
  if (!add || t.used == t.peers.size()) return nullptr;
  Peer& p = t.peers[t.used++];
  p.role = role;
  p.instance = instance;
  return &p;
}

Crossing LinkBridge::heartbeat(control::LinkWay way, const msg::Heartbeat& hb,
                               std::int64_t now_ns) noexcept {
  Peer* p = find_peer(way, hb.role, hb.instance, true);
  if (!p) {
    ++hb_[way].overflow.received;
    ++hb_[way].overflow.rejected;
    return Crossing::rejected;
  }
  p->state = hb.state;
  p->gone = false;
  p->gone_pending = false;
  const std::uint64_t tick = p->count++;
  if (mode_ == Mode::lockstep) {
    ++p->counters.received;
    ++p->counters.forwarded;
    return Crossing::forward;
  }
  const auto index = static_cast<std::uint32_t>(p - hb_[way].peers.data());
  const control::LinkFate fate = control::link_fate(config_, way, kHeartbeatStream0 + index, tick);
  return p->line->receive(hb, tick, fate, now_ns);
}

bool LinkBridge::heartbeat_gone(control::LinkWay way, std::uint8_t role,
                                std::uint32_t instance) noexcept {
  Peer* p = find_peer(way, role, instance, false);
  if (!p || p->gone) return false;
  p->gone = true;
  if (mode_ == Mode::lockstep) return true;
  p->gone_pending = true;  // after its heartbeats still on the way
  return false;
}

Crossing LinkBridge::truth(const msg::PlantTruth& in) noexcept {
  const std::size_t i = in.manipulator;
  if (i >= m_.size()) {
    ++unknown_[control::to_coordinator].received;
    ++unknown_[control::to_coordinator].rejected;
    return Crossing::rejected;
  }
  // Whichever manipulators site B's plant_sim simulates (with one plant_sim
  // for both sites, the master's too): their truth exists only there.
  BridgeCounters& c = m_[i].truth;
  ++c.received;
  ++c.forwarded;
  return Crossing::forward;
}

std::int64_t LinkBridge::next_release_ns() const noexcept {
  std::int64_t next = std::numeric_limits<std::int64_t>::max();
  for (const Manipulator& m : m_) {
    if (m.realtime_state) next = std::min(next, m.realtime_state->next_release_ns());
    if (m.realtime_command) next = std::min(next, m.realtime_command->next_release_ns());
  }
  for (const PeerTable& t : hb_) {
    for (std::size_t n = 0; n < t.used; ++n) {
      const Peer& p = t.peers[n];
      if (!p.line) continue;
      if (p.gone_pending && p.line->empty()) return std::numeric_limits<std::int64_t>::min();
      next = std::min(next, p.line->next_release_ns());
    }
  }
  return next;
}

bool LinkBridge::pop_heartbeat(std::int64_t now_ns, Released& out) noexcept {
  for (std::size_t way = 0; way < hb_.size(); ++way) {
    PeerTable& t = hb_[way];
    for (std::size_t n = 0; n < t.used; ++n) {
      Peer& p = t.peers[n];
      if (!p.line) continue;
      out.way = static_cast<control::LinkWay>(way);
      if (p.line->next_release_ns() <= now_ns && p.line->pop(now_ns, out.heartbeat)) {
        out.kind = Released::Kind::heartbeat;
        return true;
      }
      if (p.gone_pending && p.line->empty()) {
        p.gone_pending = false;
        out.kind = Released::Kind::heartbeat_gone;
        out.heartbeat = msg::Heartbeat{};
        out.heartbeat.role = p.role;
        out.heartbeat.instance = p.instance;
        return true;
      }
    }
  }
  return false;
}

bool LinkBridge::pop_due(std::int64_t now_ns, Released& out) noexcept {
  // Manipulator streams first, earliest release first across them; a
  // heartbeat a few microseconds later matters to nobody.
  for (;;) {
    std::int64_t best = std::numeric_limits<std::int64_t>::max();
    std::size_t which = 0;
    bool is_command = false;
    for (std::size_t i = 0; i < m_.size(); ++i) {
      const Manipulator& m = m_[i];
      if (m.realtime_state && m.realtime_state->next_release_ns() < best) {
        best = m.realtime_state->next_release_ns();
        which = i;
        is_command = false;
      }
      if (m.realtime_command && m.realtime_command->next_release_ns() < best) {
        best = m.realtime_command->next_release_ns();
        which = i;
        is_command = true;
      }
    }
    if (best > now_ns) break;
    Manipulator& m = m_[which];
    if (is_command) {
      if (m.realtime_command->pop(now_ns, out.command)) {
        out.kind = Released::Kind::command;
        out.way = control::from_coordinator;
        return true;
      }
    } else if (m.realtime_state->pop(now_ns, out.state)) {
      out.kind = Released::Kind::state;
      out.way = control::to_coordinator;
      return true;
    }
  }
  return pop_heartbeat(now_ns, out);
}

bool LinkBridge::samples_in_flight() const noexcept {
  for (const Manipulator& m : m_) {
    if (m.realtime_state && !m.realtime_state->empty()) return true;
    if (m.realtime_command && !m.realtime_command->empty()) return true;
  }
  return false;
}

bool LinkBridge::peers_finished() const noexcept {
  bool any = false;
  for (const PeerTable& t : hb_) {
    for (std::size_t n = 0; n < t.used; ++n) {
      const Peer& p = t.peers[n];
      any = true;
      if (!p.gone && p.state < static_cast<std::uint8_t>(PeerState::done)) return false;
    }
  }
  return any;
}

std::uint64_t LinkBridge::expected_tick(control::LinkWay way, std::size_t i) const noexcept {
  if (i >= m_.size()) return 0;
  const Manipulator& m = m_[i];
  if (way == control::to_coordinator) {
    return m.lockstep_state ? m.lockstep_state->next_tick() : 0;
  }
  return m.lockstep_command ? m.lockstep_command->next_tick() : 0;
}

namespace {

nlohmann::json stream_entry(const char* kind, control::LinkWay way, std::uint32_t stream) {
  return {{"kind", kind}, {"way", way_name(way)}, {"stream", stream}};
}

// A remote manipulator's stream in either mode, or a local one's counters.
template <typename T>
nlohmann::json manipulator_stream(const char* kind, control::LinkWay way, std::size_t i,
                                  const std::optional<LockstepStream<T>>& lockstep,
                                  const std::optional<DelayLine<T>>& realtime,
                                  const BridgeCounters& local) {
  nlohmann::json j = stream_entry(kind, way, static_cast<std::uint32_t>(i));
  j["manipulator"] = i;
  j["remote"] = lockstep || realtime;
  if (lockstep) {
    j["counters"] = lockstep->counters.to_json();
    j["link_queue"] = queue_json(lockstep->queue());
  } else if (realtime) {
    j["counters"] = line_json(*realtime);
  } else {
    j["counters"] = local.to_json();
  }
  return j;
}

}  // namespace

nlohmann::json LinkBridge::figures() const {
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t i = 0; i < m_.size(); ++i) {
    const Manipulator& m = m_[i];
    out.push_back(manipulator_stream("state", control::to_coordinator, i, m.lockstep_state,
                                     m.realtime_state, m.state_local));
    out.push_back(manipulator_stream("command", control::from_coordinator, i, m.lockstep_command,
                                     m.realtime_command, m.command_local));
    nlohmann::json t =
        stream_entry("truth", control::to_coordinator, static_cast<std::uint32_t>(i));
    t["manipulator"] = i;
    t["counters"] = m.truth.to_json();
    out.push_back(std::move(t));
  }
  for (std::size_t way = 0; way < hb_.size(); ++way) {
    const PeerTable& tab = hb_[way];
    const auto w = static_cast<control::LinkWay>(way);
    for (std::size_t n = 0; n < tab.used; ++n) {
      const Peer& p = tab.peers[n];
      nlohmann::json j =
          stream_entry("heartbeat", w, kHeartbeatStream0 + static_cast<std::uint32_t>(n));
      j["role"] = to_string(static_cast<Role>(p.role));
      j["instance"] = p.instance;
      j["heartbeats"] = p.count;
      j["counters"] = p.line ? line_json(*p.line) : p.counters.to_json();
      out.push_back(std::move(j));
    }
    if (tab.overflow.received > 0) {
      nlohmann::json j = stream_entry("heartbeat", w, 0);
      j["beyond_table"] = true;
      j["counters"] = tab.overflow.to_json();
      out.push_back(std::move(j));
    }
    if (unknown_[way].received > 0) {
      nlohmann::json j = stream_entry("unknown_manipulator", w, 0);
      j["counters"] = unknown_[way].to_json();
      out.push_back(std::move(j));
    }
  }
  return out;
}

nlohmann::json LinkBridge::totals() const {
  BridgeCounters state, command, heartbeat, truth;
  for (const Manipulator& m : m_) {
    state += m.lockstep_state   ? m.lockstep_state->counters
             : m.realtime_state ? m.realtime_state->counters
                                : m.state_local;
    command += m.lockstep_command   ? m.lockstep_command->counters
               : m.realtime_command ? m.realtime_command->counters
                                    : m.command_local;
    truth += m.truth;
  }
  for (const PeerTable& t : hb_) {
    for (std::size_t n = 0; n < t.used; ++n) {
      heartbeat += t.peers[n].line ? t.peers[n].line->counters : t.peers[n].counters;
    }
    heartbeat += t.overflow;
  }
  state += unknown_[control::to_coordinator];
  command += unknown_[control::from_coordinator];
  return {{"state", state.to_json()},
          {"command", command.to_json()},
          {"heartbeat", heartbeat.to_json()},
          {"truth", truth.to_json()}};
}

}  // namespace teleop::process
