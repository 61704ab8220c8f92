// The clock-offset estimate from heartbeat round trips
// (process/include/teleop/process/clock_offset.hpp): two simulated
// processes with clocks set apart (and one running fast) exchange
// heartbeats over asymmetric, jittered paths; each one's estimate of the
// other's offset must hold the true offset within its uncertainty.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <queue>
#include <random>
#include <vector>

#include "alloc_counter.hpp"
#include "teleop/process/clock_offset.hpp"

namespace {

using teleop::process::ClockOffset;
using teleop::process::ClockOffsets;

// One simulated process: its clock (true time × (1 + rate) + offset) and
// its estimator table.
struct Side {
  std::uint8_t role;
  std::uint32_t instance;
  double offset_ns;
  double rate;
  ClockOffsets clocks;
  std::uint64_t now(double true_ns) const {
    return static_cast<std::uint64_t>(std::llround(1e12 + offset_ns + true_ns * (1.0 + rate)));
  }
};

struct Beat {
  std::uint8_t role;
  std::uint32_t instance;
  std::uint64_t send_ns;
  bool has_echo;
  std::uint64_t echo_peer_send_ns, echo_local_recv_ns;
};

struct Event {
  double at_ns;
  int side;      // the side acting
  bool is_send;  // else: side takes `beat`
  Beat beat;
  bool operator>(const Event& o) const { return at_ns > o.at_ns; }
};

// A heartbeat from `from` as Peers::announce fills it (the echo of the
// newest beat heard from the other side).
Beat make_beat(Side& from, double t) {
  Beat b{from.role, from.instance, from.now(t), false, 0, 0};
  if (from.clocks.size() > 0 && from.clocks[0].heard) {
    b.has_echo = true;
    b.echo_peer_send_ns = from.clocks[0].peer_send_ns;
    b.echo_local_recv_ns = from.clocks[0].local_recv_ns;
  }
  from.clocks.sent(b.send_ns);
  return b;
}

// As Peers::take_echoes.
void take_beat(Side& to, const Beat& b, double t) {
  const std::uint64_t t4 = to.now(t);
  ClockOffsets::Peer* p = to.clocks.heard(b.role, b.instance, b.send_ns, t4);
  ASSERT_NE(p, nullptr);
  if (b.has_echo)
    (void)to.clocks.echo(*p, b.echo_peer_send_ns, b.echo_local_recv_ns, b.send_ns, t4);
}

// 10 Hz heartbeats each way for `seconds`; a→b base delay 60 µs, b→a 15 µs,
// each plus exponential jitter (mean 80 µs) and the receiver's polling
// residence (uniform up to 1 ms).
void exchange(Side& a, Side& b, double seconds, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::exponential_distribution<double> jitter(1.0 / 80e3);
  std::uniform_real_distribution<double> residence(0.0, 1e6);
  std::priority_queue<Event, std::vector<Event>, std::greater<>> events;
  const double period = 100e6;
  for (double t = 0; t < seconds * 1e9; t += period) {
    events.push({t + 3e6, 0, true, {}});
    events.push({t + 41.7e6, 1, true, {}});
  }
  Side* sides[2] = {&a, &b};
  while (!events.empty()) {
    const Event e = events.top();
    events.pop();
    Side& s = *sides[e.side];
    if (!e.is_send) {
      take_beat(s, e.beat, e.at_ns);
      continue;
    }
    const double base = e.side == 0 ? 60e3 : 15e3;
    const double arrive = e.at_ns + base + jitter(rng) + residence(rng);
    events.push({arrive, 1 - e.side, false, make_beat(s, e.at_ns)});
  }
}

// `seen`'s estimate of `of`'s clock, checked against the truth at the
// kept sample's time.
void expect_within(const Side& seen, const Side& of, double slack_ns) {
  ASSERT_EQ(seen.clocks.size(), 1u);
  const ClockOffset& c = seen.clocks[0].offset;
  const ClockOffset::Estimate e = c.estimate();
  ASSERT_TRUE(e.valid);
  EXPECT_GT(c.samples(), 50u);
  EXPECT_EQ(c.negative_round_trip, 0u);
  EXPECT_EQ(c.stale, 0u);
  // The true offset when the kept sample came (of's clock minus seen's).
  const double t_true =
      (static_cast<double>(e.taken_at_ns) - 1e12 - seen.offset_ns) / (1.0 + seen.rate);
  const double truth = static_cast<double>(of.now(t_true)) - static_cast<double>(seen.now(t_true));
  const double error = static_cast<double>(e.offset_ns) - truth;
  EXPECT_LE(std::abs(error), static_cast<double>(e.uncertainty_ns + e.drift_bound_ns) + slack_ns)
      << "offset " << e.offset_ns << " ns, truth " << truth << " ns, uncertainty "
      << e.uncertainty_ns << " ns, drift bound " << e.drift_bound_ns << " ns";
  EXPECT_LE(2 * e.uncertainty_ns, e.round_trip_min_ns + 1);
  EXPECT_LE(e.round_trip_min_ns, e.round_trip_median_ns);
  EXPECT_GT(e.round_trip_min_ns, 75'000);  // at least the two base delays
  EXPECT_LT(e.uncertainty_ns, 1'000'000);  // the windows' best beats the 1 ms residence
}

TEST(ClockOffset, KnownOffsetsWithinTheirUncertainty) {
  for (const double offset : {5e6, -123e3, 2.6e14}) {  // the last: hosts booted 3 days apart
    Side a{1, 0, 0.0, 0.0, {}};
    Side b{2, 0, offset, 0.0, {}};
    exchange(a, b, 20.0, 7);
    expect_within(a, b, 1.0);
    expect_within(b, a, 1.0);
    const ClockOffset::Estimate e = a.clocks[0].offset.estimate();
    EXPECT_NEAR(static_cast<double>(e.offset_ns), offset,
                static_cast<double>(e.uncertainty_ns) + 1);
  }
}

TEST(ClockOffset, DriftingClockWithinUncertaintyAndDriftBound) {
  // b runs 200 ppm fast: within δ/2 plus the drift bound (400 ppm × hold / 2)
  // of the offset at the kept sample's time, plus ρ·δ (well under 1 µs).
  Side a{1, 0, 0.0, 0.0, {}};
  Side b{2, 0, 5e6, 200e-6, {}};
  exchange(a, b, 20.0, 11);
  expect_within(a, b, 1e3);
  expect_within(b, a, 1e3);
}

TEST(ClockOffset, RejectsNegativeRoundTripAndStaleEcho) {
  ClockOffsets clocks;
  clocks.sent(1'000'000);
  ClockOffsets::Peer* p = clocks.heard(2, 0, 500'000, 1'200'000);
  ASSERT_NE(p, nullptr);
  // t1 never sent.
  EXPECT_FALSE(clocks.echo(*p, 999'999, 1'100'000, 1'150'000, 1'200'000));
  EXPECT_EQ(p->offset.stale, 1u);
  // δ = (t4 − t1) − (t3 − t2) = 200 µs − 900 µs < 0.
  EXPECT_FALSE(clocks.echo(*p, 1'000'000, 1'100'000, 2'000'000, 1'200'000));
  EXPECT_EQ(p->offset.negative_round_trip, 1u);
  EXPECT_FALSE(p->offset.estimate().valid);
  // A good one: δ = 200 − 50 = 150 µs, θ = (100 + (1150 − 1200)) / 2 = 25 µs.
  EXPECT_TRUE(clocks.echo(*p, 1'000'000, 1'100'000, 1'150'000, 1'200'000));
  const ClockOffset::Estimate e = p->offset.estimate();
  ASSERT_TRUE(e.valid);
  EXPECT_EQ(e.round_trip_min_ns, 150'000);
  EXPECT_EQ(e.offset_ns, 25'000);
  EXPECT_EQ(e.uncertainty_ns, 75'000);
  // Our send falls out of the last kSent: stale again.
  for (std::size_t i = 0; i < ClockOffsets::kSent; ++i) clocks.sent(2'000'000 + i);
  EXPECT_FALSE(clocks.echo(*p, 1'000'000, 1'100'000, 1'150'000, 1'200'000));
  EXPECT_EQ(p->offset.stale, 2u);
  EXPECT_EQ(p->offset.samples(), 1u);
}

TEST(ClockOffset, KeepsTheSmallestRoundTripOfTheWindow) {
  ClockOffset c;
  ASSERT_TRUE(c.add(0, 10, 20, 40));  // δ = 30, θ = (10 − 20) / 2 = −5
  for (std::size_t i = 0; i + 1 < ClockOffset::kWindow; ++i) ASSERT_TRUE(c.add(0, 500, 600, 2000));
  EXPECT_EQ(c.estimate().round_trip_min_ns, 30);
  EXPECT_EQ(c.estimate().offset_ns, -5);
  EXPECT_EQ(c.estimate().round_trip_median_ns, 1900);
  ASSERT_TRUE(c.add(0, 500, 600, 2000));  // the δ = 30 sample leaves the window
  EXPECT_EQ(c.estimate().round_trip_min_ns, 1900);
  EXPECT_EQ(c.samples(), ClockOffset::kWindow + 1);
}

TEST(ClockOffset, NoAllocationPerHeartbeat) {
  ClockOffsets clocks;
  ClockOffsets::Peer* p = clocks.heard(2, 0, 0, 0);
  ASSERT_NE(p, nullptr);
  std::int64_t sum = 0;
  const long n = teleop::test::allocations_during([&] {
    for (std::uint64_t k = 1; k < 1000; ++k) {
      const std::uint64_t t1 = k * 100'000'000;
      clocks.sent(t1);
      ClockOffsets::Peer* q = clocks.heard(2, 0, t1 + 5'000'000, t1 + 200'000);
      (void)clocks.echo(*q, t1, t1 + 5'100'000, t1 + 5'150'000, t1 + 200'000);
      sum += q->offset.estimate().offset_ns;
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_EQ(p->offset.samples(), 999u);
  EXPECT_EQ(p->offset.estimate().offset_ns, 5'025'000);
  EXPECT_NE(sum, 0);
}

TEST(ClockOffset, FullTableLeavesNewPeersOut) {
  ClockOffsets clocks;
  for (std::uint32_t i = 0; i < ClockOffsets::kPeers; ++i)
    ASSERT_NE(clocks.heard(1, i, 0, 0), nullptr);
  EXPECT_EQ(clocks.heard(1, 999, 0, 0), nullptr);
  EXPECT_NE(clocks.heard(1, 3, 7, 8), nullptr);  // a known one still updates
  EXPECT_EQ(clocks.size(), ClockOffsets::kPeers);
}

}  // namespace
