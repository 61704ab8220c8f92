// Time signals used as function references, operator intents and obstacle
// trajectories. Pure and allocation-free.
#pragma once

#include <cstdint>
#include <limits>

namespace teleop::control {

enum class SignalType { constant, step, ramp, sine, noise };

// One scalar trajectory s(t). Units are those of the quantity it drives
// (m for positions, N for forces). Fields not used by `type` are ignored.
//   constant: s = value
//   step:     s = initial for t < at_s, value for t >= at_s (derivatives 0)
//   ramp:     s = offset + rate_per_s * clamp(t - at_s, 0, until_s - at_s)
//   sine:     s = offset + amplitude * sin(omega_rad_s * t + phase_rad)
//   noise:    band-limited white noise, a pure function of (seed, t): samples
//             n_k ~ N(0, 1) at t_k = k h, h = 1 / (2 bandwidth_hz) (the
//             bandwidth is their Nyquist frequency), linearly interpolated,
//             s = offset + amplitude ((1 − u) n_k + u n_{k+1}), u = t/h − k.
//             amplitude is the samples' standard deviation; s's RMS over
//             time is sqrt(2/3) of it, and its power spectrum is the
//             samples' white one shaped by the interpolation, sinc⁴(f h):
//             −1.8 dB at bandwidth/2, −7.8 dB at the bandwidth. n_k comes
//             from a counter-based hash of (seed, k) (SplitMix64, Box–Muller),
//             so every process evaluating it at t gets the same bits.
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
  double bandwidth_hz = 0.0;  // noise: > 0
  double seed = 0.0;          // noise: a whole number, 0 … 2^53
};

// s(t) and its first two time derivatives (the step's and the ramp corners'
// impulses are not represented: derivatives are the one-sided smooth parts).
struct SignalSample {
  double value = 0.0;
  double rate = 0.0;
  double accel = 0.0;
};

SignalSample evaluate(const Signal& signal, double t_s) noexcept;

// The noise signal's k-th standard normal sample for a seed (the n_k above).
// A pure function of (seed, k): counter-based, no state.
double noise_sample(std::uint64_t seed, std::int64_t k) noexcept;
// The k-th uniform sample in (0, 1] for a seed, of a stream independent of
// noise_sample's for the same seed (control/link.hpp draws its losses here).
double uniform_sample(std::uint64_t seed, std::int64_t k) noexcept;

// Builders for code and tests (scenario files are the usual source).
Signal constant_signal(double value) noexcept;
Signal step_signal(double initial, double value, double at_s) noexcept;
Signal ramp_signal(double offset, double rate_per_s, double at_s,
                   double until_s = std::numeric_limits<double>::infinity()) noexcept;
Signal sine_signal(double offset, double amplitude, double omega_rad_s,
                   double phase_rad = 0.0) noexcept;
Signal noise_signal(double amplitude, double bandwidth_hz, std::uint64_t seed,
                    double offset = 0.0) noexcept;

}  // namespace teleop::control
