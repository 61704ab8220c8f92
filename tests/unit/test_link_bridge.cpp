// teleop_link's model side (process/link_bridge.hpp) against the link's own
// definitions: lockstep deliveries equal a LinkQueue fed with link_fate tick
// by tick (as the in-process run's Link), realtime releases equal receipt +
// fate.delay_s to the nanosecond, and the queues' drops.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <vector>

#include "alloc_counter.hpp"
#include "teleop/control/link.hpp"
#include "teleop/process/link_bridge.hpp"

namespace teleop::process {
namespace {

using control::from_coordinator;
using control::LinkConfig;
using control::LinkFate;
using control::to_coordinator;

constexpr std::int64_t kMs = 1'000'000;

// 1 kHz; the delay study's link: 25 ms, 10 % jitter, 1 % loss both ways.
LinkConfig config(double delay_s, double jitter_s, double loss, std::uint64_t seed = 7) {
  LinkConfig c;
  c.period_s = 0.001;
  c.seed = seed;
  c.direction[to_coordinator] = {delay_s, jitter_s, loss};
  c.direction[from_coordinator] = {delay_s, jitter_s, loss};
  return c;
}

// Manipulator 0 beside the coordinator, 1 on the far site.
const std::vector<bool> kRemote{false, true};

msg::ManipulatorState state_of(std::uint64_t k) {
  msg::ManipulatorState s{};
  s.manipulator = 1;
  s.tick = k;
  s.position_m = 1e-3 * static_cast<double>(k);
  s.velocity_m_s = -0.5 * static_cast<double>(k);
  s.fhat_ext_N = 3.0 + static_cast<double>(k);
  s.fhat_dis_N = 7.0;
  s.flags = static_cast<std::uint32_t>(k % 5);
  s.mode = 1;
  s.sensor_publish_ns = static_cast<std::int64_t>(k) * 11;
  s.link.delivered = true;
  s.link.sent_tick = k;
  s.link.e_in_J = 0.25 * static_cast<double>(k);
  return s;
}

msg::AccelerationCommand command_of(std::uint64_t k) {
  msg::AccelerationCommand c{};
  c.manipulator = 1;
  c.tick = k;
  c.accel_m_s2 = 2.0 * static_cast<double>(k);
  c.gain_x = -100.0;
  c.gain_v = -20.0;
  c.gain_f = 0.5;
  c.mode = 0;
  c.limit_flags = 3;
  c.coordinator_id = 9;
  c.sensor_publish_ns = static_cast<std::int64_t>(k) * 13;
  c.link.delivered = true;
  c.link.sent_tick = k;
  c.link.e_in_J = static_cast<double>(k);
  return c;
}

// --- lockstep --------------------------------------------------------------

TEST(LinkBridgeLockstep, StateDeliveriesEqualTheReferenceQueueTickByTick) {
  const LinkConfig c = config(0.025, 0.0025, 0.01);
  LinkBridge bridge(c, kRemote, Mode::lockstep);
  control::LinkQueue<msg::ManipulatorState> ref(control::max_delay_ticks(c));
  std::uint64_t delivered = 0, lost = 0;
  constexpr std::uint64_t kTicks = 20000;
  for (std::uint64_t k = 0; k < kTicks; ++k) {
    const msg::ManipulatorState in = state_of(k);
    msg::ManipulatorState out{};
    ASSERT_EQ(bridge.state(in, 0, out), Crossing::forward) << k;
    const LinkFate fate = control::link_fate(c, to_coordinator, 1, k);
    lost += fate.lost ? 1 : 0;
    ref.push(in, k, fate);
    const auto d = ref.take(k);
    ASSERT_EQ(out.tick, k);
    ASSERT_EQ(out.manipulator, 1);
    ASSERT_EQ(out.link.delivered, d.has_value()) << k;
    if (!d) {
      const msg::ManipulatorState zero = [] {
        msg::ManipulatorState z{};
        z.manipulator = 1;
        return z;
      }();
      ASSERT_EQ(out.link.sent_tick, 0u);
      ASSERT_EQ(out.position_m, zero.position_m);
      ASSERT_EQ(out.link.e_in_J, 0.0);
      ASSERT_EQ(out.flags, 0u);
      continue;
    }
    ++delivered;
    const msg::ManipulatorState& s = d->sample;
    ASSERT_EQ(out.link.sent_tick, d->sent_tick);
    ASSERT_EQ(out.position_m, s.position_m);
    ASSERT_EQ(out.velocity_m_s, s.velocity_m_s);
    ASSERT_EQ(out.fhat_ext_N, s.fhat_ext_N);
    ASSERT_EQ(out.fhat_dis_N, s.fhat_dis_N);
    ASSERT_EQ(out.flags, s.flags);
    ASSERT_EQ(out.mode, s.mode);
    ASSERT_EQ(out.sensor_publish_ns, s.sensor_publish_ns);
    ASSERT_EQ(out.link.e_in_J, s.link.e_in_J);
    // 25 ms − 3σ = 17.5 ms: nothing arrives sooner.
    ASSERT_GE(k - out.link.sent_tick, 17u);
  }
  EXPECT_EQ(delivered, ref.counters().delivered);
  // Seed 7's figures: with 2.5 ms of jitter at 1 ms a tick often brings
  // nothing newer (a newer state overtook it, or two arrive at once).
  EXPECT_EQ(delivered, 7560u);
  EXPECT_EQ(lost, 189u);
  EXPECT_EQ(bridge.totals()["state"]["lost"].get<std::uint64_t>(), lost);
  EXPECT_NEAR(static_cast<double>(lost) / kTicks, 0.01, 0.003);
  EXPECT_EQ(bridge.totals()["state"]["forwarded"].get<std::uint64_t>(), kTicks);
}

TEST(LinkBridgeLockstep, CommandDeliveriesEqualTheReferenceQueueTickByTick) {
  const LinkConfig c = config(0.025, 0.0025, 0.01);
  LinkBridge bridge(c, kRemote, Mode::lockstep);
  control::LinkQueue<msg::AccelerationCommand> ref(control::max_delay_ticks(c));
  for (std::uint64_t k = 0; k < 20000; ++k) {
    const msg::AccelerationCommand in = command_of(k);
    msg::AccelerationCommand out{};
    ASSERT_EQ(bridge.command(in, 0, out), Crossing::forward) << k;
    ref.push(in, k, control::link_fate(c, from_coordinator, 1, k));
    const auto d = ref.take(k);
    ASSERT_EQ(out.tick, k);
    ASSERT_EQ(out.link.delivered, d.has_value()) << k;
    ASSERT_EQ(out.link.sent_tick, d ? d->sent_tick : 0u);
    ASSERT_EQ(out.accel_m_s2, d ? d->sample.accel_m_s2 : 0.0);
    ASSERT_EQ(out.gain_x, d ? d->sample.gain_x : 0.0);
    ASSERT_EQ(out.gain_v, d ? d->sample.gain_v : 0.0);
    ASSERT_EQ(out.gain_f, d ? d->sample.gain_f : 0.0);
    ASSERT_EQ(out.limit_flags, d ? d->sample.limit_flags : 0u);
    ASSERT_EQ(out.coordinator_id, d ? d->sample.coordinator_id : 0u);
    ASSERT_EQ(out.sensor_publish_ns, d ? d->sample.sensor_publish_ns : 0);
    ASSERT_EQ(out.link.e_in_J, d ? d->sample.link.e_in_J : 0.0);
  }
}

TEST(LinkBridgeLockstep, WithoutDelayEverySampleArrivesOnItsOwnTick) {
  LinkBridge bridge(config(0.0, 0.0, 0.0), kRemote, Mode::lockstep);
  for (std::uint64_t k = 0; k < 1000; ++k) {
    msg::ManipulatorState out{};
    ASSERT_EQ(bridge.state(state_of(k), 0, out), Crossing::forward);
    ASSERT_TRUE(out.link.delivered);
    ASSERT_EQ(out.link.sent_tick, k);
    ASSERT_EQ(out.position_m, state_of(k).position_m);
    msg::AccelerationCommand cmd{};
    ASSERT_EQ(bridge.command(command_of(k), 0, cmd), Crossing::forward);
    ASSERT_TRUE(cmd.link.delivered);
    ASSERT_EQ(cmd.link.sent_tick, k);
    ASSERT_EQ(cmd.accel_m_s2, command_of(k).accel_m_s2);
  }
}

TEST(LinkBridgeLockstep, ASampleOutOfTickOrderIsRejected) {
  LinkBridge bridge(config(0.0, 0.0, 0.0), kRemote, Mode::lockstep);
  msg::ManipulatorState out{};
  ASSERT_EQ(bridge.state(state_of(0), 0, out), Crossing::forward);
  EXPECT_EQ(bridge.state(state_of(2), 0, out), Crossing::rejected);  // 1 skipped
  EXPECT_EQ(bridge.state(state_of(0), 0, out), Crossing::rejected);  // a duplicate
  EXPECT_EQ(bridge.expected_tick(to_coordinator, 1), 1u);
  EXPECT_EQ(bridge.state(state_of(1), 0, out), Crossing::forward);
  EXPECT_EQ(out.tick, 1u);
  EXPECT_EQ(bridge.totals()["state"]["rejected"].get<int>(), 2);
  EXPECT_EQ(bridge.totals()["state"]["forwarded"].get<int>(), 2);
}

TEST(LinkBridge, StatesAndCommandsOfAManipulatorBesideTheCoordinatorDoNotCross) {
  for (const Mode mode : {Mode::lockstep, Mode::realtime}) {
    LinkBridge bridge(config(0.025, 0.0, 0.0), kRemote, mode);
    msg::ManipulatorState s = state_of(0);
    s.manipulator = 0;
    msg::ManipulatorState so{};
    EXPECT_EQ(bridge.state(s, 0, so), Crossing::not_crossing);
    msg::AccelerationCommand c = command_of(0);
    c.manipulator = 0;
    msg::AccelerationCommand co{};
    EXPECT_EQ(bridge.command(c, 0, co), Crossing::not_crossing);
    // The recording channel: whatever site B simulates, at once, no model.
    msg::PlantTruth t{};
    t.manipulator = 0;
    EXPECT_EQ(bridge.truth(t), Crossing::forward);
    t.manipulator = 1;
    EXPECT_EQ(bridge.truth(t), Crossing::forward);
    s.manipulator = 5;
    EXPECT_EQ(bridge.state(s, 0, so), Crossing::rejected);  // not in the scenario
    const nlohmann::json totals = bridge.totals();
    EXPECT_EQ(totals["state"]["not_crossing"].get<int>(), 1);
    EXPECT_EQ(totals["state"]["rejected"].get<int>(), 1);
    EXPECT_EQ(totals["command"]["not_crossing"].get<int>(), 1);
    EXPECT_EQ(totals["truth"]["forwarded"].get<int>(), 2);
    EXPECT_EQ(bridge.next_release_ns(), std::numeric_limits<std::int64_t>::max());
  }
}

TEST(LinkBridgeLockstep, HeartbeatsCrossAtOnceUnchanged) {
  LinkBridge bridge(config(0.025, 0.0025, 0.5), kRemote, Mode::lockstep);
  msg::Heartbeat hb{};
  hb.role = static_cast<std::uint8_t>(Role::slave_node);
  hb.instance = 1;
  for (int n = 0; n < 100; ++n) {
    ASSERT_EQ(bridge.heartbeat(to_coordinator, hb, 0), Crossing::forward);  // 50 % loss: none lost
  }
  EXPECT_TRUE(bridge.heard(to_coordinator));
  EXPECT_FALSE(bridge.heard(from_coordinator));
  EXPECT_TRUE(bridge.heartbeat_gone(to_coordinator, hb.role, hb.instance));  // pass it on now
  EXPECT_TRUE(bridge.peers_finished());  // the only peer is gone
  EXPECT_EQ(bridge.totals()["heartbeat"]["forwarded"].get<int>(), 100);
}

// --- realtime --------------------------------------------------------------

// What a realtime stream should do with samples received at given times:
// each non-lost one released at receipt + delay_s; in release order (ties:
// receipt order), one not newer than one already released is late.
struct Expected {
  std::map<std::uint64_t, std::int64_t> release;  // tick → release (forwarded only)
  std::uint64_t lost = 0, late = 0;
};

Expected reference(const LinkConfig& c, control::LinkWay way, std::uint32_t stream,
                   const std::vector<std::int64_t>& receipt) {
  struct Item {
    std::int64_t release;
    std::uint64_t tick;
  };
  std::vector<Item> items;
  Expected e;
  for (std::uint64_t k = 0; k < receipt.size(); ++k) {
    const LinkFate f = control::link_fate(c, way, stream, k);
    if (f.lost) {
      ++e.lost;
      continue;
    }
    items.push_back({receipt[k] + std::llround(f.delay_s * 1e9), k});
  }
  std::stable_sort(items.begin(), items.end(),
                   [](const Item& a, const Item& b) { return a.release < b.release; });
  std::optional<std::uint64_t> newest;
  for (const Item& it : items) {
    if (newest && it.tick <= *newest) {
      ++e.late;
      continue;
    }
    newest = it.tick;
    e.release[it.tick] = it.release;
  }
  return e;
}

// Receipts at 1 ms with an irregular offset (as a network delivers them).
std::vector<std::int64_t> receipts(std::size_t n) {
  std::vector<std::int64_t> r(n);
  for (std::size_t k = 0; k < n; ++k) {
    r[k] = 5'000 * kMs + static_cast<std::int64_t>(k) * kMs +
           static_cast<std::int64_t>((k * 7919) % 400) * 1000;
  }
  return r;
}

TEST(LinkBridgeRealtime, ReleasesAreReceiptPlusTheFatesDelayToTheNanosecond) {
  const LinkConfig c = config(0.025, 0.0025, 0.01);
  LinkBridge bridge(c, kRemote, Mode::realtime);
  const std::vector<std::int64_t> r = receipts(20000);
  const Expected e = reference(c, to_coordinator, 1, r);
  std::map<std::uint64_t, std::int64_t> released;
  Released out;
  msg::ManipulatorState unused{};
  // Events in time order: before each receipt, every release due by then,
  // each popped at exactly its planned instant.
  auto release_until = [&](std::int64_t t) {
    for (std::int64_t next = bridge.next_release_ns(); next <= t; next = bridge.next_release_ns()) {
      if (bridge.pop_due(next, out)) {
        ASSERT_EQ(out.kind, Released::Kind::state);
        ASSERT_TRUE(released.emplace(out.state.tick, next).second);
        ASSERT_EQ(out.state.position_m, state_of(out.state.tick).position_m);  // unchanged
        ASSERT_EQ(out.state.link.sent_tick, out.state.tick);
      }
    }
  };
  std::uint64_t lost = 0;
  for (std::uint64_t k = 0; k < r.size(); ++k) {
    release_until(r[k]);
    const Crossing x = bridge.state(state_of(k), r[k], unused);
    ASSERT_EQ(x,
              control::link_fate(c, to_coordinator, 1, k).lost ? Crossing::lost : Crossing::queued);
    lost += x == Crossing::lost ? 1 : 0;
  }
  release_until(std::numeric_limits<std::int64_t>::max() - 1);
  EXPECT_EQ(released, e.release);  // the same ticks, each at its planned nanosecond
  const nlohmann::json t = bridge.totals()["state"];
  EXPECT_EQ(t["received"].get<std::uint64_t>(), r.size());
  EXPECT_EQ(t["lost"].get<std::uint64_t>(), e.lost);
  EXPECT_EQ(lost, e.lost);
  EXPECT_EQ(t["late"].get<std::uint64_t>(), e.late);
  EXPECT_GT(e.late, 0u);  // 2.5 ms of jitter at 1 ms: reordering happens
  EXPECT_EQ(t["dropped_full"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(t["forwarded"].get<std::uint64_t>(), e.release.size());
  // The hold times of the forwarded samples: their delays (the late ones,
  // delayed most, are not among them), within the histogram's 1/1024.
  std::vector<double> holds_us;
  for (const auto& [tick, at] : e.release) {
    holds_us.push_back(static_cast<double>(at - r[tick]) * 1e-3);
  }
  std::sort(holds_us.begin(), holds_us.end());
  auto rank = [&](double p) {
    return holds_us[static_cast<std::size_t>(std::ceil(p * static_cast<double>(holds_us.size()))) -
                    1];
  };
  const nlohmann::json f = bridge.figures()[3]["counters"];  // manipulator 1's state
  EXPECT_EQ(f["lateness_us"]["max_us"].get<double>(), 0.0);
  EXPECT_NEAR(f["hold_us"]["p50_us"].get<double>(), rank(0.5), rank(0.5) / 1024);
  EXPECT_NEAR(f["hold_us"]["p99_us"].get<double>(), rank(0.99), rank(0.99) / 1024);
  EXPECT_DOUBLE_EQ(f["hold_us"]["max_us"].get<double>(), holds_us.back());
  EXPECT_LE(holds_us.back(), 25000.0 + 3 * 2500.0 + 1e-3);
}

TEST(LinkBridgeRealtime, CommandsAndZeroDelayAreReleasedOnReceipt) {
  LinkBridge bridge(config(0.0, 0.0, 0.0), kRemote, Mode::realtime);
  Released out;
  msg::AccelerationCommand unused{};
  for (std::uint64_t k = 0; k < 100; ++k) {
    const std::int64_t now = 1000 * kMs + static_cast<std::int64_t>(k) * kMs;
    ASSERT_EQ(bridge.command(command_of(k), now, unused), Crossing::queued);
    ASSERT_EQ(bridge.next_release_ns(), now);
    ASSERT_TRUE(bridge.samples_in_flight());
    ASSERT_FALSE(bridge.pop_due(now - 1, out));
    ASSERT_TRUE(bridge.pop_due(now, out));
    ASSERT_FALSE(bridge.samples_in_flight());
    ASSERT_EQ(out.kind, Released::Kind::command);
    ASSERT_EQ(out.way, from_coordinator);
    ASSERT_EQ(out.command.tick, k);
    ASSERT_EQ(out.command.accel_m_s2, command_of(k).accel_m_s2);
  }
}

TEST(LinkBridgeRealtime, ASampleReleasedAfterANewerOneIsDroppedLate) {
  DelayLine<msg::ManipulatorState> line(8);
  LinkFate slow, fast;
  slow.delay_s = 0.010;
  fast.delay_s = 0.001;
  line.receive(state_of(1), 1, slow, 0);    // due at 10 ms
  line.receive(state_of(2), 2, fast, kMs);  // due at 2 ms: overtakes it
  msg::ManipulatorState out{};
  EXPECT_EQ(line.next_release_ns(), 2 * kMs);
  ASSERT_TRUE(line.pop(2 * kMs, out));
  EXPECT_EQ(out.tick, 2u);
  // Tick 1 is late: dropped as tick 2 goes, so nothing wakes for it.
  EXPECT_TRUE(line.empty());
  EXPECT_EQ(line.next_release_ns(), std::numeric_limits<std::int64_t>::max());
  EXPECT_FALSE(line.pop(10 * kMs + 500, out));
  EXPECT_EQ(line.counters.late, 1u);
  // One older than what has gone is late on arrival.
  EXPECT_EQ(line.receive(state_of(1), 1, fast, 3 * kMs), Crossing::lost);
  EXPECT_TRUE(line.empty());
  EXPECT_EQ(line.counters.late, 2u);
  EXPECT_EQ(line.counters.forwarded, 1u);
  EXPECT_EQ(line.lateness_ns.max(), 0u);  // the forwarded one on the dot
  EXPECT_EQ(line.hold_ns.max(), static_cast<std::uint64_t>(kMs));
}

TEST(LinkBridgeRealtime, AFullQueueDropsTheOldest) {
  DelayLine<msg::ManipulatorState> line(3);
  LinkFate fate;
  fate.delay_s = 0.1;
  for (std::uint64_t k = 0; k < 4; ++k) {
    EXPECT_EQ(line.receive(state_of(k), k, fate, static_cast<std::int64_t>(k) * kMs),
              Crossing::queued);
  }
  EXPECT_EQ(line.counters.dropped_full, 1u);
  msg::ManipulatorState out{};
  for (std::uint64_t k = 1; k < 4; ++k) {  // tick 0 went to make room
    ASSERT_TRUE(line.pop(1000 * kMs, out));
    EXPECT_EQ(out.tick, k);
  }
  EXPECT_FALSE(line.pop(1000 * kMs, out));
  EXPECT_EQ(line.counters.forwarded, 3u);
  EXPECT_EQ(line.counters.received, 4u);
}

TEST(LinkBridgeRealtime, HeartbeatsCrossThroughTheModelAsTheirOwnStreams) {
  const LinkConfig c = config(0.025, 0.0025, 0.0);
  LinkBridge bridge(c, kRemote, Mode::realtime);
  msg::Heartbeat plant{}, node{};
  plant.role = static_cast<std::uint8_t>(Role::plant_sim);
  node.role = static_cast<std::uint8_t>(Role::slave_node);
  node.instance = 1;
  node.echo_count = 2;
  node.echoes[1].peer_send_ns = 424242;
  const std::int64_t t0 = 100 * kMs;
  ASSERT_EQ(bridge.heartbeat(to_coordinator, plant, t0), Crossing::queued);  // stream 64
  ASSERT_EQ(bridge.heartbeat(to_coordinator, node, t0), Crossing::queued);   // stream 65
  ASSERT_EQ(bridge.heartbeat(to_coordinator, node, t0 + 100 * kMs), Crossing::queued);
  std::vector<std::pair<std::int64_t, std::uint32_t>> want = {
      {t0 + std::llround(control::link_fate(c, to_coordinator, 64, 0).delay_s * 1e9), 0},
      {t0 + std::llround(control::link_fate(c, to_coordinator, 65, 0).delay_s * 1e9), 1},
      {t0 + 100 * kMs + std::llround(control::link_fate(c, to_coordinator, 65, 1).delay_s * 1e9),
       1}};
  std::sort(want.begin(), want.end());
  Released out;
  for (const auto& [at, instance] : want) {
    ASSERT_EQ(bridge.next_release_ns(), at);
    ASSERT_TRUE(bridge.pop_due(at, out));
    EXPECT_EQ(out.kind, Released::Kind::heartbeat);
    EXPECT_EQ(out.way, to_coordinator);
    EXPECT_EQ(out.heartbeat.instance, instance);
    if (instance == 1) {
      EXPECT_EQ(out.heartbeat.echoes[1].peer_send_ns, 424242u);  // unchanged
    }
  }
  EXPECT_FALSE(bridge.peers_finished());
  plant.state = static_cast<std::uint8_t>(PeerState::done);
  ASSERT_EQ(bridge.heartbeat(to_coordinator, plant, t0 + 200 * kMs), Crossing::queued);
  // The node is gone: passed on after its last heartbeat, not before.
  EXPECT_FALSE(bridge.heartbeat_gone(to_coordinator, node.role, node.instance));
  EXPECT_TRUE(bridge.peers_finished());
  EXPECT_EQ(bridge.next_release_ns(), std::numeric_limits<std::int64_t>::min());
  ASSERT_TRUE(bridge.pop_due(t0 + 200 * kMs, out));
  EXPECT_EQ(out.kind, Released::Kind::heartbeat_gone);
  EXPECT_EQ(out.heartbeat.role, node.role);
  EXPECT_EQ(out.heartbeat.instance, 1u);
  EXPECT_GT(bridge.next_release_ns(), t0 + 200 * kMs);  // the plant's done beat
}

TEST(LinkBridgeRealtime, ReceivingAndReleasingAllocateNothing) {
  const LinkConfig c = config(0.025, 0.0025, 0.01);
  LinkBridge bridge(c, kRemote, Mode::realtime);
  msg::Heartbeat hb{};
  Released out;
  msg::ManipulatorState s{};
  msg::AccelerationCommand a{};
  bridge.heartbeat(to_coordinator, hb, 0);  // the peer's first beat takes its table entry
  const long n = test::allocations_during([&] {
    for (std::uint64_t k = 0; k < 5000; ++k) {
      const std::int64_t now = static_cast<std::int64_t>(k) * kMs;
      bridge.state(state_of(k), now, s);
      bridge.command(command_of(k), now, a);
      if (k % 100 == 0) bridge.heartbeat(from_coordinator, hb, now);
      while (bridge.pop_due(now, out)) {
      }
    }
  });
  EXPECT_EQ(n, 0);
}

}  // namespace
}  // namespace teleop::process
