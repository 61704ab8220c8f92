#include "teleop/process/drive_site.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace teleop::process {

DriveSite::DriveSite(const scenario::Scenario& s, std::size_t manipulator, std::uint64_t ticks,
                     bool lockstep, drive::Drive& drive, const LocalDrive* local)
    : node_(s, manipulator, ticks, lockstep),
      drive_(drive),
      local_(local),
      me_(manipulator),
      ticks_(ticks),
      lockstep_(lockstep),
      steps_(s.inner_steps()),
      miss_after_ns_(static_cast<std::int64_t>(std::llround(s.period_s * 1e9)) * 95 / 100),
      comm_fault_ticks_(
          static_cast<std::uint64_t>(std::ceil(s.safety.safe_after_s / s.period_s - 1e-9))),
      last_{.current_A = 0.0, .mode = drive::Mode::brake} {
  stats_.first_misses.reserve(64);
}

void DriveSite::note_release(bool late) noexcept {
  released_late_ = late;
  if (late) ++stats_.overruns;
}

void DriveSite::record_miss() noexcept {
  ++stats_.missed_ticks;
  if (!released_late_) ++stats_.missed_on_time;
  if (stats_.first_misses.size() < 64) stats_.first_misses.push_back(k_);
}

DriveSite::Out DriveSite::begin_tick(std::uint64_t tick, std::int64_t now_ns) {
  Out out;
  out.earlier = finish_late(now_ns);
  k_ = tick;
  done_ = false;
  observed_ = false;
  released_ns_ = now_ns;
  ++stats_.ticks;
  reading_ = faults_ == 0 ? drive_.read() : drive::Reading{};
  if (faults_ == 0 && reading_.faults == drive::fault_communication &&
      ++comm_faults_in_a_row_ <= comm_fault_ticks_) {
    // A transfer that failed: the tick is not observed (as a lost sensor
    // sample) and the drive holds the last command, up to safe_after_s.
    ++stats_.comm_fault_ticks;
    hold_tick();
    out.truth = truth_of_tick(applied_ ? &*applied_ : nullptr, -1.0);
    return out;
  }
  if (faults_ != 0 || reading_.faults != 0) {
    if (faults_ == 0) {
      node_.events().push({.kind = EventKind::drive_fault,
                           .tick = tick,
                           .who = static_cast<std::uint32_t>(me_),
                           .code = static_cast<std::int32_t>(reading_.faults)});
    }
    faults_ |= reading_.faults;
    last_ = {.current_A = 0.0, .mode = drive::Mode::brake};
    ++stats_.fault_ticks;
    hold_tick();
    out.truth = truth_of_tick(nullptr, -1.0);
    return out;
  }
  comm_faults_in_a_row_ = 0;
  observed_ = true;
  const msg::SensorSample sample =
      sensor_sample(me_, tick, reading_.position_m, reading_.applied_current_A, now_ns);
  const NodeLoop::Out o = node_.on_sensor(sample, now_ns);
  if (o.state) velocity_ = o.state->velocity_m_s;
  out.state = o.state;
  // A node across a link (realtime) acts on its sample at once (NodeLoop);
  // the previous tick's actuation was made by finish_late.
  if (o.actuation) out.truth = apply(o, now_ns).truth;
  return out;
}

DriveSite::Out DriveSite::on_command(const msg::AccelerationCommand& command, std::int64_t now_ns) {
  return apply(node_.on_command(command, now_ns), now_ns);
}

DriveSite::Out DriveSite::on_deadline(std::int64_t now_ns) {
  return apply(node_.on_deadline(now_ns), now_ns);
}

std::optional<msg::PlantTruth> DriveSite::finish_late(std::int64_t now_ns) {
  // Realtime: the previous tick is still waiting for its command at the
  // release of this one: it acts on the newest command first.
  if (done_) return std::nullopt;
  return apply(node_.on_deadline(std::numeric_limits<std::int64_t>::max()), now_ns).truth;
}

DriveSite::Out DriveSite::skip(std::uint64_t tick, std::int64_t now_ns) {
  Out out;
  out.earlier = finish_late(now_ns);
  k_ = tick;
  ++stats_.ticks;
  ++stats_.skipped_ticks;
  record_miss();
  observed_ = false;
  hold_tick();
  out.truth = truth_of_tick(nullptr, -1.0);
  return out;
}

void DriveSite::hold_tick() noexcept {
  // Lockstep writes the tick's every inner period here; realtime writes one
  // per inner release (inner()).
  const int writes = lockstep_ ? steps_ : 1;
  for (int m = 0; m < writes; ++m) drive_.write(last_);
  done_ = true;
}

DriveSite::Out DriveSite::inner(std::uint64_t tick, int m, std::int64_t now_ns) {
  Out out;
  if (tick != k_ || m < 1 || m >= steps_) return out;
  // Tick k's command has not come by its first inner release: act on the
  // newest one first (the inner loop does not wait).
  if (!done_) out = apply(node_.on_deadline(std::numeric_limits<std::int64_t>::max()), now_ns);
  step_inner(m);
  return out;
}

void DriveSite::step_inner(int m) {
  const drive::Reading r = observed_ ? drive_.read() : drive::Reading{};
  if (!observed_ || r.faults != 0) {
    drive_.write(last_);  // an unobserved tick, or a failed transfer: hold
    return;
  }
  const scenario::NodeActuation act = node_.inner_step(k_, m, r.position_m, r.applied_current_A);
  const bool safe = act.mode == control::NodeMode::safe && act.current_A == 0.0;
  last_ = safe ? drive::Command{.current_A = 0.0, .mode = drive::Mode::brake}
               : drive::Command{.current_A = act.current_A, .mode = drive::Mode::active};
  drive_.write(last_);
}

void DriveSite::abort() noexcept { drive_.stop(); }

DriveSite::Out DriveSite::apply(const NodeLoop::Out& from_node, std::int64_t now_ns) {
  Out out;
  if (!from_node.actuation) return out;
  const msg::ActuationCommand& a = *from_node.actuation;
  // As plant_sim applies an actuation: SAFE with zero current brakes (and
  // leaves the actuation in force as it was), anything else holds its current.
  const bool safe =
      a.mode == static_cast<std::uint8_t>(control::NodeMode::safe) && a.current_A == 0.0;
  last_ = safe ? drive::Command{.current_A = 0.0, .mode = drive::Mode::brake}
               : drive::Command{.current_A = a.current_A, .mode = drive::Mode::active};
  if (!safe) applied_ = a;
  drive_.write(last_);
  done_ = true;
  const std::int64_t ns = std::max<std::int64_t>(now_ns - released_ns_, 0);
  latency_ns_.add(static_cast<std::uint64_t>(ns));
  if (!lockstep_ && ns > miss_after_ns_) record_miss();
  out.truth = truth_of_tick(applied_ ? &*applied_ : nullptr, static_cast<double>(ns) * 1e-3);
  // Lockstep: the tick's inner steps follow at once (realtime: at their
  // releases, inner()).
  if (lockstep_) {
    for (int m = 1; m < steps_; ++m) step_inner(m);
  }
  return out;
}

msg::PlantTruth DriveSite::truth_of_tick(const msg::ActuationCommand* applied,
                                         double latency_us) const noexcept {
  const bool braking = last_.mode != drive::Mode::active;
  if (local_) {
    return truth_sample(me_, k_, local_->truth(), local_->current_A(), applied, latency_us,
                        braking);
  }
  // A hardware drive: the truth is what the node measured (the encoder, its
  // velocity estimate); the forces on the manipulator are not measured.
  control::PlantTruthSample t;
  t.x_m = reading_.position_m;
  t.v_m_s = velocity_;
  return truth_sample(me_, k_, t, braking ? 0.0 : last_.current_A, applied, latency_us, braking);
}

}  // namespace teleop::process
