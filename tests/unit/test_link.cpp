// The link model (control/link.hpp), its receiving queue, the delay guard
// and the TDPA ports (control/tdpa.hpp), against their definitions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "teleop/control/link.hpp"
#include "teleop/control/tdpa.hpp"

namespace teleop::control {
namespace {

LinkConfig config(double delay_s, double jitter_s, double loss, std::uint64_t seed = 7) {
  LinkConfig c;
  c.period_s = 0.001;
  c.seed = seed;
  c.direction[to_coordinator] = {delay_s, jitter_s, loss};
  c.direction[from_coordinator] = {delay_s, jitter_s, loss};
  return c;
}

TEST(LinkFate, NoLinkIsNoDelayNoLoss) {
  const LinkConfig c = config(0.0, 0.0, 0.0);
  for (std::uint64_t k = 0; k < 10000; ++k) {
    const LinkFate f = link_fate(c, to_coordinator, 1, k);
    ASSERT_FALSE(f.lost);
    ASSERT_EQ(f.delay_ticks, 0u);
    ASSERT_EQ(f.delay_s, 0.0);
  }
}

TEST(LinkFate, AFunctionOfSeedWayStreamAndTickAlone) {
  const LinkConfig c = config(0.025, 0.0025, 0.01);
  const LinkFate a = link_fate(c, to_coordinator, 1, 1234);
  link_fate(c, from_coordinator, 0, 99);  // no state between calls
  const LinkFate b = link_fate(c, to_coordinator, 1, 1234);
  EXPECT_EQ(a.delay_s, b.delay_s);
  EXPECT_EQ(a.lost, b.lost);
  int same_way = 0, same_stream = 0, same_seed = 0;
  const LinkConfig other = config(0.025, 0.0025, 0.01, 8);
  for (std::uint64_t k = 0; k < 1000; ++k) {
    const double d = link_fate(c, to_coordinator, 1, k).delay_s;
    same_way += d == link_fate(c, from_coordinator, 1, k).delay_s;
    same_stream += d == link_fate(c, to_coordinator, 2, k).delay_s;
    same_seed += d == link_fate(other, to_coordinator, 1, k).delay_s;
  }
  EXPECT_EQ(same_way, 0);
  EXPECT_EQ(same_stream, 0);
  EXPECT_EQ(same_seed, 0);
}

TEST(LinkFate, LossIsBernoulliAtItsRate) {
  const LinkConfig c = config(0.01, 0.001, 0.01);
  const std::uint64_t n = 200000;
  std::uint64_t lost = 0;
  for (std::uint64_t k = 0; k < n; ++k) lost += link_fate(c, to_coordinator, 0, k).lost;
  const double p = static_cast<double>(lost) / static_cast<double>(n);
  const double sigma = std::sqrt(0.01 * 0.99 / static_cast<double>(n));
  EXPECT_NEAR(p, 0.01, 4 * sigma);
}

TEST(LinkFate, JitterIsANormalClampedToThreeSigma) {
  const double d0 = 0.05, sigma = 0.005;
  const LinkConfig c = config(d0, sigma, 0.0);
  const std::uint64_t n = 200000;
  double sum = 0.0, sq = 0.0, lo = 1.0, hi = 0.0;
  for (std::uint64_t k = 0; k < n; ++k) {
    const double d = link_fate(c, from_coordinator, 3, k).delay_s;
    sum += d;
    sq += (d - d0) * (d - d0);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  const double mean = sum / static_cast<double>(n);
  const double sd = std::sqrt(sq / static_cast<double>(n));
  EXPECT_NEAR(mean, d0, 4 * sigma / std::sqrt(static_cast<double>(n)));
  // A standard normal clamped to ±3 has variance
  // 1 − 2 ∫_3^∞ (z² − 9) φ(z) dz = 1 − 2 (3 φ(3) − 8 Q(3)) = 0.99501, σ = 0.99750;
  // the standard error of the sample's σ is σ/√(2n) = 0.0016.
  EXPECT_NEAR(sd / sigma, 0.99750, 4 * 0.0016);
  EXPECT_GE(lo, d0 - 3 * sigma);
  EXPECT_LE(hi, d0 + 3 * sigma);
  EXPECT_LT(lo, d0 - 2.5 * sigma);  // the tails are reached
}

TEST(LinkFate, DelayRoundsToTicksAndIsNeverNegative) {
  const LinkConfig c = config(0.0254, 0.0, 0.0);
  EXPECT_EQ(link_fate(c, to_coordinator, 0, 5).delay_ticks, 25u);
  const LinkConfig c2 = config(0.0255001, 0.0, 0.0);
  EXPECT_EQ(link_fate(c2, to_coordinator, 0, 5).delay_ticks, 26u);
  const LinkConfig wide = config(0.001, 0.01, 0.0);
  for (std::uint64_t k = 0; k < 10000; ++k)
    ASSERT_GE(link_fate(wide, to_coordinator, 0, k).delay_s, 0.0);
}

TEST(LinkFate, ASpikeReplacesTheDelayWithinItsWindow) {
  LinkConfig c = config(0.01, 0.0, 0.0);
  c.spikes.push_back({2.0, 0.5, 0.3});
  EXPECT_EQ(link_fate(c, to_coordinator, 0, 1999).delay_ticks, 10u);
  EXPECT_EQ(link_fate(c, to_coordinator, 0, 2000).delay_ticks, 300u);
  EXPECT_EQ(link_fate(c, from_coordinator, 0, 2499).delay_ticks, 300u);
  EXPECT_EQ(link_fate(c, to_coordinator, 0, 2500).delay_ticks, 10u);
  EXPECT_GE(max_delay_ticks(c), 300u);
}

TEST(LinkFate, MaxDelayTicksBoundsEveryFate) {
  const LinkConfig c = config(0.02, 0.004, 0.0);
  const std::uint64_t bound = max_delay_ticks(c);
  for (std::uint64_t k = 0; k < 50000; ++k) {
    ASSERT_LE(link_fate(c, to_coordinator, 0, k).delay_ticks, bound);
  }
}

LinkFate after(std::uint64_t ticks, bool lost = false) {
  return {lost, 0.001 * static_cast<double>(ticks), ticks};
}

TEST(LinkQueue, DeliversOnTheArrivalTickTheNewestBySendTick) {
  LinkQueue<int> q(10);
  q.push(100, 0, after(0));
  auto d = q.take(0);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->sample, 100);
  EXPECT_EQ(d->sent_tick, 0u);
  q.push(101, 1, after(3));  // arrives for tick 4
  q.push(102, 2, after(1));  // arrives for tick 3: overtakes 101
  EXPECT_FALSE(q.take(1));
  EXPECT_FALSE(q.take(2));
  d = q.take(3);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->sample, 102);
  EXPECT_FALSE(q.take(4));  // 101 arrives after 102 was delivered: late
  EXPECT_EQ(q.counters().late, 1u);
  q.push(103, 5, after(2));
  q.push(104, 6, after(1));  // both for tick 7: 104 wins, 103 superseded
  q.push(105, 7, after(0, true));
  d = q.take(7);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->sample, 104);
  EXPECT_EQ(q.counters().superseded, 1u);
  EXPECT_EQ(q.counters().lost, 1u);
  EXPECT_EQ(q.counters().sent, 6u);
  EXPECT_EQ(q.counters().delivered, 3u);
}

TEST(DelayGuard, HoldsOverTheLimitAndReengagesAfterTheHysteresis) {
  DelayGuard g(0.1, 0.2);
  EXPECT_TRUE(g.step(0.0, 0.05));
  EXPECT_TRUE(g.step(0.1, 0.1));  // at the limit: still engaged
  EXPECT_FALSE(g.step(0.2, 0.1001));
  EXPECT_TRUE(g.changed());
  EXPECT_FALSE(g.step(0.3, 0.05));  // below since 0.3
  EXPECT_FALSE(g.step(0.45, 0.05));
  EXPECT_FALSE(g.step(0.46, 0.2));  // over again: the timer restarts
  EXPECT_FALSE(g.step(0.5, 0.05));  // below since 0.5
  EXPECT_FALSE(g.step(0.69, 0.05));
  EXPECT_TRUE(g.step(0.7, 0.05));
  EXPECT_TRUE(g.changed());
  EXPECT_EQ(g.episodes(), 1u);
}

// A coupling force pushing the arm along its motion with no energy put in
// at port 1 is output energy the channel generated.
TEST(TdpaPort, NodePortWithoutControlObservesTheGeneratedEnergy) {
  TdpaPort p(0.001, false);
  for (int k = 0; k < 100; ++k) EXPECT_EQ(p.node_force(2.0, 0.5, 0.0), 2.0);
  EXPECT_NEAR(p.observed(), -100 * 2.0 * 0.5 * 0.001, 1e-12);
  EXPECT_NEAR(p.e_out(), 0.1, 1e-12);
  EXPECT_EQ(p.e_in(), 0.0);
}

TEST(TdpaPort, NodePortControllerDissipatesExactlyTheDeficit) {
  TdpaPort p(0.001, true);
  // 0.05 J came in at the other port; the force would put out 1 mJ a tick.
  double out = 0.0;
  for (int k = 0; k < 100; ++k) {
    const double f = p.node_force(2.0, 0.5, 0.05);
    out += f * 0.5 * 0.001;
    ASSERT_GE(p.observed(), -1e-15);
    if (k < 49) {  // 50 ticks of 1 mJ use up the 0.05 J (to rounding)
      ASSERT_DOUBLE_EQ(f, 2.0);
      ASSERT_EQ(p.damping(), 0.0);
    }
  }
  EXPECT_NEAR(out, 0.05, 1e-12);  // never more out than came in
  EXPECT_NEAR(p.e_out(), 0.05, 1e-12);
  EXPECT_NEAR(p.dissipated(), 0.05, 1e-12);
  // Against the motion the arm puts energy in: no damping, input booked.
  EXPECT_EQ(p.node_force(-1.0, 0.5, 0.05), -1.0);
  EXPECT_NEAR(p.e_in(), 0.5 * 0.001, 1e-15);
}

TEST(TdpaPort, EnergyIsTheSumOfThePowers) {
  TdpaPort p(0.001, false);
  double sum = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const double f = std::sin(0.01 * k), v = std::cos(0.013 * k);
    p.node_force(f, v, 0.0);
    sum += -f * v * 0.001;  // input energy is −F·v
  }
  EXPECT_NEAR(p.e_in() - p.e_out(), sum, 1e-12);
}

}  // namespace
}  // namespace teleop::control
