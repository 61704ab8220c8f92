// The realtime coordinator's per-node service: each node answered from its
// own state and the newest held state of the others, one memory chain per
// node, the state watchdog by arrival time, and the age histograms.
#include "teleop/process/per_node_server.hpp"

#include <gtest/gtest.h>

#include <cmath>

// GCC 12 reports the replaced operator new/delete pair as mismatched once
// they are inlined into std::vector's allocator (a false positive).
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#include "alloc_counter.hpp"

using namespace teleop::control;
using teleop::process::Histogram;
using teleop::process::PerNodeServer;

namespace {

constexpr double kTs = 1e-3;
constexpr std::int64_t kMs = 1'000'000;

FunctionConfig row(const char* name, std::vector<double> c, ControllerConfig ctl,
                   FunctionKind kind = FunctionKind::position, Signal ref = constant_signal(0.0)) {
  FunctionConfig f;
  f.name = name;
  f.kind = kind;
  f.coefficients = std::move(c);
  f.reference = ref;
  f.controller = ctl;
  return f;
}

ControllerConfig discrete_smc() {
  ControllerConfig k;
  k.type = ControllerType::smc_discrete;
  k.C = 40.0;
  k.D = 30.0;
  k.Ku = 0.4;
  k.limit = 1e9;
  return k;
}

ControllerConfig force(double kf) {
  ControllerConfig k;
  k.type = ControllerType::force;
  k.Kf = kf;
  return k;
}

// The bilateral pair: ε_x− = x_m − x_s (discrete SMC, a sine reference so
// that t matters), F+ = F_m + F_s (force control).
FunctionCoordinator bilateral() {
  return FunctionCoordinator(
      std::vector<FunctionConfig>{row("x_minus", {1.0, -1.0}, discrete_smc(),
                                      FunctionKind::position, sine_signal(0.0, 0.01, 2.0, 0.0)),
                                  row("f_plus", {1.0, 1.0}, force(0.5), FunctionKind::force)},
      2, kTs, 0, 1);
}

// The same pair with a third function, x1 + x2 held at its value, in force
// instead of f_plus from t = 0.1 s (blended over 10 ms).
FunctionCoordinator phased() {
  PhaseConfig first{"bilateral", {0, 1}, {}, 0.0};
  PhaseConfig second{"rigid", {0, 2}, {}, 0.01};
  second.start = {PhaseTrigger::Source::time, 0, true, 0.1};
  FunctionCoordinator c(
      std::vector<FunctionConfig>{row("x_minus", {1.0, -1.0}, discrete_smc(),
                                      FunctionKind::position, sine_signal(0.0, 0.01, 2.0, 0.0)),
                                  row("f_plus", {1.0, 1.0}, force(0.5), FunctionKind::force),
                                  row("x_plus", {1.0, 1.0}, discrete_smc(), FunctionKind::position,
                                      sine_signal(0.0, 0.0, 1.0, 0.0))},
      2, kTs, 0, 1, {first, second});
  c.set_switch_rate(0.05);
  return c;
}

PerNodeServer::Config config(bool watchdog = true) { return {2, kTs, watchdog, 0.003, 0.05}; }

Vec vec(double a, double b) {
  Vec v(2);
  v << a, b;
  return v;
}

struct Sample {
  double x, v, f;
};

Sample master_at(std::uint64_t k) {
  const double t = static_cast<double>(k) * kTs;
  return {0.02 * std::sin(3.0 * t), 0.06 * std::cos(3.0 * t), 0.3 + 0.1 * t};
}
Sample slave_at(std::uint64_t k) {
  const double t = static_cast<double>(k) * kTs;
  return {0.019 * std::sin(3.0 * t + 0.1), 0.057 * std::cos(3.0 * t + 0.1), -0.2 - 0.05 * t};
}

}  // namespace

TEST(Histogram, ExactBelow1024AndWithinATenthOfAPercentAbove) {
  Histogram h;
  EXPECT_EQ(h.percentile(0.5), 0.0);
  for (std::uint64_t v = 1; v <= 100; ++v) h.add(v);
  EXPECT_EQ(h.count(), 100u);
  EXPECT_EQ(h.percentile(0.50), 50.0);  // nearest rank: the 50th of 1..100
  EXPECT_EQ(h.percentile(0.99), 99.0);
  EXPECT_EQ(h.percentile(1.0), 100.0);
  EXPECT_EQ(h.max(), 100u);

  Histogram big;
  for (std::uint64_t v : {1500u, 12'345u, 987'654u, 40'000'000u}) {
    Histogram one;
    one.add(v);
    EXPECT_NEAR(one.percentile(0.5), static_cast<double>(v), static_cast<double>(v) / 1024.0);
    EXPECT_LE(one.percentile(0.5), static_cast<double>(v)) << "never above the maximum";
    big.add(v);
    big.add(v + 1);  // another value in the same or the next bucket, so the middle is reported
  }
  big.add(1u << 30);
  const double p = big.percentile(0.5);  // the 5th of 9 values: 987'654
  EXPECT_NEAR(p, 987'654.0, 987'654.0 / 1024.0);
  EXPECT_EQ(big.max(), 1u << 30);
}

TEST(Histogram, AddAllocatesNothing) {
  Histogram h;
  const long allocations = teleop::test::allocations_during([&] {
    for (std::uint64_t v = 0; v < 100'000; v += 7) h.add(v * 1000);
  });
  EXPECT_EQ(allocations, 0);
}

TEST(PerNodeServer, StatesOfOneTickServeExactlyWhatTheGatheredCoordinatorComputes) {
  // One plant clock: both states of tick k come before either is served;
  // each chain then steps exactly as the lockstep coordinator does, tick
  // after tick, discrete-SMC memory included.
  FunctionCoordinator gathered = bilateral();
  CoordinatorOutput out = gathered.make_output();
  PerNodeServer server(bilateral(), config());
  for (std::uint64_t k = 0; k < 200; ++k) {
    const Sample m = master_at(k), s = slave_at(k);
    const std::int64_t now = static_cast<std::int64_t>(k) * kMs;
    ASSERT_TRUE(server.accept(0, k, m.x, m.v, m.f, 11, now));
    ASSERT_TRUE(server.accept(1, k, s.x, s.v, s.f, 12, now + 10'000));
    ASSERT_TRUE(server.ready());
    gathered.step(static_cast<double>(k) * kTs, vec(m.x, s.x), vec(m.v, s.v), vec(m.f, s.f), out);
    const PerNodeServer::Served a = server.serve(0, now + 20'000);
    const PerNodeServer::Served b = server.serve(1, now + 30'000);
    ASSERT_EQ(a.tick, k);
    ASSERT_EQ(b.tick, k);
    ASSERT_EQ(a.accel_m_s2, out.a(0)) << "tick " << k;
    ASSERT_EQ(b.accel_m_s2, out.a(1)) << "tick " << k;
    EXPECT_EQ(a.sensor_publish_ns, 11);
    EXPECT_EQ(b.sensor_publish_ns, 12);
    EXPECT_FALSE(a.hold || b.hold);
    EXPECT_FALSE(server.pending(0) || server.pending(1));
  }
  // Ages at serve time: the master's state was 30 µs old for the slave,
  // the slave's 10 µs for the master.
  EXPECT_EQ(server.other_age_us(0).percentile(0.5), 10.0);
  EXPECT_EQ(server.other_age_us(1).percentile(0.5), 30.0);
  EXPECT_EQ(server.stale_serves(), 0u);
}

TEST(PerNodeServer, PhasedFunctionsServeWhatTheGatheredCoordinatorComputesAcrossTheSwitch) {
  // Three functions for two manipulators: each chain switches on the same
  // tick as the gathered coordinator and blends the same way.
  FunctionCoordinator gathered = phased();
  CoordinatorOutput out = gathered.make_output();
  PerNodeServer server(phased(), config());
  bool switched = false;
  for (std::uint64_t k = 0; k < 200; ++k) {
    const Sample m = master_at(k), s = slave_at(k);
    const std::int64_t now = static_cast<std::int64_t>(k) * kMs;
    ASSERT_TRUE(server.accept(0, k, m.x, m.v, m.f, 11, now));
    ASSERT_TRUE(server.accept(1, k, s.x, s.v, s.f, 12, now + 10'000));
    gathered.step(static_cast<double>(k) * kTs, vec(m.x, s.x), vec(m.v, s.v), vec(m.f, s.f), out);
    switched = switched || out.switched;
    ASSERT_EQ(server.serve(0, now + 20'000).accel_m_s2, out.a(0)) << "tick " << k;
    ASSERT_EQ(server.serve(1, now + 30'000).accel_m_s2, out.a(1)) << "tick " << k;
    ASSERT_EQ(server.output(0).phase, out.phase) << "tick " << k;
  }
  EXPECT_TRUE(switched);
  EXPECT_EQ(out.phase, 1);
}

TEST(PerNodeServer, EachNodeIsAnsweredAtOnceFromItsStateAndTheOthersNewest) {
  // Two clocks half a period apart, the slave's started two periods after
  // the master's (tick numbers two apart): node 0's command at its tick k
  // uses the slave's newest state (tick k − 2), its position predicted by
  // the half period since it came, and t = k·Ts; each chain is the discrete
  // SMC stepped at its own node's ticks.
  FunctionCoordinator chain_m = bilateral(), chain_s = bilateral();
  CoordinatorOutput om = chain_m.make_output(), os = chain_s.make_output();
  PerNodeServer server(bilateral(), config());
  Sample held_s{};
  Sample held_m{};
  ASSERT_TRUE(server.accept(0, 0, master_at(0).x, master_at(0).v, master_at(0).f, 0, 0));
  ASSERT_TRUE(server.accept(0, 1, master_at(1).x, master_at(1).v, master_at(1).f, 0, kMs));
  EXPECT_FALSE(server.ready()) << "no slave state yet: the master is not answered";
  for (std::uint64_t k = 2; k < 300; ++k) {
    const std::int64_t t_m = static_cast<std::int64_t>(k) * kMs;
    const std::uint64_t ks = k - 2;
    const Sample m = master_at(k), s = slave_at(ks);
    ASSERT_TRUE(server.accept(0, k, m.x, m.v, m.f, 0, t_m));
    held_m = m;
    if (k > 2) {
      ASSERT_TRUE(server.pending(0));
      ASSERT_FALSE(server.pending(1)) << "the slave's state of this period is not in yet";
      const PerNodeServer::Served a = server.serve(0, t_m);
      // The slave's state came half a period ago: its position is
      // predicted that far ahead from its velocity.
      chain_m.step(static_cast<double>(k) * kTs, vec(m.x, held_s.x + held_s.v * 0.5e-3),
                   vec(m.v, held_s.v), vec(m.f, held_s.f), om);
      ASSERT_EQ(a.tick, k);
      ASSERT_EQ(a.accel_m_s2, om.a(0)) << "tick " << k;
      EXPECT_EQ(a.other_age_ns, kMs / 2);
      EXPECT_FALSE(a.hold);
    }
    ASSERT_TRUE(server.accept(1, ks, s.x, s.v, s.f, 0, t_m + kMs / 2));
    held_s = s;
    ASSERT_TRUE(server.ready());
    const PerNodeServer::Served b = server.serve(1, t_m + kMs / 2);
    chain_s.step(static_cast<double>(ks) * kTs, vec(held_m.x + held_m.v * 0.5e-3, s.x),
                 vec(held_m.v, s.v), vec(held_m.f, s.f), os);
    ASSERT_EQ(b.tick, ks);
    ASSERT_EQ(b.accel_m_s2, os.a(1)) << "tick " << ks;
    EXPECT_EQ(b.other_age_ns, kMs / 2);
    if (k > 2) {
      ASSERT_EQ(server.output(0).eps(0), om.eps(0));
    }
  }
  EXPECT_EQ(server.other_age_us(0).percentile(0.99), 500.0);
  EXPECT_EQ(server.other_age_us(1).max(), 500u);
}

TEST(PerNodeServer, AnotherTicksStateIsPredictedByItsAgeUpToHoldAfter) {
  // ε_x− = x_m − x_s with the slave's state of an older tick: x_s is
  // predicted by v_s times the time since it came, never more than
  // hold_after_s (3 ms here).
  PerNodeServer server(bilateral(), config());
  ASSERT_TRUE(server.accept(1, 10, 0.002, 0.05, 0.0, 0, 0));
  ASSERT_TRUE(server.accept(0, 11, 0.003, 0.0, 0.0, 0, 800'000));
  (void)server.serve(0, 800'000);
  EXPECT_DOUBLE_EQ(server.output(0).eps(0), 0.003 - (0.002 + 0.05 * 0.8e-3));
  ASSERT_TRUE(server.accept(0, 12, 0.003, 0.0, 0.0, 0, 2'500'000));
  (void)server.serve(0, 2'500'000);
  EXPECT_DOUBLE_EQ(server.output(0).eps(0), 0.003 - (0.002 + 0.05 * 2.5e-3));
  ASSERT_TRUE(server.accept(0, 13, 0.003, 0.0, 0.0, 0, 2'900'000));
  (void)server.serve(0, 2'900'000);
  EXPECT_DOUBLE_EQ(server.output(0).eps(0), 0.003 - (0.002 + 0.05 * 2.9e-3));
  ASSERT_TRUE(server.accept(0, 14, 0.003, 0.0, 0.0, 0, 9'000'000));
  (void)server.serve(0, 9'000'000);
  EXPECT_DOUBLE_EQ(server.output(0).eps(0), 0.003 - (0.002 + 0.05 * 3e-3));  // capped
  // A state of node 0's own tick is taken as it is.
  ASSERT_TRUE(server.accept(1, 14, 0.002, 0.05, 0.0, 0, 9'100'000));
  (void)server.serve(1, 9'400'000);
  EXPECT_DOUBLE_EQ(server.output(1).eps(0), 0.003 - 0.002);
}

TEST(PerNodeServer, OlderOrRepeatedStatesAreRefused) {
  PerNodeServer server(bilateral(), config());
  EXPECT_TRUE(server.accept(0, 5, 0, 0, 0, 0, 0));
  EXPECT_FALSE(server.accept(0, 5, 1, 0, 0, 0, 1));
  EXPECT_FALSE(server.accept(0, 4, 1, 0, 0, 0, 1));
  EXPECT_FALSE(server.accept(2, 9, 1, 0, 0, 0, 1)) << "no node 2";
  EXPECT_FALSE(server.ready()) << "nothing is served before every node has sent a state";
  EXPECT_TRUE(server.accept(1, 0, 0, 0, 0, 0, 1));
  EXPECT_TRUE(server.ready());
  EXPECT_EQ(server.tick(0), 5u);
}

TEST(PerNodeServer, ALostNodeHoldsTheSystemAfterHoldAfterAndItsReturnReengages) {
  PerNodeServer server(bilateral(), config());
  std::int64_t now = 0;
  std::uint64_t k = 0;
  const auto tick = [&](bool slave_sends) {
    now = static_cast<std::int64_t>(k) * kMs;
    (void)server.accept(0, k, 0.001, 0, 0, 0, now);
    const PerNodeServer::Served a = server.serve(0, now + 1000);
    PerNodeServer::Served b;
    if (slave_sends) {
      (void)server.accept(1, k, 0.0, 0, 0, 0, now + 2000);
      b = server.serve(1, now + 3000);
    }
    ++k;
    return std::make_pair(a, b);
  };
  for (int i = 0; i < 10; ++i) EXPECT_FALSE(tick(true).first.hold);
  // The slave goes silent at tick 10: its state is 1, 2, 3 ms old at the
  // master's ticks 10, 11, 12, older than hold_after_s (3 ms) at 13 (it is
  // suspect), and still not back a period later, at 14: HOLD.
  for (int i = 0; i < 4; ++i) EXPECT_FALSE(tick(false).first.hold) << "tick " << k - 1;
  const auto [held, unused] = tick(false);
  EXPECT_TRUE(held.hold);
  EXPECT_EQ(held.event, PerNodeServer::Event::hold_began);
  EXPECT_EQ(held.stale_node, 1u);
  EXPECT_GT(held.stale_age_ns, 3 * kMs);
  EXPECT_EQ(server.hold_episodes(), 1u);
  for (int i = 0; i < 20; ++i) EXPECT_TRUE(tick(false).first.hold);
  // Back: both fresh, the functions re-engage (the position reference is
  // offset to where ε is, so the command starts without a step).
  const auto [back_m, back_s] = tick(true);
  EXPECT_FALSE(back_m.hold && back_s.hold);
  EXPECT_FALSE(server.holding());
  EXPECT_EQ(server.hold_episodes(), 1u);
  EXPECT_GT(server.stale_serves(), 20u);
}

TEST(PerNodeServer, AMachineStallIsNotTakenForALostNode) {
  // The machine stops for 15 ms. Afterwards the plant releases the missed
  // ticks at once, and the slave's states of three ticks come before the
  // master's first: the master's state is 15 ms old, but it comes within
  // the period that confirms a loss. No HOLD.
  PerNodeServer server(bilateral(), config());
  for (std::uint64_t k = 0; k < 10; ++k) {
    const std::int64_t now = static_cast<std::int64_t>(k) * kMs;
    (void)server.accept(0, k, 0, 0, 0, 0, now);
    (void)server.serve(0, now);
    (void)server.accept(1, k, 0, 0, 0, 0, now + 1000);
    (void)server.serve(1, now + 1000);
  }
  const std::int64_t after = 25 * kMs;
  for (std::uint64_t k = 25; k < 28; ++k) {
    const std::int64_t now = after + static_cast<std::int64_t>(k - 25) * 50'000;
    ASSERT_TRUE(server.accept(1, k, 0, 0, 0, 0, now));
    const PerNodeServer::Served b = server.serve(1, now);
    EXPECT_FALSE(b.hold);
    EXPECT_GT(b.other_age_ns, 15 * kMs);
  }
  for (std::uint64_t k = 25; k < 28; ++k) {
    const std::int64_t now = after + 200'000 + static_cast<std::int64_t>(k - 25) * 50'000;
    ASSERT_TRUE(server.accept(0, k, 0, 0, 0, 0, now));
    EXPECT_FALSE(server.serve(0, now).hold);
  }
  EXPECT_EQ(server.hold_episodes(), 0u);
  EXPECT_EQ(server.stale_serves(), 3u) << "the slave served three times with the old master state";
}

TEST(PerNodeServer, WithoutTheWatchdogNothingHolds) {
  PerNodeServer server(bilateral(), config(false));
  (void)server.accept(1, 0, 0, 0, 0, 0, 0);
  for (std::uint64_t k = 0; k < 100; ++k) {
    (void)server.accept(0, k, 0, 0, 0, 0, static_cast<std::int64_t>(k) * kMs);
    EXPECT_FALSE(server.serve(0, static_cast<std::int64_t>(k) * kMs).hold);
  }
}

TEST(PerNodeServer, ANodeFirstSeenOnARunningSystemReengagesItsChain) {
  // A restarted coordinator: node 0's first state is of tick 5000. Its
  // chain starts as FunctionCoordinator::begin_reengage does (references
  // offset to where the functions are); node 1's first state is tick 0, a
  // normal start, even when its first serve comes later.
  PerNodeServer server(bilateral(), config());
  (void)server.accept(1, 0, 0.0, 0.01, -0.1, 0, 0);
  (void)server.accept(0, 5000, 0.004, 0.02, 0.1, 0, 1000);
  const PerNodeServer::Served a = server.serve(0, 1000);
  EXPECT_TRUE(a.joined);
  FunctionCoordinator expected = bilateral();
  CoordinatorOutput out = expected.make_output();
  expected.begin_reengage(0.05);
  // Node 1's state (another tick) came 1 µs before: predicted by 1 µs.
  expected.step(5.0, vec(0.004, 0.0 + 0.01 * 1e-6), vec(0.02, 0.01), vec(0.1, -0.1), out);
  EXPECT_EQ(a.accel_m_s2, out.a(0));
  EXPECT_TRUE(out.reengaging);

  const PerNodeServer::Served b = server.serve(1, 1000);
  EXPECT_FALSE(b.joined);
  FunctionCoordinator plain = bilateral();
  plain.step(0.0, vec(0.004, 0.0), vec(0.02, 0.01), vec(0.1, -0.1), out);
  EXPECT_EQ(b.accel_m_s2, out.a(1));
}

TEST(PerNodeServer, ServingAllocatesNothing) {
  PerNodeServer server(bilateral(), config());
  const long allocations = teleop::test::allocations_during([&] {
    for (std::uint64_t k = 0; k < 1000; ++k) {
      const std::int64_t now = static_cast<std::int64_t>(k) * kMs;
      (void)server.accept(0, k, 0.001, 0, 0.1, 0, now);
      (void)server.serve(0, now);
      (void)server.accept(1, k, 0.0, 0, -0.1, 0, now + 300'000);
      (void)server.serve(1, now + 300'000);
    }
  });
  EXPECT_EQ(allocations, 0);
}

TEST(PerNodeServer, RefusesAConfigThatDoesNotMatchTheCoordinator) {
  PerNodeServer::Config c = config();
  c.n = 3;
  EXPECT_THROW(PerNodeServer(bilateral(), c), std::invalid_argument);
  c = config();
  c.hold_after_s = 0.0;
  EXPECT_THROW(PerNodeServer(bilateral(), c), std::invalid_argument);
}
