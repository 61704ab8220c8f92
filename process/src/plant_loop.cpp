#include "teleop/process/plant_loop.hpp"

#include <cmath>

#include "teleop/scenario/builders.hpp"

namespace teleop::process {

namespace {
std::uint32_t mask_of(const std::vector<std::size_t>& local) {
  std::uint32_t m = 0;
  for (std::size_t g : local) m |= 1u << g;
  return m;
}
}  // namespace

PlantLoop::PlantLoop(const scenario::Scenario& s, const std::vector<std::size_t>& local,
                     std::uint64_t ticks, bool lockstep)
    : local_(local),
      ticks_(ticks),
      period_s_(s.period_s),
      lockstep_(lockstep),
      watchdog_(s.safety.watchdog),
      drive_timeout_ticks_(
          static_cast<std::uint64_t>(std::ceil(s.safety.safe_after_s / s.period_s - 1e-9))),
      plant_(scenario::make_plant(s, local)),
      gate_(s.manipulators.size(), mask_of(local)) {
  // Scenario index → local index (or −1 when another plant_sim simulates it).
  local_of_.fill(-1);
  for (std::size_t l = 0; l < local_.size(); ++l) local_of_[local_[l]] = static_cast<int>(l);
  stats_.first_misses.reserve(64);
}

void PlantLoop::begin_tick(std::uint64_t tick, std::int64_t deadline_ns) noexcept {
  k_ = tick;
  open_ = true;
  finished_ = false;
  deadline_ns_ = deadline_ns;
  for (std::size_t l = 0; l < local_.size(); ++l) applied_[l].this_tick = false;
}

msg::SensorSample PlantLoop::sensor_sample(std::size_t l, std::int64_t now_ns) noexcept {
  published_ns_[l] = now_ns;
  return process::sensor_sample(local_[l], k_, plant_->measured_position(l), currents_[l], now_ns);
}

void PlantLoop::close_if_due(std::int64_t now_ns) noexcept {
  if (!lockstep_ && open_ && now_ns >= deadline_ns_) open_ = false;
}

void PlantLoop::on_actuation(const msg::ActuationCommand& a, std::int64_t now_ns) noexcept {
  if (!gate_.admit(a)) return;
  const auto l = static_cast<std::size_t>(local_of_[a.manipulator]);
  if (a.mode == static_cast<std::uint8_t>(control::NodeMode::safe) && a.current_A == 0.0) {
    // A node going SAFE: zero current at once, whatever the tick.
    if (!safe_latched_[l]) {
      events_.push({.kind = EventKind::went_safe, .tick = k_, .who = a.manipulator});
    }
    safe_latched_[l] = true;
    return;
  }
  const Applied& slot = applied_[l];
  if (a.tick != k_ || slot.this_tick || !open_) {
    if (!lockstep_ && (a.tick < k_ || (a.tick == k_ && !open_ && !slot.this_tick))) {
      ++stats_.late_actuations;
    } else {
      (void)gate_.stale();
    }
    return;
  }
  apply(l, a, now_ns);
}

void PlantLoop::apply(std::size_t l, const msg::ActuationCommand& a, std::int64_t now_ns) noexcept {
  Applied& slot = applied_[l];
  slot.cmd = a;
  slot.have = true;
  slot.this_tick = true;
  safe_latched_[l] = false;
  last_on_time_[l] = k_;
  slot.received_ns = now_ns;
}

bool PlantLoop::complete() const noexcept {
  if (!open_) return false;
  for (std::size_t l = 0; l < local_.size(); ++l) {
    if (!applied_[l].this_tick) return false;
  }
  return true;
}

void PlantLoop::finish() noexcept {
  const double t = static_cast<double>(k_) * period_s_;
  open_ = false;
  finished_ = true;
  for (std::size_t l = 0; l < local_.size(); ++l) {
    const Applied& a = applied_[l];
    // Realtime: a missing actuation holds the previous current (ZOH), up to
    // the drive watchdog.
    currents_[l] = a.have ? a.cmd.current_A : 0.0;
    const bool starved =
        !lockstep_ && watchdog_ && a.have && k_ - last_on_time_[l] > drive_timeout_ticks_;
    if (safe_latched_[l] || starved) {
      currents_[l] = 0.0;
      if (starved) ++stats_.drive_watchdog_ticks;
    }
    double latency_us = -1.0;
    if (a.this_tick) {
      const std::int64_t ns = a.received_ns - published_ns_[l];
      latency_ns_.add(static_cast<std::uint64_t>(std::max<std::int64_t>(ns, 0)));
      latency_us = static_cast<double>(ns) * 1e-3;
    }
    truths_[l] = truth_sample(local_[l], k_, plant_->truth(l, t), currents_[l],
                              a.have ? &a.cmd : nullptr, latency_us, safe_latched_[l] || starved);
    // SAFE brakes: zero current and the windings shorted (the drive's own
    // watchdog does the same).
    plant_->set_braking(l, safe_latched_[l] || starved);
  }
  plant_->advance(t, currents_.data());
}

void PlantLoop::record_miss() noexcept {
  ++stats_.missed_ticks;
  if (stats_.first_misses.size() < 64) stats_.first_misses.push_back(k_);
}

void PlantLoop::count_missed() noexcept {
  if (!released_late_) ++stats_.missed_on_time;
  record_miss();
}

void PlantLoop::note_release(bool late) noexcept {
  released_late_ = late;
  if (late) ++stats_.overruns;
}

void PlantLoop::skip(std::uint64_t tick) noexcept {
  k_ = tick;
  for (std::size_t l = 0; l < local_.size(); ++l) applied_[l].this_tick = false;
  ++stats_.skipped_ticks;
  record_miss();
}

std::vector<std::size_t> PlantLoop::missing() const {
  std::vector<std::size_t> out;
  for (std::size_t l = 0; l < local_.size(); ++l) {
    if (!applied_[l].this_tick) out.push_back(local_[l]);
  }
  return out;
}

}  // namespace teleop::process
