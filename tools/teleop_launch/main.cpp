// teleop_launch: starts plant_sim, master_node, slave_node and
// function_coordinator as separate OS processes on loopback DDS, records the
// run (trace.csv, summary.json, plot.png, logs/<process>.log) and
// supervises the processes: a child that dies ends the run with a non-zero
// exit that names it.
//
// options.* the command line, plan.* what runs (checked before anything
// touches the disk), launch.* the run itself.
#include <cstdio>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "launch.hpp"

namespace launch = teleop::launch;
using namespace teleop_launch;

int main(int argc, char** argv) {
  CLI::App app{
      "Runs a scenario as four processes (plant_sim, master_node, slave_node,\n"
      "function_coordinator) over loopback DDS and records it into DIR.",
      "teleop_launch"};
  LaunchOptions options;
  add_launch_options(app, options);
  teleop::process::one_line_parse_errors(app);
  if (const int rc = teleop::process::parse_command_line(app, argc, argv); rc >= 0) return rc;
  if (!options.remote_domain_given) {
    const std::uint32_t d = options.common.domain;
    options.remote_domain = d < teleop::process::kMaxDomain ? d + 1 : d - 1;
  }

  auto log = spdlog::stderr_color_mt("teleop_launch");
  log->set_pattern("teleop_launch: %^%l%$: %v");
  Plan plan;
  try {
    plan = make_plan(options);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "teleop_launch: %s\n", e.what());
    return launch::kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "teleop_launch: %s\n", e.what());
    return launch::kExitFailure;
  }
  Launch run(std::move(options), std::move(plan), log);
  return run.run();
}
