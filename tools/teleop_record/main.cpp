// teleop_record: the recorder of teleop_launch as a process of its own, for
// runs whose processes were started elsewhere (the two sites of
// docs/deploy.md, or by hand). Writes DIR/trace.csv, DIR/summary.json and
// DIR/plot.png; exits 0 only when every tick of the run was recorded.
#include <atomic>
#include <chrono>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "teleop/launch/cli.hpp"
#include "teleop/launch/outputs.hpp"
#include "teleop/process/recorder.hpp"
#include "teleop/scenario/builders.hpp"

namespace launch = teleop::launch;
namespace tp = teleop::process;

namespace {

struct Options {
  tp::CommonOptions common;
  launch::OutputOptions out;
  double drain_s = 2.0;
};

// -1: go on; else the exit code (0 for --help, 2 for a bad command line).
int parse_options(int argc, char** argv, Options& o) {
  CLI::App app{
      "Records a run whose processes (plant_sim, master_node, slave_node,\n"
      "function_coordinator) were started elsewhere, for example on the two machines of\n"
      "docs/deploy.md: run it on any machine that reaches both sites, with the options the\n"
      "processes were started with, and start plant_sim and function_coordinator with\n"
      "--expect-recorder so that they wait for it. It prints a 'recording' line once it is\n"
      "ready, writes DIR/trace.csv, DIR/summary.json and DIR/plot.png, and exits 0 only when\n"
      "every tick of the run was recorded.",
      "teleop_record"};
  tp::add_common_options(app, o.common);
  launch::add_output_options(app, o.out, "recording",
                             "no progress bar and no summary (the 'recording' line stays)");
  app.add_option("--drain-s", o.drain_s,
                 "once the plants report done, stop after this many seconds without new rows")
      ->check(CLI::Range(0.0, 3600.0))
      ->default_val(2.0);
  tp::one_line_parse_errors(app);
  if (const int rc = tp::parse_command_line(app, argc, argv); rc >= 0) return rc;
  // Off the control path: never SCHED_FIFO, never a PM QoS request, whatever
  // the shared options say (the processes it records take them).
  o.common.rt_priority = 0;
  o.common.idle_latency_us = -1;
  o.common.identity = "recorder";  // its DDS Security certificate
  return -1;
}

// The recorder's DDS context, the recorder writing DIR/trace.csv, and the
// flag SIGINT/SIGTERM set.
struct Recording {
  std::unique_ptr<tp::Context> ctx;
  std::unique_ptr<tp::Recorder> recorder;
  const std::atomic<bool>* interrupted = nullptr;
};

// Scenario, options, DDS configuration and security files are checked
// before the output directory is touched. -1: go on; else the exit code.
int start_recording(const Options& o, const std::shared_ptr<spdlog::logger>& log, Recording& rec) {
  try {
    teleop::scenario::Scenario scenario = teleop::scenario::load_scenario(o.common.scenario_path);
    teleop::scenario::apply_link_options(scenario, o.common.link_spec, o.common.delay_compensation);
    (void)teleop::scenario::make_coordinator(scenario);
    tp::validate_common_options(o.common, scenario);
    rec.ctx = std::make_unique<tp::Context>(o.common, std::move(scenario), log);
    launch::prepare_output_dir(o.out.dir, o.out.force);
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return launch::kExitUsage;
  }
  rec.interrupted = &launch::install_stop_signals();
  try {
    const std::filesystem::path trace = std::filesystem::path(o.out.dir) / "trace.csv";
    rec.recorder = std::make_unique<tp::Recorder>(*rec.ctx, trace);
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return launch::kExitFailure;
  }
  return -1;
}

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
  launch::ProgressBar bar(
      o.out.quiet ? std::string() : ctx.scenario.name + " (" + tp::to_string(o.common.mode) + ")");
  while (!finished.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const std::uint64_t rows = recorder.rows();
    if (rows > 0 && first_row == Clock::time_point{}) first_row = Clock::now();
    if (!o.out.quiet) bar.update(rows, ctx.ticks);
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

// What went wrong during the recording, logged; kExitOk when nothing did.
int recording_errors(const Options& o, const Recording& rec, const Outcome& outcome,
                     spdlog::logger& log) {
  int exit_code = launch::kExitOk;
  if (!outcome.error.empty()) {
    log.error("{}", outcome.error);
    exit_code = launch::kExitFailure;
  }
  if (outcome.no_plant) {
    log.error(
        "no plant data within {} s: is every process started with the same --domain, "
        "--system-id and --mode?",
        o.common.startup_timeout_s);
    exit_code = launch::kExitFailure;
  }
  if (!rec.recorder->trace_ok()) {
    log.error("cannot write {}", (std::filesystem::path(o.out.dir) / "trace.csv").string());
    exit_code = launch::kExitFailure;
  }
  return exit_code;
}

// summary.json, the plot, the printed summary and the --report; the exit
// code of the whole recording.
int finish_recording(const Options& o, const Recording& rec, const Outcome& outcome,
                     spdlog::logger& log) {
  int exit_code = recording_errors(o, rec, outcome, log);
  const tp::Context& ctx = *rec.ctx;
  const std::uint64_t rows = rec.recorder->rows();
  const bool complete = rows == ctx.ticks;
  const nlohmann::json extra = {{"recorder", rec.recorder->stats()},
                                {"complete", complete},
                                {"interrupted", outcome.interrupted},
                                {"domain", o.common.domain},
                                {"system_id", o.common.system_id}};
  const launch::RunResult result{
      ctx.scenario, tp::to_string(o.common.mode), rec.recorder->metrics(), outcome.wall_s, extra,
      rows,         rec.recorder->requests()};
  const launch::WrittenOutputs written = launch::write_run_outputs(
      o.out, result, [&log](const std::string& error) { log.error("{}", error); });
  if (!written.summary_written) exit_code = launch::kExitFailure;
  if (!o.common.report_path.empty()) {
    tp::write_report(ctx, "teleop_record",
                     {{"rows", rows},
                      {"ticks", ctx.ticks},
                      {"complete", complete},
                      {"interrupted", outcome.interrupted},
                      {"recorder", rec.recorder->stats()},
                      {"clock_offsets", rec.recorder->clock_offsets()}});
  }
  if (!complete) log.error("recorded {} of {} ticks", rows, ctx.ticks);
  if (outcome.interrupted) return launch::kExitInterrupted;
  if (!complete && exit_code == launch::kExitOk) exit_code = launch::kExitFailure;
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (const int rc = parse_options(argc, argv, o); rc >= 0) return rc;
  auto log = spdlog::stderr_color_mt("teleop_record");
  log->set_pattern("teleop_record: %^%l%$: %v");
  log->set_level(spdlog::level::from_str(o.common.log_level));

  Recording rec;
  if (const int rc = start_recording(o, log, rec); rc >= 0) return rc;
  std::cout << fmt::format("teleop_record: recording {} on domain {} into {}",
                           rec.ctx->scenario.name, o.common.domain, o.out.dir)
            << std::endl;
  const Outcome outcome = record_run(*rec.recorder, *rec.ctx, o, *rec.interrupted);
  return finish_recording(o, rec, outcome, *log);
}
