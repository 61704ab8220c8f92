#include "options.hpp"

#include <utility>

namespace teleop_launch {

namespace {

// The shared options as the launcher's --help speaks of them: the launcher
// passes them on to the processes it starts.
void describe_for_the_launcher(CLI::App& app) {
  const std::pair<const char*, const char*> texts[] = {
      {"--security",
       "DDS Security: the directory make-pki.sh wrote (docs/deploy.md); every process and the "
       "recorder use their identity from it"},
      {"--log-level", "the processes' log level"},
      {"--startup-timeout", "seconds to wait for discovery"},
      {"--rt-priority", "realtime: the processes' SCHED_FIFO priority (0: off)"},
      {"--idle-latency-us",
       "the CPU wake-up latency the processes hold while running (/dev/cpu_dma_latency; 0: idle "
       "CPUs poll; -1: leave the idle states alone)"},
  };
  for (const auto& [name, text] : texts) app.get_option(name)->description(text);
}

void add_start_options(CLI::App& app, LaunchOptions& o) {
  app.add_option("--bin-dir", o.bin_dir, "where the process executables are");
  app.add_option("--start-order", o.start_order,
                 "comma-separated order in which to start the processes (every one of "
                 "plant_sim, the node names, function_coordinator once), or 'shuffle'");
  app.add_option("--start-delay-ms", o.start_delay_ms, "delay between starting two processes")
      ->check(CLI::Range(0, 60000));
  app.add_option("--cpus", o.cpus,
                 "run every process (and the recorder) on these CPUs only, e.g. 0 or 0-1 "
                 "(docs/performance.md: on a VM one CPU can be faster)");
  app.add_option("--drive", o.drive,
                 "every node's drive instead of the scenario's manipulators[i].drive: dds "
                 "(plant_sim over DDS) or local (each node simulates its manipulator and owns its "
                 "site's clock: no plant_sim)");
  app.add_option("--remote-domain", o.remote_domain,
                 "with a link (the scenario's link: or --link): the DDS domain of the site away "
                 "from the coordinator; teleop_link joins it to --domain (default: --domain + 1)")
      ->check(CLI::Range(std::uint32_t{0}, teleop::process::kMaxDomain))
      ->each([&o](const std::string&) { o.remote_domain_given = true; });
}

void add_fault_options(CLI::App& app, LaunchOptions& o) {
  app.add_flag("--keep-going", o.keep_going,
               "when a node or coordinator dies, keep the others running (they HOLD, then SAFE)");
  app.add_flag("--standby-coordinator", o.standby,
               "realtime: also start a hot-standby function_coordinator that takes over when the "
               "primary dies");
  app.add_flag("--restart", o.restart,
               "restart a node or coordinator that died (implies --keep-going)");
  app.add_option("--restart-delay-ms", o.restart_delay_ms, "delay before a restart")
      ->check(CLI::Range(0, 60000));
  app.add_option("--xmit-lossiness", o.xmit_lossiness,
                 "fault injection: every process drops this many outgoing packets per thousand")
      ->check(CLI::Range(0, 1000));
}

}  // namespace

void add_launch_options(CLI::App& app, LaunchOptions& o) {
  teleop::process::add_shared_options(app, o.common);
  describe_for_the_launcher(app);
  teleop::launch::add_output_options(app, o.out, "run");
  add_start_options(app, o);
  add_fault_options(app, o);
}

}  // namespace teleop_launch
