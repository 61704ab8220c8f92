#include "teleop/scenario/link_ends.hpp"

#include <algorithm>
#include <limits>

namespace teleop::scenario {

control::LinkConfig link_config(const Scenario& s) {
  control::LinkConfig c;
  c.period_s = s.period_s;
  if (!s.link) return c;
  c.seed = s.link->seed;
  c.direction[control::to_coordinator] = s.link->states;
  c.direction[control::from_coordinator] = s.link->commands;
  c.spikes = s.link->spikes;
  return c;
}

namespace {

// The delay of what was delivered at tick k (NaN: nothing was).
double delay_s(std::uint64_t k, const void* delivered, std::uint64_t sent_tick,
               double period_s) noexcept {
  return delivered ? static_cast<double>(k - sent_tick) * period_s
                   : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

CoordinatorEnd::CoordinatorEnd(const Scenario& s, std::size_t i)
    : correct_(s.link && s.link->own_state_correction), period_s_(s.period_s) {
  newest_.x_m = s.manipulators[i].initial_position_m;
}

CoordinatorEnd::View CoordinatorEnd::receive(std::uint64_t k, const StateCrossing* delivered,
                                             std::uint64_t sent_tick) noexcept {
  if (delivered) {
    newest_ = *delivered;
    newest_tick_ = sent_tick;
  }
  return {newest_, k - newest_tick_, delay_s(k, delivered, sent_tick, period_s_)};
}

CommandCrossing CoordinatorEnd::send(double accel_m_s2,
                                     const control::FunctionCoordinator::OwnGains& g,
                                     bool hold_requested, std::uint32_t limits,
                                     double others_e_in_J) const noexcept {
  if (!correct_) return {accel_m_s2, {}, hold_requested, limits, others_e_in_J, newest_};
  const double own = g.x * newest_.x_m + g.v * newest_.v_m_s + g.f * newest_.fhat_N;
  return {accel_m_s2 - own, g, hold_requested, limits, others_e_in_J, newest_};
}

CoordinatorLinkSide::CoordinatorLinkSide(const Scenario& s)
    : remote_(s.link ? s.link->remote : std::vector<bool>(s.manipulators.size(), false)),
      period_s_(s.period_s),
      reengage_rate_(s.safety.reengage_rate_m_per_s),
      guard_(s.safety.max_delay_s, s.safety.reengage_after_s) {
  ends_.reserve(s.manipulators.size());
  for (std::size_t i = 0; i < s.manipulators.size(); ++i) ends_.emplace_back(s, i);
  remote_.resize(ends_.size(), false);
}

CoordinatorEnd::View CoordinatorLinkSide::receive(std::size_t i, std::uint64_t k,
                                                  const StateCrossing* delivered,
                                                  std::uint64_t sent_tick) noexcept {
  const CoordinatorEnd::View view = ends_[i].receive(k, delivered, sent_tick);
  if (remote_[i]) {
    oldest_s_ = std::max(oldest_s_, static_cast<double>(view.age_ticks) * period_s_);
  }
  return view;
}

bool CoordinatorLinkSide::settle(double t_s, control::FunctionCoordinator& coordinator) noexcept {
  const bool engaged = guard_.step(t_s, oldest_s_);
  if (guard_.changed() && engaged) coordinator.begin_reengage(reengage_rate_);
  holding_ = !engaged;
  oldest_s_ = 0.0;
  return holding_;
}

CommandCrossing CoordinatorLinkSide::send(std::size_t i,
                                          const control::FunctionCoordinator& coordinator,
                                          const control::CoordinatorOutput& out) const noexcept {
  // This port's share of the others' input energy (all of it for n = 2).
  double total_in = 0.0;
  for (const CoordinatorEnd& e : ends_) total_in += e.e_in();
  const double share = ends_.size() > 1 ? 1.0 / static_cast<double>(ends_.size() - 1) : 0.0;
  return ends_[i].send(out.a(static_cast<int>(i)), coordinator.own_gains(i, out),
                       out.singular || holding_, out.limit_flags(i),
                       (total_in - ends_[i].e_in()) * share);
}

NodeEnd::NodeEnd(const Scenario& s, std::size_t i)
    : mass_kg_(s.manipulators[i].nominal.mass_kg),
      period_s_(s.period_s),
      guard_(s.safety.max_delay_s, s.safety.reengage_after_s),
      port_(s.period_s, s.delay_compensation == DelayCompensation::tdpa) {}

StateCrossing NodeEnd::state(const control::NodeEstimate& e) const noexcept {
  return {e.x_m, e.v_m_s, e.fhat_ext_N, port_.e_in()};
}

NodeEnd::Act NodeEnd::receive(std::uint64_t k, double t_s, const CommandCrossing* delivered,
                              std::uint64_t sent_tick, const control::NodeEstimate& e) noexcept {
  if (delivered) {
    newest_ = *delivered;
    newest_tick_ = sent_tick;
    arrived_tick_ = k;
  }
  Act act;
  act.rx_delay_s = delay_s(k, delivered, sent_tick, period_s_);
  if (!newest_) {
    // No command yet: the watchdog counts from the start, as a node's does.
    act.watchdog_age_s = static_cast<double>(k + 1) * period_s_;
    port_.node_force(0.0, e.v_m_s, 0.0);
    return act;
  }
  const CommandCrossing& c = *newest_;
  act.command_age_ticks = k - newest_tick_;
  act.watchdog_age_s = static_cast<double>(k - arrived_tick_) * period_s_;
  const bool engaged = guard_.step(t_s, static_cast<double>(*act.command_age_ticks) * period_s_);
  const bool hold = c.hold_requested || !engaged;
  const double a =
      c.coupling_m_s2 + c.gains.x * e.x_m + c.gains.v * e.v_m_s + c.gains.f * e.fhat_ext_N;
  // The port is the drive's: the force it puts on the arm beyond the
  // external force, M_n a − F̂_ext, against the arm's velocity. While
  // holding the node's own HOLD law acts, not the coupling.
  const double force = mass_kg_ * a - e.fhat_ext_N;
  const double applied = port_.node_force(hold ? 0.0 : force, e.v_m_s, c.e_in_J);
  act.held = {hold ? a : (applied + e.fhat_ext_N) / mass_kg_, hold, c.limits};
  return act;
}

}  // namespace teleop::scenario
