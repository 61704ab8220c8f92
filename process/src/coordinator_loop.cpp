#include "teleop/process/coordinator_loop.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>

#include "teleop/scenario/requests.hpp"

#include "teleop/scenario/builders.hpp"

namespace teleop::process {

CoordinatorLoop::CoordinatorLoop(const scenario::Scenario& s, std::uint64_t ticks, bool lockstep,
                                 std::uint32_t instance)
    : scenario_(s),
      n_(s.manipulators.size()),
      ticks_(ticks),
      period_s_(s.period_s),
      lockstep_(lockstep),
      instance_(instance),
      reengage_rate_(s.safety.reengage_rate_m_per_s),
      coordinator_(scenario::make_coordinator(s)),
      output_(coordinator_.make_output()),
      gate_(n_, (1u << n_) - 1u),
      x_(static_cast<int>(n_)),
      v_(static_cast<int>(n_)),
      f_(static_cast<int>(n_)) {
  if (s.link) link_.emplace(s);
  if (!lockstep && !s.link) {
    server_.emplace(coordinator_,
                    PerNodeServer::Config{n_, s.period_s, s.safety.watchdog, s.safety.hold_after_s,
                                          s.safety.reengage_rate_m_per_s});
  }
}

bool CoordinatorLoop::on_state(const msg::ManipulatorState& st, std::int64_t now_ns) {
  if (!gate_.admit(st)) return false;
  if (st.tick >= ticks_) return gate_.stale();
  if (!lockstep_ && !link_) {
    if (!server_->accept(st.manipulator, st.tick, st.position_m, st.velocity_m_s, st.fhat_ext_N,
                         st.sensor_publish_ns, now_ns)) {
      return gate_.stale();
    }
    started_ = true;
    return true;
  }
  Latest& l = latest_[st.manipulator];
  // Lockstep: exactly the next tick. Realtime with a link: a node across it
  // is behind by the delay, so only newer than the last of the node's.
  const bool behind = lockstep_ && st.tick < next_tick_;
  if (behind || (l.valid && st.tick <= l.tick)) return gate_.stale();
  l = {true,    st.tick, st.position_m, st.velocity_m_s, st.fhat_ext_N, st.sensor_publish_ns,
       st.link, true};
  started_ = true;
  return true;
}

msg::ControlReply CoordinatorLoop::on_request(const msg::ControlRequest& request) {
  msg::ControlReply reply{};
  reply.request_id = request.request_id;
  reply.coordinator_id = instance_;
  const std::string text(request.text, strnlen(request.text, sizeof request.text));
  std::snprintf(reply.text, sizeof reply.text, "%s", text.c_str());
  const auto reject = [&](const std::string& why) {
    std::snprintf(reply.reason, sizeof reply.reason, "%s", why.c_str());
    events_.push({.kind = EventKind::request,
                  .tick = next_tick_,
                  .who = static_cast<std::uint32_t>(request.request_id)});
    return reply;
  };
  auto parsed = scenario::parse_request(scenario_, text);
  if (const auto* why = std::get_if<std::string>(&parsed)) return reject(*why);
  const control::OperatorRequest& r = std::get<control::OperatorRequest>(parsed);
  using Kind = control::OperatorRequest::Kind;
  const std::uint64_t tick = request.has_at_tick ? request.at_tick : next_tick_;
  // Clutched at `tick`, by the accepted requests of ticks up to it.
  const auto after = clutched_from_tick_.upper_bound(tick);
  const bool clutched = after != clutched_from_tick_.begin() && std::prev(after)->second;
  if (r.kind == Kind::clutch_on && clutched) return reject("already clutched at that tick");
  if (r.kind == Kind::clutch_off && !clutched) return reject("not clutched at that tick");
  if (tick < next_tick_) {
    return reject("tick " + std::to_string(tick) + " is already computed (next is " +
                  std::to_string(next_tick_) + ")");
  }
  if (tick >= ticks_) {
    return reject("tick " + std::to_string(tick) + " is after the run's last (" +
                  std::to_string(ticks_ - 1) + ")");
  }
  const bool room = lockstep_ ? coordinator_.schedule(r, tick) : server_->schedule(r, tick);
  if (!room) return reject("too many requests waiting for their tick");
  if (r.kind != Kind::set) clutched_from_tick_[tick] = r.kind == Kind::clutch_on;
  reply.accepted = true;
  reply.tick = tick;
  events_.push({.kind = EventKind::request,
                .tick = tick,
                .who = static_cast<std::uint32_t>(request.request_id),
                .flag = true});
  return reply;
}

const CoordinatorLoop::Out& CoordinatorLoop::serve(std::int64_t now_ns) {
  out_.command_count = 0;
  out_.status_count = 0;
  if (lockstep_) {
    // Exactly the next tick, from every node.
    bool all = true;
    for (std::size_t i = 0; i < n_; ++i)
      all = all && latest_[i].valid && latest_[i].tick == next_tick_;
    if (all) compute_gathered(next_tick_);
  } else if (link_) {
    serve_link();
  } else {
    serve_each(now_ns);
  }
  return out_;
}

void CoordinatorLoop::compute_gathered(std::uint64_t tick) {
  if (!computed_any_ && tick > 0) {
    coordinator_.begin_reengage(reengage_rate_);
    events_.push({.kind = EventKind::joined_reengaging, .tick = tick});
  }
  computed_any_ = true;
  if (link_) {
    compute_through_link(tick);
    return;
  }
  for (std::size_t i = 0; i < n_; ++i) {
    const int ii = static_cast<int>(i);
    x_(ii) = latest_[i].x;
    v_(ii) = latest_[i].v;
    f_(ii) = latest_[i].f;
  }
  coordinator_.step(static_cast<double>(tick) * period_s_, x_, v_, f_, output_);
  note_singular(output_.singular, tick);
  for (std::size_t i = 0; i < n_; ++i) {
    // A singular J(q): a = 0 and HOLD, as the in-process run asks its nodes.
    out_.commands[out_.command_count++] =
        command_sample(i, tick, output_.a(static_cast<int>(i)), output_.singular,
                       output_.limit_flags(i), instance_, latest_[i].sensor_ns);
  }
  out_.statuses[out_.status_count++] = status_sample(instance_, tick, output_);
  next_tick_ = tick + 1;
  finished_ = next_tick_ >= ticks_;
}

void CoordinatorLoop::serve_link() {
  std::optional<std::uint64_t> reached;  // the oldest newest tick of the site's nodes
  for (std::size_t i = 0; i < n_; ++i) {
    if (link_->remote(i)) continue;
    const std::uint64_t t = latest_[i].valid ? latest_[i].tick : 0;
    if (!latest_[i].valid || t < next_tick_) return;
    reached = reached ? std::min(*reached, t) : t;
  }
  if (!reached) return;  // validation keeps a node on the coordinator's site (realtime)
  compute_gathered(*reached);
}

void CoordinatorLoop::compute_through_link(std::uint64_t tick) {
  const double t = static_cast<double>(tick) * period_s_;
  std::array<scenario::CoordinatorEnd::View, control::kMaxManipulators> views{};
  for (std::size_t i = 0; i < n_; ++i) {
    Latest& l = latest_[i];
    const scenario::StateCrossing c{l.x, l.v, l.f, l.link.e_in_J};
    const bool delivered = l.valid && l.fresh && l.link.delivered;
    // A far site's tick may run a little ahead (realtime): as fresh as this tick's.
    views[i] = link_->receive(i, tick, delivered ? &c : nullptr, std::min(l.link.sent_tick, tick));
    l.fresh = false;
    const int ii = static_cast<int>(i);
    x_(ii) = views[i].state.x_m;
    v_(ii) = views[i].state.v_m_s;
    f_(ii) = views[i].state.fhat_N;
  }
  const bool holding = link_->settle(t, coordinator_);
  coordinator_.step(t, x_, v_, f_, output_);
  note_singular(output_.singular, tick);
  for (std::size_t i = 0; i < n_; ++i) {
    out_.commands[out_.command_count++] = command_sample(
        i, tick, link_->send(i, coordinator_, output_), instance_, latest_[i].sensor_ns);
  }
  msg::FunctionStatus& fs = out_.statuses[out_.status_count++];
  fs = status_sample(instance_, tick, output_);
  for (std::size_t i = 0; i < n_; ++i) {
    fs.state_age[i] = views[i].age_ticks;
    fs.rx_delay_state_s[i] = views[i].rx_delay_s;
  }
  fs.delay_hold = holding;
  next_tick_ = tick + 1;
  finished_ = next_tick_ >= ticks_;
}

void CoordinatorLoop::note_singular(bool singular, std::uint64_t tick) noexcept {
  if (singular) ++singular_ticks_;
  if (singular && !singular_) events_.push({.kind = EventKind::singular, .tick = tick});
  singular_ = singular;
}

void CoordinatorLoop::serve_each(std::int64_t now_ns) {
  if (!server_->ready()) return;
  for (std::size_t i = 0; i < n_; ++i) {
    if (!server_->pending(i)) continue;
    const PerNodeServer::Served r = server_->serve(i, now_ns);
    out_.commands[out_.command_count++] = command_sample(
        i, r.tick, r.accel_m_s2, r.hold, r.limit_flags, instance_, r.sensor_publish_ns);
    ++serves_;
    note_singular(server_->output(i).singular, r.tick);
    // One recorded status per tick: the first serve of each new tick.
    if (!last_status_tick_ || r.tick > *last_status_tick_) {
      out_.statuses[out_.status_count++] = status_sample(instance_, r.tick, server_->output(i));
      last_status_tick_ = r.tick;
    }
    if (r.joined && !logged_join_) {
      logged_join_ = true;
      events_.push({.kind = EventKind::joined_reengaging, .tick = r.tick});
    }
    if (r.event == PerNodeServer::Event::hold_began) {
      events_.push({.kind = EventKind::hold_began,
                    .tick = r.tick,
                    .who = static_cast<std::uint32_t>(r.stale_node),
                    .value = static_cast<double>(r.stale_age_ns) * 1e-9});
    } else if (r.event == PerNodeServer::Event::reengaged) {
      events_.push({.kind = EventKind::reengaged, .tick = r.tick});
    }
  }
  bool all_last = true;
  std::uint64_t oldest = UINT64_MAX;
  for (std::size_t i = 0; i < n_; ++i) {
    all_last = all_last && server_->tick(i) + 1 >= ticks_;
    oldest = std::min(oldest, server_->tick(i) + 1);
  }
  next_tick_ = oldest;
  if (all_last) finished_ = true;
}

}  // namespace teleop::process
