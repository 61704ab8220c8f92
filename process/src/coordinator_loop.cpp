#include "teleop/process/coordinator_loop.hpp"

#include <algorithm>

#include "teleop/scenario/builders.hpp"

namespace teleop::process {

CoordinatorLoop::CoordinatorLoop(const scenario::Scenario& s, std::uint64_t ticks, bool lockstep,
                                 std::uint32_t instance)
    : n_(s.manipulators.size()),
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
  if (!lockstep) {
    server_.emplace(coordinator_,
                    PerNodeServer::Config{n_, s.period_s, s.safety.watchdog, s.safety.hold_after_s,
                                          s.safety.reengage_rate_m_per_s});
  }
}

bool CoordinatorLoop::on_state(const msg::ManipulatorState& st, std::int64_t now_ns) {
  if (!gate_.admit(st)) return false;
  if (st.tick >= ticks_) return gate_.stale();
  if (!lockstep_) {
    if (!server_->accept(st.manipulator, st.tick, st.position_m, st.velocity_m_s, st.fhat_ext_N,
                         st.sensor_publish_ns, now_ns)) {
      return gate_.stale();
    }
    started_ = true;
    return true;
  }
  Latest& l = latest_[st.manipulator];
  if (st.tick < next_tick_ || (l.valid && st.tick <= l.tick)) return gate_.stale();
  l = {true, st.tick, st.position_m, st.velocity_m_s, st.fhat_ext_N, st.sensor_publish_ns};
  started_ = true;
  return true;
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
  for (std::size_t i = 0; i < n_; ++i) {
    const int ii = static_cast<int>(i);
    x_(ii) = latest_[i].x;
    v_(ii) = latest_[i].v;
    f_(ii) = latest_[i].f;
  }
  coordinator_.step(static_cast<double>(tick) * period_s_, x_, v_, f_, output_);
  for (std::size_t i = 0; i < n_; ++i) {
    out_.commands[out_.command_count++] =
        command_sample(i, tick, output_.a(static_cast<int>(i)), false, output_.force_limited,
                       instance_, latest_[i].sensor_ns);
  }
  out_.statuses[out_.status_count++] = status_sample(instance_, tick, output_);
  next_tick_ = tick + 1;
  finished_ = next_tick_ >= ticks_;
}

void CoordinatorLoop::serve_each(std::int64_t now_ns) {
  if (!server_->ready()) return;
  for (std::size_t i = 0; i < n_; ++i) {
    if (!server_->pending(i)) continue;
    const PerNodeServer::Served r = server_->serve(i, now_ns);
    out_.commands[out_.command_count++] = command_sample(
        i, r.tick, r.accel_m_s2, r.hold, r.force_limited, instance_, r.sensor_publish_ns);
    ++serves_;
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
