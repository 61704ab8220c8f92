// A node with a polled drive (`local`, or a user's hardware drive) as a
// plain class: the node owns its site's tick clock, as plant_sim does for a
// node over DDS. No DDS, clock or logging inside; the adapter
// (drive_node.cpp) releases the ticks, writes what this returns and logs
// the events.
//
// With an inner loop (inner_period_s, N steps a tick) the drive is read and
// written once per inner period: step 0 is the tick above, steps 1 … N − 1
// are NodeLoop::inner_step with the held command, as in process.
//
// Tick k (the two-hop tick: node → coordinator → node):
//   begin_tick(k): read the drive (encoder, current held over the last
//     period) → NodeLoop::on_sensor → the ManipulatorState of tick k;
//   on_command / on_deadline: NodeLoop's ActuationCommand of tick k → the
//     drive holds it over [t_k, t_k+1) → the PlantTruth of tick k.
// The node's math is NodeLoop's, sample for sample the same as with a drive
// over DDS: the reading becomes the SensorSample plant_sim would have sent
// and the actuation becomes the drive's command as plant_sim applies it
// (SAFE with zero current brakes; anything else holds its current).
//
// A reading with a fault bit is not used. A communication fault alone (a
// transfer that failed or timed out) is taken as a lost sensor sample: the
// tick is not observed and the drive holds the last command, for up to
// safety.safe_after_s of such ticks in a row. Any other fault, or that many,
// brakes the drive for the rest of the run (faulted()); the coordinator
// sees no more states of this node and HOLDs the system.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "teleop/drive/drive.hpp"
#include "teleop/process/histogram.hpp"
#include "teleop/process/local_drive.hpp"
#include "teleop/process/node_loop.hpp"

namespace teleop::process {

class DriveSite {
 public:
  // `local`: the drive when it is the simulated one (its truth is recorded);
  // nullptr for a hardware drive (the truth is what the node measured).
  DriveSite(const scenario::Scenario& s, std::size_t manipulator, std::uint64_t ticks,
            bool lockstep, drive::Drive& drive, const LocalDrive* local);

  struct Out {
    std::optional<msg::ManipulatorState> state;
    std::optional<msg::PlantTruth> truth;
    // Realtime: the tick before, actuated only now (its command never came):
    // its truth, to write before `truth`.
    std::optional<msg::PlantTruth> earlier;
    bool any() const noexcept { return state || truth || earlier; }
  };

  // Tick k released at `now_ns`.
  Out begin_tick(std::uint64_t tick, std::int64_t now_ns);
  Out on_command(const msg::AccelerationCommand& command, std::int64_t now_ns);
  // Realtime: once deadline_ns() has passed, acts on the newest command held.
  Out on_deadline(std::int64_t now_ns);
  // Realtime with an inner loop (scenario inner_period_s, N inner steps per
  // tick): inner step m = 1 … N − 1 of the current tick, at its release.
  // If the tick's command has not come, the newest one is acted on first.
  // (Lockstep runs the inner steps right after the tick's actuation.)
  Out inner(std::uint64_t tick, int m, std::int64_t now_ns);
  int inner_steps() const noexcept { return steps_; }

  // Realtime: this site's machine woke after tick's deadline; the drive
  // holds the last command over the tick, which is not observed.
  Out skip(std::uint64_t tick, std::int64_t now_ns);

  std::int64_t deadline_ns() const noexcept { return node_.deadline_ns(); }
  // Tick k's actuation is written (or the tick was skipped).
  bool tick_done() const noexcept { return done_; }
  std::uint64_t tick() const noexcept { return k_; }
  bool finished() const noexcept { return done_ && k_ + 1 >= ticks_; }
  bool faulted() const noexcept { return faults_ != 0; }
  std::uint32_t faults() const noexcept { return faults_; }
  // Leaving abnormally: the drive brakes now.
  void abort() noexcept;

  NodeLoop& node() noexcept { return node_; }
  const NodeLoop& node() const noexcept { return node_; }

  // Realtime: the tick was released more than half a period late (or not).
  void note_release(bool late) noexcept;

  // A tick misses its deadline, as plant_sim counts it, when the drive did
  // not get its actuation within 0.95 of a period of the release (or the
  // tick was skipped); a tick that acted on an older command in time is
  // NodeLoop's no_fresh_command, not a miss.
  struct Stats {
    std::uint64_t ticks = 0;                  // released (or skipped)
    std::uint64_t skipped_ticks = 0;          // woke after the tick's deadline
    std::uint64_t missed_ticks = 0;           // actuation later than 0.95 periods, or skipped
    std::uint64_t missed_on_time = 0;         // … of ticks released on time
    std::uint64_t overruns = 0;               // released more than half a period late
    std::uint64_t fault_ticks = 0;            // braked for a drive fault
    std::uint64_t comm_fault_ticks = 0;       // not observed: the transfer failed
    std::vector<std::uint64_t> first_misses;  // the first 64 missed ticks
  };
  const Stats& stats() const noexcept { return stats_; }
  // Tick released → its actuation written to the drive, ns (fixed memory).
  const Histogram& latency_ns() const noexcept { return latency_ns_; }

 private:
  Out apply(const NodeLoop::Out& from_node, std::int64_t now_ns);
  void record_miss() noexcept;
  void hold_tick() noexcept;
  std::optional<msg::PlantTruth> finish_late(
      std::int64_t now_ns);  // an unobserved tick: the drive holds the last command
  void step_inner(int m);
  msg::PlantTruth truth_of_tick(const msg::ActuationCommand* applied,
                                double latency_us) const noexcept;

  NodeLoop node_;
  drive::Drive& drive_;
  const LocalDrive* local_;
  std::size_t me_;
  std::uint64_t ticks_;
  bool lockstep_;
  int steps_;
  std::int64_t miss_after_ns_;
  bool released_late_ = false;
  std::uint64_t comm_fault_ticks_;  // in a row, before a communication fault latches
  std::uint64_t comm_faults_in_a_row_ = 0;
  std::uint64_t k_ = 0;
  bool done_ = true;
  bool observed_ = false;  // this tick's reading was taken by the node
  std::int64_t released_ns_ = 0;
  drive::Reading reading_{};
  double velocity_ = 0.0;  // the node's estimate of this tick
  drive::Command last_{};
  std::optional<msg::ActuationCommand> applied_;
  std::uint32_t faults_ = 0;
  Stats stats_;
  Histogram latency_ns_;
};

}  // namespace teleop::process
