#include "teleop/record/link_metrics.hpp"

#include <algorithm>
#include <cmath>

#include "teleop/control/link.hpp"
#include "teleop/scenario/link_ends.hpp"

namespace teleop::record {

void LinkMetrics::Histogram::add(std::uint64_t ticks) noexcept {
  ++bins[std::min<std::uint64_t>(ticks, bins.size() - 1)];
  ++count;
  max = std::max(max, ticks);
}

nlohmann::json delay_figures(const std::vector<std::uint64_t>& bins, std::uint64_t max_ticks,
                             double period_s) {
  std::uint64_t count = 0;
  for (const std::uint64_t b : bins) count += b;
  nlohmann::json j;
  j["count"] = count;
  if (count == 0) {
    for (const char* k : {"p50", "p99", "max"}) j[k] = nullptr;
    return j;
  }
  // The smallest delay d with at least q of the samples at or below it.
  const auto quantile = [&](double q) {
    const auto need = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count)));
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b + 1 < bins.size(); ++b) {
      seen += bins[b];
      if (seen >= need) return std::min<std::uint64_t>(b, max_ticks);
    }
    return max_ticks;
  };
  j["p50"] = static_cast<double>(quantile(0.5)) * period_s;
  j["p99"] = static_cast<double>(quantile(0.99)) * period_s;
  j["max"] = static_cast<double>(max_ticks) * period_s;
  return j;
}

nlohmann::json LinkMetrics::Histogram::result(double period_s) const {
  return delay_figures(bins, max, period_s);
}

LinkMetrics::LinkMetrics(const Scenario& s, const TraceLayout& layout)
    : suffix_(layout.suffix), period_s_(s.period_s) {
  const std::size_t bins =
      static_cast<std::size_t>(control::max_delay_ticks(scenario::link_config(s))) + 2;
  for (std::size_t i = 0; i < layout.n; ++i) {
    PerManipulator p;
    p.index = i;
    p.remote = std::find(layout.remote.begin(), layout.remote.end(), i) != layout.remote.end();
    if (p.remote) {
      for (Histogram* h : {&p.rx_states, &p.rx_commands, &p.state_age, &p.command_age}) {
        h->bins.assign(bins, 0);
      }
    }
    per_.push_back(std::move(p));
  }
}

void LinkMetrics::add(const TickRecord& r) noexcept {
  const auto ticks = [this](double delay_s) {
    return static_cast<std::uint64_t>(std::llround(delay_s / period_s_));
  };
  for (PerManipulator& p : per_) {
    const std::size_t i = p.index;
    if (p.remote) {
      if (!std::isnan(r.rx_state_delay[i])) p.rx_states.add(ticks(r.rx_state_delay[i]));
      if (!std::isnan(r.rx_command_delay[i])) p.rx_commands.add(ticks(r.rx_command_delay[i]));
      p.state_age.add(r.state_age[i]);
      p.command_age.add(r.command_age[i]);
    }
    p.min_energy = std::min(p.min_energy, r.energy_node[i]);
    p.max_damping = std::max(p.max_damping, r.damping_node[i]);
    p.hold_ticks += r.mode[i] == static_cast<std::uint8_t>(control::NodeMode::hold);
    p.safe_ticks += r.mode[i] == static_cast<std::uint8_t>(control::NodeMode::safe);
  }
  min_link_ = std::min(min_link_, r.energy_link);
  delay_hold_ticks_ += r.delay_hold;
  delay_hold_episodes_ += r.delay_hold && !was_holding_;
  was_holding_ = r.delay_hold;
}

nlohmann::json LinkMetrics::result() const {
  nlohmann::json j;
  nlohmann::json per = nlohmann::json::object();
  for (const PerManipulator& p : per_) {
    nlohmann::json m;
    if (p.remote) {
      m["delivered_delay_s"] = {{"states", p.rx_states.result(period_s_)},
                                {"commands", p.rx_commands.result(period_s_)}};
      m["acted_on_age_s"] = {{"coordinator", p.state_age.result(period_s_)},
                             {"node", p.command_age.result(period_s_)}};
    }
    m["min_energy_J"] = p.min_energy;
    m["max_damping_Ns_per_m"] = p.max_damping;
    m["hold_ticks"] = p.hold_ticks;
    m["safe_ticks"] = p.safe_ticks;
    per[suffix_[p.index]] = std::move(m);
  }
  j["manipulators"] = std::move(per);
  j["min_link_energy_J"] = min_link_;
  j["energy_generated_J"] = std::max(0.0, -min_link_);
  j["delay_hold_ticks"] = delay_hold_ticks_;
  j["delay_hold_episodes"] = delay_hold_episodes_;
  return j;
}

}  // namespace teleop::record
