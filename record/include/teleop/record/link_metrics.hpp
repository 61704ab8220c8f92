// The link's figures for summary.json (`link`), accumulated tick by tick
// from the trace's link columns (TickRecord::state_age ... delay_hold), so
// teleop_sim and the recorder give the same figures from the same rows.
//
// Per manipulator (by its trace suffix), in `manipulators`:
//   min_energy_J: the lowest observed energy W of its TDPA port;
//   max_damping_Ns_per_m: the largest α its passivity controller used;
//   hold_ticks, safe_ticks: ticks its node was in HOLD / SAFE;
// and for one whose node is across the link:
//   delivered_delay_s.{states,commands}.{p50,p99,max,count}: the delay of
//     the samples its receivers took (the newest arriving each tick), as
//     they measured it (teleop_sim's link_samples has every arrival's:
//     taking the newest favours the quicker ones under jitter);
//   acted_on_age_s.{coordinator,node}.{p50,p99,max}: the age of the state
//     the coordinator used and of the command the node used, every tick.
// For the coupling network: min_link_energy_J (its Σ E_in − Σ E_out at the
// lowest) and energy_generated_J = max(0, −min_link_energy_J); the
// coordinator's delay guard: delay_hold_ticks, delay_hold_episodes.
// Percentiles are over whole ticks (histograms of delays in periods, O(1)
// memory per tick).
#pragma once

#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "teleop/record/trace.hpp"

namespace teleop::record {

// {count, p50, p99, max} (s) of delays counted in whole ticks: bins[d] the
// samples d ticks on the way, the last bin those beyond; max_ticks the
// largest seen (all null but count without samples).
nlohmann::json delay_figures(const std::vector<std::uint64_t>& bins, std::uint64_t max_ticks,
                             double period_s);

class LinkMetrics {
 public:
  LinkMetrics(const Scenario& scenario, const TraceLayout& layout);
  void add(const TickRecord& r) noexcept;
  nlohmann::json result() const;

 private:
  // Counts per whole tick of delay, the last bin for everything beyond.
  struct Histogram {
    std::vector<std::uint64_t> bins;
    std::uint64_t count = 0;
    std::uint64_t max = 0;
    void add(std::uint64_t ticks) noexcept;
    nlohmann::json result(double period_s) const;
  };
  struct PerManipulator {
    std::size_t index = 0;
    bool remote = false;
    Histogram rx_states, rx_commands, state_age, command_age;
    double min_energy = 0.0;
    double max_damping = 0.0;
    std::uint64_t hold_ticks = 0, safe_ticks = 0;
  };
  double min_link_ = 0.0;
  std::vector<PerManipulator> per_;
  std::vector<std::string> suffix_;
  double period_s_;
  std::uint64_t delay_hold_ticks_ = 0;
  std::uint64_t delay_hold_episodes_ = 0;
  bool was_holding_ = false;
};

}  // namespace teleop::record
