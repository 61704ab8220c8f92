#include "teleop/process/common.hpp"

#include <algorithm>
#include <fcntl.h>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "teleop/launch/cli.hpp"
#include "teleop/record/metrics.hpp"
#include "teleop/transport/security.hpp"

namespace teleop::process {

const char* to_string(Mode mode) noexcept {
  return mode == Mode::lockstep ? "lockstep" : "realtime";
}

const char* to_string(Role role) noexcept {
  switch (role) {
    case Role::plant_sim: return "plant_sim";
    case Role::master_node: return "master_node";
    case Role::slave_node: return "slave_node";
    case Role::coordinator: return "function_coordinator";
    case Role::recorder: return "recorder";
  }
  return "unknown";
}

void add_common_options(CLI::App& app, CommonOptions& o) {
  add_shared_options(app, o);
  app.add_option("--dds-config", o.dds_config, "Cyclone DDS XML configuration file")
      ->check(CLI::ExistingFile);
  app.add_option("--report", o.report_path, "write a JSON report of the run here at exit");
  app.add_option("--stall-timeout", o.stall_timeout_s,
                 "lockstep: fail when a tick makes no progress for this many seconds")
      ->check(CLI::Range(0.1, 3600.0))
      ->default_val(10.0);
  app.add_flag("--expect-recorder", o.expect_recorder,
               "wait for a recorder to match before streaming (the launcher sets this)");
}

int parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? launch::kExitOk : launch::kExitUsage;
  }
  return -1;
}

// The participant's Cyclone configuration: --dds-config (nullopt without
// it: Cyclone reads CYCLONEDDS_URI itself) and, with --security, the DDS
// Security fragment of this identity before it (Cyclone uses the first
// Security element of the list, so the option wins over one in the file).
// An explicit configuration makes Cyclone ignore CYCLONEDDS_URI, so with
// security and no --dds-config CYCLONEDDS_URI joins the list. Throws
// (naming the file) when a security file is missing or unusable: never
// falls back to running unsecured.
std::optional<std::string> participant_config(const CommonOptions& o) {
  std::string config;
  if (!o.dds_config.empty()) {
    config = "file://" + std::filesystem::absolute(o.dds_config).string();
  }
  if (o.security_dir.empty()) {
    return config.empty() ? std::nullopt : std::optional<std::string>(config);
  }
  if (config.empty()) {
    if (const char* env = std::getenv("CYCLONEDDS_URI"); env != nullptr) config = env;
  }
  const std::string security =
      transport::security_config_xml(transport::security_files(o.security_dir, o.identity));
  return config.empty() ? security : security + "," + config;
}

Context::Context(CommonOptions opts, scenario::Scenario s, std::shared_ptr<spdlog::logger> logger)
    : options(std::move(opts)),
      scenario(std::move(s)),
      log(std::move(logger)),
      participant(options.domain, participant_config(options)),
      publisher(participant, options.system_id),
      subscriber(participant, options.system_id) {
  ticks = scenario.ticks();
  if (options.duration_s > 0.0) {
    ticks = static_cast<std::uint64_t>(std::llround(options.duration_s / scenario.period_s));
    if (ticks == 0) throw std::invalid_argument("--duration is shorter than one period");
  }
  period_ns = static_cast<std::int64_t>(std::llround(scenario.period_s * 1e9));
  // The recording streams go out as one message per flush (write_deferred);
  // control samples, each to its own manipulator's readers, with write().
  transport::enable_write_batching();
}

namespace {
std::vector<std::string> partitions_of(const std::string& system_id,
                                       const std::vector<std::size_t>& manipulators) {
  std::vector<std::string> out;
  for (std::size_t i : manipulators) out.push_back(transport::partition_for(system_id, i));
  return out;
}
}  // namespace

transport::Publisher Context::publisher_for(const std::vector<std::size_t>& manipulators) const {
  return transport::Publisher(participant, partitions_of(options.system_id, manipulators));
}

transport::Subscriber Context::subscriber_for(const std::vector<std::size_t>& manipulators) const {
  return transport::Subscriber(participant, partitions_of(options.system_id, manipulators));
}

void hold_idle_latency(int microseconds, spdlog::logger& log) {
  // The request lasts while the file is open: for the rest of the process.
  static int fd = -1;
  if (fd >= 0) return;
  fd = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
  if (fd < 0) {
    log.warn(
        "cannot open /dev/cpu_dma_latency ({}): idle CPUs may take long to wake, which adds "
        "to every DDS hop (--idle-latency-us -1 silences this)",
        std::strerror(errno));
    return;
  }
  const std::int32_t value = microseconds;
  if (::write(fd, &value, sizeof value) != static_cast<ssize_t>(sizeof value)) {
    log.warn("cannot set the CPU wake-up latency to {} us ({})", microseconds,
             std::strerror(errno));
    ::close(fd);
    fd = -1;
    return;
  }
  log.info("CPU wake-up latency held at {} us while running", microseconds);
}

void enter_realtime_scheduling(const CommonOptions& options, spdlog::logger& log) {
  if (options.mode != Mode::realtime || options.rt_priority <= 0) return;
  // Before the participant exists, so that every thread DDS starts
  // inherits the policy; memory locked so that no page fault stalls a tick.
  sched_param sp{};
  sp.sched_priority = options.rt_priority;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
    log.warn("cannot use SCHED_FIFO priority {} ({}): running with normal scheduling",
             options.rt_priority, std::strerror(errno));
    return;
  }
  // Locked memory counts in full; the threads' stacks were made small at
  // start-up (use_small_thread_stacks).
  // One malloc arena: per-thread arenas would be locked in full too.
  mallopt(M_ARENA_MAX, 1);
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    log.warn("cannot lock memory ({}): page faults may delay ticks", std::strerror(errno));
  }
}

std::unique_ptr<Context> make_context(const CommonOptions& options, const std::string& process_name,
                                      int& exit_code) {
  auto log = spdlog::stderr_color_mt(process_name);
  log->set_pattern("%Y-%m-%d %H:%M:%S.%e %n %^%l%$: %v");
  log->set_level(spdlog::level::from_str(options.log_level));
  scenario::Scenario scenario;
  try {
    scenario = scenario::load_scenario(options.scenario_path);
    scenario::apply_link_options(scenario, options.link_spec, options.delay_compensation);
    validate_common_options(options, scenario);
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    exit_code = launch::kExitUsage;
    return nullptr;
  }
  enter_realtime_scheduling(options, *log);
  if (options.idle_latency_us >= 0) {
    hold_idle_latency(options.idle_latency_us, *log);
  }
  try {
    CommonOptions with_identity = options;
    if (with_identity.identity.empty()) with_identity.identity = process_name;
    auto ctx = std::make_unique<Context>(std::move(with_identity), std::move(scenario), log);
    log->info("scenario {} (hash {:016x}), {} ticks of {} s, mode {}, domain {}, system id {}",
              ctx->scenario.name, ctx->scenario.content_hash, ctx->ticks, ctx->scenario.period_s,
              to_string(options.mode), options.domain, options.system_id);
    if (!ctx->options.security_dir.empty()) {
      log->info("DDS Security on: identity {} from {}", ctx->options.identity,
                ctx->options.security_dir);
    }
    return ctx;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    exit_code = launch::kExitUsage;
    return nullptr;
  }
}

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

void sleep_until_ns(std::int64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1000000000LL);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1000000000LL);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

long peak_rss_kib() noexcept {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  }
  return 0;
}

void write_report(const Context& ctx, const std::string& process_name, nlohmann::json report) {
  const long rss = peak_rss_kib();
  ctx.log->info("peak RSS {:.1f} MiB", static_cast<double>(rss) / 1024.0);
  report["process"] = process_name;
  report["peak_rss_kib"] = rss;
  report["scenario_hash"] = ctx.scenario.content_hash;
  if (ctx.options.report_path.empty()) return;
  try {
    record::write_json_atomic(ctx.options.report_path, report);
  } catch (const std::exception& e) {
    ctx.log->error("cannot write report: {}", e.what());
  }
}

}  // namespace teleop::process

namespace teleop::process {

void use_small_thread_stacks() noexcept {
  // 256 KiB stacks for every thread started from here on (the shutdown
  // watcher, DDS's threads) instead of the 8 MiB default: in realtime mode
  // memory is locked, and locked stacks count in full.
  pthread_attr_t attr;
  if (pthread_getattr_default_np(&attr) == 0) {
    pthread_attr_setstacksize(&attr, 256u << 10);
    pthread_setattr_default_np(&attr);
    pthread_attr_destroy(&attr);
  }
}

int process_main(int argc, char** argv, const std::string& name, const std::string& description,
                 const std::function<void(CLI::App&)>& add_options,
                 const std::function<int(Context&)>& run) {
  CLI::App app{description, name};
  CommonOptions options;
  add_common_options(app, options);
  if (add_options) add_options(app);
  if (const int rc = parse_command_line(app, argc, argv); rc >= 0) return rc;
  use_small_thread_stacks();
  try {
    transport::ShutdownSignal shutdown{transport::GuardCondition{}};
    int rc = 0;
    std::unique_ptr<Context> ctx = make_context(options, name, rc);
    if (!ctx) return rc;
    try {
      return run(*ctx);
    } catch (const std::invalid_argument& e) {
      ctx->log->error("{}", e.what());
      return launch::kExitUsage;
    } catch (const std::exception& e) {
      ctx->log->error("{}", e.what());
      return launch::kExitFailure;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
    return launch::kExitFailure;
  }
}

}  // namespace teleop::process

namespace teleop::process {

void add_shared_options(CLI::App& app, CommonOptions& o) {
  app.add_option("scenario", o.scenario_path, "scenario file (YAML)")->required();
  app.add_option("--mode", o.mode, "lockstep (deterministic, simulated time) or realtime")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, Mode>{{"lockstep", Mode::lockstep}, {"realtime", Mode::realtime}},
          CLI::ignore_case))
      ->default_str("lockstep");
  app.add_option("--domain", o.domain, "DDS domain id")
      ->check(CLI::Range(std::uint32_t{0}, kMaxDomain))
      ->default_val(0);
  app.add_option("--system-id", o.system_id,
                 "system id (DDS partition teleop.<id>): keeps systems on one network apart")
      ->check(system_id_error)
      ->default_val("default");
  app.add_option("--security", o.security_dir,
                 "DDS Security on: the directory make-pki.sh wrote (docs/deploy.md); this process "
                 "uses identities/<process name>/ in it and refuses to start without its files")
      ->check(CLI::ExistingDirectory);
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->default_val("info");
  app.add_option("--duration", o.duration_s, "run this many seconds instead of duration_s")
      ->check(CLI::Range(1e-9, 1e9));
  app.add_option("--startup-timeout", o.startup_timeout_s, "seconds to wait for the peers")
      ->check(CLI::Range(0.1, 3600.0))
      ->default_val(30.0);
  app.add_option("--rt-priority", o.rt_priority,
                 "realtime mode: SCHED_FIFO priority 1..98 of the process and its DDS threads "
                 "(0: normal scheduling)")
      ->check(CLI::Range(0, 98))
      ->default_val(40);
  app.add_option("--idle-latency-us", o.idle_latency_us,
                 "keep idle CPUs able to wake within this many microseconds while the process "
                 "runs (a PM QoS request on /dev/cpu_dma_latency, as cyclictest makes; 0 lets "
                 "idle CPUs poll instead of halting, which makes every DDS hop cheaper but on a "
                 "CPU-quota VM gets the VM throttled, docs/performance.md); -1: leave the idle "
                 "states alone")
      ->check(CLI::Range(-1, 100000))
      ->default_val(-1);
  launch::add_link_options(app, o.link_spec, o.delay_compensation);
}

std::string system_id_error(const std::string& v) {
  if (v.empty() || v.size() > 64) return "system id must be 1..64 characters";
  for (char c : v) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) {
      return "system id may contain only letters, digits, '_' and '-', got '" + v + "'";
    }
  }
  return {};
}

void validate_common_options(const CommonOptions& o, const scenario::Scenario& s) {
  scenario::check_distributed(s);
  if (const std::string e = system_id_error(o.system_id); !e.empty()) {
    throw std::invalid_argument("--system-id: " + e);
  }
  if (o.domain > kMaxDomain) {
    throw std::invalid_argument("--domain: " + std::to_string(o.domain) + " is not in 0.." +
                                std::to_string(kMaxDomain));
  }
  if (o.duration_s > 0.0 && std::llround(o.duration_s / s.period_s) == 0) {
    throw std::invalid_argument(
        fmt::format("--duration {} is shorter than one period ({} s)", o.duration_s, s.period_s));
  }
  if (s.link && o.mode == Mode::realtime &&
      std::all_of(s.link->remote.begin(), s.link->remote.end(), [](bool r) { return r; })) {
    throw std::invalid_argument(
        "link.between: in realtime the coordinator's site needs a node (its ticks clock the "
        "coordinator); put one on function_coordinator's site, or run in lockstep");
  }
}

void one_line_parse_errors(CLI::App& app) {
  app.failure_message([](const CLI::App* a, const CLI::Error& e) {
    return a->get_name() + ": " + e.what() + " (--help lists the options)\n";
  });
}

}  // namespace teleop::process
