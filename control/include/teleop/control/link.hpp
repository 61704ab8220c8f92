// A network link between two sites, as a model (docs/control.md, "Delay"):
// each sample that crosses it, in either direction, is lost or delayed by a
// fate that depends only on (seed, direction, stream, tick), never on what
// crossed before. So teleop_sim, the teleop_link bridge and a test agree on
// every sample's fate without sharing any state, and a run is reproducible
// from its seed.
//
// Delay of the sample sent at tick k (t = k·Ts): d = max(0, d0 + σ·z), z a
// standard normal clamped to ±3 (control::noise_sample: counter-based),
// d0 = delay_s, σ = jitter_s; within a spike (at_s <= t < at_s + for_s) d0
// is the spike's delay_s. Loss: Bernoulli with probability `loss`, drawn
// independently of z (control::uniform_sample). In ticks the delay is llround(d / Ts): a sample
// sent at tick k arrives for tick k + n, and n = 0 is as if there were no link. Later samples may
// arrive before earlier ones (reordering); the receiver keeps the newest by the tick it was sent at
// (LinkQueue).
//
// Real-time contract: link_fate is noexcept and pure; LinkQueue allocates
// at construction only.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace teleop::control {

struct DelaySpike {
  double at_s = 0.0;
  double for_s = 0.0;
  double delay_s = 0.0;
};

struct LinkDirection {
  double delay_s = 0.0;
  double jitter_s = 0.0;  // σ of the normal, before the clamp to ±3σ
  double loss = 0.0;      // in [0, 1)
};

struct LinkConfig {
  double period_s = 0.001;
  std::uint64_t seed = 1;
  LinkDirection direction[2];  // 0: to the coordinator (states), 1: from it (commands)
  std::vector<DelaySpike> spikes;
};

// Which way a sample crosses.
enum LinkWay : std::uint8_t { to_coordinator = 0, from_coordinator = 1 };

struct LinkFate {
  bool lost = false;
  double delay_s = 0.0;           // before rounding (also for a lost sample)
  std::uint64_t delay_ticks = 0;  // llround(delay_s / period_s)
};

// The fate of the sample of `stream` (e.g. a manipulator index; the heartbeat
// has its own) sent at `tick` the way `way`.
LinkFate link_fate(const LinkConfig& config, LinkWay way, std::uint32_t stream,
                   std::uint64_t tick) noexcept;

// The largest delay in ticks any sample can get (the 3σ bound, spikes too):
// what a receiving queue must hold.
std::uint64_t max_delay_ticks(const LinkConfig& config) noexcept;

// The receiving end of one stream: samples are pushed as they are sent
// (with their fate) and taken out on the tick they arrive for. A sample
// older (by its send tick) than one already delivered is dropped as late.
template <typename T>
class LinkQueue {
 public:
  struct Counters {
    std::uint64_t sent = 0;
    std::uint64_t lost = 0;        // by the link
    std::uint64_t late = 0;        // arrived after a newer one was delivered (reordered)
    std::uint64_t superseded = 0;  // arrived on the same tick as a newer one
    std::uint64_t delivered = 0;   // taken by the receiver
  };

  explicit LinkQueue(std::uint64_t max_delay_ticks)
      : slots_(static_cast<std::size_t>(max_delay_ticks) + 2), arrivals_(slots_.size() + 1, 0) {}

  // Sample sent at `tick` with its fate. A full queue cannot happen for a
  // fate of link_fate with the same config (at most max_delay_ticks + 1 in
  // flight); were it to, the oldest is counted lost.
  void push(const T& sample, std::uint64_t tick, const LinkFate& fate) noexcept {
    ++counters_.sent;
    if (fate.lost) {
      ++counters_.lost;
      return;
    }
    if (count_ == slots_.size()) {
      drop_oldest();
      ++counters_.lost;
    }
    slots_[(head_ + count_) % slots_.size()] = {sample, tick, tick + fate.delay_ticks,
                                                fate.delay_s};
    ++count_;
  }

  struct Delivery {
    T sample;
    std::uint64_t sent_tick;
    double delay_s;
  };

  // Everything due by `tick`: the newest by send tick (nullopt when nothing
  // new arrived); older ones that arrive are counted late.
  std::optional<Delivery> take(std::uint64_t tick) noexcept {
    std::optional<Delivery> best;
    std::size_t kept = 0;
    for (std::size_t n = 0; n < count_; ++n) {
      Slot& s = slots_[(head_ + n) % slots_.size()];
      if (s.arrive_tick > tick) {
        slots_[(head_ + kept) % slots_.size()] = s;
        ++kept;
        continue;
      }
      ++arrivals_[std::min<std::size_t>(tick - s.sent_tick, arrivals_.size() - 1)];
      if (newest_ && s.sent_tick <= *newest_) {
        ++counters_.late;  // a newer one was delivered on an earlier tick
      } else if (best && s.sent_tick <= best->sent_tick) {
        ++counters_.superseded;
      } else {
        if (best) ++counters_.superseded;
        best = Delivery{s.sample, s.sent_tick, s.delay_s};
      }
    }
    count_ = kept;
    if (best) {
      newest_ = best->sent_tick;
      ++counters_.delivered;
    }
    return best;
  }

  const Counters& counters() const noexcept { return counters_; }
  // How many of the samples that arrived (delivered, superseded or late)
  // were d ticks on the way, for d = 0 … (the last entry: that many or more).
  const std::vector<std::uint64_t>& arrivals() const noexcept { return arrivals_; }

 private:
  struct Slot {
    T sample{};
    std::uint64_t sent_tick = 0;
    std::uint64_t arrive_tick = 0;
    double delay_s = 0.0;
  };
  void drop_oldest() noexcept {
    head_ = (head_ + 1) % slots_.size();
    --count_;
  }

  std::vector<Slot> slots_;
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  std::optional<std::uint64_t> newest_;
  Counters counters_;
  std::vector<std::uint64_t> arrivals_;
};

// Disengaging on delay (safety.max_delay_s), as industrial teleoperation
// does: engaged while the age of what is acted on is at most max_delay_s;
// once over it, disengaged until the age has stayed at or below it for
// reengage_after_s (hysteresis in time).
class DelayGuard {
 public:
  DelayGuard(double max_delay_s, double reengage_after_s) noexcept
      : max_(max_delay_s), after_(reengage_after_s) {}
  // Returns whether engaged after this step.
  bool step(double t_s, double age_s) noexcept;
  bool engaged() const noexcept { return engaged_; }
  bool changed() const noexcept { return changed_; }  // at this step
  std::uint64_t episodes() const noexcept { return episodes_; }

 private:
  double max_;
  double after_;
  bool engaged_ = true;
  bool changed_ = false;
  std::optional<double> below_since_;
  std::uint64_t episodes_ = 0;
};

}  // namespace teleop::control
