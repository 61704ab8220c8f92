// Unit tests of teleop_transport over loopback Cyclone DDS.
//
// Every test uses its own domain id(s) so test executables (and ctest -j) can
// run side by side without seeing each other:
//   101 (+102)  RoundTrip.SensorSampleBitExact          over the wire
//   103 (+104)  RoundTrip.FunctionStatusArraysBitExact  over the wire
//   105         Keyed.InstancesKeepLastOnePerInstance
//   106         Partition.SystemsOnOneDomainAreIsolated
//   107 (+108)  Lockstep.ThousandSamplesInOrderWithoutLoss  over the wire
//   109         Take.PreallocatedSampleAllocatesNothing
//   110         Participant.BadConfig*, Log.* (the domain is never created)
//   111 (+112)  Matched.* over the wire
//   113 (+114)  Heartbeat.TransientLocalAndLivelinessLoss over the wire
//   115         Participant.SameDomainSharedDifferentConfigRejected
//   116         Ownership.ExclusiveStrongestWriterWins
//   117         Matched.IncompatibleQosNeverMatches
//   118         Participant.DefaultConfigFromEnvironment (the processes' path)
//   119 (+120)  FaultInjection.MutedWriterDeliversAfterUnmute over the wire
//   121 (+122)  Listener.* over the wire, with write batching
//   (none)      Config.*, Qos.*, Partition.SystemIdValidated, Shutdown.*
// "Over the wire": two local domains d and d+1 with ExternalDomainId d, so
// the two participants talk through the loopback UDP stack instead of
// Cyclone's in-process delivery. No sleeps: every wait is a waitset or a
// matched-status wait with a bounded timeout.

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>
#include <string>
#include <vector>

#include "c_alloc_counter.hpp"
#include "loopback.hpp"
#include "teleop/transport/transport.hpp"

// ---------------------------------------------------------------------------
// Allocation counting for the take test: Cyclone allocates with malloc, not
// operator new (c_alloc_counter.hpp; its own threads are not counted).

namespace {

using namespace std::chrono_literals;
using teleop::msg::FunctionStatus;
using teleop::msg::Heartbeat;
using teleop::msg::SensorSample;
namespace tt = teleop::transport;
using teleop::test::drain_until;
using teleop::test::loopback;

using teleop::test::c_allocations_during;

// Over the wire: participant pa on local domain d and pb on d + 1, both with
// ExternalDomainId d, so what one sends reaches the other through the
// loopback UDP stack.
struct WireParticipants {
  WireParticipants(std::uint32_t domain, bool write_batching)
      : pa(loopback(domain, domain)), pb(loopback(domain + 1, domain)) {
    // Once both domains exist: the writers created afterwards batch.
    if (write_batching) tt::enable_write_batching();
  }
  tt::Participant pa;
  tt::Participant pb;
};

// A lockstep writer of T on pa and a reader on pb in partition `system`, and
// a waitset on the reader.
template <class T>
struct WireLink : WireParticipants {
  WireLink(std::uint32_t domain, const char* system, bool write_batching = false)
      : WireParticipants(domain, write_batching),
        ta(pa, tt::qos::lockstep()),
        tb(pb, tt::qos::lockstep()),
        w(tt::Publisher(pa, system), ta),
        r(tt::Subscriber(pb, system), tb) {
    ws.attach(r.read_condition());
  }
  tt::Topic<T> ta;
  tt::Topic<T> tb;
  tt::Writer<T> w;
  tt::Reader<T> r;
  tt::WaitSet ws;
};

std::uint64_t bits(double d) { return std::bit_cast<std::uint64_t>(d); }

// Doubles whose bit patterns a lossy path would change.
const std::vector<double> kAwkwardDoubles = {
    0.1,
    -0.0,
    std::numeric_limits<double>::denorm_min(),
    std::numeric_limits<double>::min() / 3.0,
    std::numeric_limits<double>::max(),
    -std::numeric_limits<double>::infinity(),
    std::bit_cast<double>(std::uint64_t{0x7ff8'0000'dead'beefULL}),  // NaN with payload
    3.141592653589793,
};

// --------------------------------------------------------------------- config

TEST(Config, HelperMatchesDeployFile) {
  std::ifstream in(std::string(TELEOP_SOURCE_DIR) + "/deploy/cyclonedds/loopback.xml");
  ASSERT_TRUE(in) << "deploy/cyclonedds/loopback.xml missing";
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), tt::loopback_config_xml());
}

TEST(Config, HelperSetsDomainAndExternalId) {
  const std::string xml = tt::loopback_config_xml(7, 9);
  EXPECT_NE(xml.find("<Domain id=\"7\">"), std::string::npos);
  EXPECT_NE(xml.find("<ExternalDomainId>9</ExternalDomainId>"), std::string::npos);
  EXPECT_NE(xml.find("<NetworkInterface name=\"lo\"/>"), std::string::npos);
  EXPECT_EQ(tt::loopback_config_xml(7).find("ExternalDomainId"), std::string::npos);
}

TEST(Qos, RealtimeStreamRejectsDegenerateDeadlines) {
  EXPECT_THROW((void)tt::qos::realtime_stream(0.0), tt::TransportError);
  EXPECT_THROW((void)tt::qos::realtime_stream(-0.001), tt::TransportError);
  EXPECT_THROW((void)tt::qos::realtime_stream(std::nan("")), tt::TransportError);
  EXPECT_THROW((void)tt::qos::realtime_stream(0.001, 0), tt::TransportError);
  EXPECT_NO_THROW((void)tt::qos::realtime_stream(0.001));
}

TEST(Partition, SystemIdValidated) {
  EXPECT_EQ(tt::partition_for("lab-1_a"), "teleop.lab-1_a");
  EXPECT_THROW((void)tt::partition_for(""), tt::TransportError);
  EXPECT_THROW((void)tt::partition_for("a*"), tt::TransportError);
  EXPECT_THROW((void)tt::partition_for("a.b"), tt::TransportError);
}

// ---------------------------------------------------------------- participant

TEST(Participant, BadConfigThrowsWithCycloneMessage) {
  const std::string bad =
      R"(<CycloneDDS><Domain id="any"><General><Bogus>1</Bogus></General></Domain></CycloneDDS>)";
  try {
    tt::Participant p(110, bad);
    FAIL() << "expected TransportError";
  } catch (const tt::TransportError& e) {
    const std::string what = e.what();
    EXPECT_LT(e.code(), 0);
    EXPECT_EQ(e.call(), "dds_create_domain");
    EXPECT_NE(what.find("Participant(domain 110)"), std::string::npos) << what;
    EXPECT_NE(what.find("dds_create_domain"), std::string::npos) << what;
    EXPECT_NE(what.find(tt::retcode_text(e.code())), std::string::npos) << what;
    EXPECT_NE(what.find("Bogus"), std::string::npos) << what;  // the config parser's own message
  }
}

TEST(Participant, BadConfigFileThrows) {
  try {
    tt::Participant p(110, "file:///nonexistent/teleop-loopback.xml");
    FAIL() << "expected TransportError";
  } catch (const tt::TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("nonexistent"), std::string::npos) << e.what();
  }
}

TEST(Participant, SameDomainSharedDifferentConfigRejected) {
  const std::string cfg = tt::loopback_config_xml(115);
  {
    tt::Participant a(115, cfg);
    tt::Participant b(115, cfg);  // same config: shares the domain
    tt::Participant c(115);       // no config: joins the live domain
    EXPECT_NE(a.handle(), b.handle());
    EXPECT_THROW(tt::Participant(115, tt::loopback_config_xml(115, 200)), tt::TransportError);
  }
  // All gone: the domain was deleted and may be created anew, any config.
  EXPECT_NO_THROW(tt::Participant(115, tt::loopback_config_xml(115, 200)));
}

TEST(Participant, DefaultConfigFromEnvironment) {
  // Without a config string, Cyclone reads CYCLONEDDS_URI: the way the
  // processes are configured by the launcher.
  const char* old = std::getenv("CYCLONEDDS_URI");
  const std::string saved = old ? old : "";
  struct Restore {
    bool had;
    std::string value;
    ~Restore() {
      if (had) {
        setenv("CYCLONEDDS_URI", value.c_str(), 1);
      } else {
        unsetenv("CYCLONEDDS_URI");
      }
    }
  } restore{old != nullptr, saved};

  setenv("CYCLONEDDS_URI", "<CycloneDDS><Domain><General><Bogus/></General></Domain></CycloneDDS>",
         1);
  try {
    tt::Participant bad(118);
    FAIL() << "expected TransportError";
  } catch (const tt::TransportError& e) {
    EXPECT_EQ(e.call(), "dds_create_participant");
    EXPECT_NE(std::string(e.what()).find("Bogus"), std::string::npos) << e.what();
  }

  const std::string uri =
      "file://" + std::string(TELEOP_SOURCE_DIR) + "/deploy/cyclonedds/loopback.xml";
  setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  std::optional<tt::Writer<SensorSample>> w;
  std::optional<tt::Reader<SensorSample>> r;
  {
    // Only the writer and reader survive this scope: they keep their
    // publisher/subscriber, topic and participant alive (no dangling handles).
    tt::Participant p(118);
    EXPECT_EQ(p.domain_id(), 118u);
    tt::Topic<SensorSample> topic(p, tt::qos::command());
    w.emplace(tt::Publisher(p, "env"), topic);
    r.emplace(tt::Subscriber(p, "env"), topic);
  }
  ASSERT_TRUE(w->wait_for_readers(1, 10s));
  tt::WaitSet ws;
  ws.attach(r->read_condition());
  SensorSample s{};
  s.tick = 5;
  ASSERT_TRUE(w->write(s).ok());
  std::uint64_t tick = 0;
  ASSERT_TRUE(drain_until(
      ws, *r, [&](const SensorSample& x, const tt::SampleInfo&) { tick = x.tick; },
      [&] { return tick == 5; }));
}

TEST(Log, HandlerReceivesCycloneMessages) {
  std::vector<std::string> messages;
  std::mutex mu;
  tt::set_dds_log_handler([&](tt::DdsLogLevel level, std::uint32_t, std::string_view msg) {
    std::lock_guard lock(mu);
    if (level == tt::DdsLogLevel::error) messages.emplace_back(msg);
  });
  EXPECT_THROW(tt::Participant(110, "<CycloneDDS><Domain><Nonsense/></Domain></CycloneDDS>"),
               tt::TransportError);
  tt::set_dds_log_handler({});  // back to Cyclone's own sink
  std::lock_guard lock(mu);
  ASSERT_FALSE(messages.empty());
  EXPECT_NE(messages.front().find("Nonsense"), std::string::npos) << messages.front();
}

// ------------------------------------------------------------------ round trip

TEST(RoundTrip, SensorSampleBitExact) {
  WireLink<SensorSample> link(101, "rt");
  ASSERT_TRUE(link.w.wait_for_readers(1, 10s));

  std::vector<SensorSample> sent;
  for (std::size_t i = 0; i < kAwkwardDoubles.size(); ++i) {
    SensorSample s{};
    s.manipulator = static_cast<std::uint8_t>(i % 2);
    s.tick = 0xFFFF'FFFF'0000'0000ULL + i;
    s.position_m = kAwkwardDoubles[i];
    s.publish_ns = -1234567890123LL - static_cast<std::int64_t>(i);
    ASSERT_TRUE(link.w.write(s, 1'000 + static_cast<std::int64_t>(i)).ok());
    sent.push_back(s);
  }
  std::vector<std::pair<SensorSample, tt::SampleInfo>> got;
  ASSERT_TRUE(drain_until(
      link.ws, link.r,
      [&](const SensorSample& s, const tt::SampleInfo& info) { got.emplace_back(s, info); },
      [&] { return got.size() >= sent.size(); }));
  ASSERT_EQ(got.size(), sent.size());
  // take() returns samples instance by instance (manipulator 0's, then 1's),
  // so restore write order by tick before comparing.
  std::sort(got.begin(), got.end(),
            [](const auto& a, const auto& b) { return a.first.tick < b.first.tick; });
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(got[i].first.manipulator, sent[i].manipulator);
    EXPECT_EQ(got[i].first.tick, sent[i].tick);
    EXPECT_EQ(bits(got[i].first.position_m), bits(sent[i].position_m)) << i;
    EXPECT_EQ(got[i].first.publish_ns, sent[i].publish_ns);
    EXPECT_EQ(got[i].second.source_timestamp_ns, 1'000 + static_cast<std::int64_t>(i));
    EXPECT_EQ(got[i].second.instance_state, tt::InstanceState::alive);
    EXPECT_NE(got[i].second.publication_handle, 0u);
  }
}

TEST(RoundTrip, FunctionStatusArraysBitExact) {
  WireLink<FunctionStatus> link(103, "rt");
  ASSERT_TRUE(link.w.wait_for_readers(1, 10s));

  FunctionStatus s{};
  s.coordinator_id = 0xA5A5A5A5u;
  s.tick = 42;
  s.n = teleop::msg::max_manipulators;
  for (unsigned j = 0; j < teleop::msg::max_manipulators; ++j) {
    s.eps[j] = kAwkwardDoubles[j % kAwkwardDoubles.size()];
    s.eps_rate[j] = -kAwkwardDoubles[(j + 3) % kAwkwardDoubles.size()];
    s.v[j] = std::ldexp(1.0 + j, -1070);  // subnormal territory
  }
  s.eps_x = std::nextafter(1.0, 2.0);
  s.eps_f = -std::numeric_limits<double>::epsilon();
  ASSERT_TRUE(link.w.write(s).ok());

  FunctionStatus got{};
  bool have = false;
  ASSERT_TRUE(drain_until(
      link.ws, link.r,
      [&](const FunctionStatus& g, const tt::SampleInfo&) {
        got = g;
        have = true;
      },
      [&] { return have; }));
  EXPECT_EQ(got.coordinator_id, s.coordinator_id);
  EXPECT_EQ(got.tick, s.tick);
  EXPECT_EQ(got.n, s.n);
  for (unsigned j = 0; j < teleop::msg::max_manipulators; ++j) {
    EXPECT_EQ(bits(got.eps[j]), bits(s.eps[j])) << j;
    EXPECT_EQ(bits(got.eps_rate[j]), bits(s.eps_rate[j])) << j;
    EXPECT_EQ(bits(got.v[j]), bits(s.v[j])) << j;
  }
  EXPECT_EQ(bits(got.eps_x), bits(s.eps_x));
  EXPECT_EQ(bits(got.eps_f), bits(s.eps_f));
}

// ---------------------------------------------------------------------- keyed

TEST(Keyed, InstancesKeepLastOnePerInstance) {
  tt::Participant p = loopback(105);
  tt::Topic<SensorSample> topic(p, tt::qos::realtime_stream(0.001));
  tt::Writer<SensorSample> w(tt::Publisher(p, "keyed"), topic);
  tt::Reader<SensorSample> r(tt::Subscriber(p, "keyed"), topic);
  tt::WaitSet ws;
  ws.attach(r.read_condition());
  ASSERT_TRUE(w.wait_for_readers(1, 10s));

  // Interleave both instances; KEEP_LAST 1 keeps the newest of EACH, so
  // manipulator 1's samples never displace manipulator 0's.
  for (std::uint64_t tick = 1; tick <= 5; ++tick) {
    for (std::uint8_t m = 0; m < 2; ++m) {
      SensorSample s{};
      s.manipulator = m;
      s.tick = tick;
      s.position_m = 0.5 * m + static_cast<double>(tick);
      ASSERT_TRUE(w.write(s).ok());
    }
  }
  std::map<int, std::vector<std::uint64_t>> ticks;
  ASSERT_TRUE(drain_until(
      ws, r,
      [&](const SensorSample& s, const tt::SampleInfo&) { ticks[s.manipulator].push_back(s.tick); },
      [&] {
        return ticks[0].size() && ticks[0].back() == 5 && ticks[1].size() && ticks[1].back() == 5;
      }));
  // Same-domain delivery is synchronous inside dds_write, so by the time the
  // reader looked, each instance held exactly its newest sample.
  EXPECT_EQ(ticks[0], std::vector<std::uint64_t>{5});
  EXPECT_EQ(ticks[1], std::vector<std::uint64_t>{5});
}

// ------------------------------------------------------------------ partition

TEST(Partition, SystemsOnOneDomainAreIsolated) {
  tt::Participant pa = loopback(106);
  tt::Participant pb = loopback(106);  // same domain, same config: shared
  tt::Topic<SensorSample> ta(pa, tt::qos::command());
  tt::Topic<SensorSample> tb(pb, tt::qos::command());
  tt::Writer<SensorSample> wa(tt::Publisher(pa, "a"), ta);
  tt::Writer<SensorSample> wb(tt::Publisher(pb, "b"), tb);
  tt::Reader<SensorSample> ra(tt::Subscriber(pb, "a"), tb);  // cross-participant on purpose
  tt::Reader<SensorSample> rb(tt::Subscriber(pa, "b"), ta);
  ASSERT_TRUE(wa.wait_for_readers(1, 10s));
  ASSERT_TRUE(wb.wait_for_readers(1, 10s));
  ASSERT_TRUE(ra.wait_for_writers(1, 10s));
  ASSERT_TRUE(rb.wait_for_writers(1, 10s));
  EXPECT_EQ(wa.matched().current_count, 1u);  // a's reader only, never b's
  EXPECT_EQ(wb.matched().current_count, 1u);
  EXPECT_EQ(ra.matched().current_count, 1u);

  SensorSample s{};
  s.tick = 1;
  ASSERT_TRUE(wa.write(s).ok());
  s.tick = 2;
  ASSERT_TRUE(wb.write(s).ok());

  for (auto* pair : {&ra, &rb}) {
    const std::uint64_t expected = pair == &ra ? 1 : 2;
    tt::WaitSet ws;
    ws.attach(pair->read_condition());
    std::vector<std::uint64_t> got;
    ASSERT_TRUE(drain_until(
        ws, *pair, [&](const SensorSample& x, const tt::SampleInfo&) { got.push_back(x.tick); },
        [&] { return !got.empty(); }));
    EXPECT_EQ(got, std::vector<std::uint64_t>{expected});
  }
}

// ------------------------------------------------------------------- lockstep

TEST(Lockstep, ThousandSamplesInOrderWithoutLoss) {
  WireLink<SensorSample> link(107, "ls");
  ASSERT_TRUE(link.w.wait_for_readers(1, 10s));

  constexpr std::uint64_t kCount = 1000;
  constexpr std::int64_t kPeriodNs = 1'000'000;
  for (std::uint64_t k = 0; k < kCount; ++k) {
    SensorSample s{};
    s.manipulator = static_cast<std::uint8_t>(k % 2);
    s.tick = k;
    s.position_m = static_cast<double>(k) * 1e-3;
    // Lockstep stamps with simulated time (see qos::lockstep()).
    const tt::Status st = link.w.write(s, static_cast<std::int64_t>(k) * kPeriodNs);
    ASSERT_TRUE(st.ok()) << st.text();
  }
  // Order is per instance: a take returns one manipulator's samples, then
  // the other's. Within an instance, every tick must arrive, in order.
  std::vector<std::uint64_t> got[2];
  got[0].reserve(kCount);
  got[1].reserve(kCount);
  ASSERT_TRUE(drain_until(
      link.ws, link.r,
      [&](const SensorSample& s, const tt::SampleInfo&) {
        got[s.manipulator % 2].push_back(s.tick);
      },
      [&] { return got[0].size() + got[1].size() >= kCount; }, 30s))
      << "received " << got[0].size() + got[1].size();
  for (std::uint64_t m = 0; m < 2; ++m) {
    ASSERT_EQ(got[m].size(), kCount / 2) << "manipulator " << m;
    for (std::uint64_t i = 0; i < kCount / 2; ++i)
      ASSERT_EQ(got[m][i], 2 * i + m) << "manipulator " << m;
  }
  EXPECT_TRUE(link.w.wait_for_acks(5s).ok());
}

// ------------------------------------------------------------------- listener

// Samples taken in a DataListener on the receive thread, written in pairs
// with write batching (one message per pair); a throwing callback is
// counted, not propagated.
TEST(Listener, TakesOnTheReceiveThreadInOrderAndCountsThrows) {
  WireLink<SensorSample> link(121, "ls", true);
  ASSERT_TRUE(link.w.wait_for_readers(1, 10s));

  std::mutex m;
  std::condition_variable cv;
  std::vector<std::uint64_t> got[2];
  std::atomic<bool> other_thread{true};
  std::atomic<int> throw_next{0};
  const std::thread::id test_thread = std::this_thread::get_id();
  constexpr std::uint64_t kPairs = 300;
  {
    tt::DataListener listener(link.r.node(), [&] {
      if (std::this_thread::get_id() == test_thread) other_thread = false;
      if (throw_next.exchange(0) != 0) throw std::runtime_error("from the callback");
      std::lock_guard<std::mutex> lk(m);
      (void)link.r.take_all([&](const SensorSample& s, const tt::SampleInfo& info) {
        if (info.valid_data) got[s.manipulator % 2].push_back(s.tick);
      });
      cv.notify_all();
    });
    for (std::uint64_t k = 0; k < kPairs; ++k) {
      if (k == kPairs / 2) throw_next = 1;  // that callback takes nothing
      for (std::uint8_t man = 0; man < 2; ++man) {
        SensorSample s{};
        s.manipulator = man;
        s.tick = k;
        ASSERT_TRUE(link.w.write_deferred(s, static_cast<std::int64_t>(k) * 1000).ok());
      }
      link.w.flush();
    }
    std::unique_lock<std::mutex> lk(m);
    ASSERT_TRUE(cv.wait_for(lk, 20s, [&] { return got[0].size() + got[1].size() >= 2 * kPairs; }))
        << "received " << got[0].size() + got[1].size();
    lk.unlock();
    EXPECT_EQ(listener.failures(), 1u);
  }
  EXPECT_TRUE(other_thread);
  for (std::uint64_t man = 0; man < 2; ++man) {
    ASSERT_EQ(got[man].size(), kPairs);
    for (std::uint64_t i = 0; i < kPairs; ++i) ASSERT_EQ(got[man][i], i);
  }
}

// Destroying a DataListener waits for a callback that is running, so the
// state it uses can go right after.
TEST(Listener, RemovalWaitsForARunningCallback) {
  WireLink<SensorSample> link(121, "rm");
  ASSERT_TRUE(link.w.wait_for_readers(1, 10s));
  std::atomic<bool> entered{false}, finished{false};
  auto listener = std::make_unique<tt::DataListener>(link.r.node(), [&] {
    entered = true;
    std::this_thread::sleep_for(200ms);
    finished = true;
  });
  ASSERT_TRUE(link.w.write(SensorSample{}).ok());
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (!entered && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(1ms);
  ASSERT_TRUE(entered);
  listener.reset();
  EXPECT_TRUE(finished);
}

// ----------------------------------------------------------------------- take

TEST(Take, PreallocatedSampleAllocatesNothing) {
  tt::Participant p = loopback(109);
  tt::Topic<FunctionStatus> topic(p, tt::qos::lockstep());
  tt::Writer<FunctionStatus> w(tt::Publisher(p, "alloc"), topic);
  tt::Reader<FunctionStatus> r(tt::Subscriber(p, "alloc"), topic);
  tt::WaitSet ws;
  ws.attach(r.read_condition());
  ASSERT_TRUE(w.wait_for_readers(1, 10s));

  // The counter itself must see allocations, or the zero below means nothing.
  ASSERT_GT(c_allocations_during([] { free(malloc(16)); }), 0);

  FunctionStatus sample{};
  tt::SampleInfo info{};
  // Warm up: the first take may set up per-thread state inside Cyclone.
  FunctionStatus out{};
  out.tick = 0;
  ASSERT_TRUE(w.write(out).ok());
  ASSERT_GT(ws.wait(10s), 0);
  ASSERT_EQ(r.take(sample, info), 1);

  for (std::uint64_t k = 1; k <= 50; ++k) {
    out.tick = k;
    out.eps[0] = static_cast<double>(k);
    ASSERT_TRUE(w.write(out).ok());
    ASSERT_GT(ws.wait(10s), 0);
    std::int32_t n = 0;
    const long allocs = c_allocations_during([&] { n = r.take(sample, info); });
    ASSERT_EQ(n, 1);
    EXPECT_TRUE(info.valid_data);
    EXPECT_EQ(sample.tick, k);
    EXPECT_EQ(allocs, 0) << "take #" << k;
  }
  // Nothing left: take reports 0, still without allocating.
  std::int32_t n = -1;
  EXPECT_EQ(c_allocations_during([&] { n = r.take(sample, info); }), 0);
  EXPECT_EQ(n, 0);
}

// -------------------------------------------------------------------- matched

TEST(Matched, WaitTimesOutWithoutPeerAndSucceedsWithOne) {
  tt::Participant pa = loopback(111, 111);
  tt::Topic<SensorSample> ta(pa, tt::qos::realtime_stream(0.001));
  tt::Writer<SensorSample> w(tt::Publisher(pa, "m"), ta);
  EXPECT_EQ(w.matched().current_count, 0u);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(w.wait_for_readers(1, 200ms));
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 190ms);

  tt::Participant pb = loopback(112, 111);
  tt::Topic<SensorSample> tb(pb, tt::qos::realtime_stream(0.001));
  tt::Reader<SensorSample> r(tt::Subscriber(pb, "m"), tb);
  EXPECT_TRUE(w.wait_for_readers(1, 10s));
  EXPECT_TRUE(r.wait_for_writers(1, 10s));
  EXPECT_EQ(w.matched().current_count, 1u);
  EXPECT_EQ(r.matched().current_count, 1u);
  EXPECT_FALSE(w.wait_for_readers(2, 100ms));
}

TEST(Matched, IncompatibleQosNeverMatches) {
  // Best-effort writer vs reliable reader: Cyclone reports no error, the pair
  // just never matches. This is why every profile is used for topic, reader
  // and writer alike.
  tt::Participant p = loopback(117);
  tt::Topic<SensorSample> t(p, tt::qos::realtime_stream(0.001), "teleop/test_incompatible");
  tt::Writer<SensorSample> w(tt::Publisher(p, "x"), t);
  tt::Reader<SensorSample> r(tt::Subscriber(p, "x"), t, tt::qos::command());
  EXPECT_FALSE(r.wait_for_writers(1, 300ms));
}

// ------------------------------------------------------------------ heartbeat

TEST(Heartbeat, TransientLocalAndLivelinessLoss) {
  tt::Participant pa = loopback(113, 113);
  tt::Participant pb = loopback(114, 113);
  const tt::Qos q = tt::qos::heartbeat(200ms);
  tt::Topic<Heartbeat> ta(pa, q);
  tt::Topic<Heartbeat> tb(pb, q);
  tt::Writer<Heartbeat> w(tt::Publisher(pa, "hb"), ta);
  Heartbeat hb{};
  hb.role = 3;
  hb.instance = 7;
  hb.tick = 99;
  ASSERT_TRUE(w.write(hb).ok());  // before any reader exists

  tt::Reader<Heartbeat> r(tt::Subscriber(pb, "hb"), tb);  // late joiner
  tt::WaitSet ws;
  ws.attach(r.read_condition());
  std::vector<std::uint64_t> ticks;
  ASSERT_TRUE(drain_until(
      ws, r, [&](const Heartbeat& h, const tt::SampleInfo&) { ticks.push_back(h.tick); },
      [&] { return !ticks.empty(); }));
  EXPECT_EQ(ticks, std::vector<std::uint64_t>{99});  // TRANSIENT_LOCAL delivered history

  // Stop beating: after the 200 ms lease the instance loses its writer.
  bool lost = false;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (!lost && std::chrono::steady_clock::now() < deadline) {
    ASSERT_GE(ws.wait(deadline - std::chrono::steady_clock::now()), 0);
    (void)r.take_all([&](const Heartbeat& h, const tt::SampleInfo& info) {
      if (!info.valid_data && info.instance_state == tt::InstanceState::no_writers) {
        lost = true;
        EXPECT_EQ(h.role, 3);  // key fields identify the dead process
        EXPECT_EQ(h.instance, 7u);
      }
    });
  }
  EXPECT_TRUE(lost);
  // (The liveliness-changed status is updated by Cyclone just after the
  // instance state, so it is not asserted here: the contract processes rely
  // on is the no_writers sample above.)
}

// ------------------------------------------------------------ fault injection

TEST(FaultInjection, MutedWriterDeliversAfterUnmute) {
  WireLink<SensorSample> link(119, "fi");
  ASSERT_TRUE(link.w.wait_for_readers(1, 10s));

  ASSERT_TRUE(link.pa.set_deafmute(false, true, std::chrono::nanoseconds::max()).ok());
  SensorSample s{};
  s.tick = 77;
  ASSERT_TRUE(link.w.write(s).ok());  // reliable: kept until acknowledged
  EXPECT_EQ(link.ws.wait(300ms), 0);  // muted: nothing reaches the reader
  ASSERT_TRUE(link.pa.set_deafmute(false, false, std::chrono::nanoseconds::max()).ok());
  std::uint64_t tick = 0;
  EXPECT_TRUE(drain_until(
      link.ws, link.r, [&](const SensorSample& x, const tt::SampleInfo&) { tick = x.tick; },
      [&] { return tick == 77; }));
}

// ------------------------------------------------------------------ ownership

TEST(Ownership, ExclusiveStrongestWriterWins) {
  tt::Participant p = loopback(116);
  const tt::Qos q = tt::qos::exclusive_ownership(tt::qos::command(), 0);  // readers: kind only
  tt::Topic<teleop::msg::AccelerationCommand> topic(p, q);
  tt::Publisher pub(p, "own");
  tt::Reader<teleop::msg::AccelerationCommand> r(tt::Subscriber(p, "own"), topic);
  auto weak = std::make_unique<tt::Writer<teleop::msg::AccelerationCommand>>(
      pub, topic, tt::qos::exclusive_ownership(tt::qos::command(), 5));
  auto strong = std::make_unique<tt::Writer<teleop::msg::AccelerationCommand>>(
      pub, topic, tt::qos::exclusive_ownership(tt::qos::command(), 10));
  ASSERT_TRUE(r.wait_for_writers(2, 10s));
  tt::WaitSet ws;
  ws.attach(r.read_condition());

  teleop::msg::AccelerationCommand c{};
  c.manipulator = 0;
  std::vector<std::uint64_t> got;
  auto take = [&](std::uint64_t until_tick) {
    return drain_until(
        ws, r,
        [&](const teleop::msg::AccelerationCommand& x, const tt::SampleInfo&) {
          got.push_back(x.tick);
        },
        [&] { return !got.empty() && got.back() == until_tick; });
  };
  c.tick = 1;
  ASSERT_TRUE(strong->write(c).ok());
  ASSERT_TRUE(take(1));
  c.tick = 2;
  ASSERT_TRUE(weak->write(c).ok());  // rejected: the strong writer owns the instance
  c.tick = 3;
  ASSERT_TRUE(strong->write(c).ok());
  ASSERT_TRUE(take(3));
  EXPECT_EQ(got, (std::vector<std::uint64_t>{1, 3}));

  strong.reset();  // primary gone: the standby takes over
  c.tick = 4;
  ASSERT_TRUE(weak->write(c).ok());
  ASSERT_TRUE(take(4));
  EXPECT_EQ(got.back(), 4u);
}

// ------------------------------------------------------------------- shutdown

TEST(Shutdown, SignalWakesWaitSetThroughGuard) {
  tt::GuardCondition guard;
  tt::WaitSet ws;
  ws.attach(guard, 42);
  {
    tt::ShutdownSignal sig(guard);
    EXPECT_FALSE(tt::ShutdownSignal::requested());
    EXPECT_THROW(tt::ShutdownSignal second(guard), tt::TransportError);
    ASSERT_EQ(std::raise(SIGINT), 0);  // handled: the process survives
    std::intptr_t tokens[2] = {0, 0};
    ASSERT_EQ(ws.wait(10s, tokens), 1);
    EXPECT_EQ(tokens[0], 42);
    EXPECT_TRUE(tt::ShutdownSignal::requested());
    EXPECT_TRUE(guard.triggered());
  }
  // Handler restored to gtest's/the default one.
  struct sigaction now {};
  ASSERT_EQ(sigaction(SIGINT, nullptr, &now), 0);
  EXPECT_EQ(now.sa_handler, SIG_DFL);

  ASSERT_TRUE(guard.reset().ok());
  EXPECT_EQ(ws.wait(0ns), 0);
}

TEST(Shutdown, RequestFromCodeTakesTheSamePath) {
  tt::GuardCondition guard;
  tt::WaitSet ws;
  ws.attach(guard);
  tt::ShutdownSignal sig(guard, {SIGUSR1});
  tt::ShutdownSignal::request();
  EXPECT_TRUE(tt::ShutdownSignal::requested());
  EXPECT_EQ(ws.wait(10s), 1);
}

}  // namespace
