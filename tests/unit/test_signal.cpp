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
