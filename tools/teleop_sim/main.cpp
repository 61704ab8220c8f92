// teleop_sim: the whole loop (plant, nodes, coordinator) in one process, with
// the tick order of the distributed system. Writes DIR/trace.csv,
// DIR/summary.json and DIR/plot.png.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "teleop/runtime/cli.hpp"
#include "teleop/runtime/metrics.hpp"
#include "teleop/runtime/plot.hpp"
#include "teleop/runtime/recording_queue.hpp"
#include "teleop/runtime/report.hpp"
#include "teleop/runtime/scenario.hpp"
#include "teleop/runtime/system.hpp"
#include "teleop/runtime/trace.hpp"

namespace rt = teleop::runtime;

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
  std::string out_dir;
  double duration_s = 0.0;
  bool force = false;
  bool no_plot = false;
  bool quiet = false;
  app.add_option("scenario", scenario_path, "scenario file (YAML, DESIGN.md §4)")->required();
  app.add_option("--out,-o", out_dir, "output directory for the run")->required();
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
  app.add_flag("--force", force, "overwrite the outputs in an existing output directory");
  app.add_flag("--no-plot", no_plot, "do not render plot.png");
  app.add_flag("--quiet,-q", quiet, "print nothing but errors");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? rt::kExitOk : rt::kExitUsage;
  }

  rt::Scenario scenario;
  try {
    scenario = rt::load_scenario(scenario_path);
    // Build everything once before touching the disk, so bad parameters
    // leave no output directory behind.
    (void)rt::make_coordinator(scenario);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "teleop_sim: %s\n", e.what());
    return rt::kExitUsage;
  }
  std::uint64_t ticks = scenario.ticks();
  if (duration_s > 0.0) {
    ticks = static_cast<std::uint64_t>(std::llround(duration_s / scenario.period_s));
    if (ticks == 0) {
      std::fprintf(stderr, "teleop_sim: --duration %g is shorter than one period (%g s)\n",
                   duration_s, scenario.period_s);
      return rt::kExitUsage;
    }
  }

  const std::filesystem::path dir(out_dir);
  try {
    rt::prepare_output_dir(dir, force);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "teleop_sim: %s\n", e.what());
    return rt::kExitUsage;
  }

  const std::atomic<bool>& stop = rt::install_stop_signals();
  try {
    const rt::TraceLayout layout = rt::make_trace_layout(scenario);
    rt::TraceWriter trace(dir / "trace.csv", layout, rt::TraceBuffering::blocks);
    rt::MetricsAccumulator metrics(layout, scenario.settle_s);
    rt::ProgressBar bar(quiet ? std::string() : scenario.name);
    rt::InProcessOptions options;
    options.ticks = ticks;
    options.stop = &stop;
    if (!quiet) options.progress = [&](std::uint64_t d, std::uint64_t t) { bar.update(d, t); };

    // The rows are formatted, written and measured on the queue's writer
    // thread. push() waits for room, so no tick is lost; close() (also on
    // an exception, from the destructor) writes out everything queued.
    rt::RecordingQueue<rt::TickRecord> records(
        kQueuedTicks,
        [&](const rt::TickRecord& r) {
          trace.write(r);
          metrics.add(r);
        },
        [&] { trace.flush(); }, kWakeBatch);
    const auto start = std::chrono::steady_clock::now();
    const rt::InProcessResult result =
        rt::run_inprocess(scenario, options, [&](const rt::TickRecord& r) { records.push(r); });
    records.close();
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    bar.finish();
    trace.close();
    if (!trace.ok()) {
      std::fprintf(stderr, "teleop_sim: writing %s failed: %s\n",
                   (dir / "trace.csv").c_str(), std::strerror(trace.error()));
      return rt::kExitFailure;
    }

    nlohmann::json extra;
    extra["interrupted"] = result.interrupted;
    const nlohmann::json summary =
        rt::make_summary(scenario, "inprocess", metrics.result(), wall, extra);
    rt::write_json_atomic(dir / "summary.json", summary);
    std::string plot_note;
    if (!no_plot) {
      try {
        rt::write_plot(dir);
      } catch (const std::exception& e) {
        plot_note = e.what();
      }
    }
    if (!quiet) rt::print_summary(std::cout, summary, dir, no_plot ? "" : "plot.png", plot_note);
    if (!plot_note.empty()) {
      std::fprintf(stderr, "teleop_sim: plot failed: %s\n", plot_note.c_str());
      return rt::kExitFailure;
    }
    return result.interrupted ? rt::kExitInterrupted : rt::kExitOk;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "teleop_sim: %s\n", e.what());
    return rt::kExitFailure;
  }
}
