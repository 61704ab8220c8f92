// What every process of the distributed system shares: the command line,
// the DDS participant for its system id, clocks, sample validation and the
// end-of-run report.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <spdlog/logger.h>

#include "teleop/scenario/scenario.hpp"
#include "teleop/process/wire.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::process {

enum class Mode { lockstep, realtime };
const char* to_string(Mode mode) noexcept;

// Heartbeat roles (Heartbeat.role on the wire).
enum class Role : std::uint8_t {
  plant_sim = 1,
  master_node = 2,
  slave_node = 3,
  coordinator = 4,
  recorder = 5,
};
const char* to_string(Role role) noexcept;

// Heartbeat states (Heartbeat.state on the wire).
enum class PeerState : std::uint8_t { starting = 0, ready = 1, running = 2, done = 3, failed = 4 };

struct CommonOptions {
  std::string scenario_path;
  Mode mode = Mode::lockstep;
  std::uint32_t domain = 0;
  std::string system_id = "default";
  std::string dds_config;  // Cyclone XML file; empty: CYCLONEDDS_URI / defaults
  // DDS Security: the directory make-pki.sh wrote (empty: security off) and
  // the identity whose certificate and permissions to use (make_context
  // sets it to the process name when empty).
  std::string security_dir;
  std::string identity;
  std::string log_level = "info";
  double duration_s = 0.0;  // 0: the scenario's duration
  // --link KEY=VALUE,... and --delay-compensation over the scenario's
  // (scenario::apply_link_options; empty: not given).
  std::string link_spec;
  std::string delay_compensation;
  std::string report_path;  // JSON report written at exit
  double startup_timeout_s = 30.0;
  double stall_timeout_s = 10.0;  // lockstep: no progress for this long is a failure
  bool expect_recorder = false;
  // Realtime mode: SCHED_FIFO priority for the process (and the DDS threads
  // it creates, which inherit it); 0 keeps the normal scheduler.
  int rt_priority = 40;
  // The CPU wake-up latency (µs) this process asks the kernel for while it
  // runs (/dev/cpu_dma_latency); -1 leaves the idle states alone.
  int idle_latency_us = -1;
};

// Adds the options every process takes: the shared ones (add_shared_options)
// and --dds-config, --report, --stall-timeout, --expect-recorder.
void add_common_options(CLI::App& app, CommonOptions& options);

// Parses argv with CLI11; returns -1 to go on, or the exit code to return
// (0 for --help, 2 for bad arguments).
int parse_command_line(CLI::App& app, int argc, char** argv);

// The participant's Cyclone configuration: --dds-config, and with
// --security the security fragment of options.identity (before it).
std::optional<std::string> participant_config(const CommonOptions& options);

// Everything a process loop needs, built once at start-up (throws on any
// setup error: the scenario, the DDS config, the partition).
struct Context {
  CommonOptions options;
  scenario::Scenario scenario;
  std::uint64_t ticks = 0;
  std::int64_t period_ns = 0;
  std::shared_ptr<spdlog::logger> log;
  transport::Participant participant;
  transport::Publisher publisher;
  transport::Subscriber subscriber;

  Context(CommonOptions opts, scenario::Scenario s, std::shared_ptr<spdlog::logger> logger);
  // Simulated source timestamp of tick k (lockstep writers stamp with it:
  // monotone per instance and identical in every run).
  std::int64_t tick_stamp_ns(std::uint64_t tick) const noexcept {
    return static_cast<std::int64_t>(tick) * period_ns;
  }
  // The control streams addressed to one manipulator (sensor samples,
  // acceleration commands, actuations) travel in that manipulator's
  // partition, teleop.<id>.m<i>, so that each reaches only the processes
  // that handle it: with one site per machine, nothing of one site's tick
  // crosses to the other but the state and the command. A publisher or
  // subscriber for the given manipulators (scenario indices).
  transport::Publisher publisher_for(const std::vector<std::size_t>& manipulators) const;
  transport::Subscriber subscriber_for(const std::vector<std::size_t>& manipulators) const;
};

// Loads the scenario (ScenarioError → exit 2 with its one-line message) and
// builds the Context; logs and returns nullptr on failure, with exit_code set.
// Asks the kernel to keep CPU wake-up latency at most `microseconds` for the
// rest of the process (a PM QoS request, /dev/cpu_dma_latency); warns when it
// cannot. Every process does this in make_context (--idle-latency-us).
void hold_idle_latency(int microseconds, spdlog::logger& log);

// Realtime mode with --rt-priority > 0: SCHED_FIFO at that priority for
// the process and every thread it starts from now on (call it before the
// participants exist), and memory locked; warns when it cannot. make_context
// does this.
void enter_realtime_scheduling(const CommonOptions& options, spdlog::logger& log);

std::unique_ptr<Context> make_context(const CommonOptions& options, const std::string& process_name,
                                      int& exit_code);

std::int64_t monotonic_ns() noexcept;
// Sleeps until the CLOCK_MONOTONIC instant (absolute, no drift).
void sleep_until_ns(std::int64_t deadline_ns) noexcept;

// Peak resident set size of this process (VmHWM), KiB; 0 if unknown.
long peak_rss_kib() noexcept;

// Writes the report (if a path was given) atomically and logs RSS.
void write_report(const Context& ctx, const std::string& process_name, nlohmann::json report);

}  // namespace teleop::process

namespace teleop::process {

// The whole main of a process: CLI (common options plus `add_options`),
// scenario, Context, SIGINT/SIGTERM handling, and `run`, with exceptions
// turned into a logged one-line error and an exit code.
// 256 KiB default stacks for the threads started from now on (DDS's, the
// shutdown watcher): in realtime memory is locked, and stacks count in full.
// process_main does this first.
void use_small_thread_stacks() noexcept;

int process_main(int argc, char** argv, const std::string& name, const std::string& description,
                 const std::function<void(CLI::App&)>& add_options,
                 const std::function<int(Context&)>& run);

}  // namespace teleop::process

namespace teleop::process {

// The highest DDS domain id (Cyclone's port mapping).
inline constexpr std::uint32_t kMaxDomain = 230;

// The options the launcher shares with the processes and hands on to them,
// with the processes' checks: scenario positional, --mode, --domain,
// --system-id, --security, --log-level, --duration, --startup-timeout,
// --rt-priority, --idle-latency-us.
void add_shared_options(CLI::App& app, CommonOptions& options);

// Why `system_id` cannot name a system, empty when it can: 1..64 letters,
// digits, '_' or '-', so that the partition teleop.<id> is neither a
// wildcard pattern nor another system's partition.
std::string system_id_error(const std::string& system_id);

// The checks of the shared options that need the scenario too, and the
// option checks again for options that did not come from a command line:
// --system-id, --domain, --duration at least one period, a node beside the
// coordinator in realtime with a link; and what the processes cannot run
// (scenario::check_distributed: an inner period). Throws
// std::invalid_argument with a one-line message naming the option or the
// key.
void validate_common_options(const CommonOptions& options, const scenario::Scenario& scenario);

// Makes parse_command_line print a bad command line as one line,
// "<program>: <what is wrong> (--help lists the options)".
void one_line_parse_errors(CLI::App& app);

}  // namespace teleop::process
