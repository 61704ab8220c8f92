// A hostile/broken participant for the integration tests: joins a run's
// domain and system id and publishes samples that must never be applied —
// non-finite values, unknown manipulator ids, ticks beyond the run — on
// the sensor, command and actuation topics, for a given time.
#include <chrono>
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
  teleop::process::add_common_options(app, opt);
  app.add_option("--for", seconds, "how long to publish (s)");
  if (const int rc = teleop::process::parse_command_line(app, argc, argv); rc >= 0) return rc;
  int rc = 0;
  auto ctx = teleop::process::make_context(opt, "inject_bad_samples", rc);
  if (!ctx) return rc;
  teleop::process::Topics topics(*ctx);
  teleop::transport::Writer<teleop::msg::SensorSample> sensor(ctx->publisher, topics.sensor);
  teleop::transport::Writer<teleop::msg::AccelerationCommand> accel(ctx->publisher, topics.accel);
  teleop::transport::Writer<teleop::msg::ActuationCommand> actuation(ctx->publisher, topics.actuation);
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
