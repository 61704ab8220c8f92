#include "launch.hpp"

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <thread>

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "teleop/launch/outputs.hpp"

namespace fs = std::filesystem;
namespace launch = teleop::launch;
namespace tp = teleop::process;
using namespace std::chrono_literals;

namespace teleop_launch {

Launch::Launch(LaunchOptions options, Plan plan, std::shared_ptr<spdlog::logger> log)
    : opt_(std::move(options)),
      plan_(std::move(plan)),
      dir_(opt_.out.dir),
      log_(std::move(log)),
      bar_(opt_.out.quiet ? std::string()
                          : plan_.scenario.name + " (" + tp::to_string(opt_.common.mode) + ")") {
  for (std::size_t i = 0; i < plan_.children.size(); ++i) {
    if (plan_.children[i].clock) clocks_.push_back(i);
  }
}

int Launch::run() {
  if (const int rc = prepare_output(); rc >= 0) return rc;
  const std::atomic<bool>& interrupted = launch::install_stop_signals();
  if (const int rc = start_recorder(); rc >= 0) return rc;
  add_children();

  std::atomic<bool> stop_recorder{false};
  std::thread recording([this, &stop_recorder] { recorder_->run(stop_recorder); });
  const auto wall_start = std::chrono::steady_clock::now();
  try {
    sup_.start_all();
  } catch (const std::exception& e) {
    failure_ = e.what();
    exit_code_ = launch::kExitFailure;
  }
  supervise(interrupted);
  if (exit_code_ == launch::kExitOk && !faults_.empty()) exit_code_ = launch::kExitFaults;
  // Give the recorder what is still in flight, then stop it.
  if (exit_code_ != launch::kExitOk) stop_recorder = true;
  recording.join();
  bar_.finish();
  wall_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (!failure_.empty()) log_->error("{}", failure_);
  return write_outputs();
}

// The output directory and its logs/ (the launcher's own log goes to the
// terminal and to logs/teleop_launch.log), and the loopback-pinned DDS
// configuration every process and the recorder use.
int Launch::prepare_output() {
  try {
    launch::prepare_output_dir(dir_, opt_.out.force);
    fs::create_directories(dir_ / "logs");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "teleop_launch: %s\n", e.what());
    return launch::kExitUsage;
  }
  log_->sinks().push_back(std::make_shared<spdlog::sinks::basic_file_sink_mt>(
      (dir_ / "logs" / "teleop_launch.log").string(), true));
  const fs::path config = dir_ / "logs" / "cyclonedds.xml";
  std::ofstream(config) << dds_config_xml(opt_.common.domain, opt_.xmit_lossiness);
  opt_.common.dds_config = config.string();
  if (plan_.scenario.link) {
    // The other site: its own domain and configuration.
    const fs::path remote = dir_ / "logs" / "cyclonedds-remote.xml";
    std::ofstream(remote) << dds_config_xml(opt_.remote_domain, opt_.xmit_lossiness);
    remote_common_ = opt_.common;
    remote_common_.domain = opt_.remote_domain;
    remote_common_.dds_config = remote.string();
  }
  return -1;
}

int Launch::start_recorder() {
  try {
    auto rec_log = spdlog::stderr_color_mt("recorder");
    rec_log->set_level(spdlog::level::warn);
    tp::CommonOptions rec_opt = opt_.common;
    rec_opt.identity = "recorder";  // the recorder's certificate; children use their own names
    ctx_ = std::make_unique<tp::Context>(rec_opt, plan_.scenario, rec_log);
    recorder_ = std::make_unique<tp::Recorder>(*ctx_, dir_ / "trace.csv");
  } catch (const std::exception& e) {
    log_->error("{}", e.what());
    return launch::kExitFailure;
  }
  return -1;
}

void Launch::add_children() {
  for (std::size_t i = 0; i < plan_.children.size(); ++i) {
    const auto delay = std::chrono::milliseconds(i == 0 ? 0 : opt_.start_delay_ms);
    Planned child = plan_.children[i];
    if (child.program == "teleop_link") {
      child.args.insert(child.args.end(), {"--remote-domain", std::to_string(remote_common_.domain),
                                           "--remote-dds-config", remote_common_.dds_config});
    }
    sup_.add(child_spec(child, child.site == 1 ? remote_common_ : opt_.common, dir_, delay));
  }
}

void Launch::supervise(const std::atomic<bool>& interrupted) {
  bool stopping = !failure_.empty();
  while (!stopping) {
    const std::vector<std::size_t> ended = sup_.wait_any(20ms, &interrupted);
    if (!opt_.out.quiet) bar_.update(recorder_->rows(), ctx_->ticks);
    if (interrupted.load()) {
      bar_.finish();
      log_->warn("interrupted: putting the nodes in SAFE and stopping the processes");
      exit_code_ = launch::kExitInterrupted;
      stopping = true;
      break;
    }
    for (const std::size_t index : ended) stopping = child_ended(index) || stopping;
    restart_due();
    if (run_over()) break;
  }
  if (stopping) stop_all();
}

// A child that ended: nothing when it exited 0; with --keep-going or
// --restart a node or coordinator is a fault the run survives (and is
// restarted after --restart-delay-ms); otherwise it ends the run.
bool Launch::child_ended(std::size_t index) {
  const launch::ChildStatus& st = sup_.status(index);
  if (st.state == launch::ChildState::exited && st.exit_code == 0) return false;
  // A site's clock (plant_sim, a node with a local drive) ends the run.
  if ((opt_.keep_going || opt_.restart) && !plan_.children[index].clock) {
    bar_.finish();
    log_->warn("{}; the others go on{}", sup_.describe(index),
               opt_.restart ? " (restarting it)" : "");
    faults_.push_back(sup_.describe(index));
    if (opt_.restart) {
      const auto delay = std::chrono::milliseconds(opt_.restart_delay_ms);
      restarts_.push_back({index, std::chrono::steady_clock::now() + delay});
    }
    return false;
  }
  failure_ = sup_.describe(index);
  exit_code_ = launch::kExitFailure;
  return true;
}

void Launch::restart_due() {
  const auto now = std::chrono::steady_clock::now();
  for (auto it = restarts_.begin(); it != restarts_.end();) {
    if (now < it->at) {
      ++it;
      continue;
    }
    try {
      sup_.restart(it->index);
      log_->warn("restarted {}", sup_.status(it->index).name);
    } catch (const std::exception& e) {
      log_->error("cannot restart: {}", e.what());
    }
    it = restarts_.erase(it);
  }
}

// The run ends when every site's clock (plant_sim, the nodes with a local
// drive) has ended; nodes or a coordinator that are still up after it are
// told to stop.
bool Launch::run_over() {
  const bool clocks_ended = std::all_of(clocks_.begin(), clocks_.end(), [&](std::size_t i) {
    const launch::ChildState st = sup_.status(i).state;
    return st != launch::ChildState::running && st != launch::ChildState::not_started;
  });
  if (clocks_ended && restarts_.empty()) {
    if (!sup_.wait_all(3000ms)) sup_.terminate_all(2000ms);
    return true;
  }
  return sup_.wait_all(0ms) && restarts_.empty();
}

// Stops the run: the nodes first (they command zero current on SIGTERM),
// then everything else.
void Launch::stop_all() {
  for (std::size_t i = 0; i < plan_.children.size(); ++i) {
    const std::string& program = plan_.children[i].program;
    if (program == "master_node" || program == "slave_node") sup_.signal(i, SIGTERM);
  }
  std::this_thread::sleep_for(100ms);
  sup_.terminate_all(3000ms);
}

// summary.json (with the processes' reports merged in), the plot, the
// printed summary; a run that recorded fewer rows than it has ticks fails.
int Launch::write_outputs() {
  std::vector<launch::ProcessEnd> ends;
  for (std::size_t i = 0; i < plan_.children.size(); ++i) {
    ends.push_back({plan_.children[i].name, sup_.describe(i)});
  }
  nlohmann::json extra = launch::merge_process_reports(dir_ / "logs", ends);
  const std::uint64_t rows = recorder_->rows();
  extra["recorder"] = recorder_->stats();
  extra["interrupted"] = exit_code_ == launch::kExitInterrupted;
  extra["faults"] = faults_;
  extra["complete"] = rows == ctx_->ticks;
  extra["domain"] = opt_.common.domain;
  if (plan_.scenario.link) extra["remote_domain"] = opt_.remote_domain;
  extra["system_id"] = opt_.common.system_id;
  const launch::RunResult result{plan_.scenario,
                                 tp::to_string(opt_.common.mode),
                                 recorder_->metrics(),
                                 wall_s_,
                                 extra,
                                 rows,
                                 recorder_->requests()};
  const launch::WrittenOutputs written = launch::write_run_outputs(
      opt_.out, result, [this](const std::string& error) { log_->error("{}", error); });
  if (!written.summary_written) exit_code_ = launch::kExitFailure;
  if (!opt_.out.quiet) std::cout << "logs:    " << (dir_ / "logs").string() << "\n";
  if ((exit_code_ == launch::kExitOk || exit_code_ == launch::kExitFaults) && rows != ctx_->ticks) {
    log_->error("recorded {} of {} ticks", rows, ctx_->ticks);
    exit_code_ = launch::kExitFailure;
  }
  return exit_code_;
}

}  // namespace teleop_launch
