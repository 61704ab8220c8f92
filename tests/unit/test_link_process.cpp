// teleop_link's DDS side (process/link_process.hpp) between two loopback
// domains, 216 (site A) and 217 (site B), in one process: what the test
// writes at one site comes out at the other as the link's model says. A
// system id of its own keeps it apart from other tests on those domains.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "loopback.hpp"
#include "temp_dir.hpp"
#include "teleop/control/link.hpp"
#include "teleop/process/link_bridge.hpp"
#include "teleop/process/link_process.hpp"
#include "teleop/process/topics.hpp"
#include "teleop/scenario/link_ends.hpp"
#include "teleop/transport/config.hpp"

namespace teleop::process {
namespace {

constexpr std::uint32_t kDomainA = 216;
constexpr std::uint32_t kDomainB = 217;
constexpr std::size_t kSlave = 1;  // default_delayed.yaml: the slave is on site B
constexpr auto kWait = std::chrono::seconds(10);

std::string config_file(const test::TempDir& dir, std::uint32_t domain) {
  const std::string path = (dir.path() / ("dds" + std::to_string(domain) + ".xml")).string();
  std::ofstream(path) << transport::loopback_config_xml(domain);
  return path;
}

// Two sites' contexts for the bridge, two for the test's own endpoints.
struct Sites {
  explicit Sites(Mode mode, const std::string& link = {}) {
    scenario =
        scenario::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/scenarios/default_delayed.yaml");
    if (!link.empty()) scenario::set_link(scenario, link);
    CommonOptions o;
    o.mode = mode;
    // One system id per test: ctest runs the tests of this file side by side.
    o.system_id =
        std::string("link-") + ::testing::UnitTest::GetInstance()->current_test_info()->name();
    o.domain = kDomainA;
    o.dds_config = config_file(dir, kDomainA);
    CommonOptions ob = o;
    ob.domain = kDomainB;
    ob.dds_config = config_file(dir, kDomainB);
    auto log = std::make_shared<spdlog::logger>("test_link_process");
    a.emplace(o, scenario, log);
    b.emplace(ob, scenario, log);
    test_a.emplace(o, scenario, log);
    test_b.emplace(ob, scenario, log);
  }
  test::TempDir dir{"teleop-link-process"};
  scenario::Scenario scenario;
  std::optional<Context> a, b, test_a, test_b;
};

// The test's readers keep what comes (best effort or not) until taken, so
// that a loaded host's late wake-up costs it no sample.
transport::Qos deep(transport::Qos q) {
  q.keep_last(1024);
  return q;
}

// The test's endpoints: a node's at site B (states out, commands in), the
// coordinator's at site A (states in, commands out), heartbeats both.
struct Ends {
  explicit Ends(Sites& s)
      : ta(*s.test_a),
        tb(*s.test_b),
        hb_topic_a(s.test_a->participant, transport::qos::heartbeat(std::chrono::seconds(2))),
        hb_topic_b(s.test_b->participant, transport::qos::heartbeat(std::chrono::seconds(2))),
        state_out(s.test_b->publisher, tb.state),
        state_in(s.test_a->subscriber, ta.state, deep(ta.state.qos())),
        accel_pub(s.test_a->publisher_for({kSlave})),
        accel_out(accel_pub, ta.accel),
        accel_sub(s.test_b->subscriber_for({kSlave})),
        accel_in(accel_sub, tb.accel),
        hb_out(s.test_b->publisher, hb_topic_b),
        hb_in(s.test_a->subscriber, hb_topic_a),
        hb_out_a(s.test_a->publisher, hb_topic_a) {
    ws.attach(state_in.read_condition());
    ws.attach(accel_in.read_condition());
    ws.attach(hb_in.read_condition());
  }
  // Both ways matched through the bridge's endpoints.
  bool matched() const {
    return state_out.wait_for_readers(1, kWait) && state_in.wait_for_writers(1, kWait) &&
           accel_out.wait_for_readers(1, kWait) && accel_in.wait_for_writers(1, kWait) &&
           hb_out.wait_for_readers(1, kWait) && hb_in.wait_for_writers(1, kWait);
  }
  Topics ta, tb;
  transport::Topic<msg::Heartbeat> hb_topic_a, hb_topic_b;
  transport::Writer<msg::ManipulatorState> state_out;
  transport::Reader<msg::ManipulatorState> state_in;
  transport::Publisher accel_pub;
  transport::Writer<msg::AccelerationCommand> accel_out;
  transport::Subscriber accel_sub;
  transport::Reader<msg::AccelerationCommand> accel_in;
  transport::Writer<msg::Heartbeat> hb_out;
  transport::Reader<msg::Heartbeat> hb_in;
  transport::Writer<msg::Heartbeat> hb_out_a;  // a process of site A
  transport::WaitSet ws;
};

// The bridge running on its own thread until stopped.
struct Running {
  Running(Sites& s, Mode mode)
      : bridge(scenario::link_config(s.scenario), s.scenario.link->remote, mode),
        io(*s.a, *s.b, bridge),
        thread([this] { rc = io.run(wake, &stop); }) {}
  ~Running() { finish(); }
  // Until the run ends by itself.
  int join() {
    thread.join();
    return rc;
  }
  int finish() {
    if (thread.joinable()) {
      stop = true;
      (void)wake.trigger();
      thread.join();
    }
    return rc;
  }
  LinkBridge bridge;
  LinkProcess io;
  transport::GuardCondition wake;
  std::atomic<bool> stop{false};
  int rc = -1;
  std::thread thread;
};

msg::ManipulatorState state_of(std::uint64_t k) {
  msg::ManipulatorState s{};
  s.manipulator = kSlave;
  s.tick = k;
  s.position_m = 1e-4 * static_cast<double>(k);
  s.link.delivered = true;
  s.link.sent_tick = k;
  s.link.e_in_J = 0.5 * static_cast<double>(k);
  return s;
}

msg::AccelerationCommand command_of(std::uint64_t k) {
  msg::AccelerationCommand c{};
  c.manipulator = kSlave;
  c.tick = k;
  c.accel_m_s2 = -2.0 * static_cast<double>(k);
  c.link.delivered = true;
  c.link.sent_tick = k;
  return c;
}

TEST(LinkProcess, LockstepDeliversTheModelsSamplesTickByTickAcrossTheDomains) {
  Sites sites(Mode::lockstep);
  Ends ends(sites);
  Running run(sites, Mode::lockstep);
  ASSERT_TRUE(ends.matched());
  const control::LinkConfig c = scenario::link_config(sites.scenario);
  constexpr std::uint64_t kTicks = 400;
  msg::Heartbeat hb{};
  hb.role = static_cast<std::uint8_t>(Role::slave_node);
  hb.instance = 1;
  hb.echo_count = 1;
  hb.echoes[0].peer_send_ns = 777;
  ASSERT_TRUE(ends.hb_out.write(hb));
  for (std::uint64_t k = 0; k < kTicks; ++k) {
    ASSERT_TRUE(ends.state_out.write(state_of(k), static_cast<std::int64_t>(k)));
    ASSERT_TRUE(ends.accel_out.write(command_of(k), static_cast<std::int64_t>(k)));
  }
  std::vector<msg::ManipulatorState> states;
  std::vector<msg::AccelerationCommand> commands;
  std::vector<std::int64_t> stamps;
  std::optional<msg::Heartbeat> hb_seen;
  auto done = [&] {
    (void)ends.accel_in.take_all(
        [&](const msg::AccelerationCommand& s, const transport::SampleInfo& info) {
          if (info.valid_data) commands.push_back(s);
        });
    (void)ends.hb_in.take_all([&](const msg::Heartbeat& h, const transport::SampleInfo& info) {
      if (info.valid_data) hb_seen = h;
    });
    return states.size() == kTicks && commands.size() == kTicks && hb_seen;
  };
  ASSERT_TRUE(test::drain_until(
      ends.ws, ends.state_in,
      [&](const msg::ManipulatorState& s, const transport::SampleInfo& info) {
        states.push_back(s);
        stamps.push_back(info.source_timestamp_ns);
      },
      done));
  control::LinkQueue<msg::ManipulatorState> ref_states(control::max_delay_ticks(c));
  control::LinkQueue<msg::AccelerationCommand> ref_commands(control::max_delay_ticks(c));
  for (std::uint64_t k = 0; k < kTicks; ++k) {
    ref_states.push(state_of(k), k, control::link_fate(c, control::to_coordinator, kSlave, k));
    ref_commands.push(command_of(k), k,
                      control::link_fate(c, control::from_coordinator, kSlave, k));
    const auto ds = ref_states.take(k);
    const auto dc = ref_commands.take(k);
    ASSERT_EQ(states[k].tick, k);
    ASSERT_EQ(stamps[k], sites.a->tick_stamp_ns(k));  // the delivery tick's simulated time
    ASSERT_EQ(states[k].link.delivered, ds.has_value()) << k;
    ASSERT_EQ(states[k].link.sent_tick, ds ? ds->sent_tick : 0u);
    ASSERT_EQ(states[k].position_m, ds ? ds->sample.position_m : 0.0);
    ASSERT_EQ(states[k].link.e_in_J, ds ? ds->sample.link.e_in_J : 0.0);
    ASSERT_EQ(commands[k].tick, k);
    ASSERT_EQ(commands[k].link.delivered, dc.has_value()) << k;
    ASSERT_EQ(commands[k].accel_m_s2, dc ? dc->sample.accel_m_s2 : 0.0);
  }
  EXPECT_EQ(hb_seen->echoes[0].peer_send_ns, 777u);  // unchanged
  EXPECT_EQ(run.finish(), 130);                      // stopped
  const nlohmann::json totals = run.io.report()["totals"];
  EXPECT_EQ(totals["state"]["forwarded"].get<std::uint64_t>(), kTicks);
  EXPECT_EQ(totals["command"]["forwarded"].get<std::uint64_t>(), kTicks);
  EXPECT_EQ(totals["heartbeat"]["forwarded"].get<std::uint64_t>(), 1u);
}

TEST(LinkProcess, EndsOnceEveryPeerIsDoneAndNothingCrossedForASecond) {
  Sites sites(Mode::realtime);
  Ends ends(sites);
  Running run(sites, Mode::realtime);
  ASSERT_TRUE(ends.matched());
  ASSERT_TRUE(ends.hb_out_a.wait_for_readers(1, kWait));
  msg::Heartbeat b{}, a{};
  b.role = static_cast<std::uint8_t>(Role::plant_sim);
  b.state = static_cast<std::uint8_t>(PeerState::done);
  a.role = static_cast<std::uint8_t>(Role::coordinator);
  a.state = static_cast<std::uint8_t>(PeerState::failed);
  const std::int64_t sent = monotonic_ns();
  ASSERT_TRUE(ends.hb_out.write(b));
  ASSERT_TRUE(ends.hb_out_a.write(a));
  EXPECT_EQ(run.join(), 0);
  // One quiet second from the start (heartbeats are no traffic that keeps
  // it going), polled every 0.1 s.
  const double after_s = static_cast<double>(monotonic_ns() - sent) * 1e-9;
  EXPECT_LT(after_s, 1.5);
  EXPECT_EQ(run.io.report()["totals"]["heartbeat"]["received"].get<int>(), 2);
}

TEST(LinkProcess, RealtimeHoldsEachSampleForItsDelay) {
  Sites sites(Mode::realtime, "delay_s=0.02,jitter_s=0,loss=0.05");
  Ends ends(sites);
  Running run(sites, Mode::realtime);
  ASSERT_TRUE(ends.matched());
  constexpr std::uint64_t kTicks = 200;
  const control::LinkConfig c = scenario::link_config(sites.scenario);
  std::uint64_t lost = 0, last = 0;  // the last tick the link does not lose
  for (std::uint64_t k = 0; k < kTicks; ++k) {
    const bool l = control::link_fate(c, control::to_coordinator, kSlave, k).lost;
    lost += l ? 1 : 0;
    if (!l) last = k;
  }
  // Taken as they come, on a thread of their own, while the test writes.
  std::vector<std::uint64_t> ticks;
  std::thread reader([&] {
    (void)test::drain_until(
        ends.ws, ends.state_in,
        [&](const msg::ManipulatorState& s, const transport::SampleInfo&) {
          ticks.push_back(s.tick);
        },
        [&] { return !ticks.empty() && ticks.back() == last; }, std::chrono::seconds(3));
  });
  std::int64_t next = monotonic_ns();
  for (std::uint64_t k = 0; k < kTicks; ++k) {
    EXPECT_TRUE(ends.state_out.write(state_of(k)));
    next += 1'000'000;  // paced at 1 kHz, as a node writes
    sleep_until_ns(next);
  }
  reader.join();
  EXPECT_EQ(run.finish(), 130);
  const nlohmann::json report = run.io.report();
  const nlohmann::json& t = report["totals"]["state"];
  // Best effort, keep-last 1 into the bridge too: a loaded host loses a few
  // before the link does (test_link_bridge has the exact figures).
  const auto received = t["received"].get<std::uint64_t>();
  EXPECT_LE(received, kTicks);
  EXPECT_GE(received, kTicks * 95 / 100);
  EXPECT_LE(t["lost"].get<std::uint64_t>(), lost);
  EXPECT_EQ(t["late"].get<std::uint64_t>(), 0u);  // no jitter: no reordering
  const auto forwarded = t["forwarded"].get<std::uint64_t>();
  EXPECT_EQ(forwarded + t["lost"].get<std::uint64_t>() + t["dropped_full"].get<std::uint64_t>(),
            received);
  for (std::size_t n = 1; n < ticks.size(); ++n) ASSERT_GT(ticks[n], ticks[n - 1]);
  for (std::uint64_t k : ticks) {
    ASSERT_FALSE(control::link_fate(c, control::to_coordinator, kSlave, k).lost) << k;
  }
  EXPECT_EQ(ticks.size(), forwarded);  // in one process: none lost after the bridge
  const nlohmann::json& hold = report["streams"][3]["counters"]["hold_us"];
  EXPECT_GE(hold["p50_us"].get<double>(), 20000.0);
  EXPECT_LT(hold["p50_us"].get<double>(), 20000.0 + 2000.0);  // woken within 2 ms, p50
  std::printf(
      "realtime 20 ms hold: p50 %.1f us, p99 %.1f us, max %.1f us; lateness p50 %.1f us, "
      "p99 %.1f us, max %.1f us\n",
      hold["p50_us"].get<double>(), hold["p99_us"].get<double>(), hold["max_us"].get<double>(),
      report["streams"][3]["counters"]["lateness_us"]["p50_us"].get<double>(),
      report["streams"][3]["counters"]["lateness_us"]["p99_us"].get<double>(),
      report["streams"][3]["counters"]["lateness_us"]["max_us"].get<double>());
}

}  // namespace
}  // namespace teleop::process
