// teleop_sim: the whole loop (plant, nodes, coordinator) in one process, with
// the tick order of the distributed system. Writes DIR/trace.csv,
// DIR/summary.json and DIR/plot.png.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "teleop/launch/cli.hpp"
#include "teleop/record/metrics.hpp"
#include "teleop/launch/outputs.hpp"
#include "teleop/record/recording_queue.hpp"
#include "teleop/scenario/scenario.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/scenario/builders.hpp"
#include "teleop/record/trace.hpp"

namespace scenario = teleop::scenario;
namespace record = teleop::record;
namespace launch = teleop::launch;
namespace process = teleop::process;

namespace {
// Ticks the simulation may run ahead of the trace writer.
constexpr std::size_t kQueuedTicks = 4096;
// An idle writer thread is woken once this many ticks are queued, not at
// every tick.
constexpr std::size_t kWakeBatch = 256;
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Runs a teleoperation scenario in one process (plant, master/slave nodes, function\n"
      "coordinator) and writes DIR/trace.csv, DIR/summary.json and DIR/plot.png."};
  std::string scenario_path;
  launch::OutputOptions out;
  double duration_s = 0.0;
  app.add_option("scenario", scenario_path, "scenario file (YAML, DESIGN.md §4)")->required();
  launch::add_output_options(app, out, "run");
  app.add_option("--duration", duration_s, "run this many seconds instead of duration_s")
      ->check(CLI::Validator(
          [](const std::string& v) -> std::string {
            try {
              const double d = std::stod(v);
              if (std::isfinite(d) && d > 0.0) return {};
            } catch (const std::exception&) {
            }
            return "expected a positive number of seconds, got '" + v + "'";
          },
          "SECONDS"));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? launch::kExitOk : launch::kExitUsage;
  }

  scenario::Scenario scenario;
  try {
    scenario = scenario::load_scenario(scenario_path);
    // Build everything once before touching the disk, so bad parameters
    // leave no output directory behind.
    (void)scenario::make_coordinator(scenario);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "teleop_sim: %s\n", e.what());
    return launch::kExitUsage;
  }
  std::uint64_t ticks = scenario.ticks();
  if (duration_s > 0.0) {
    ticks = static_cast<std::uint64_t>(std::llround(duration_s / scenario.period_s));
    if (ticks == 0) {
      std::fprintf(stderr, "teleop_sim: --duration %g is shorter than one period (%g s)\n",
                   duration_s, scenario.period_s);
      return launch::kExitUsage;
    }
  }

  const std::filesystem::path dir(out.dir);
  try {
    launch::prepare_output_dir(dir, out.force);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "teleop_sim: %s\n", e.what());
    return launch::kExitUsage;
  }

  const std::atomic<bool>& stop = launch::install_stop_signals();
  try {
    const record::TraceLayout layout = record::make_trace_layout(scenario);
    record::TraceWriter trace(dir / "trace.csv", layout, record::TraceBuffering::blocks);
    record::MetricsAccumulator metrics(layout, scenario.settle_s);
    launch::ProgressBar bar(out.quiet ? std::string() : scenario.name);
    process::InProcessOptions options;
    options.ticks = ticks;
    options.stop = &stop;
    if (!out.quiet) options.progress = [&](std::uint64_t d, std::uint64_t t) { bar.update(d, t); };

    // The rows are formatted, written and measured on the queue's writer
    // thread. push() waits for room, so no tick is lost; close() (also on
    // an exception, from the destructor) writes out everything queued.
    record::RecordingQueue<record::TickRecord> records(
        kQueuedTicks,
        [&](const record::TickRecord& r) {
          trace.write(r);
          metrics.add(r);
        },
        [&] { trace.flush(); }, kWakeBatch);
    const auto start = std::chrono::steady_clock::now();
    const process::InProcessResult result =
        process::run_inprocess(scenario, options, [&](const record::TickRecord& r) { records.push(r); });
    records.close();
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    bar.finish();
    trace.close();
    if (!trace.ok()) {
      std::fprintf(stderr, "teleop_sim: writing %s failed: %s\n",
                   (dir / "trace.csv").c_str(), std::strerror(trace.error()));
      return launch::kExitFailure;
    }

    const launch::RunResult run{scenario, "inprocess", metrics.result(), wall,
                                {{"interrupted", result.interrupted}}, result.ticks};
    const launch::WrittenOutputs written = launch::write_run_outputs(
        out, run, [](const std::string& e) { std::fprintf(stderr, "teleop_sim: %s\n", e.c_str()); });
    if (!written.summary_written || !written.plot_error.empty()) return launch::kExitFailure;
    return result.interrupted ? launch::kExitInterrupted : launch::kExitOk;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "teleop_sim: %s\n", e.what());
    return launch::kExitFailure;
  }
}
