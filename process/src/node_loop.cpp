#include "teleop/process/node_loop.hpp"

#include <algorithm>
#include <cmath>

#include "teleop/scenario/builders.hpp"

namespace teleop::process {

NodeLoop::NodeLoop(const scenario::Scenario& s, std::size_t manipulator, std::uint64_t ticks,
                   bool lockstep)
    : me_(manipulator),
      ticks_(ticks),
      period_s_(s.period_s),
      steps_(s.inner_steps()),
      inner_s_(s.inner_period()),
      lockstep_(lockstep),
      command_wait_ns_(static_cast<std::int64_t>(std::llround(s.period_s * 1e9)) * 6 / 10),
      // The largest acceleration the scenario's coordinator can send this
      // manipulator: Σ_j |T⁻¹_ij| · limit_j (plus rounding room).
      max_command_accel_(scenario::max_command_accel(s, manipulator) * (1.0 + 1e-9)),
      node_(scenario::node_config(s, manipulator)),
      safety_(scenario::node_safety_config(s, manipulator)),
      gate_(s.manipulators.size(), 1u << manipulator) {
  if (s.link) {
    end_.emplace(s, manipulator);
    across_ = !lockstep && s.link->remote[manipulator];
  }
}

bool NodeLoop::acceptable(const msg::SensorSample& sample) {
  if (!gate_.admit(sample)) return false;
  // In lockstep exactly the next tick; in realtime the newest (older ones are stale).
  if (sample.tick < next_sensor_tick_ || (pending_ && sample.tick <= *pending_) ||
      sample.tick >= ticks_) {
    return gate_.stale();
  }
  return true;
}

// With a link the coupling c is not bounded by the coordinator's limits (it
// is a − g·z_used, the own part taken out), but c + g·z_used is the
// coordinator's acceleration, which is: the node checks that (and, in
// lockstep, that the command is the one for a tick it has sensed).
// NodeSafety's workspace and velocity limits act on what it makes of it
// with its own newer state.
bool NodeLoop::acceptable_across(const msg::AccelerationCommand& cmd) {
  const double a = cmd.accel_m_s2 + cmd.gain_x * cmd.used_x_m + cmd.gain_v * cmd.used_v_m_s +
                   cmd.gain_f * cmd.used_fhat_N;
  if (cmd.link.delivered && std::abs(a) > max_command_accel_) return gate_.implausible();
  if (newest_ && cmd.tick <= newest_->tick) return gate_.stale();
  if (cmd.tick >= ticks_) return gate_.stale();
  if (across_) return true;  // realtime across the link: any newer one, acted on at the next tick
  const bool sensed =
      pending_ ? cmd.tick <= *pending_ : (next_sensor_tick_ > 0 && cmd.tick < next_sensor_tick_);
  return sensed || gate_.stale();
}

NodeLoop::Out NodeLoop::on_sensor(const msg::SensorSample& sample, std::int64_t now_ns) {
  Out out;
  if (!acceptable(sample)) return out;
  // Realtime: a newer sample arrived before the command; act now on what we
  // have for the old tick, then take the new one.
  if (pending_) out.actuation = actuate(false);
  stats_.sensor_age_sum_ns += now_ns - sample.publish_ns;
  ++stats_.sensor_age_count;
  if (!first_sensed_ && sample.tick > 0) {
    // Joining a running system (a restart): start the observers from the
    // present state, and HOLD until fresh commands blend in.
    node_.start_at(sample.position_m, sample.applied_current_A);
    safety_.start_in_hold(sample.position_m);
    events_.push({.kind = EventKind::joined_in_hold,
                  .tick = sample.tick,
                  .who = static_cast<std::uint32_t>(me_)});
  }
  const std::uint64_t at = sample.tick * static_cast<std::uint64_t>(steps_);
  const std::uint64_t elapsed = last_observed_ ? at - *last_observed_ : 1;
  estimate_ = node_.observe(sample.position_m, sample.applied_current_A, elapsed);
  last_observed_ = at;
  out.state = state_sample(me_, sample.tick, estimate_, safety_.mode(), sample.publish_ns);
  if (end_) out.state->link = {true, sample.tick, end_->state(estimate_).e_in_J};
  pending_ = sample.tick;
  if (!first_sensed_) first_sensed_ = sample.tick;
  pending_sensor_ns_ = sample.publish_ns;
  deadline_ns_ = now_ns + command_wait_ns_;
  // Across the link in realtime: act now on what has arrived.
  if (across_) out.actuation = actuate(arrived_.has_value());
  return out;
}

bool NodeLoop::acceptable(const msg::AccelerationCommand& cmd) {
  if (!gate_.admit(cmd)) return false;
  if (end_) return acceptable_across(cmd);
  if (std::abs(cmd.accel_m_s2) > max_command_accel_) {
    return gate_.implausible();  // more than the coordinator can ever ask for
  }
  if (newest_ && cmd.tick <= newest_->tick) return gate_.stale();
  // A command must be for a tick this node has sensed (none yet: none).
  const bool sensed =
      pending_ ? cmd.tick <= *pending_ : (next_sensor_tick_ > 0 && cmd.tick < next_sensor_tick_);
  if (!sensed || cmd.tick >= ticks_) return gate_.stale();
  return true;
}

NodeLoop::Out NodeLoop::on_command(const msg::AccelerationCommand& cmd, std::int64_t now_ns) {
  Out out;
  if (!acceptable(cmd)) return out;
  newest_ = cmd;
  if (end_) arrived_ = cmd;  // delivered to the node's end when it acts
  if (across_) return out;
  if (pending_ && cmd.tick == *pending_) {
    stats_.command_age_sum_ns += now_ns - pending_sensor_ns_;
    ++stats_.command_age_count;
    out.actuation = actuate(true);
  }
  return out;
}

NodeLoop::Out NodeLoop::on_deadline(std::int64_t now_ns) {
  Out out;
  if (pending_ && !lockstep_ && now_ns >= deadline_ns_) out.actuation = actuate(false);
  return out;
}

void NodeLoop::through_link(std::uint64_t k) {
  // In lockstep teleop_link's sample for a tick nothing arrived for is
  // not a delivery.
  const msg::AccelerationCommand* d = arrived_ && arrived_->link.delivered ? &*arrived_ : nullptr;
  const scenario::CommandCrossing c = d ? crossing_of(*d) : scenario::CommandCrossing{};
  // A far site's tick may run a little ahead of this one's (realtime):
  // such a command is as fresh as one of this tick.
  const std::uint64_t sent = d ? std::min(d->link.sent_tick, k) : 0;
  act_ = end_->receive(k, static_cast<double>(k) * period_s_, d ? &c : nullptr, sent, estimate_);
  arrived_.reset();
}

msg::ActuationCommand NodeLoop::actuate(bool fresh) {
  const std::uint64_t k = *pending_;
  if (end_) through_link(k);
  const scenario::NodeActuation act = act_on_newest(k, 0);
  msg::ActuationCommand out = actuation_sample(me_, k, act, estimate_, fresh,
                                               newest_ ? &*newest_ : nullptr, pending_sensor_ns_);
  if (end_) out.link = node_link_figures(act_, end_->port());
  if (!fresh) ++stats_.no_fresh_command;
  ++ticks_done_;
  next_sensor_tick_ = k + 1;
  pending_.reset();
  return out;
}

scenario::NodeActuation NodeLoop::inner_step(std::uint64_t k, int m, double position_m,
                                             double applied_current_A) {
  const std::uint64_t at = k * static_cast<std::uint64_t>(steps_) + static_cast<std::uint64_t>(m);
  const std::uint64_t elapsed = last_observed_ ? at - *last_observed_ : 1;
  estimate_ = node_.observe(position_m, applied_current_A, elapsed);
  last_observed_ = at;
  return act_on_newest(k, m);
}

scenario::NodeActuation NodeLoop::act_on_newest(std::uint64_t k, int m) {
  // The command's age: from its tick to inner step m of tick k (in ticks of
  // the run's period plus m inner periods, as in process); without any
  // command yet, the time since the first sensor sample.
  // With a link: what the node's end made of the newest delivery, aged by
  // the watchdog from its arrival.
  const std::uint64_t behind = newest_ ? k - newest_->tick : k - first_sensed_.value_or(k) + 1;
  const double in_tick_s = static_cast<double>(m) * inner_s_;
  const double age_s =
      end_ ? act_.watchdog_age_s + in_tick_s : static_cast<double>(behind) * period_s_ + in_tick_s;
  const double t = static_cast<double>(k) * period_s_ + in_tick_s;
  const scenario::HeldCommand held =
      end_ ? act_.held
           : scenario::HeldCommand{newest_ ? newest_->accel_m_s2 : 0.0,
                                   newest_ && newest_->mode == 1,
                                   newest_ ? newest_->limit_flags : 0u};
  const bool hold_requested = held.hold_requested;
  const scenario::NodeActuation act = scenario::actuate_node(
      node_, safety_, t, age_s, hold_requested, held.accel_m_s2, held.limits, estimate_);
  if (act.mode != last_mode_) {
    events_.push({.kind = EventKind::mode_change,
                  .tick = k,
                  .who = static_cast<std::uint32_t>(me_),
                  .from = static_cast<std::uint8_t>(last_mode_),
                  .to = static_cast<std::uint8_t>(act.mode),
                  .flag = hold_requested,
                  .value = age_s});
    last_mode_ = act.mode;
  }
  if (safety_.braking() && !braking_) {
    events_.push({.kind = EventKind::braking,
                  .tick = k,
                  .who = static_cast<std::uint32_t>(me_),
                  .value = age_s});
  }
  braking_ = safety_.braking();
  return act;
}

}  // namespace teleop::process
