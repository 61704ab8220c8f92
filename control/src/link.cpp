#include "teleop/control/link.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::control {

namespace {

// SplitMix64's finaliser: a bijective mix of 64 bits.
std::uint64_t mix(std::uint64_t z) noexcept {
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// A uniform double in (0, 1) from 64 bits (53 of them, never 0).
double unit(std::uint64_t bits) noexcept {
  return (static_cast<double>(bits >> 11) + 0.5) * 0x1.0p-53;
}

}  // namespace

LinkFate link_fate(const LinkConfig& c, LinkWay way, std::uint32_t stream,
                   std::uint64_t tick) noexcept {
  const LinkDirection& d = c.direction[way];
  // Three independent draws per sample, each a hash of the whole key.
  const std::uint64_t key =
      mix(mix(c.seed) ^ (static_cast<std::uint64_t>(way) << 32 | stream)) ^ tick;
  const double u_loss = unit(mix(key ^ 0x6C6F7373ULL));  // "loss"
  const double u1 = unit(mix(key ^ 0x6A697431ULL));      // "jit1"
  const double u2 = unit(mix(key ^ 0x6A697432ULL));      // "jit2"
  const double z =
      std::clamp(std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2), -3.0, 3.0);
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
