#include "teleop/control/signal.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::control {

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
