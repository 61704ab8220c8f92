// teleop_launch: starts plant_sim, master_node, slave_node and
// function_coordinator as separate OS processes on loopback DDS, records the
// run (trace.csv, summary.json, plot.png, logs/<process>.log) and
// supervises the processes: a child that dies ends the run with a non-zero
// exit that names it.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "teleop/process/recorder.hpp"
#include "teleop/launch/cli.hpp"
#include "teleop/record/metrics.hpp"
#include "teleop/launch/plot.hpp"
#include "teleop/record/report.hpp"
#include "teleop/launch/supervisor.hpp"
#include "teleop/scenario/builders.hpp"
#include "teleop/transport/config.hpp"

namespace fs = std::filesystem;
namespace scenario = teleop::scenario;
namespace record = teleop::record;
namespace launch = teleop::launch;
namespace tp = teleop::process;

namespace {

// One child of the run: its name (log and report file names), the program
// and the arguments only it gets.
struct Planned {
  std::string name;
  std::string program;
  std::vector<std::string> args;
};

// plant_sim, one node per manipulator (master_node / slave_node by role,
// named <program>.<id> when the role is not unique), function_coordinator.
std::vector<Planned> plan_processes(const scenario::Scenario& s, bool standby) {
  std::vector<Planned> plan{{"plant_sim", "plant_sim", {}}};
  std::size_t masters = 0;
  for (const auto& m : s.manipulators) masters += m.role == scenario::Role::master ? 1 : 0;
  const std::size_t slaves = s.manipulators.size() - masters;
  for (const auto& m : s.manipulators) {
    const bool master = m.role == scenario::Role::master;
    const std::string program = master ? "master_node" : "slave_node";
    const bool unique = (master ? masters : slaves) == 1;
    plan.push_back({unique ? program : program + "." + m.id, program, {"--manipulator", m.id}});
  }
  plan.push_back({"function_coordinator", "function_coordinator", {}});
  if (standby) plan.push_back({"function_coordinator.standby", "function_coordinator", {"--standby"}});
  return plan;
}

// The processes' executables: next to this one when installed, or in the
// build tree's sibling directories.
fs::path find_executable(const fs::path& bin_dir, const std::string& name) {
  std::vector<fs::path> candidates;
  if (!bin_dir.empty()) {
    candidates = {bin_dir / name, bin_dir / name / name};
  } else {
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec).parent_path();
    candidates = {self / name, self.parent_path().parent_path() / name / name};
  }
  for (const auto& c : candidates) {
    if (::access(c.c_str(), X_OK) == 0) return c;
  }
  throw std::runtime_error("cannot find the " + name + " executable (looked at " +
                           candidates.front().string() + "); use --bin-dir");
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception&) {
    return nullptr;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Runs a scenario as four processes (plant_sim, master_node, slave_node,\n"
      "function_coordinator) over loopback DDS and records it into DIR.",
      "teleop_launch"};
  tp::CommonOptions opt;
  std::string out_dir;
  std::string bin_dir;
  std::string order;
  int start_delay_ms = 0;
  bool force = false, no_plot = false, quiet = false, keep_going = false, restart = false;
  int restart_delay_ms = 500;
  bool standby = false;
  int xmit_lossiness = 0;
  app.add_option("scenario", opt.scenario_path, "scenario file (YAML)")->required();
  app.add_option("--out,-o", out_dir, "output directory for the run")->required();
  app.add_option("--mode", opt.mode, "lockstep (deterministic) or realtime")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, tp::Mode>{{"lockstep", tp::Mode::lockstep},
                                          {"realtime", tp::Mode::realtime}},
          CLI::ignore_case))
      ->default_str("lockstep");
  app.add_option("--domain", opt.domain, "DDS domain id")->check(CLI::Range(0, 230))->default_val(0);
  app.add_option("--system-id", opt.system_id, "system id (DDS partition)")->default_val("default");
  app.add_option("--duration", opt.duration_s, "run this many seconds instead of duration_s")
      ->check(CLI::Range(1e-9, 1e9));
  app.add_option("--log-level", opt.log_level, "the processes' log level")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->default_val("info");
  app.add_option("--startup-timeout", opt.startup_timeout_s, "seconds to wait for discovery")
      ->default_val(30.0);
  app.add_option("--security", opt.security_dir,
                 "DDS Security: the directory make-pki.sh wrote (docs/deploy.md); every process "
                 "and the recorder use their identity from it")
      ->check(CLI::ExistingDirectory);
  app.add_option("--bin-dir", bin_dir, "where the process executables are");
  app.add_option("--start-order", order,
                 "comma-separated order in which to start the processes (every one of "
                 "plant_sim, the node names, function_coordinator once), or 'shuffle'");
  app.add_option("--start-delay-ms", start_delay_ms, "delay between starting two processes")
      ->check(CLI::Range(0, 60000));
  app.add_flag("--keep-going", keep_going,
               "when a node or coordinator dies, keep the others running (they HOLD, then SAFE)");
  app.add_flag("--standby-coordinator", standby,
               "realtime: also start a hot-standby function_coordinator that takes over when the "
               "primary dies");
  app.add_flag("--restart", restart, "restart a node or coordinator that died (implies --keep-going)");
  app.add_option("--restart-delay-ms", restart_delay_ms, "delay before a restart")
      ->check(CLI::Range(0, 60000));
  app.add_option("--xmit-lossiness", xmit_lossiness,
                 "fault injection: every process drops this many outgoing packets per thousand")
      ->check(CLI::Range(0, 1000));
  app.add_option("--rt-priority", opt.rt_priority, "realtime: the processes' SCHED_FIFO priority (0: off)")
      ->check(CLI::Range(0, 98))
      ->default_val(40);
  app.add_option("--idle-latency-us", opt.idle_latency_us,
                 "the CPU wake-up latency the processes hold while running "
                 "(/dev/cpu_dma_latency; 0: idle CPUs poll; -1: leave the idle states alone)")
      ->check(CLI::Range(-1, 100000))
      ->default_val(-1);
  std::string cpus;
  app.add_option("--cpus", cpus,
                 "run every process (and the recorder) on these CPUs only, e.g. 0 or 0-1 "
                 "(docs/performance.md: on a VM one CPU can be faster)");
  app.add_flag("--force", force, "overwrite the outputs in an existing output directory");
  app.add_flag("--no-plot", no_plot, "do not render plot.png");
  app.add_flag("--quiet,-q", quiet, "print nothing but errors");
  if (const int rc = tp::parse_command_line(app, argc, argv); rc >= 0) return rc;

  auto log = spdlog::stderr_color_mt("teleop_launch");
  log->set_pattern("teleop_launch: %^%l%$: %v");

  // Validate everything before touching the disk.
  scenario::Scenario scenario;
  try {
    scenario = scenario::load_scenario(opt.scenario_path);
    (void)scenario::make_coordinator(scenario);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "teleop_launch: %s\n", e.what());
    return launch::kExitUsage;
  }
  if (standby && opt.mode != tp::Mode::realtime) {
    std::fprintf(stderr, "teleop_launch: --standby-coordinator needs --mode realtime\n");
    return launch::kExitUsage;
  }
  if (!cpus.empty()) {
    try {
      launch::pin_to_cpus(launch::parse_cpu_list(cpus));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "teleop_launch: --cpus: %s\n", e.what());
      return launch::kExitUsage;
    }
  }
  std::vector<Planned> plan = plan_processes(scenario, standby);
  if (order == "shuffle") {
    std::mt19937 rng(static_cast<unsigned>(std::random_device{}()));
    std::shuffle(plan.begin(), plan.end(), rng);
  } else if (!order.empty()) {
    std::vector<Planned> ordered;
    std::stringstream ss(order);
    for (std::string item; std::getline(ss, item, ',');) {
      auto it = std::find_if(plan.begin(), plan.end(), [&](const Planned& p) { return p.name == item; });
      if (it == plan.end()) {
        std::string names;
        for (const auto& p : plan) names += (names.empty() ? "" : ",") + p.name;
        std::fprintf(stderr, "teleop_launch: --start-order: no process '%s' in this run (have %s)\n",
                     item.c_str(), names.c_str());
        return launch::kExitUsage;
      }
      ordered.push_back(*it);
      plan.erase(it);
    }
    if (!plan.empty()) {
      std::fprintf(stderr, "teleop_launch: --start-order must name every process once (missing %s)\n",
                   plan.front().name.c_str());
      return launch::kExitUsage;
    }
    plan = std::move(ordered);
  }
  std::vector<fs::path> executables;
  try {
    for (const auto& p : plan) executables.push_back(find_executable(bin_dir, p.program));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "teleop_launch: %s\n", e.what());
    return launch::kExitFailure;
  }

  const fs::path dir(out_dir);
  try {
    launch::prepare_output_dir(dir, force);
    fs::create_directories(dir / "logs");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "teleop_launch: %s\n", e.what());
    return launch::kExitUsage;
  }
  // The launcher's own log goes to the terminal and to logs/teleop_launch.log.
  log->sinks().push_back(
      std::make_shared<spdlog::sinks::basic_file_sink_mt>((dir / "logs" / "teleop_launch.log").string(), true));

  const fs::path config = dir / "logs" / "cyclonedds.xml";
  {
    std::ofstream out(config);
    std::string xml = teleop::transport::loopback_config_xml(opt.domain);
    if (xmit_lossiness > 0) {
      const std::string tag = "  </Domain>";
      xml.insert(xml.rfind(tag), fmt::format("    <Internal><Test><XmitLossiness>{}</XmitLossiness></Test></Internal>\n",
                                             xmit_lossiness));
    }
    out << xml;
  }
  opt.dds_config = config.string();
  const std::atomic<bool>& interrupted = launch::install_stop_signals();

  std::unique_ptr<tp::Context> ctx;
  std::unique_ptr<tp::Recorder> recorder;
  try {
    auto rec_log = spdlog::stderr_color_mt("recorder");
    rec_log->set_level(spdlog::level::warn);
    tp::CommonOptions rec_opt = opt;
    rec_opt.identity = "recorder";  // the recorder's certificate; children use their own names
    ctx = std::make_unique<tp::Context>(rec_opt, scenario, rec_log);
    recorder = std::make_unique<tp::Recorder>(*ctx, dir / "trace.csv");
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return launch::kExitFailure;
  }

  launch::Supervisor sup;
  std::vector<std::size_t> index_of(plan.size());
  for (std::size_t i = 0; i < plan.size(); ++i) {
    const std::string& name = plan[i].name;
    launch::ChildSpec spec;
    spec.name = name;
    spec.executable = executables[i];
    spec.args = {fs::absolute(opt.scenario_path).string(),
                 "--mode", tp::to_string(opt.mode),
                 "--domain", std::to_string(opt.domain),
                 "--system-id", opt.system_id,
                 "--dds-config", fs::absolute(config).string(),
                 "--log-level", opt.log_level,
                 "--startup-timeout", fmt::format("{}", opt.startup_timeout_s),
                 "--rt-priority", std::to_string(opt.rt_priority),
                 "--idle-latency-us", std::to_string(opt.idle_latency_us),
                 "--report", fs::absolute(dir / "logs" / (name + ".json")).string()};
    spec.args.insert(spec.args.end(), plan[i].args.begin(), plan[i].args.end());
    if (opt.duration_s > 0.0) {
      spec.args.push_back("--duration");
      spec.args.push_back(fmt::format("{}", opt.duration_s));
    }
    if (name == "plant_sim" || name == "function_coordinator") spec.args.push_back("--expect-recorder");
    if (!opt.security_dir.empty()) {
      spec.args.push_back("--security");
      spec.args.push_back(fs::absolute(opt.security_dir).string());
    }
    spec.log_file = dir / "logs" / (name + ".log");
    spec.start_delay = std::chrono::milliseconds(i == 0 ? 0 : start_delay_ms);
    index_of[i] = sup.add(spec);
  }

  std::atomic<bool> stop_recorder{false};
  std::thread recording([&] { recorder->run(stop_recorder); });
  const auto wall_start = std::chrono::steady_clock::now();
  int exit_code = launch::kExitOk;
  std::string failure;
  try {
    sup.start_all();
  } catch (const std::exception& e) {
    failure = e.what();
    exit_code = launch::kExitFailure;
  }

  launch::ProgressBar bar(quiet ? std::string() : scenario.name + " (" + tp::to_string(opt.mode) + ")");
  // Stops the run: the nodes first (they command zero current on SIGTERM),
  // then everything else.
  const auto stop_all = [&] {
    for (std::size_t i = 0; i < plan.size(); ++i) {
      if (plan[i].program == "master_node" || plan[i].program == "slave_node") {
        sup.signal(index_of[i], SIGTERM);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    sup.terminate_all(std::chrono::milliseconds(3000));
  };
  struct PendingRestart {
    std::size_t index;
    std::chrono::steady_clock::time_point at;
  };
  std::vector<PendingRestart> restarts;
  std::vector<std::string> faults;  // children that died while the run went on
  bool stopping = !failure.empty();
  while (!stopping) {
    const auto ended = sup.wait_any(std::chrono::milliseconds(20), &interrupted);
    if (!quiet) bar.update(recorder->rows(), ctx->ticks);
    if (interrupted.load()) {
      bar.finish();
      log->warn("interrupted: putting the nodes in SAFE and stopping the processes");
      exit_code = launch::kExitInterrupted;
      stopping = true;
      break;
    }
    for (std::size_t idx : ended) {
      const launch::ChildStatus& st = sup.status(idx);
      const bool clean = st.state == launch::ChildState::exited && st.exit_code == 0;
      if (clean) continue;
      const std::size_t i = static_cast<std::size_t>(
          std::find(index_of.begin(), index_of.end(), idx) - index_of.begin());
      const bool is_plant = plan[i].program == "plant_sim";
      if ((keep_going || restart) && !is_plant) {
        bar.finish();
        log->warn("{}; the others go on{}", sup.describe(idx), restart ? " (restarting it)" : "");
        faults.push_back(sup.describe(idx));
        if (restart) {
          restarts.push_back({idx, std::chrono::steady_clock::now() +
                                       std::chrono::milliseconds(restart_delay_ms)});
        }
        continue;
      }
      failure = sup.describe(idx);
      exit_code = launch::kExitFailure;
      stopping = true;
    }
    const auto now = std::chrono::steady_clock::now();
    for (auto it = restarts.begin(); it != restarts.end();) {
      if (now < it->at) {
        ++it;
        continue;
      }
      try {
        sup.restart(it->index);
        log->warn("restarted {}", sup.status(it->index).name);
      } catch (const std::exception& e) {
        log->error("cannot restart: {}", e.what());
      }
      it = restarts.erase(it);
    }
    // The run ends when the plant ends; nodes or a coordinator that are
    // still up after it are told to stop.
    const launch::ChildStatus& plant_status = sup.status(index_of[static_cast<std::size_t>(
        std::find_if(plan.begin(), plan.end(), [](const Planned& p) { return p.program == "plant_sim"; }) -
        plan.begin())]);
    if (plant_status.state != launch::ChildState::running && plant_status.state != launch::ChildState::not_started &&
        restarts.empty()) {
      if (!sup.wait_all(std::chrono::milliseconds(3000))) sup.terminate_all(std::chrono::milliseconds(2000));
      break;
    }
    if (sup.wait_all(std::chrono::milliseconds(0)) && restarts.empty()) break;
  }
  if (stopping) stop_all();
  if (exit_code == launch::kExitOk && !faults.empty()) exit_code = launch::kExitFaults;
  // Give the recorder what is still in flight, then stop it.
  if (exit_code != launch::kExitOk) stop_recorder = true;
  recording.join();
  bar.finish();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (!failure.empty()) log->error("{}", failure);

  // Merge the processes' reports into the summary.
  nlohmann::json extra;
  nlohmann::json processes = nlohmann::json::object();
  nlohmann::json rss = nlohmann::json::object();
  std::uint64_t rejected = 0;
  std::uint64_t no_fresh = 0;
  for (std::size_t i = 0; i < plan.size(); ++i) {
    const std::string& name = plan[i].name;
    nlohmann::json rep = read_json(dir / "logs" / (name + ".json"));
    processes[name] = {{"status", sup.describe(index_of[i])}};
    if (rep.is_object()) {
      rejected += rep.value("rejected_samples", std::uint64_t{0});
      no_fresh += rep.value("no_fresh_command_ticks", std::uint64_t{0});
      rss[name] = static_cast<double>(rep.value("peak_rss_kib", 0L)) / 1024.0;
      if (name == "plant_sim") {
        for (const char* key : {"deadline_miss_fraction", "deadline_miss_on_time_fraction",
                                "latency_p50_us", "latency_p99_us",
                                "latency_max_us", "late_actuations", "plant_overruns"}) {
          if (rep.contains(key)) extra[key] = rep[key];
        }
        if (rep.contains("ticks_per_second")) extra["ticks_per_second"] = rep["ticks_per_second"];
      }
      if (name == "function_coordinator") {
        // Realtime: what each node's commands saw of the other nodes' states.
        for (const char* key : {"other_state_age_us", "hold_episodes", "stale_state_ticks"}) {
          if (rep.contains(key)) extra[key] = rep[key];
        }
      }
    }
  }
  extra["rejected_samples"] = rejected;
  extra["no_fresh_command_ticks"] = no_fresh;
  extra["peak_rss_mib"] = rss;
  extra["processes"] = processes;
  extra["recorder"] = recorder->stats();
  extra["interrupted"] = exit_code == launch::kExitInterrupted;
  extra["faults"] = faults;
  extra["complete"] = recorder->rows() == ctx->ticks;
  extra["domain"] = opt.domain;
  extra["system_id"] = opt.system_id;
  nlohmann::json summary = record::make_summary(scenario, tp::to_string(opt.mode), recorder->metrics(), wall, extra);
  try {
    record::write_json_atomic(dir / "summary.json", summary);
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    exit_code = launch::kExitFailure;
  }
  std::string plot_error;
  if (!no_plot && recorder->rows() > 0) {
    try {
      launch::write_plot(dir);
    } catch (const std::exception& e) {
      plot_error = e.what();
      log->error("plot failed: {}", plot_error);
    }
  }
  if (!quiet) {
    record::print_summary(std::cout, summary, dir, no_plot ? "" : "plot.png", plot_error);
    std::cout << "logs:    " << (dir / "logs").string() << "\n";
  }
  if ((exit_code == launch::kExitOk || exit_code == launch::kExitFaults) && recorder->rows() != ctx->ticks) {
    log->error("recorded {} of {} ticks", recorder->rows(), ctx->ticks);
    exit_code = launch::kExitFailure;
  }
  return exit_code;
}
