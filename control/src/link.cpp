#include "teleop/control/link.hpp"

#include <algorithm>
#include <cmath>

#include "teleop/control/signal.hpp"

namespace teleop::control {

LinkFate link_fate(const LinkConfig& c, LinkWay way, std::uint32_t stream,
                   std::uint64_t tick) noexcept {
  const LinkDirection& d = c.direction[way];
  // One seed per (direction, stream); the jitter from noise_sample's
  // stream, the loss from uniform_sample's, independent of each other.
  const std::uint64_t seed = c.seed ^ (static_cast<std::uint64_t>(way) << 32 | stream);
  const auto k = static_cast<std::int64_t>(tick);
  const double z = std::clamp(noise_sample(seed, k), -3.0, 3.0);
  const double u_loss = uniform_sample(seed, k);
  const double t = static_cast<double>(tick) * c.period_s;
  double base = d.delay_s;
  for (const DelaySpike& s : c.spikes) {
    if (t >= s.at_s && t < s.at_s + s.for_s) base = s.delay_s;
  }
  LinkFate f;
  f.lost = u_loss < d.loss;
  f.delay_s = std::max(0.0, base + d.jitter_s * z);
  f.delay_ticks = static_cast<std::uint64_t>(std::llround(f.delay_s / c.period_s));
  return f;
}

std::uint64_t max_delay_ticks(const LinkConfig& c) noexcept {
  double worst = 0.0;
  for (const LinkDirection& d : c.direction) {
    double base = d.delay_s;
    for (const DelaySpike& s : c.spikes) base = std::max(base, s.delay_s);
    worst = std::max(worst, base + 3.0 * d.jitter_s);
  }
  return static_cast<std::uint64_t>(std::llround(worst / c.period_s)) + 1;
}

bool DelayGuard::step(double t_s, double age_s) noexcept {
  const bool was = engaged_;
  if (age_s > max_) {
    engaged_ = false;
    below_since_.reset();
  } else if (!engaged_) {
    if (!below_since_) below_since_ = t_s;
    // (to a nanosecond: t_s is k·Ts, and k·Ts − j·Ts may round below (k − j)·Ts)
    if (t_s - *below_since_ >= after_ - 1e-9) engaged_ = true;
  }
  changed_ = engaged_ != was;
  if (changed_ && !engaged_) ++episodes_;
  return engaged_;
}

}  // namespace teleop::control
