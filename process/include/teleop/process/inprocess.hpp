// The in-process simulator: plant, nodes and coordinator in one thread,
// with the tick order of the distributed system. No DDS: teleop_sim, the
// tests and the benchmarks run it.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <utility>
#include <vector>

#include "teleop/control/coordinator.hpp"

#include "teleop/control/plant.hpp"
#include "teleop/record/trace.hpp"
#include "teleop/scenario/scenario.hpp"

namespace teleop::process {

// Fills the plant-side fields of a tick record from the truth of
// manipulator `global`: the in-process run's and the recorder's one path.
void record_truth_sample(const control::PlantTruthSample& truth, std::size_t global,
                         record::TickRecord& record) noexcept;

// The same from `plant` (local index `local`) at time t.
void record_truth(const control::Plant& plant, std::size_t local, std::size_t global, double t_s,
                  record::TickRecord& record) noexcept;

struct InProcessOptions {
  std::uint64_t ticks = 0;                  // 0: the scenario's own tick count
  const std::atomic<bool>* stop = nullptr;  // polled every tick
  std::function<void(std::uint64_t done, std::uint64_t total)> progress;  // ~10 Hz of ticks
  // Operator requests to apply, each at its tick (in order): a replayed
  // run's events.jsonl (teleop_sim --events).
  std::vector<std::pair<std::uint64_t, control::OperatorRequest>> requests;
};

struct InProcessResult {
  std::uint64_t ticks = 0;
  bool interrupted = false;
  // Ticks the coordinator found J(q) singular (HOLD), and the first of them.
  std::uint64_t singular_ticks = 0;
  std::optional<std::uint64_t> singular_from;
  // With a link, per manipulator whose node is remote (its index): each
  // direction's sample counts and how long every sample that arrived was
  // on the way (control::LinkQueue::arrivals, in ticks).
  struct LinkDirectionCounts {
    std::uint64_t sent = 0, lost = 0, late = 0, superseded = 0, delivered = 0;
    std::vector<std::uint64_t> arrivals;
  };
  struct LinkCounts {
    std::size_t manipulator = 0;
    LinkDirectionCounts states, commands;
  };
  std::vector<LinkCounts> link;
};

// Runs plant, nodes and coordinator in one thread with the tick order of the
// distributed system (DESIGN.md §3): sense(k) → observe → coordinate →
// actuate → record → integrate to k+1. `sink` sees every tick's record.
InProcessResult run_inprocess(const scenario::Scenario& scenario, const InProcessOptions& options,
                              const std::function<void(const record::TickRecord&)>& sink);

}  // namespace teleop::process
