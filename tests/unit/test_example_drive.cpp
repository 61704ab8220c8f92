// The drive registry, and the example serial drive against its simulated
// device (step mode: the test decides how much simulated time passes, so
// nothing here depends on wall-clock timing except the reply timeouts).
#include "example_serial_drive.hpp"

#include <gtest/gtest.h>

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "register_example_drive.hpp"
#include "simulated_device.hpp"
#include "teleop/drive/drive.hpp"

using namespace teleop::drive;
using namespace teleop::drive::example;

namespace {

// A drive and its step-mode device on the two ends of a socketpair.
struct Bench {
  std::unique_ptr<SimulatedDevice> device;
  std::unique_ptr<ExampleSerialDrive> drive;
};

// The reply timeout is generous: the device answers at once unless a test
// withholds the reply, and a loaded machine must not make a test fail.
Bench make_bench(SimulatedDeviceParams device, ExampleSerialConfig serial = {}, bool start = true) {
  int ends[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, ends) != 0) {
    throw std::runtime_error(std::string("socketpair: ") + std::strerror(errno));
  }
  device.step_mode = true;
  serial.fd = ends[0];
  if (serial.reply_timeout_s == 0.0) {
    serial.period_s = 10.0;
    serial.reply_timeout_s = 2.0;
  }
  Bench b;
  b.device = std::make_unique<SimulatedDevice>(ends[1], device);
  b.drive = std::make_unique<ExampleSerialDrive>(serial);
  if (start) b.drive->start();
  return b;
}

Command active(double current_A) { return {current_A, Mode::active}; }

template <typename Fn>
std::string message_of(Fn&& fn) {
  try {
    fn();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// A name no earlier test (or repetition, --gtest_repeat) has registered.
std::string fresh(const std::string& stem) {
  static int n = 0;
  return stem + "_" + std::to_string(++n);
}

void ensure_example_registered() {
  static std::once_flag once;
  std::call_once(once, [] { register_example_drive(); });
}

}  // namespace

// ---------------------------------------------------------------- interface

TEST(DriveText, ModesAndFaultsAreNamed) {
  EXPECT_STREQ(to_string(Mode::active), "active");
  EXPECT_STREQ(to_string(Mode::brake), "brake");
  EXPECT_STREQ(to_string(Mode::off), "off");
  EXPECT_EQ(describe_faults(0), "none");
  EXPECT_EQ(describe_faults(fault_communication | fault_encoder), "communication, encoder");
  EXPECT_EQ(describe_faults(fault_undervoltage | fault_device), "undervoltage, device");
  EXPECT_EQ(describe_faults(fault_overcurrent | (1u << 7)), "overcurrent, bit 7");
}

// ---------------------------------------------------------------- registry

TEST(DriveRegistry, MakesARegisteredDriveWithTheSpec) {
  struct Fake final : Drive {
    explicit Fake(double limit) : limit_A(limit) {}
    void start() override {}
    Reading read() noexcept override { return {limit_A, 0.0, 0}; }
    void write(const Command&) noexcept override {}
    void stop() noexcept override {}
    double limit_A;
  };
  const std::string name = fresh("test_fake");
  register_drive(name,
                 [](const DriveSpec& s) { return std::make_unique<Fake>(s.current_limit_A); });
  EXPECT_TRUE(has_drive(name));
  DriveSpec spec;
  spec.current_limit_A = 4.5;
  const auto drive = make_drive(name, spec);
  ASSERT_NE(drive, nullptr);
  EXPECT_EQ(drive->read().position_m, 4.5);
}

TEST(DriveRegistry, AnUnknownNameIsRefusedListingTheKnownOnes) {
  ensure_example_registered();
  EXPECT_FALSE(has_drive("nosuch"));
  const std::string m = message_of([] { make_drive("nosuch", DriveSpec{}); });
  EXPECT_TRUE(contains(m, "'nosuch'")) << m;
  EXPECT_TRUE(contains(m, "example")) << m;
  EXPECT_TRUE(contains(m, "dds, local")) << m;
  EXPECT_THROW(make_drive("nosuch", DriveSpec{}), std::invalid_argument);
}

TEST(DriveRegistry, ANameIsRegisteredOnce) {
  const Factory f = [](const DriveSpec&) { return std::unique_ptr<Drive>(); };
  const std::string name = fresh("test_twice");
  register_drive(name, f);
  const std::string m = message_of([&] { register_drive(name, f); });
  EXPECT_TRUE(contains(m, "'" + name + "' is already registered")) << m;
  EXPECT_THROW(register_drive(name, f), std::invalid_argument);
}

TEST(DriveRegistry, TheStockNamesAreReserved) {
  const Factory f = [](const DriveSpec&) { return std::unique_ptr<Drive>(); };
  for (const char* name : {"dds", "local"}) {
    EXPECT_THROW(register_drive(name, f), std::invalid_argument) << name;
    EXPECT_TRUE(contains(message_of([&] { register_drive(name, f); }), "reserved")) << name;
    EXPECT_FALSE(has_drive(name));
  }
  EXPECT_THROW(register_drive("", f), std::invalid_argument);
  EXPECT_THROW(register_drive("test_no_factory", Factory{}), std::invalid_argument);
  EXPECT_FALSE(has_drive("test_no_factory"));
}

TEST(DriveRegistry, AFactoryReturningNoDriveIsAnError) {
  const std::string name = fresh("test_null");
  register_drive(name, [](const DriveSpec&) { return std::unique_ptr<Drive>(); });
  EXPECT_THROW(make_drive(name, DriveSpec{}), std::runtime_error);
}

TEST(DriveRegistry, TheNamesAreListedSorted) {
  const Factory f = [](const DriveSpec&) { return std::unique_ptr<Drive>(); };
  const std::string zz = fresh("test_zz"), aa = fresh("test_aa");
  register_drive(zz, f);
  register_drive(aa, f);
  const std::vector<std::string> names = registered_drives();
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
  EXPECT_NE(std::find(names.begin(), names.end(), zz), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), aa), names.end());
}

// ---------------------------------------------------------------- protocol

TEST(ExampleProtocol, Crc16CcittMatchesItsCheckValue) {
  const char* check = "123456789";
  EXPECT_EQ(protocol::crc16_ccitt(reinterpret_cast<const std::uint8_t*>(check), 9), 0x29B1);
  EXPECT_EQ(protocol::crc16_ccitt(nullptr, 0), 0xFFFF);
}

TEST(ExampleProtocol, ACommandFrameRoundTripsWithItsDocumentedLayout) {
  const protocol::CommandFrame sent{200, static_cast<std::uint8_t>(Mode::active), -123456};
  std::array<std::uint8_t, protocol::command_size> bytes{};
  protocol::encode(sent, bytes);
  // sync, sequence, mode, −123456 = 0xFFFE1DC0 little-endian, CRC little-endian
  EXPECT_EQ(bytes[0], 0xA5);
  EXPECT_EQ(bytes[1], 200);
  EXPECT_EQ(bytes[2], 0);
  EXPECT_EQ(bytes[3], 0xC0);
  EXPECT_EQ(bytes[4], 0x1D);
  EXPECT_EQ(bytes[5], 0xFE);
  EXPECT_EQ(bytes[6], 0xFF);
  const std::uint16_t crc = protocol::crc16_ccitt(bytes.data(), 7);
  EXPECT_EQ(bytes[7], crc & 0xFF);
  EXPECT_EQ(bytes[8], crc >> 8);
  protocol::CommandFrame got;
  ASSERT_EQ(protocol::decode(bytes.data(), bytes.size(), got), protocol::Decode::ok);
  EXPECT_EQ(got.sequence, sent.sequence);
  EXPECT_EQ(got.mode, sent.mode);
  EXPECT_EQ(got.current_mA, sent.current_mA);
}

TEST(ExampleProtocol, AReplyFrameRoundTrips) {
  const protocol::ReplyFrame sent{7, protocol::status_watchdog | fault_encoder,
                                  std::numeric_limits<std::int32_t>::min(), 2147483647};
  std::array<std::uint8_t, protocol::reply_size> bytes{};
  protocol::encode(sent, bytes);
  EXPECT_EQ(bytes[0], 0x5A);
  protocol::ReplyFrame got;
  ASSERT_EQ(protocol::decode(bytes.data(), bytes.size(), got), protocol::Decode::ok);
  EXPECT_EQ(got.sequence, sent.sequence);
  EXPECT_EQ(got.status, sent.status);
  EXPECT_EQ(got.counts, sent.counts);
  EXPECT_EQ(got.current_mA, sent.current_mA);
}

TEST(ExampleProtocol, EverySingleBitErrorAndAShortFrameAreDetected) {
  std::array<std::uint8_t, protocol::reply_size> bytes{};
  protocol::encode(protocol::ReplyFrame{3, 0, 123456, -1500}, bytes);
  protocol::ReplyFrame got;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      auto flipped = bytes;
      flipped[i] = static_cast<std::uint8_t>(flipped[i] ^ (1u << bit));
      const protocol::Decode d = protocol::decode(flipped.data(), flipped.size(), got);
      EXPECT_EQ(d, i == 0 ? protocol::Decode::bad_sync : protocol::Decode::bad_crc)
          << i << ":" << bit;
    }
  }
  EXPECT_EQ(protocol::decode(bytes.data(), bytes.size() - 1, got), protocol::Decode::short_frame);
}

TEST(ExampleProtocol, StatusBitsMapToFaults) {
  EXPECT_EQ(protocol::faults_from_status(0), 0u);
  EXPECT_EQ(protocol::faults_from_status(fault_encoder | fault_overtemperature),
            fault_encoder | fault_overtemperature);
  EXPECT_EQ(protocol::faults_from_status(protocol::status_watchdog), fault_device);
  EXPECT_EQ(protocol::faults_from_status(protocol::status_bad_mode | fault_overcurrent),
            fault_device | fault_overcurrent);
  EXPECT_EQ(protocol::faults_from_status(1u), fault_device);  // bit 0 is not the device's to set
}

// ---------------------------------------------------------------- drive and device

TEST(ExampleSerialDrive, PositionIsTheCountsOverCountsPerMetre) {
  // counts = ⌊x · counts_per_m⌋: 12.3456 → 12 and −12.3456 → −13 counts.
  for (const double x : {0.0123456, -0.0123456}) {
    SimulatedDeviceParams p;
    p.counts_per_m = 1000.0;
    p.initial_position_m = x;
    ExampleSerialConfig c;
    c.counts_per_m = 1000.0;
    Bench b = make_bench(p, c);
    const Reading r = b.drive->read();
    EXPECT_EQ(r.faults, 0u);
    EXPECT_EQ(r.position_m, (x > 0 ? 12.0 : -13.0) / 1000.0) << x;
    EXPECT_EQ(b.device->state().counts, x > 0 ? 12 : -13);
  }
}

TEST(ExampleSerialDrive, AConstantCurrentGivesTheClosedFormMotion) {
  // No friction: x = ½ (K_t i / m) t², v = (K_t i / m) t. The device's state
  // is exact to rounding (1e-15 m); the reading is within one count below it.
  SimulatedDeviceParams p;
  p.mass_kg = 2.0;
  p.kt_N_per_A = 0.5;
  p.watchdog_s = 10.0;
  ExampleSerialConfig c;
  c.current_limit_A = 5.0;
  Bench b = make_bench(p, c);
  const double i = 1.5, a = p.kt_N_per_A * i / p.mass_kg, t = 0.1;
  b.drive->write(active(i));
  for (int k = 0; k < 100; ++k) b.device->advance(t / 100);
  const SimulatedDeviceState s = b.device->state();
  EXPECT_NEAR(s.position_m, 0.5 * a * t * t, 1e-15);
  EXPECT_NEAR(s.velocity_m_s, a * t, 1e-15);
  b.drive->write(active(i));
  const Reading r = b.drive->read();
  EXPECT_EQ(r.faults, 0u);
  EXPECT_LE(r.position_m, 0.5 * a * t * t + 1e-15);
  EXPECT_GT(r.position_m, 0.5 * a * t * t - 1.0 / p.counts_per_m);
  EXPECT_EQ(r.applied_current_A, 1.5);
}

TEST(ExampleSerialDrive, ViscousMotionIsTheExponentialClosedForm) {
  // m ẍ = F − c ẋ from rest: x = (F/c) t − (F/c)(m/c)(1 − e^{−ct/m}).
  SimulatedDeviceParams p;
  p.mass_kg = 0.5;
  p.kt_N_per_A = 2.0;
  p.viscous_Ns_per_m = 3.0;
  p.watchdog_s = 10.0;
  Bench b = make_bench(p);
  const double force = 2.0 * 0.8, tau = p.mass_kg / p.viscous_Ns_per_m, t = 0.4;
  const double vinf = force / p.viscous_Ns_per_m;
  b.drive->write(active(0.8));
  for (int k = 0; k < 40; ++k) b.device->advance(t / 40);
  const SimulatedDeviceState s = b.device->state();
  EXPECT_NEAR(s.position_m, vinf * t - vinf * tau * (1.0 - std::exp(-t / tau)), 1e-14);
  EXPECT_NEAR(s.velocity_m_s, vinf * (1.0 - std::exp(-t / tau)), 1e-14);
}

TEST(ExampleSerialDrive, CommandsAreClampedAndANonFiniteCurrentIsZero) {
  SimulatedDeviceParams p;
  p.current_limit_A = 2.0;
  ExampleSerialConfig c;
  c.current_limit_A = 1.25;
  Bench b = make_bench(p, c);
  b.drive->write(active(50.0));
  EXPECT_EQ(b.device->state().current_A, 1.25);  // the drive's limit
  b.drive->write(active(-50.0));
  EXPECT_EQ(b.device->state().current_A, -1.25);
  b.drive->write(active(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_EQ(b.device->state().current_A, 0.0);
  b.drive->write(active(0.4));
  b.drive->write(active(0.4));
  EXPECT_EQ(b.drive->read().applied_current_A, 0.4);
}

TEST(ExampleSerialDrive, TheDevicesOwnLimitHoldsToo) {
  SimulatedDeviceParams p;
  p.current_limit_A = 0.5;
  ExampleSerialConfig c;
  c.current_limit_A = 3.0;
  Bench b = make_bench(p, c);
  b.drive->write(active(2.0));
  EXPECT_EQ(b.device->state().current_A, 0.5);
}

TEST(ExampleSerialDrive, ANoReplyTimesOutAsACommunicationFault) {
  // The only wall-clock test: the device withholds one reply; write() waits
  // its timeout (50 ms) and no longer than a generous bound.
  SimulatedDeviceParams p;
  ExampleSerialConfig c;
  c.period_s = 0.5;
  c.reply_timeout_s = 0.05;
  Bench b = make_bench(p, c);
  ASSERT_EQ(b.drive->read().faults, 0u);
  b.device->inject_next_reply(ReplyFault::silent);
  const auto t0 = std::chrono::steady_clock::now();
  b.drive->write(active(0.1));
  const double waited_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(waited_s, 0.05);
  EXPECT_LT(waited_s, 2.0);
  EXPECT_EQ(b.drive->read().faults, static_cast<std::uint32_t>(fault_communication));
  EXPECT_EQ(b.drive->stats().timeouts, 1u);
  b.drive->write(active(0.1));  // the next transfer recovers
  EXPECT_EQ(b.drive->read().faults, 0u);
  EXPECT_EQ(b.drive->stats().replies, 2u);  // start's and this one
}

TEST(ExampleSerialDrive, AHalfReplyIsAShortFrame) {
  SimulatedDeviceParams p;
  ExampleSerialConfig c;
  c.period_s = 0.5;
  c.reply_timeout_s = 0.05;
  Bench b = make_bench(p, c);
  b.device->inject_next_reply(ReplyFault::short_frame);
  b.drive->write(active(0.1));
  EXPECT_EQ(b.drive->read().faults, static_cast<std::uint32_t>(fault_communication));
  EXPECT_EQ(b.drive->stats().short_frames, 1u);
  EXPECT_EQ(b.drive->stats().timeouts, 0u);
  b.drive->write(active(0.1));
  EXPECT_EQ(b.drive->read().faults, 0u);
}

TEST(ExampleSerialDrive, ACorruptReplyIsACommunicationFault) {
  Bench b = make_bench({});
  b.drive->write(active(0.2));
  const double before_m = b.drive->read().position_m;
  b.device->inject_next_reply(ReplyFault::bad_crc);
  b.drive->write(active(0.2));
  const Reading r = b.drive->read();
  EXPECT_EQ(r.faults, static_cast<std::uint32_t>(fault_communication));
  EXPECT_EQ(r.position_m, before_m);  // the newest valid reply's
  EXPECT_EQ(b.drive->stats().bad_crc, 1u);
  b.device->inject_next_reply(ReplyFault::wrong_sequence);
  b.drive->write(active(0.2));
  EXPECT_EQ(b.drive->read().faults, static_cast<std::uint32_t>(fault_communication));
  EXPECT_EQ(b.drive->stats().wrong_sequence, 1u);
  b.drive->write(active(0.2));
  EXPECT_EQ(b.drive->read().faults, 0u);
  EXPECT_EQ(b.drive->stats().timeouts, 0u);
}

TEST(ExampleSerialDrive, DeviceFaultsPassThroughTheStatusWord) {
  Bench b = make_bench({});
  b.device->set_status(fault_encoder | fault_undervoltage);
  b.drive->write(active(0.0));
  EXPECT_EQ(b.drive->read().faults, fault_encoder | fault_undervoltage);
  b.device->set_status(1u << 20);  // a bit of the device's own
  b.drive->write(active(0.0));
  EXPECT_EQ(b.drive->read().faults, static_cast<std::uint32_t>(fault_device));
}

TEST(ExampleSerialDrive, StartChecksTheDeviceAnswersFaultFree) {
  // Nobody on the other end: start() throws naming the timeout.
  int ends[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, ends), 0);
  UniqueFd silent_end(ends[1]);
  ExampleSerialConfig c;
  c.fd = ends[0];
  c.start_timeout_s = 0.05;
  ExampleSerialDrive drive(c);
  const std::string m = message_of([&] { drive.start(); });
  EXPECT_TRUE(contains(m, "no valid reply")) << m;
  EXPECT_TRUE(contains(m, "timeout")) << m;
  EXPECT_THROW(drive.start(), std::runtime_error);
  // A device reporting a fault at start.
  Bench b = make_bench({}, {}, false);
  b.device->set_status(fault_overtemperature);
  const std::string f = message_of([&] { b.drive->start(); });
  EXPECT_TRUE(contains(f, "overtemperature")) << f;
}

TEST(SimulatedDevice, ACorruptCommandIsDroppedAndTheNextFrameFound) {
  // The node's end by hand: two stray bytes, a command with a bad CRC and a
  // good one in one write; only the good one is applied and answered.
  int ends[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, ends), 0);
  UniqueFd node(ends[0]);
  SimulatedDeviceParams p;
  p.step_mode = true;
  SimulatedDevice device(ends[1], p);
  std::array<std::uint8_t, protocol::command_size> bad{}, good{};
  protocol::encode(protocol::CommandFrame{1, 0, 700}, bad);
  bad[8] ^= 0x01;
  protocol::encode(protocol::CommandFrame{2, 0, 300}, good);
  std::vector<std::uint8_t> bytes = {0x00, 0x11};
  bytes.insert(bytes.end(), bad.begin(), bad.end());
  bytes.insert(bytes.end(), good.begin(), good.end());
  ASSERT_EQ(::write(node.get(), bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  std::array<std::uint8_t, protocol::reply_size> in{};
  std::size_t got = 0;
  while (got < in.size()) {
    pollfd pfd{node.get(), POLLIN, 0};
    ASSERT_EQ(::poll(&pfd, 1, 5000), 1) << "no reply within 5 s";
    const ssize_t k = ::read(node.get(), in.data() + got, in.size() - got);
    ASSERT_GT(k, 0);
    got += static_cast<std::size_t>(k);
  }
  protocol::ReplyFrame reply;
  ASSERT_EQ(protocol::decode(in.data(), in.size(), reply), protocol::Decode::ok);
  EXPECT_EQ(reply.sequence, 2);
  const SimulatedDeviceState s = device.state();
  EXPECT_EQ(s.current_A, 0.3);
  EXPECT_EQ(s.counters.commands, 1u);
  EXPECT_GE(s.counters.bad_frames, 1u);  // a 0xA5 inside the bad frame may count as another
  EXPECT_GE(s.counters.garbage_bytes, 2u);
}

TEST(ExampleSerialDrive, TheDeviceWatchdogCutsTheCurrentUntilABrake) {
  // 1 A on 1 kg (1 m/s²) for the 50 ms watchdog, then braked (c = 20 Ns/m):
  //   x = ½·1·0.05² + 0.05·(1 − e^{−20·0.05})/20 after 0.1 s.
  SimulatedDeviceParams p;
  p.watchdog_s = 0.05;
  p.brake_damping_Ns_per_m = 20.0;
  Bench b = make_bench(p);
  b.drive->write(active(1.0));
  b.device->advance(0.1);
  SimulatedDeviceState s = b.device->state();
  EXPECT_TRUE(s.watchdog_tripped);
  EXPECT_EQ(s.mode, Mode::brake);
  EXPECT_EQ(s.current_A, 0.0);
  EXPECT_NEAR(s.position_m, 0.5 * 0.05 * 0.05 + 0.05 * (1.0 - std::exp(-1.0)) / 20.0, 1e-15);
  EXPECT_NEAR(s.velocity_m_s, 0.05 * std::exp(-1.0), 1e-15);
  // Latched: an active command is not applied and the reading says why.
  b.drive->write(active(1.0));
  EXPECT_EQ(b.drive->read().faults, static_cast<std::uint32_t>(fault_device));
  EXPECT_EQ(b.device->state().current_A, 0.0);
  // A brake command clears it; then the current is applied again.
  b.drive->write({0.0, Mode::brake});
  EXPECT_EQ(b.drive->read().faults, 0u);
  b.drive->write(active(1.0));
  EXPECT_EQ(b.device->state().current_A, 1.0);
  EXPECT_FALSE(b.device->state().watchdog_tripped);
}

TEST(ExampleSerialDrive, StopBrakesAndMayBeCalledAgain) {
  // Braking from v₀ with no current: v = v₀ e^{−c t/m}.
  SimulatedDeviceParams p;
  p.initial_velocity_m_s = 0.2;
  p.mass_kg = 2.0;
  p.brake_damping_Ns_per_m = 8.0;
  p.watchdog_s = 10.0;
  Bench b = make_bench(p);
  b.drive->write(active(0.7));
  b.drive->stop();
  SimulatedDeviceState s = b.device->state();
  EXPECT_EQ(s.mode, Mode::brake);
  EXPECT_EQ(s.current_A, 0.0);
  b.device->advance(0.25);
  EXPECT_NEAR(b.device->state().velocity_m_s, 0.2 * std::exp(-8.0 * 0.25 / 2.0), 1e-15);
  const std::uint64_t commands = b.device->state().counters.commands;
  b.drive->stop();
  EXPECT_EQ(b.device->state().counters.commands, commands + 1);
  EXPECT_EQ(b.device->state().mode, Mode::brake);
  // Before start() there is nothing to stop.
  Bench idle = make_bench({}, {}, false);
  idle.drive->stop();
  EXPECT_EQ(idle.device->state().counters.commands, 0u);
}

TEST(ExampleSerialDrive, ReadAndWriteAllocateNothing) {
  SimulatedDeviceParams p;
  p.watchdog_s = 100.0;
  Bench b = make_bench(p);
  std::uint32_t faults = 0;
  const long n = teleop::test::allocations_during([&] {
    for (int k = 0; k < 1000; ++k) {
      faults |= b.drive->read().faults;
      b.drive->write(active(0.001 * (k % 100)));
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_EQ(faults, 0u);
  EXPECT_EQ(b.drive->stats().replies, 1001u);
}

TEST(ExampleSerialDrive, TheConstructorNamesTheBadField) {
  ExampleSerialConfig c;
  c.fd = -1;
  c.device = "/dev/ttyUSB0";
  c.counts_per_m = 0.0;
  EXPECT_TRUE(contains(message_of([&] { ExampleSerialDrive d(c); }), "counts_per_m"));
  c.counts_per_m = 1e6;
  c.reply_timeout_s = 0.002;  // ≥ the 1 ms period
  EXPECT_TRUE(contains(message_of([&] { ExampleSerialDrive d(c); }), "reply_timeout_s"));
  c.reply_timeout_s = 0.0;  // 200 µs < 250 µs on the wire at 1 Mbaud
  EXPECT_TRUE(contains(message_of([&] { ExampleSerialDrive d(c); }), "wire time"));
  c.baud = 2000000;
  EXPECT_NO_THROW(ExampleSerialDrive{c});
  c.baud = 12345;
  EXPECT_TRUE(contains(message_of([&] { ExampleSerialDrive d(c); }), "baud"));
  c.device.clear();
  EXPECT_TRUE(contains(message_of([&] { ExampleSerialDrive d(c); }), "device"));
  EXPECT_THROW(ExampleSerialDrive{c}, std::invalid_argument);
}

// ---------------------------------------------------------------- "example" in the registry

TEST(ExampleDriveArgs, TheDefaultsAreTheSimulatedDevice) {
  DriveSpec spec;
  spec.period_s = 0.002;
  spec.kt_N_per_A = 3.0;
  spec.current_limit_A = 4.0;
  const ExampleDriveArgs a = parse_example_drive_args(spec);
  EXPECT_TRUE(a.simulated);
  EXPECT_EQ(a.serial.counts_per_m, 1e6);
  EXPECT_EQ(a.serial.period_s, 0.002);
  EXPECT_EQ(a.serial.current_limit_A, 4.0);
  EXPECT_EQ(a.device.mass_kg, 1.0);
  EXPECT_EQ(a.device.kt_N_per_A, 3.0);
  EXPECT_EQ(a.device.current_limit_A, 4.0);
  spec.args = {"device=/dev/ttyS3", "baud=2000000", "counts_per_m=4096", "timeout_s=0.0005"};
  const ExampleDriveArgs t = parse_example_drive_args(spec);
  EXPECT_FALSE(t.simulated);
  EXPECT_EQ(t.serial.device, "/dev/ttyS3");
  EXPECT_EQ(t.serial.baud, 2000000);
  EXPECT_EQ(t.serial.counts_per_m, 4096.0);
  EXPECT_EQ(t.serial.reply_timeout_s, 0.0005);
}

TEST(ExampleDriveArgs, UnknownOrMalformedArgsAreRefusedNamingTheArg) {
  const auto refusal = [](std::vector<std::string> args) {
    DriveSpec spec;
    spec.current_limit_A = 1.0;
    spec.args = std::move(args);
    return message_of([&] { parse_example_drive_args(spec); });
  };
  std::string m = refusal({"speed=3"});
  EXPECT_TRUE(contains(m, "'speed=3'") && contains(m, "known: device, baud")) << m;
  m = refusal({"baud"});
  EXPECT_TRUE(contains(m, "'baud'") && contains(m, "key=value")) << m;
  m = refusal({"device=/dev/ttyUSB0", "baud=fast"});
  EXPECT_TRUE(contains(m, "'baud=fast'") && contains(m, "termios rate")) << m;
  m = refusal({"mass_kg=-1"});
  EXPECT_TRUE(contains(m, "'mass_kg=-1'") && contains(m, "positive")) << m;
  m = refusal({"counts_per_m=1e6x"});
  EXPECT_TRUE(contains(m, "'counts_per_m=1e6x'")) << m;
  m = refusal({"device=/dev/ttyUSB0", "mass_kg=2"});
  EXPECT_TRUE(contains(m, "'mass_kg=2'") && contains(m, "device=sim only")) << m;
  m = refusal({"baud=115200"});
  EXPECT_TRUE(contains(m, "'baud=115200'") && contains(m, "tty device only")) << m;
  m = refusal({"watchdog_s=1", "watchdog_s=2"});
  EXPECT_TRUE(contains(m, "given twice")) << m;
  m = refusal({"device="});
  EXPECT_TRUE(contains(m, "'device='")) << m;
  DriveSpec spec;
  spec.args = {"x=1"};
  EXPECT_THROW(parse_example_drive_args(spec), std::invalid_argument);
}

TEST(ExampleDriveArgs, TheRegisteredSimulatedDriveRunsInRealTime) {
  // device=sim: a SimulatedDevice in real-time mode behind a socketpair.
  // Generous timeouts: only that the loop closes is checked.
  ensure_example_registered();
  DriveSpec spec;
  spec.period_s = 2.0;
  spec.kt_N_per_A = 2.0;
  spec.current_limit_A = 3.0;
  spec.args = {"device=sim", "mass_kg=2", "timeout_s=1", "watchdog_s=100", "position_m=0.25"};
  const std::unique_ptr<Drive> drive = make_drive("example", spec);
  drive->start();
  Reading r = drive->read();
  EXPECT_EQ(r.faults, 0u);
  EXPECT_NEAR(r.position_m, 0.25, 1e-6);
  drive->write(active(1.0));
  drive->write(active(1.0));
  r = drive->read();
  EXPECT_EQ(r.faults, 0u);
  EXPECT_EQ(r.applied_current_A, 1.0);
  EXPECT_GE(r.position_m, 0.25 - 1e-6);
  drive->stop();
  drive->stop();
}
