// A hostile/broken participant for the integration tests: joins a run's
// domain and system id and publishes samples that must never be applied —
// non-finite values, unknown manipulator ids, ticks beyond the run — on
// the sensor, command and actuation topics, for a given time.
#include <chrono>
#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

#include <spdlog/sinks/stdout_color_sinks.h>

#include "teleop/process/common.hpp"
#include "teleop/process/topics.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Publishes invalid samples into a running system (test tool)."};
  teleop::process::CommonOptions opt;
  double seconds = 3.0;
  bool impersonate = false;
  int strength = -1;
  bool absurd_only = false;
  teleop::process::add_common_options(app, opt);
  app.add_option("--for", seconds, "how long to publish (s)");
  app.add_flag("--impersonate", impersonate,
               "realtime: follow the run's ticks and publish commands for the current tick under "
               "the coordinator's id, absurd (1e9 m/s^2) and plausible-but-wrong (±5 m/s^2)");
  app.add_option("--strength", strength, "ownership strength of the impersonating writer");
  app.add_flag("--absurd-only", absurd_only, "impersonate with absurd values only");
  if (const int rc = teleop::process::parse_command_line(app, argc, argv); rc >= 0) return rc;
  int rc = 0;
  auto ctx = teleop::process::make_context(opt, "inject_bad_samples", rc);
  if (!ctx) return rc;
  teleop::process::Topics topics(*ctx);
  // Into every manipulator's partition, where the control streams travel.
  std::vector<std::size_t> all(ctx->scenario.manipulators.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  const teleop::transport::Publisher pub = ctx->publisher_for(all);
  const teleop::transport::Subscriber sub = ctx->subscriber_for(all);
  teleop::transport::Writer<teleop::msg::SensorSample> sensor(pub, topics.sensor);
  teleop::transport::Writer<teleop::msg::AccelerationCommand> accel(pub, topics.accel);
  teleop::transport::Writer<teleop::msg::ActuationCommand> actuation(pub, topics.actuation);
  if (impersonate) {
    teleop::transport::Reader<teleop::msg::SensorSample> sensors(sub, topics.sensor);
    teleop::transport::Writer<teleop::msg::AccelerationCommand> strong(
        pub, topics.accel,
        strength >= 0 ? teleop::transport::qos::exclusive_ownership(topics.accel.qos(), strength)
                      : topics.accel.qos());
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    std::uint64_t sent = 0, tick = 0;
    teleop::msg::SensorSample s{};
    teleop::transport::SampleInfo info;
    while (std::chrono::steady_clock::now() < until) {
      while (sensors.take(s, info) > 0) {
        if (info.valid_data) tick = std::max<std::uint64_t>(tick, s.tick);
      }
      for (std::uint8_t m = 0; m < 2; ++m) {
        teleop::msg::AccelerationCommand a{};
        a.manipulator = m;
        a.tick = tick;
        a.coordinator_id = 1;  // the primary coordinator's id
        a.accel_m_s2 = (sent % 2) ? 1e9 : -1e9;
        (void)strong.write(a);
        ++sent;
        if (!absurd_only) {
          a.accel_m_s2 = (sent % 2) ? 5.0 : -5.0;
          (void)strong.write(a);
          ++sent;
        }
      }
      std::this_thread::sleep_for(std::chrono::microseconds(300));
    }
    ctx->log->info("published {} impersonating commands", sent);
    return 0;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  std::uint64_t sent = 0;
  std::int64_t stamp = 0;
  while (std::chrono::steady_clock::now() < end) {
    for (std::uint8_t m = 0; m < 2; ++m) {
      // Stamps far in the future would make by-source-timestamp readers drop
      // the real samples that follow; use a small, growing stamp instead.
      ++stamp;
      teleop::msg::AccelerationCommand a{};
      a.manipulator = m;
      a.tick = 1;
      a.accel_m_s2 = (sent % 2) ? nan : inf;
      (void)accel.write(a, stamp);
      a.accel_m_s2 = 1e3;
      a.manipulator = 7;  // no such manipulator
      (void)accel.write(a, stamp);
      a.manipulator = m;
      a.tick = std::numeric_limits<std::uint64_t>::max();  // beyond the run
      (void)accel.write(a, stamp);
      teleop::msg::SensorSample s{};
      s.manipulator = m;
      s.tick = 1;
      s.position_m = nan;
      (void)sensor.write(s, stamp);
      teleop::msg::ActuationCommand c{};
      c.manipulator = m;
      c.tick = 1;
      c.current_A = nan;
      (void)actuation.write(c, stamp);
      c.manipulator = 9;
      c.current_A = 1.0;
      (void)actuation.write(c, stamp);
      sent += 6;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ctx->log->info("published {} invalid samples", sent);
  return 0;
}
