// The process loops as plain classes (process/node_loop.hpp,
// coordinator_loop.hpp, plant_loop.hpp), driven with synthetic samples and
// no DDS: the node's HOLD on command silence and its rejections, the
// coordinator's gathered tick and its HOLD on a stale state, the plant's
// zero-order hold, drive watchdog and SAFE latch — and the three wired by
// hand in lockstep reproduce the in-process simulator bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <limits>
#include <string>
#include <vector>

#include "teleop/process/coordinator_loop.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/process/node_loop.hpp"
#include "teleop/process/plant_loop.hpp"
#include "teleop/scenario/builders.hpp"
#include "teleop/scenario/link_ends.hpp"

using teleop::control::NodeMode;
using teleop::process::CoordinatorLoop;
using teleop::process::EventKind;
using teleop::process::NodeLoop;
using teleop::process::PlantLoop;
namespace msg = teleop::msg;
namespace scenario = teleop::scenario;

namespace {

constexpr std::int64_t kMs = 1'000'000;

scenario::Scenario default_scenario() {
  return scenario::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/scenarios/default.yaml");
}

msg::SensorSample sensor(std::size_t m, std::uint64_t tick, double x = 0.0, double i = 0.0) {
  msg::SensorSample s{};
  s.manipulator = static_cast<std::uint8_t>(m);
  s.tick = tick;
  s.position_m = x;
  s.applied_current_A = i;
  s.publish_ns = static_cast<std::int64_t>(tick) * kMs;
  return s;
}

msg::AccelerationCommand command(std::size_t m, std::uint64_t tick, double a = 0.0,
                                 bool hold = false) {
  return teleop::process::command_sample(m, tick, a, hold, false, 0,
                                         static_cast<std::int64_t>(tick) * kMs);
}

msg::ManipulatorState state(std::size_t m, std::uint64_t tick, double x = 0.0) {
  msg::ManipulatorState s{};
  s.manipulator = static_cast<std::uint8_t>(m);
  s.tick = tick;
  s.position_m = x;
  return s;
}

msg::ActuationCommand actuation(std::size_t m, std::uint64_t tick, double current) {
  msg::ActuationCommand a{};
  a.manipulator = static_cast<std::uint8_t>(m);
  a.tick = tick;
  a.current_A = current;
  return a;
}

scenario::Scenario delayed_scenario() {
  return scenario::load_scenario(std::string(TELEOP_SOURCE_DIR) +
                                 "/scenarios/default_delayed.yaml");
}

// ---- node ------------------------------------------------------------------

TEST(NodeLoop, AnswersASensorSampleWithItsStateAndTheCommandWithItsActuation) {
  const scenario::Scenario s = default_scenario();
  NodeLoop node(s, 1, 100, true);
  const NodeLoop::Out a = node.on_sensor(sensor(1, 0, 1e-3), 0);
  ASSERT_TRUE(a.state);
  EXPECT_FALSE(a.actuation);
  EXPECT_EQ(a.state->tick, 0u);
  EXPECT_EQ(a.state->position_m, 1e-3);
  EXPECT_TRUE(node.waiting_for_command());
  const NodeLoop::Out b = node.on_command(command(1, 0, 2.0), 0);
  ASSERT_TRUE(b.actuation);
  EXPECT_EQ(b.actuation->tick, 0u);
  EXPECT_TRUE(b.actuation->fresh_command);
  EXPECT_EQ(b.actuation->accel_m_s2, 2.0);
  EXPECT_EQ(node.ticks_done(), 1u);
  EXPECT_EQ(node.next_sensor_tick(), 1u);
}

TEST(NodeLoop, RejectsADuplicateAFutureAndAForeignTick) {
  const scenario::Scenario s = default_scenario();
  NodeLoop node(s, 1, 10, true);
  (void)node.on_sensor(sensor(1, 0), 0);
  (void)node.on_command(command(1, 0), 0);
  EXPECT_FALSE(node.on_sensor(sensor(1, 0), 0).any());   // the tick again
  EXPECT_FALSE(node.on_sensor(sensor(1, 10), 0).any());  // beyond the run
  EXPECT_EQ(node.rejected().stale_or_duplicate, 2u);
  EXPECT_FALSE(node.on_command(command(1, 0), 0).any());  // a command for a tick done
  EXPECT_FALSE(node.on_command(command(1, 5), 0).any());  // for a tick not sensed yet
  EXPECT_EQ(node.rejected().stale_or_duplicate, 4u);
  EXPECT_FALSE(node.on_sensor(sensor(0, 1), 0).any());  // the master's: not ours, not counted
  EXPECT_FALSE(node.on_sensor(sensor(7, 1), 0).any());  // no such manipulator
  EXPECT_EQ(node.rejected().unknown_manipulator, 1u);
  EXPECT_FALSE(node.on_sensor(sensor(1, 1, std::nan("")), 0).any());
  EXPECT_EQ(node.rejected().non_finite, 1u);
  (void)node.on_sensor(sensor(1, 1), 0);
  EXPECT_FALSE(node.on_command(command(1, 1, 1e12), 0).any());  // more than T⁻¹·limits allows
  EXPECT_EQ(node.rejected().implausible, 1u);
  EXPECT_EQ(node.rejected().total(), 7u);
}

TEST(NodeLoop, HoldsAfterHoldAfterSOfCommandSilenceInRealtime) {
  const scenario::Scenario s = default_scenario();
  ASSERT_DOUBLE_EQ(s.safety.hold_after_s, 0.003);
  NodeLoop node(s, 1, 100, false);
  std::vector<std::uint8_t> modes;
  for (std::uint64_t k = 0; k < 12; ++k) {
    const std::int64_t t = static_cast<std::int64_t>(k) * kMs;
    (void)node.on_sensor(sensor(1, k), t);
    EXPECT_EQ(node.deadline_ns(), t + 6 * kMs / 10);
    NodeLoop::Out out = k < 2 ? node.on_command(command(1, k), t) : node.on_deadline(t + kMs / 2);
    if (k >= 2) {
      EXPECT_FALSE(out.actuation) << "acted before the wait ended, tick " << k;
      out = node.on_deadline(node.deadline_ns());
    }
    ASSERT_TRUE(out.actuation);
    modes.push_back(out.actuation->mode);
  }
  // The newest command is of tick 1: its age at tick k is (k − 1) ms; HOLD
  // once it exceeds 3 ms.
  const auto hold = static_cast<std::uint8_t>(NodeMode::hold);
  const auto active = static_cast<std::uint8_t>(NodeMode::active);
  EXPECT_EQ(modes, (std::vector<std::uint8_t>{active, active, active, active, active, hold, hold,
                                              hold, hold, hold, hold, hold}));
  EXPECT_EQ(node.events().count(EventKind::mode_change), 1u);
  EXPECT_EQ(node.stats().no_fresh_command, 10u);
  // The slave's sixth tick of silent HOLD (brake_after_s = 5 ms) brakes, once.
  ASSERT_EQ(node.events().count(EventKind::braking), 1u);
  std::vector<teleop::process::Event> braking;
  node.events().drain([&](const teleop::process::Event& e) {
    if (e.kind == EventKind::braking) braking.push_back(e);
  });
  ASSERT_EQ(braking.size(), 1u);
  EXPECT_EQ(braking[0].tick, 10u);
  EXPECT_NEAR(braking[0].value, 0.009, 1e-12);
}

TEST(NodeLoop, LockstepNeverActsWithoutItsCommand) {
  const scenario::Scenario s = default_scenario();
  NodeLoop node(s, 0, 100, true);
  (void)node.on_sensor(sensor(0, 0), 0);
  EXPECT_EQ(node.deadline_ns(), 0);
  EXPECT_FALSE(node.on_deadline(std::numeric_limits<std::int64_t>::max()).any());
  EXPECT_TRUE(node.waiting_for_command());
}

TEST(NodeLoop, ANewerSampleBeforeTheCommandActsOnTheOldTickFirst) {
  const scenario::Scenario s = default_scenario();
  NodeLoop node(s, 1, 100, false);
  (void)node.on_sensor(sensor(1, 0), 0);
  const NodeLoop::Out out = node.on_sensor(sensor(1, 1), kMs);
  ASSERT_TRUE(out.actuation);
  ASSERT_TRUE(out.state);
  EXPECT_EQ(out.actuation->tick, 0u);
  EXPECT_FALSE(out.actuation->fresh_command);
  EXPECT_EQ(out.state->tick, 1u);
}

TEST(NodeLoop, JoiningARunningSystemStartsInHold) {
  const scenario::Scenario s = default_scenario();
  NodeLoop node(s, 1, 1000, false);
  const NodeLoop::Out out = node.on_sensor(sensor(1, 500, 2e-3), 0);
  ASSERT_TRUE(out.state);
  EXPECT_EQ(out.state->mode, static_cast<std::uint8_t>(NodeMode::hold));
  EXPECT_EQ(out.state->position_m, 2e-3);
  EXPECT_EQ(node.events().count(EventKind::joined_in_hold), 1u);
  const msg::ActuationCommand safe = node.abort_actuation();
  EXPECT_EQ(safe.mode, static_cast<std::uint8_t>(NodeMode::safe));
  EXPECT_EQ(safe.current_A, 0.0);
}

// ---- coordinator -------------------------------------------------------------

// Realtime across the link: a command for the tick sensed never comes in
// time, so the node acts on its sample at once with what has arrived, and
// a command that arrives is its end's delivery at the next tick.
TEST(NodeLoop, RealtimeAcrossTheLinkActsAtOnceOnTheNewestArrival) {
  const scenario::Scenario s = delayed_scenario();
  ASSERT_TRUE(s.link->remote[1]);
  NodeLoop node(s, 1, 1000, false);
  NodeLoop::Out out = node.on_sensor(sensor(1, 0), 0);
  ASSERT_TRUE(out.state && out.actuation);
  EXPECT_FALSE(out.actuation->link.has_command);
  EXPECT_EQ(node.deadline_ns(), 0);  // nothing to wait for
  for (std::uint64_t k = 1; k < 30; ++k) ASSERT_TRUE(node.on_sensor(sensor(1, k), 0).actuation);
  // The command of tick 4 arrives at tick 29 (25 ms), with a coupling of 0.5.
  msg::AccelerationCommand c = command(1, 4, 0.5);
  c.link = {true, 4, 0.0};
  EXPECT_FALSE(node.on_command(c, 0).any());
  out = node.on_sensor(sensor(1, 30), 0);
  ASSERT_TRUE(out.actuation);
  EXPECT_TRUE(out.actuation->link.has_command);
  EXPECT_EQ(out.actuation->link.command_age_ticks, 26u);
  EXPECT_NEAR(out.actuation->link.rx_delay_s, 0.026, 1e-12);
  out = node.on_sensor(sensor(1, 31), 0);  // nothing new: the same command, older
  EXPECT_EQ(out.actuation->link.command_age_ticks, 27u);
  EXPECT_TRUE(std::isnan(out.actuation->link.rx_delay_s));
  EXPECT_FALSE(node.on_command(c, 0).any());  // the same tick again: stale
  EXPECT_EQ(node.rejected().stale_or_duplicate, 1u);
}

// With a link the coupling alone is unbounded (a − g·z_used): the node
// checks c + g·z_used, the coordinator's acceleration, against what the
// coordinator can ever ask for, as it checks a command without a link.
TEST(NodeLoop, AcrossTheLinkTheCoordinatorsAccelerationIsChecked) {
  const scenario::Scenario s = delayed_scenario();
  const double max = scenario::max_command_accel(s, 1);
  NodeLoop node(s, 1, 1000, false);
  for (std::uint64_t k = 0; k < 5; ++k) ASSERT_TRUE(node.on_sensor(sensor(1, k), 0).actuation);
  msg::AccelerationCommand c = command(1, 1, 3.0 * max);  // c beyond the bound ...
  c.gain_x = -4000.0;
  c.used_x_m = 2.0 * max / 4000.0;  // ... but c + g·z_used = max: accepted
  c.link = {true, 1, 0.0};
  EXPECT_FALSE(node.on_command(c, 0).any());
  EXPECT_EQ(node.rejected().total(), 0u);
  c.tick = c.link.sent_tick = 2;
  c.used_x_m = 1.0 * max / 4000.0;  // c + g·z_used = 2 max: implausible
  EXPECT_FALSE(node.on_command(c, 0).any());
  EXPECT_EQ(node.rejected().implausible, 1u);
}

// Realtime with a link: the coordinator's site clocks the coordinator —
// tick k is computed once the master (beside it) sent tick k, with the
// newest state of the slave across the link, however old.
TEST(CoordinatorLoop, RealtimeWithALinkComputesOnItsSitesTicks) {
  const scenario::Scenario s = delayed_scenario();
  CoordinatorLoop coord(s, 1000, false, 0);
  EXPECT_FALSE(coord.per_node());
  msg::ManipulatorState m = state(0, 0), sl = state(1, 0, 0.01);
  m.link = {true, 0, 0.0};
  sl.link = {true, 0, 0.0};
  ASSERT_TRUE(coord.on_state(sl, 0));
  EXPECT_EQ(coord.serve(0).command_count, 0u);  // the master has not sent tick 0
  ASSERT_TRUE(coord.on_state(m, 0));
  const CoordinatorLoop::Out& out = coord.serve(0);
  ASSERT_EQ(out.command_count, 2u);
  ASSERT_EQ(out.status_count, 1u);
  EXPECT_EQ(out.statuses[0].tick, 0u);
  EXPECT_EQ(out.statuses[0].state_age[1], 0u);
  EXPECT_NEAR(out.statuses[0].eps_x, -0.01, 1e-15);
  for (std::uint64_t k = 1; k <= 25; ++k) {
    m.tick = m.link.sent_tick = k;
    ASSERT_TRUE(coord.on_state(m, 0));
    ASSERT_EQ(coord.serve(0).status_count, 1u);
  }
  EXPECT_EQ(coord.serve(0).status_count, 0u);
  EXPECT_EQ(out.statuses[0].tick, 25u);
  EXPECT_EQ(out.statuses[0].state_age[1], 25u);  // the slave's tick-0 state
  EXPECT_TRUE(std::isnan(out.statuses[0].rx_delay_state_s[1]));
  sl.tick = sl.link.sent_tick = 1;
  ASSERT_TRUE(coord.on_state(sl, 0));
  m.tick = m.link.sent_tick = 26;
  ASSERT_TRUE(coord.on_state(m, 0));
  ASSERT_EQ(coord.serve(0).status_count, 1u);
  EXPECT_EQ(out.statuses[0].state_age[1], 25u);
  EXPECT_NEAR(out.statuses[0].rx_delay_state_s[1], 0.025, 1e-12);
  EXPECT_FALSE(coord.on_state(sl, 0));  // not newer
}

TEST(CoordinatorLoop, LockstepComputesOnceEveryStateOfTheTickIsIn) {
  const scenario::Scenario s = default_scenario();
  CoordinatorLoop coord(s, 100, true, 0);
  EXPECT_TRUE(coord.on_state(state(0, 0, 1e-3), 0));
  EXPECT_EQ(coord.serve(0).command_count, 0u);
  EXPECT_TRUE(coord.on_state(state(1, 0), 0));
  const CoordinatorLoop::Out& out = coord.serve(0);
  ASSERT_EQ(out.command_count, 2u);
  EXPECT_EQ(out.status_count, 1u);
  EXPECT_EQ(out.commands[0].manipulator, 0u);
  EXPECT_EQ(out.commands[1].manipulator, 1u);
  EXPECT_EQ(out.statuses[0].eps_x, 1e-3);  // x_m − x_s as it saw them
  EXPECT_EQ(coord.next_tick(), 1u);
  EXPECT_FALSE(coord.on_state(state(0, 0), 0));    // a computed tick again
  EXPECT_FALSE(coord.on_state(state(1, 100), 0));  // beyond the run
  EXPECT_EQ(coord.rejected().stale_or_duplicate, 2u);
}

TEST(CoordinatorLoop, RealtimeHoldsOnAStaleStateAndReengagesWhenFresh) {
  const scenario::Scenario s = default_scenario();
  CoordinatorLoop coord(s, 1000, false, 0);
  bool held = false;
  for (std::uint64_t k = 0; k < 12; ++k) {
    const std::int64_t t = static_cast<std::int64_t>(k) * kMs;
    ASSERT_TRUE(coord.on_state(state(0, k), t));
    if (k == 0) {
      ASSERT_TRUE(coord.on_state(state(1, 0), t));  // the slave falls silent after tick 0
    }
    const CoordinatorLoop::Out& out = coord.serve(t);
    ASSERT_GE(out.command_count, 1u);
    held = out.commands[0].mode == 1;
    if (k <= 3) {
      EXPECT_FALSE(held) << "tick " << k;
    }
  }
  EXPECT_TRUE(held);
  EXPECT_EQ(coord.events().count(EventKind::hold_began), 1u);
  EXPECT_EQ(coord.server().hold_episodes(), 1u);
  // The slave is back: every state fresh, the HOLD ends.
  for (std::uint64_t k = 12; k < 16; ++k) {
    const std::int64_t t = static_cast<std::int64_t>(k) * kMs;
    ASSERT_TRUE(coord.on_state(state(1, k), t));
    ASSERT_TRUE(coord.on_state(state(0, k), t));
    (void)coord.serve(t);
  }
  EXPECT_EQ(coord.events().count(EventKind::reengaged), 1u);
}

// ---- plant -------------------------------------------------------------------

TEST(PlantLoop, HoldsTheLastCurrentOnAMissingActuationUpToTheDriveWatchdog) {
  const scenario::Scenario s = default_scenario();
  const std::vector<std::size_t> local{1};
  PlantLoop plant(s, local, 1000, false);
  plant.begin_tick(0, kMs);
  plant.on_actuation(actuation(1, 0, 0.25), kMs / 2);
  EXPECT_TRUE(plant.complete());
  plant.finish();
  EXPECT_EQ(plant.truths()[0].current_A, 0.25);
  EXPECT_TRUE(plant.truths()[0].actuation_on_time);
  const auto timeout =
      static_cast<std::uint64_t>(std::ceil(s.safety.safe_after_s / s.period_s - 1e-9));
  for (std::uint64_t k = 1; k <= timeout + 1; ++k) {
    plant.begin_tick(k, static_cast<std::int64_t>(k + 1) * kMs);
    plant.close_if_due(static_cast<std::int64_t>(k + 1) * kMs);  // nothing came by the deadline
    EXPECT_FALSE(plant.complete());
    plant.finish();
    EXPECT_FALSE(plant.truths()[0].actuation_on_time);
    EXPECT_EQ(plant.truths()[0].current_A, k <= timeout ? 0.25 : 0.0) << "tick " << k;
  }
  EXPECT_EQ(plant.stats().drive_watchdog_ticks, 1u);
}

TEST(PlantLoop, ALateActuationIsCountedNotApplied) {
  const scenario::Scenario s = default_scenario();
  PlantLoop plant(s, {0}, 100, false);
  plant.begin_tick(0, kMs);
  plant.close_if_due(kMs);
  plant.on_actuation(actuation(0, 0, 1.0), kMs);
  plant.finish();
  EXPECT_EQ(plant.truths()[0].current_A, 0.0);
  EXPECT_EQ(plant.stats().late_actuations, 1u);
}

TEST(PlantLoop, ANodeGoingSafeLatchesZeroCurrent) {
  const scenario::Scenario s = default_scenario();
  PlantLoop plant(s, {0, 1}, 100, true);
  plant.begin_tick(0, 0);
  plant.on_actuation(actuation(0, 0, 0.5), 0);
  EXPECT_FALSE(plant.complete());  // lockstep: every local actuation
  plant.on_actuation(actuation(1, 0, 0.5), 0);
  ASSERT_TRUE(plant.complete());
  plant.finish();
  plant.begin_tick(1, 0);
  plant.on_actuation(teleop::process::safe_actuation(1, 7), 0);
  plant.on_actuation(actuation(0, 1, 0.5), 0);
  EXPECT_FALSE(plant.complete());
  EXPECT_EQ(plant.missing(), std::vector<std::size_t>{1});
  plant.finish();
  EXPECT_EQ(plant.truths()[0].current_A, 0.5);
  EXPECT_EQ(plant.truths()[1].current_A, 0.0);
  EXPECT_EQ(plant.truths()[1].node_mode, static_cast<std::uint8_t>(NodeMode::safe));
  EXPECT_EQ(plant.events().count(EventKind::went_safe), 1u);
}

// ---- the three together ------------------------------------------------------

// Plant, nodes and coordinator wired by hand in lockstep, with samples passed
// as the DDS adapters pass them, against run_inprocess: the same doubles.
TEST(Loops, WiredInLockstepTheyReproduceTheInProcessRunBitForBit) {
  for (const char* name : {"default", "thesis_force_control", "thesis_three_legged"}) {
    const scenario::Scenario s =
        scenario::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
    const std::uint64_t ticks = std::min<std::uint64_t>(s.ticks(), 1500);
    const std::size_t n = s.manipulators.size();
    std::vector<teleop::record::TickRecord> expected;
    teleop::process::InProcessOptions o;
    o.ticks = ticks;
    (void)teleop::process::run_inprocess(
        s, o, [&](const teleop::record::TickRecord& r) { expected.push_back(r); });

    PlantLoop plant(s, scenario::all_manipulators(s), ticks, true);
    CoordinatorLoop coord(s, ticks, true, 0);
    std::vector<NodeLoop> nodes;
    for (std::size_t i = 0; i < n; ++i) nodes.emplace_back(s, i, ticks, true);
    for (std::uint64_t k = 0; k < ticks; ++k) {
      plant.begin_tick(k, 0);
      for (std::size_t i = 0; i < n; ++i) {
        const NodeLoop::Out st = nodes[i].on_sensor(plant.sensor_sample(i, 0), 0);
        ASSERT_TRUE(st.state);
        ASSERT_TRUE(coord.on_state(*st.state, 0));
      }
      const CoordinatorLoop::Out& out = coord.serve(0);
      ASSERT_EQ(out.command_count, n);
      ASSERT_EQ(out.status_count, 1u);
      const msg::FunctionStatus status = out.statuses[0];
      for (std::size_t c = 0; c < n; ++c) {
        const msg::AccelerationCommand cmd = out.commands[c];
        const NodeLoop::Out act = nodes[cmd.manipulator].on_command(cmd, 0);
        ASSERT_TRUE(act.actuation);
        plant.on_actuation(*act.actuation, 0);
      }
      ASSERT_TRUE(plant.complete());
      plant.finish();
      const teleop::record::TickRecord& r = expected[k];
      for (std::size_t i = 0; i < n; ++i) {
        ASSERT_EQ(plant.truths()[i].position_m, r.x[i]) << name << " tick " << k;
        ASSERT_EQ(plant.truths()[i].velocity_m_s, r.v[i]) << name << " tick " << k;
        ASSERT_EQ(plant.truths()[i].current_A, r.current[i]) << name << " tick " << k;
        ASSERT_EQ(plant.truths()[i].fhat_ext_N, r.fhat[i]) << name << " tick " << k;
        ASSERT_EQ(status.eps[i], r.eps[i]) << name << " tick " << k;
      }
      ASSERT_EQ(status.eps_x, r.eps_x) << name << " tick " << k;
    }
  }
}

// What teleop_link does in lockstep for one stream: the sample of tick k
// through the link's queue, out re-stamped with k (delivered or not).
template <typename Sample>
Sample restamped(teleop::control::LinkQueue<Sample>& q, const teleop::control::LinkConfig& c,
                 teleop::control::LinkWay way, const Sample& sample) {
  const std::uint64_t k = sample.tick;
  q.push(sample, k, teleop::control::link_fate(c, way, sample.manipulator, k));
  const auto d = q.take(k);
  Sample out{};
  if (d) out = d->sample;
  out.manipulator = sample.manipulator;
  out.tick = k;
  out.link.delivered = d.has_value();
  out.link.sent_tick = d ? d->sent_tick : 0;
  return out;
}

// With the link of default_delayed.yaml (25 ms, jitter, loss, TDPA) and a
// 300 ms spike: the loops, with the slave's samples re-stamped as
// teleop_link re-stamps them, act exactly as the in-process run.
TEST(Loops, WiredInLockstepThroughTheLinkTheyReproduceTheInProcessRunBitForBit) {
  scenario::Scenario s =
      scenario::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/scenarios/default_delayed.yaml");
  s.link->spikes.push_back({0.6, 0.3, 0.3});
  const std::uint64_t ticks = 1500;
  const std::size_t n = s.manipulators.size();
  std::vector<teleop::record::TickRecord> expected;
  teleop::process::InProcessOptions o;
  o.ticks = ticks;
  (void)teleop::process::run_inprocess(
      s, o, [&](const teleop::record::TickRecord& r) { expected.push_back(r); });

  const teleop::control::LinkConfig config = scenario::link_config(s);
  const std::uint64_t depth = teleop::control::max_delay_ticks(config);
  teleop::control::LinkQueue<msg::ManipulatorState> states(depth);
  teleop::control::LinkQueue<msg::AccelerationCommand> commands(depth);
  PlantLoop plant(s, scenario::all_manipulators(s), ticks, true);
  CoordinatorLoop coord(s, ticks, true, 0);
  std::vector<NodeLoop> nodes;
  for (std::size_t i = 0; i < n; ++i) nodes.emplace_back(s, i, ticks, true);
  bool held = false;
  for (std::uint64_t k = 0; k < ticks; ++k) {
    plant.begin_tick(k, 0);
    for (std::size_t i = 0; i < n; ++i) {
      NodeLoop::Out st = nodes[i].on_sensor(plant.sensor_sample(i, 0), 0);
      ASSERT_TRUE(st.state);
      if (s.link->remote[i])
        *st.state = restamped(states, config, teleop::control::to_coordinator, *st.state);
      ASSERT_TRUE(coord.on_state(*st.state, 0));
    }
    const CoordinatorLoop::Out& out = coord.serve(0);
    ASSERT_EQ(out.command_count, n);
    const msg::FunctionStatus status = out.statuses[0];
    for (std::size_t c = 0; c < n; ++c) {
      msg::AccelerationCommand cmd = out.commands[c];
      if (s.link->remote[cmd.manipulator]) {
        cmd = restamped(commands, config, teleop::control::from_coordinator, cmd);
      }
      const NodeLoop::Out act = nodes[cmd.manipulator].on_command(cmd, 0);
      ASSERT_TRUE(act.actuation);
      plant.on_actuation(*act.actuation, 0);
    }
    ASSERT_TRUE(plant.complete());
    plant.finish();
    const teleop::record::TickRecord& r = expected[k];
    for (std::size_t i = 0; i < n; ++i) {
      const msg::PlantTruth& t = plant.truths()[i];
      ASSERT_EQ(t.position_m, r.x[i]) << "tick " << k;
      ASSERT_EQ(t.current_A, r.current[i]) << "tick " << k;
      ASSERT_EQ(t.link.energy_J, r.energy_node[i]) << "tick " << k;
      ASSERT_EQ(t.link.damping, r.damping_node[i]) << "tick " << k;
      ASSERT_EQ(t.link.has_command ? t.link.command_age_ticks : k + 1, r.command_age[i]);
      ASSERT_EQ(status.eps[i], r.eps[i]) << "tick " << k;
      ASSERT_EQ(status.state_age[i], r.state_age[i]) << "tick " << k;
    }
    ASSERT_EQ(status.delay_hold, r.delay_hold) << "tick " << k;
    held = held || r.delay_hold;
  }
  EXPECT_TRUE(held);  // the spike made the system HOLD
  EXPECT_GT(states.counters().lost, 0u);
}

}  // namespace

namespace {
msg::ControlRequest request(const char* text, std::optional<std::uint64_t> at = std::nullopt) {
  msg::ControlRequest r{};
  static std::uint64_t id = 0;
  r.request_id = ++id;
  r.has_at_tick = at.has_value();
  r.at_tick = at.value_or(0);
  std::snprintf(r.text, sizeof r.text, "%s", text);
  return r;
}
std::string reason(const msg::ControlReply& r) { return std::string(r.reason); }
}  // namespace

TEST(CoordinatorLoop, OperatorRequestsAreCheckedAgainstTheClutchAtTheirTick) {
  const scenario::Scenario s =
      scenario::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/scenarios/clutch.yaml");
  CoordinatorLoop coord(s, 10000, true, 7);
  // A release with no clutch before its tick, then the clutch, then the
  // release again; a second clutch while clutched; a computed tick.
  msg::ControlReply r = coord.on_request(request("clutch off", 4000));
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(reason(r), "not clutched at that tick");
  r = coord.on_request(request("clutch on", 2000));
  EXPECT_TRUE(r.accepted);
  EXPECT_EQ(r.tick, 2000u);
  EXPECT_EQ(r.coordinator_id, 7u);
  EXPECT_EQ(std::string(r.text), "clutch on");
  EXPECT_EQ(reason(coord.on_request(request("clutch on", 3000))), "already clutched at that tick");
  EXPECT_EQ(reason(coord.on_request(request("clutch off", 1000))), "not clutched at that tick");
  EXPECT_TRUE(coord.on_request(request("clutch off", 4000)).accepted);
  EXPECT_EQ(reason(coord.on_request(request("phase engaged", 10000))),
            "tick 10000 is after the run's last (9999)");
  // Without --at-tick: the next tick to compute.
  r = coord.on_request(request("set force_sum.Kf 4"));
  EXPECT_TRUE(r.accepted);
  EXPECT_EQ(r.tick, 0u);
  for (std::uint64_t k = 0; k < 3; ++k) {
    ASSERT_TRUE(coord.on_state(state(0, k), 0));
    ASSERT_TRUE(coord.on_state(state(1, k), 0));
    (void)coord.serve(0);
  }
  EXPECT_EQ(reason(coord.on_request(request("phase engaged", 2))),
            "tick 2 is already computed (next is 3)");
}

namespace {

// The slave's travel after the coordinator dies, the three loops wired by
// hand in realtime on a synthetic clock (the nodes' watchdogs and the
// plant's SAFE latch as they run): default.yaml without its obstacle, the
// hand's intent moving at v0 from t = 0, the coordinator silent from 1.5 s.
// Returns the speed at the kill, the farthest the slave went from where it
// was then, where it ended, and how far it moved in SAFE (m/s, m).
struct Stop {
  double speed = 0.0, farthest = 0.0, end = 0.0;
  double in_safe = 0.0, speed_at_safe = 0.0;
  double safe_for_s = 0.0;  // from SAFE to the end of the run
};

Stop stop_after_coordinator_kill(double v0, double brake_Ns_per_m) {
  scenario::Scenario s = default_scenario();
  s.environment.reset();
  s.op->intent = {};
  s.op->intent.type = teleop::control::SignalType::ramp;
  s.op->intent.rate_per_s = v0;
  s.manipulators[1].brake_damping_Ns_per_m = brake_Ns_per_m;
  const std::uint64_t ticks = 2500, kill = 1500;
  const std::size_t n = s.manipulators.size(), slave = 1;
  PlantLoop plant(s, scenario::all_manipulators(s), ticks, false);
  CoordinatorLoop coord(s, ticks, true, 0);
  std::vector<NodeLoop> nodes;
  for (std::size_t i = 0; i < n; ++i) nodes.emplace_back(s, i, ticks, false);
  Stop stop;
  double x_kill = 0.0, x_safe = 0.0;
  bool safe = false;
  for (std::uint64_t k = 0; k < ticks; ++k) {
    const std::int64_t t = static_cast<std::int64_t>(k) * kMs;
    plant.begin_tick(k, t);
    for (std::size_t i = 0; i < n; ++i) {
      const NodeLoop::Out st = nodes[i].on_sensor(plant.sensor_sample(i, t), t);
      if (k < kill && st.state) (void)coord.on_state(*st.state, t);
    }
    if (k < kill) {
      const CoordinatorLoop::Out& out = coord.serve(t);
      for (std::size_t c = 0; c < out.command_count; ++c) {
        const NodeLoop::Out act = nodes[out.commands[c].manipulator].on_command(out.commands[c], t);
        if (act.actuation) plant.on_actuation(*act.actuation, t);
      }
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        const NodeLoop::Out act = nodes[i].on_deadline(nodes[i].deadline_ns());
        if (act.actuation) plant.on_actuation(*act.actuation, t);
      }
    }
    plant.finish();
    const msg::PlantTruth& truth = plant.truths()[slave];
    if (k == kill) {
      x_kill = truth.position_m;
      stop.speed = truth.velocity_m_s;
    }
    if (k >= kill) stop.farthest = std::max(stop.farthest, std::abs(truth.position_m - x_kill));
    if (!safe && truth.node_mode == static_cast<std::uint8_t>(NodeMode::safe)) {
      safe = true;
      x_safe = truth.position_m;
      stop.speed_at_safe = truth.velocity_m_s;
      stop.safe_for_s = static_cast<double>(ticks - k) * s.period_s;
    }
  }
  const double x_end = plant.truths()[slave].position_m;
  stop.end = x_end - x_kill;
  stop.in_safe = safe ? x_end - x_safe : 0.0;
  return stop;
}

TEST(StopDistance, AfterACoordinatorKill) {
  // default.yaml's slave (0.2 kg) with its dynamic brake, and the same
  // without one (it coasts in SAFE): the stop table of docs/architecture.md.
  const scenario::Scenario d = default_scenario();
  const double brake = d.manipulators[1].brake_damping_Ns_per_m;
  ASSERT_GT(brake, 0.0);
  // Before braking the slave runs on for hold_after_s + brake_after_s and
  // the tick or two the watchdog needs to see the age; a critically damped
  // brake at ω_b then goes on at most v/(e ω_b).
  const double run_on_s = d.safety.hold_after_s + d.safety.brake_after_s + 2.0 * d.period_s;
  const double brake_s = 1.0 / (std::exp(1.0) * d.safety.brake_rate_rad_s);
  for (const double v0 : {0.01, 0.03, 0.033, 0.10}) {
    const Stop coasting = stop_after_coordinator_kill(v0, 0.0);
    for (const double b : {brake, 0.0}) {
      const Stop s = b > 0.0 ? stop_after_coordinator_kill(v0, b) : coasting;
      std::printf(
          "brake %.1f N s/m, %.3f m/s at the kill: farthest %.3f mm, at rest %.3f mm, %.3f mm in "
          "SAFE (entered at %.4f m/s)\n",
          b, s.speed, 1e3 * s.farthest, 1e3 * s.end, 1e3 * s.in_safe, s.speed_at_safe);
      EXPECT_NEAR(s.speed, v0, 0.02 * v0);
      EXPECT_LE(s.farthest, v0 * (run_on_s + brake_s)) << v0;
      if (v0 >= 0.03 && v0 < 0.05) {
        EXPECT_LE(s.farthest, 0.5e-3) << v0;  // the stop-distance bar (docs/architecture.md)
      }
      if (b > 0.0) {
        EXPECT_LT(std::abs(s.in_safe), 0.2 * std::abs(coasting.in_safe)) << v0;
      }
      // In SAFE no current: the arm decays under B + b alone, from the speed
      // it had, x − x_safe = (M v_safe / c)(1 − e^{−c T / M}), c = B + b.
      const auto& arm = d.manipulators[1].plant;
      const double c = arm.viscous_friction_Ns_per_m + b;
      const double coast =
          arm.mass_kg * s.speed_at_safe / c * (1.0 - std::exp(-c * s.safe_for_s / arm.mass_kg));
      EXPECT_NEAR(s.in_safe, coast, 0.03 * std::abs(coast)) << v0;
    }
  }
}

}  // namespace
