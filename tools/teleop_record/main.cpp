// teleop_record: the recorder of teleop_launch as a process of its own, for
// runs whose processes were started elsewhere (the two sites of
// docs/deploy.md, or by hand). Writes DIR/trace.csv, DIR/summary.json and
// DIR/plot.png; exits 0 only when every tick of the run was recorded.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "teleop/process/recorder.hpp"
#include "teleop/launch/cli.hpp"
#include "teleop/record/metrics.hpp"
#include "teleop/launch/plot.hpp"
#include "teleop/record/report.hpp"
#include "teleop/scenario/builders.hpp"

namespace fs = std::filesystem;
namespace scenario = teleop::scenario;
namespace record = teleop::record;
namespace launch = teleop::launch;
namespace tp = teleop::process;

namespace {

struct Options {
  tp::CommonOptions common;
  std::string out_dir;
  double drain_s = 2.0;
  bool force = false;
  bool no_plot = false;
  bool quiet = false;
};

// How a recording ended. wall_s counts from the first recorded row: the
// processes are started by hand, so the time spent waiting for them says
// nothing about the run.
struct Outcome {
  bool interrupted = false;
  bool no_plant = false;
  std::string error;  // the recorder thread threw
  double wall_s = 0.0;
};

// Runs the recorder on its own thread until it returns. Sets its stop flag
// on SIGINT/SIGTERM, and when no row arrived within the startup timeout (the
// recorder alone would wait for ever); either way it then writes out the
// rows that are complete.
Outcome record_run(tp::Recorder& recorder, const tp::Context& ctx, const Options& o,
               const std::atomic<bool>& interrupted) {
  Outcome out;
  std::atomic<bool> stop{false};
  std::atomic<bool> finished{false};
  std::thread recording([&] {
    try {
      recorder.run(stop, o.drain_s);
    } catch (const std::exception& e) {
      out.error = e.what();
    }
    finished = true;
  });
  using Clock = std::chrono::steady_clock;
  const auto started = Clock::now();
  const auto startup_timeout = std::chrono::duration<double>(o.common.startup_timeout_s);
  Clock::time_point first_row{};
  launch::ProgressBar bar(o.quiet ? std::string()
                              : ctx.scenario.name + " (" + tp::to_string(o.common.mode) + ")");
  while (!finished.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const std::uint64_t rows = recorder.rows();
    if (rows > 0 && first_row == Clock::time_point{}) first_row = Clock::now();
    if (!o.quiet) bar.update(rows, ctx.ticks);
    if (stop.load()) continue;
    if (interrupted.load()) {
      out.interrupted = true;
      stop = true;
    } else if (rows == 0 && Clock::now() - started >= startup_timeout) {
      out.no_plant = true;
      stop = true;
    }
  }
  recording.join();
  bar.finish();
  if (first_row != Clock::time_point{}) {
    out.wall_s = std::chrono::duration<double>(Clock::now() - first_row).count();
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Records a run whose processes (plant_sim, master_node, slave_node,\n"
      "function_coordinator) were started elsewhere, for example on the two machines of\n"
      "docs/deploy.md: run it on any machine that reaches both sites, with the options the\n"
      "processes were started with, and start plant_sim and function_coordinator with\n"
      "--expect-recorder so that they wait for it. It prints a 'recording' line once it is\n"
      "ready, writes DIR/trace.csv, DIR/summary.json and DIR/plot.png, and exits 0 only when\n"
      "every tick of the run was recorded.",
      "teleop_record"};
  Options o;
  tp::add_common_options(app, o.common);
  app.add_option("--out,-o", o.out_dir, "output directory for the recording")->required();
  app.add_option("--drain-s", o.drain_s,
                 "once the plants report done, stop after this many seconds without new rows")
      ->check(CLI::Range(0.0, 3600.0))
      ->default_val(2.0);
  app.add_flag("--force", o.force, "overwrite the outputs in an existing output directory");
  app.add_flag("--no-plot", o.no_plot, "do not render plot.png");
  app.add_flag("--quiet,-q", o.quiet, "no progress bar and no summary (the 'recording' line stays)");
  if (const int rc = tp::parse_command_line(app, argc, argv); rc >= 0) return rc;
  // Off the control path: never SCHED_FIFO, never a PM QoS request, whatever
  // the shared options say (the processes it records take them).
  o.common.rt_priority = 0;
  o.common.idle_latency_us = -1;
  o.common.identity = "recorder";  // its DDS Security certificate

  auto log = spdlog::stderr_color_mt("teleop_record");
  log->set_pattern("teleop_record: %^%l%$: %v");
  log->set_level(spdlog::level::from_str(o.common.log_level));

  // Scenario, DDS configuration and security files are checked before the
  // output directory is touched.
  std::unique_ptr<tp::Context> ctx;
  try {
    scenario::Scenario scenario = scenario::load_scenario(o.common.scenario_path);
    (void)scenario::make_coordinator(scenario);
    ctx = std::make_unique<tp::Context>(o.common, std::move(scenario), log);
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return launch::kExitUsage;
  }
  const fs::path dir(o.out_dir);
  try {
    launch::prepare_output_dir(dir, o.force);
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return launch::kExitUsage;
  }
  const std::atomic<bool>& interrupted = launch::install_stop_signals();
  std::unique_ptr<tp::Recorder> recorder;
  try {
    recorder = std::make_unique<tp::Recorder>(*ctx, dir / "trace.csv");
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return launch::kExitFailure;
  }
  std::cout << fmt::format("teleop_record: recording {} on domain {} into {}", ctx->scenario.name,
                           o.common.domain, dir.string())
            << std::endl;

  const Outcome outcome = record_run(*recorder, *ctx, o, interrupted);
  const std::uint64_t rows = recorder->rows();
  const bool complete = rows == ctx->ticks;
  int exit_code = launch::kExitOk;
  if (!outcome.error.empty()) {
    log->error("{}", outcome.error);
    exit_code = launch::kExitFailure;
  }
  if (outcome.no_plant) {
    log->error("no plant data within {} s: is every process started with the same --domain, "
               "--system-id and --mode?",
               o.common.startup_timeout_s);
    exit_code = launch::kExitFailure;
  }
  if (!recorder->trace_ok()) {
    log->error("cannot write {}", (dir / "trace.csv").string());
    exit_code = launch::kExitFailure;
  }

  nlohmann::json extra;
  extra["recorder"] = recorder->stats();
  extra["complete"] = complete;
  extra["interrupted"] = outcome.interrupted;
  extra["domain"] = o.common.domain;
  extra["system_id"] = o.common.system_id;
  const nlohmann::json summary = record::make_summary(ctx->scenario, tp::to_string(o.common.mode),
                                                  recorder->metrics(), outcome.wall_s, extra);
  try {
    record::write_json_atomic(dir / "summary.json", summary);
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    exit_code = launch::kExitFailure;
  }
  std::string plot_error;
  if (!o.no_plot && rows > 0) {
    try {
      launch::write_plot(dir);
    } catch (const std::exception& e) {
      plot_error = e.what();
      log->error("plot failed: {}", plot_error);
    }
  }
  if (!o.quiet) record::print_summary(std::cout, summary, dir, o.no_plot ? "" : "plot.png", plot_error);
  if (!o.common.report_path.empty()) {
    tp::write_report(*ctx, "teleop_record", {{"rows", rows}, {"ticks", ctx->ticks},
                                             {"complete", complete},
                                             {"interrupted", outcome.interrupted},
                                             {"recorder", recorder->stats()}});
  }

  if (!complete) log->error("recorded {} of {} ticks", rows, ctx->ticks);
  if (outcome.interrupted) return launch::kExitInterrupted;
  if (!complete && exit_code == launch::kExitOk) exit_code = launch::kExitFailure;
  return exit_code;
}
