// Reference / intent / obstacle signals and their derivatives.
#include "teleop/control/signal.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace teleop::control;

TEST(Signal, SineDerivativesMatchFiniteDifferences) {
  const Signal s = sine_signal(0.02, 0.01, 1.3, 0.4);
  const double t = 0.77, h = 1e-5;
  const SignalSample mid = evaluate(s, t);
  const double rate = (evaluate(s, t + h).value - evaluate(s, t - h).value) / (2 * h);
  const double accel = (evaluate(s, t + h).rate - evaluate(s, t - h).rate) / (2 * h);
  EXPECT_NEAR(mid.value, 0.02 + 0.01 * std::sin(1.3 * t + 0.4), 1e-15);
  EXPECT_NEAR(mid.rate, rate, 1e-9);
  EXPECT_NEAR(mid.accel, accel, 1e-8);
}

TEST(Signal, StepSwitchesAtItsTime) {
  const Signal s = step_signal(-1.0, 2.0, 0.5);
  EXPECT_EQ(evaluate(s, 0.4999).value, -1.0);
  EXPECT_EQ(evaluate(s, 0.5).value, 2.0);
  EXPECT_EQ(evaluate(s, 0.7).rate, 0.0);
}

TEST(Signal, RampRisesBetweenItsTimesAndHoldsAfter) {
  const Signal s = ramp_signal(0.1, 0.2, 1.0, 2.0);
  EXPECT_DOUBLE_EQ(evaluate(s, 0.5).value, 0.1);
  EXPECT_DOUBLE_EQ(evaluate(s, 0.5).rate, 0.0);
  EXPECT_DOUBLE_EQ(evaluate(s, 1.5).value, 0.2);
  EXPECT_DOUBLE_EQ(evaluate(s, 1.5).rate, 0.2);
  EXPECT_DOUBLE_EQ(evaluate(s, 3.0).value, 0.3);
  EXPECT_DOUBLE_EQ(evaluate(s, 3.0).rate, 0.0);
}

TEST(Signal, ConstantHasNoDerivatives) {
  const SignalSample c = evaluate(constant_signal(4.0), 12.0);
  EXPECT_EQ(c.value, 4.0);
  EXPECT_EQ(c.rate, 0.0);
  EXPECT_EQ(c.accel, 0.0);
}

// Band-limited white noise: a pure function of (seed, t).
TEST(Signal, NoiseSamplesAreStandardNormal) {
  // 200 000 samples: the mean within 4 standard errors (4/sqrt(N) = 0.009),
  // the variance within 2 %, the fourth moment near 3 (a normal's), and
  // neighbours uncorrelated (|r| < 0.01).
  constexpr int kN = 200000;
  double sum = 0.0, sum2 = 0.0, sum4 = 0.0, lag = 0.0;
  double prev = noise_sample(7, -1);
  for (int k = 0; k < kN; ++k) {
    const double n = noise_sample(7, k);
    sum += n;
    sum2 += n * n;
    sum4 += n * n * n * n;
    lag += n * prev;
    prev = n;
  }
  EXPECT_NEAR(sum / kN, 0.0, 0.009);
  EXPECT_NEAR(sum2 / kN, 1.0, 0.02);
  EXPECT_NEAR(sum4 / kN, 3.0, 0.1);
  EXPECT_LT(std::abs(lag / kN), 0.01);
}

TEST(Signal, NoiseInterpolatesItsSamplesAndItsRateIsTheSlope) {
  const Signal s = noise_signal(0.5, 100.0, 42, 1.0);  // samples every 5 ms
  const double h = 0.005;
  for (int k = -3; k < 20; ++k) {
    // At a sample's time (t/h may round just below k: u ≈ 1 of the interval before).
    EXPECT_NEAR(evaluate(s, k * h).value, 1.0 + 0.5 * noise_sample(42, k), 1e-14) << k;
    const double slope = 0.5 * (noise_sample(42, k + 1) - noise_sample(42, k)) / h;
    EXPECT_NEAR(evaluate(s, (k + 0.3) * h).rate, slope, 1e-9 * std::abs(slope) + 1e-12);
    EXPECT_NEAR(evaluate(s, (k + 0.5) * h).value,
                1.0 + 0.25 * (noise_sample(42, k) + noise_sample(42, k + 1)), 1e-15);
  }
}

TEST(Signal, NoiseRmsIsTheInterpolationsShareOfTheAmplitude) {
  // Over 2000 samples at 10 points each: RMS² = amplitude² · 2/3 within 5 %.
  const Signal s = noise_signal(2.0e-6, 500.0, 3);
  double sum2 = 0.0;
  constexpr int kPoints = 20000;
  for (int i = 0; i < kPoints; ++i) {
    const double v = evaluate(s, i * 1e-4).value;
    sum2 += v * v;
  }
  EXPECT_NEAR(sum2 / kPoints / (2.0e-6 * 2.0e-6), 2.0 / 3.0, 0.05);
}

TEST(Signal, NoiseIsTheSameForASeedAndDiffersBetweenSeeds) {
  const Signal a = noise_signal(1.0, 50.0, 11);
  const Signal b = noise_signal(1.0, 50.0, 11);
  const Signal c = noise_signal(1.0, 50.0, 12);
  double cross = 0.0, power = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const double t = i * 0.01;  // one sample apart: h = 10 ms
    EXPECT_EQ(evaluate(a, t).value, evaluate(b, t).value);
    cross += evaluate(a, t).value * evaluate(c, t).value;
    power += evaluate(a, t).value * evaluate(a, t).value;
  }
  EXPECT_LT(std::abs(cross / power), 0.05);
}
