// plant_sim's loop as a plain class: the simulated manipulators of one site
// (or all), the tick's sensor samples out, its actuations in, the drive's
// zero-order hold and watchdog, the truth to record, and the realtime
// bookkeeping of the tick clock. No DDS, clock or logging inside: the
// adapter (plant_process.cpp) passes the time, owns the sleeping and writes
// what this returns.
//
// Tick k: begin_tick(k) → sensor_sample(l) for each local manipulator →
// on_actuation(…) until complete() (lockstep) or the deadline (realtime) →
// finish(): the current applied over [t_k, t_k+1), the truth of tick k, and
// the integration to k + 1.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "teleop/control/plant.hpp"
#include "teleop/process/events.hpp"
#include "teleop/process/histogram.hpp"
#include "teleop/process/wire.hpp"
#include "teleop/scenario/scenario.hpp"

namespace teleop::process {

// When tick k is released on a plant's clock: t0 + round(k · period · (1 + skew)).
struct ReleaseClock {
  std::int64_t t0_ns = 0;
  double period_ns = 0.0;  // scaled by the skew
  std::int64_t release_of(std::uint64_t tick) const noexcept {
    return t0_ns + static_cast<std::int64_t>(std::llround(static_cast<double>(tick) * period_ns));
  }
};

class PlantLoop {
 public:
  PlantLoop(const scenario::Scenario& s, const std::vector<std::size_t>& local, std::uint64_t ticks,
            bool lockstep);

  // Opens tick k: actuations for it are taken until `deadline_ns` (realtime).
  void begin_tick(std::uint64_t tick, std::int64_t deadline_ns) noexcept;
  // Tick k's sensor sample of local manipulator l, published at `now_ns`.
  msg::SensorSample sensor_sample(std::size_t l, std::int64_t now_ns) noexcept;
  // Realtime: once the deadline has passed, actuations are late.
  void close_if_due(std::int64_t now_ns) noexcept;
  void on_actuation(const msg::ActuationCommand& a, std::int64_t now_ns) noexcept;
  // Open, and every local manipulator's actuation of this tick is in.
  bool complete() const noexcept;
  bool finished_tick() const noexcept { return finished_; }

  // Applies the actuations and integrates to k + 1; the truths of tick k,
  // one per local manipulator (truths()[0 .. local_count()).
  void finish() noexcept;
  const std::array<msg::PlantTruth, control::kMaxManipulators>& truths() const noexcept {
    return truths_;
  }
  std::size_t local_count() const noexcept { return local_.size(); }

  // Realtime bookkeeping (the adapter owns the clock):
  // the tick in flight was not finished by the next release;
  void count_missed() noexcept;
  // the tick was released more than half a period late (or not);
  void note_release(bool late) noexcept;
  // the plant's own machine woke after tick's deadline: not published,
  // integrated with the held current (call finish() next).
  void skip(std::uint64_t tick) noexcept;
  // The run is over after `ticks` ticks.
  void end(std::uint64_t ticks) noexcept { k_ = ticks; }

  std::uint64_t tick() const noexcept { return k_; }
  // The local manipulators (scenario ids' indices) still missing this tick's actuation.
  std::vector<std::size_t> missing() const;

  struct Stats {
    std::uint64_t late_actuations = 0;
    std::uint64_t missed_ticks = 0;    // some actuation did not arrive in its period
    std::uint64_t missed_on_time = 0;  // … of ticks the plant released on time
    std::uint64_t overruns = 0;        // the plant itself woke more than half a period late
    std::uint64_t skipped_ticks = 0;   // woke after the tick's deadline: not published
    std::uint64_t drive_watchdog_ticks = 0;
    std::vector<std::uint64_t> first_misses;  // the first 64 missed ticks, for diagnosis
  };
  const Stats& stats() const noexcept { return stats_; }
  // Sensor published → actuation received, ns (fixed memory).
  const Histogram& latency_ns() const noexcept { return latency_ns_; }
  const RejectCounts& rejected() const noexcept { return gate_.counts(); }
  EventLog& events() noexcept { return events_; }

 private:
  struct Applied {
    msg::ActuationCommand cmd{};
    bool have = false;
    bool this_tick = false;
    std::int64_t received_ns = 0;
  };
  void apply(std::size_t l, const msg::ActuationCommand& a, std::int64_t now_ns) noexcept;
  void record_miss() noexcept;

  std::vector<std::size_t> local_;
  std::uint64_t ticks_;
  double period_s_;
  bool lockstep_;
  bool watchdog_;
  std::uint64_t drive_timeout_ticks_;
  std::unique_ptr<control::Plant> plant_;
  std::array<int, control::kMaxManipulators> local_of_{};
  SampleGate gate_;
  EventLog events_;
  Stats stats_;
  Histogram latency_ns_;
  std::array<Applied, control::kMaxManipulators> applied_{};
  std::array<double, control::kMaxManipulators> currents_{};
  std::array<std::int64_t, control::kMaxManipulators> published_ns_{};
  // The drive's own watchdog: no actuation for longer than safe_after_s, or
  // a node that announced SAFE, means zero current.
  std::array<bool, control::kMaxManipulators> safe_latched_{};
  std::array<std::uint64_t, control::kMaxManipulators> last_on_time_{};
  std::array<msg::PlantTruth, control::kMaxManipulators> truths_{};
  std::uint64_t k_ = 0;
  bool open_ = false;
  bool finished_ = true;
  bool released_late_ = false;
  std::int64_t deadline_ns_ = 0;
};

}  // namespace teleop::process
