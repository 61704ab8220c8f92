#include "teleop/control/signal.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::control {
namespace {

// SplitMix64's output function: a bijective mix of a 64-bit counter.
std::uint64_t mix(std::uint64_t z) noexcept {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// A uniform number in (0, 1] from the 53 high bits.
double unit_interval(std::uint64_t bits) noexcept {
  return (static_cast<double>(bits >> 11) + 1.0) * 0x1.0p-53;
}

SignalSample noise(const Signal& s, double t) noexcept {
  const double h = 0.5 / s.bandwidth_hz;
  const double position = t / h;
  const double k = std::floor(position);
  if (!std::isfinite(position) || std::abs(k) > 0x1.0p62) return {s.offset, 0.0, 0.0};
  const auto seed = static_cast<std::uint64_t>(s.seed);
  const auto ki = static_cast<std::int64_t>(k);
  const double n0 = noise_sample(seed, ki);
  const double n1 = noise_sample(seed, ki + 1);
  const double u = position - k;
  return {s.offset + s.amplitude * ((1.0 - u) * n0 + u * n1), s.amplitude * (n1 - n0) / h, 0.0};
}

}  // namespace

double noise_sample(std::uint64_t seed, std::int64_t k) noexcept {
  // Two independent uniforms per sample from the counter 2k, 2k + 1 of the
  // seed's stream (the seed mixed once, so nearby seeds give unrelated
  // streams), then Box–Muller.
  const std::uint64_t stream = mix(seed ^ 0x5851f42d4c957f2dULL);
  const std::uint64_t counter = static_cast<std::uint64_t>(k) * 2u;
  const double u1 = unit_interval(mix(stream + counter));
  const double u2 = unit_interval(mix(stream + counter + 1u));
  constexpr double kTwoPi = 6.283185307179586476925;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
}

double uniform_sample(std::uint64_t seed, std::int64_t k) noexcept {
  const std::uint64_t stream = mix(seed ^ 0x2545f4914f6cdd1dULL);
  return unit_interval(mix(stream + static_cast<std::uint64_t>(k)));
}

SignalSample evaluate(const Signal& s, double t) noexcept {
  switch (s.type) {
    case SignalType::constant: return {s.value, 0.0, 0.0};
    case SignalType::step: return {t >= s.at_s ? s.value : s.initial, 0.0, 0.0};
    case SignalType::ramp: {
      const double span = s.until_s - s.at_s;
      const double elapsed = std::clamp(t - s.at_s, 0.0, span);
      const bool moving = t >= s.at_s && t < s.until_s;
      return {s.offset + s.rate_per_s * elapsed, moving ? s.rate_per_s : 0.0, 0.0};
    }
    case SignalType::sine: {
      const double phase = s.omega_rad_s * t + s.phase_rad;
      const double sn = std::sin(phase);
      const double cs = std::cos(phase);
      return {s.offset + s.amplitude * sn, s.amplitude * s.omega_rad_s * cs,
              -s.amplitude * s.omega_rad_s * s.omega_rad_s * sn};
    }
    case SignalType::noise:
      return s.bandwidth_hz > 0.0 ? noise(s, t) : SignalSample{s.offset, 0.0, 0.0};
  }
  return {};
}

Signal constant_signal(double value) noexcept {
  return {.type = SignalType::constant, .value = value};
}

Signal step_signal(double initial, double value, double at_s) noexcept {
  return {.type = SignalType::step, .value = value, .initial = initial, .at_s = at_s};
}

Signal ramp_signal(double offset, double rate_per_s, double at_s, double until_s) noexcept {
  return {.type = SignalType::ramp,
          .at_s = at_s,
          .until_s = until_s,
          .rate_per_s = rate_per_s,
          .offset = offset};
}

Signal sine_signal(double offset, double amplitude, double omega_rad_s, double phase_rad) noexcept {
  return {.type = SignalType::sine,
          .offset = offset,
          .amplitude = amplitude,
          .omega_rad_s = omega_rad_s,
          .phase_rad = phase_rad};
}

}  // namespace teleop::control

namespace teleop::control {

Signal noise_signal(double amplitude, double bandwidth_hz, std::uint64_t seed,
                    double offset) noexcept {
  return {.type = SignalType::noise,
          .offset = offset,
          .amplitude = amplitude,
          .bandwidth_hz = bandwidth_hz,
          .seed = static_cast<double>(seed)};
}

}  // namespace teleop::control
