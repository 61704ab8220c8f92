// teleop_link: the network link between the two sites of a scenario with a
// `link:`, as a bridge between two DDS domains (process/link_process.hpp;
// the model side, process/link_bridge.hpp). Parses, checks, wires, runs.
#include <atomic>
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "teleop/launch/cli.hpp"
#include "teleop/process/link_bridge.hpp"
#include "teleop/process/link_process.hpp"
#include "teleop/scenario/link_ends.hpp"
#include "teleop/transport/shutdown.hpp"

namespace launch = teleop::launch;
namespace tp = teleop::process;
namespace scenario = teleop::scenario;

namespace {

constexpr const char* kDescription =
    "The network link between the two sites of a scenario with a link (docs/scenarios.md, \"The\n"
    "link\"), as a bridge between two DDS domains: --domain is site A's (function_coordinator,\n"
    "the nodes beside it, their plant_sim, teleop_record), --remote-domain site B's (the far\n"
    "nodes and their plant_sim). What crosses:\n"
    "  B -> A  each far manipulator's ManipulatorState, through the link's model (states);\n"
    "  A -> B  each far manipulator's AccelerationCommand, through the model (commands);\n"
    "  both    every Heartbeat, unchanged (startup barrier, watchdogs, clock offsets);\n"
    "  B -> A  PlantTruth, at once and unchanged: the recording channel to teleop_record, the\n"
    "          observer's and not the system's, so the model never touches it (reliable\n"
    "          keep-all, the recording QoS).\n"
    "States and commands of a manipulator beside the coordinator are not the link's:\n"
    "counted, never forwarded. Lockstep: deliveries by ticks, exactly those of teleop_sim\n"
    "(each tick's sample pushed into the link's queue and one sample per tick written out,\n"
    "re-stamped with the tick it is delivered for, link.delivered false when none arrived);\n"
    "heartbeats at once. Realtime: each sample held for its fate's delay on CLOCK_MONOTONIC\n"
    "(heartbeats too, as streams of their own), lost ones dropped, ones overtaken by a newer\n"
    "one dropped as late. Runs until Ctrl-C (exit 130), or until every process it heard from\n"
    "has ended and nothing crossed for 1 s (exit 0); exits 1 when a site sends no heartbeat\n"
    "within --startup-timeout. The bridge announces no heartbeat of its own: it is the link,\n"
    "not a process of the system.";

struct Options {
  tp::CommonOptions common;
  std::uint32_t remote_domain = 0;
  std::string remote_dds_config;
};

// -1: go on; else the exit code (0 for --help, 2 for a bad command line).
int parse_options(int argc, char** argv, Options& o) {
  CLI::App app{kDescription, "teleop_link"};
  tp::add_common_options(app, o.common);
  app.add_option("--remote-domain", o.remote_domain, "site B's DDS domain id (the far site)")
      ->check(CLI::Range(std::uint32_t{0}, tp::kMaxDomain))
      ->required();
  app.add_option("--remote-dds-config", o.remote_dds_config,
                 "Cyclone DDS XML configuration of site B's participant (default: --dds-config's)")
      ->check(CLI::ExistingFile);
  tp::one_line_parse_errors(app);
  if (const int rc = tp::parse_command_line(app, argc, argv); rc >= 0) return rc;
  o.common.expect_recorder = false;  // the sites wait for their recorder, not the link
  o.common.identity = "teleop_link";
  return -1;
}

// The scenario with --link over its link, and the options checked against
// it; throws std::invalid_argument with the one line to print.
scenario::Scenario load(const Options& o) {
  if (!o.common.security_dir.empty()) {
    throw std::invalid_argument(
        "--security: the bridge does not support DDS Security yet: run both sites' domains "
        "without it");
  }
  if (o.remote_domain == o.common.domain) {
    throw std::invalid_argument(fmt::format(
        "the bridge's two domains are the same ({}): the sites would be one", o.remote_domain));
  }
  scenario::Scenario s = scenario::load_scenario(o.common.scenario_path);
  scenario::apply_link_options(s, o.common.link_spec, o.common.delay_compensation);
  if (!s.link) {
    throw std::invalid_argument(
        o.common.scenario_path +
        ": the scenario has no link: add a `link:` section or give --link KEY=VALUE,...");
  }
  tp::validate_common_options(o.common, s);
  return s;
}

void log_start(const tp::Context& a, const tp::Context& b, const tp::LinkBridge& bridge) {
  std::string remote;
  for (std::size_t i = 0; i < a.scenario.manipulators.size(); ++i) {
    if (bridge.remote(i)) remote += (remote.empty() ? "" : ", ") + a.scenario.manipulators[i].id;
  }
  const teleop::control::LinkConfig& c = bridge.config();
  const auto& st = c.direction[teleop::control::to_coordinator];
  const auto& cm = c.direction[teleop::control::from_coordinator];
  a.log->info(
      "bridging {} ({}): site A domain {} <-> site B domain {}, system id {}; far "
      "manipulators: {}; states {} s ± {} s, loss {}; commands {} s ± {} s, loss {}; seed {}, "
      "{} spikes, at most {} ticks on the way",
      a.scenario.name, tp::to_string(a.options.mode), a.options.domain, b.options.domain,
      a.options.system_id, remote, st.delay_s, st.jitter_s, st.loss, cm.delay_s, cm.jitter_s,
      cm.loss, c.seed, c.spikes.size(), teleop::control::max_delay_ticks(c));
}

void log_end(const tp::Context& a, const nlohmann::json& report) {
  for (const auto& [kind, c] : report["totals"].items()) {
    a.log->info(
        "{}: received {}, forwarded {}, lost {}, late {}, dropped (full) {}, not crossing {}, "
        "rejected {}",
        kind, c["received"].get<std::uint64_t>(), c["forwarded"].get<std::uint64_t>(),
        c["lost"].get<std::uint64_t>(), c["late"].get<std::uint64_t>(),
        c["dropped_full"].get<std::uint64_t>(), c["not_crossing"].get<std::uint64_t>(),
        c["rejected"].get<std::uint64_t>());
  }
  if (const auto failures = report["write_failures"].get<std::uint64_t>(); failures > 0) {
    a.log->warn("{} writes failed", failures);
  }
}

// Both sites' contexts (B's: --remote-domain, --remote-dds-config), the
// bridge and its DDS side; the run and its report.
int bridge_sites(const Options& o, scenario::Scenario s, const std::shared_ptr<spdlog::logger>& log,
                 const teleop::transport::GuardCondition& wake) {
  tp::CommonOptions remote = o.common;
  remote.domain = o.remote_domain;
  if (!o.remote_dds_config.empty()) remote.dds_config = o.remote_dds_config;
  std::unique_ptr<tp::Context> a, b;
  std::unique_ptr<tp::LinkBridge> bridge;
  std::unique_ptr<tp::LinkProcess> io;
  try {
    const std::vector<bool> far = s.link->remote;
    bridge = std::make_unique<tp::LinkBridge>(scenario::link_config(s), far, o.common.mode);
    a = std::make_unique<tp::Context>(o.common, s, log);
    b = std::make_unique<tp::Context>(remote, std::move(s), log);
    io = std::make_unique<tp::LinkProcess>(*a, *b, *bridge);
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return launch::kExitUsage;
  }
  log_start(*a, *b, *bridge);
  const int rc = io->run(wake);
  const nlohmann::json report = io->report();
  log_end(*a, report);
  tp::write_report(*a, "teleop_link", report);
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (const int rc = parse_options(argc, argv, o); rc >= 0) return rc;
  tp::use_small_thread_stacks();
  auto log = spdlog::stderr_color_mt("teleop_link");
  log->set_pattern("%Y-%m-%d %H:%M:%S.%e %n %^%l%$: %v");
  log->set_level(spdlog::level::from_str(o.common.log_level));
  scenario::Scenario s;
  try {
    s = load(o);
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return launch::kExitUsage;
  }
  try {
    const teleop::transport::GuardCondition wake;
    const teleop::transport::ShutdownSignal shutdown{wake};
    tp::enter_realtime_scheduling(o.common, *log);
    if (o.common.idle_latency_us >= 0) tp::hold_idle_latency(o.common.idle_latency_us, *log);
    return bridge_sites(o, std::move(s), log, wake);
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return launch::kExitFailure;
  }
}
