// Time signals used as function references, operator intents and obstacle
// trajectories. Pure and allocation-free.
#pragma once

#include <limits>

namespace teleop::control {

enum class SignalType { constant, step, ramp, sine };

// One scalar trajectory s(t). Units are those of the quantity it drives
// (m for positions, N for forces). Fields not used by `type` are ignored.
//   constant: s = value
//   step:     s = initial for t < at_s, value for t >= at_s (derivatives 0)
//   ramp:     s = offset + rate_per_s * clamp(t - at_s, 0, until_s - at_s)
//   sine:     s = offset + amplitude * sin(omega_rad_s * t + phase_rad)
struct Signal {
  SignalType type = SignalType::constant;
  double value = 0.0;
  double initial = 0.0;
  double at_s = 0.0;
  double until_s = std::numeric_limits<double>::infinity();
  double rate_per_s = 0.0;
  double offset = 0.0;
  double amplitude = 0.0;
  double omega_rad_s = 0.0;
  double phase_rad = 0.0;
};

// s(t) and its first two time derivatives (the step's and the ramp corners'
// impulses are not represented: derivatives are the one-sided smooth parts).
struct SignalSample {
  double value = 0.0;
  double rate = 0.0;
  double accel = 0.0;
};

SignalSample evaluate(const Signal& signal, double t_s) noexcept;

// Builders for code and tests (scenario files are the usual source).
Signal constant_signal(double value) noexcept;
Signal step_signal(double initial, double value, double at_s) noexcept;
Signal ramp_signal(double offset, double rate_per_s, double at_s,
                   double until_s = std::numeric_limits<double>::infinity()) noexcept;
Signal sine_signal(double offset, double amplitude, double omega_rad_s,
                   double phase_rad = 0.0) noexcept;

}  // namespace teleop::control
