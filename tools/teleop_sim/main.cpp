// teleop_sim: the whole loop (plant, nodes, coordinator) in one process, with
// the tick order of the distributed system. Writes DIR/trace.csv,
// DIR/summary.json and DIR/plot.png.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "teleop/launch/cli.hpp"
#include "teleop/record/link_metrics.hpp"
#include "teleop/record/metrics.hpp"
#include "teleop/launch/outputs.hpp"
#include "teleop/record/recording_queue.hpp"
#include "teleop/scenario/requests.hpp"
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

struct SimOptions {
  std::string scenario_path;
  launch::OutputOptions out;
  double duration_s = 0.0;
  std::string events_path;         // replay the operator requests of this events.jsonl
  std::string link_spec;           // --link KEY=VALUE,...
  std::string delay_compensation;  // --delay-compensation none|tdpa
};

// The operator requests replayed (--events): to apply, and to record.
struct Replay {
  std::vector<std::pair<std::uint64_t, teleop::control::OperatorRequest>> requests;
  std::vector<record::AppliedRequest> applied;
};

// Parses the command line; returns -1 to go on, else the exit code.
int parse(int argc, char** argv, SimOptions& o) {
  CLI::App app{
      "Runs a teleoperation scenario in one process (plant, master/slave nodes, function\n"
      "coordinator) and writes DIR/trace.csv, DIR/summary.json and DIR/plot.png."};
  app.add_option("scenario", o.scenario_path, "scenario file (YAML, DESIGN.md §4)")->required();
  launch::add_output_options(app, o.out, "run");
  app.add_option("--duration", o.duration_s, "run this many seconds instead of duration_s")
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
  launch::add_link_options(app, o.link_spec, o.delay_compensation);
  app.add_option("--events", o.events_path,
                 "replay the operator requests (teleop_ctl) of a run's events.jsonl, each at its "
                 "tick: a distributed run switched by hand, reproduced in process")
      ->check(CLI::ExistingFile);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? launch::kExitOk : launch::kExitUsage;
  }
  return -1;
}

// With a link the graded watchdog counts from the newest command's
// arrival: under jitter several ticks may pass without a newer one.
void warn_of_link_watchdog(const scenario::Scenario& s) {
  if (!s.link || !s.safety.watchdog) return;
  const double jitter = std::max(s.link->states.jitter_s, s.link->commands.jitter_s);
  const double gap = 3.0 * jitter + 2.0 * s.period_s;
  if (s.safety.hold_after_s >= gap) return;
  std::fprintf(stderr,
               "teleop_sim: warning: safety.hold_after_s (%g s) is below the link's arrival gaps "
               "(3 x jitter_s + 2 periods = %g s): the remote nodes will HOLD between arrivals; "
               "raise hold_after_s (the delay itself is judged by safety.max_delay_s)\n",
               s.safety.hold_after_s, gap);
}

// The scenario and its tick count, checked before the disk is touched, so
// bad parameters leave no output directory behind; 0 ticks on a bad input
// (said on stderr).
std::uint64_t load(const SimOptions& o, scenario::Scenario& s, Replay& replay) {
  try {
    s = scenario::load_scenario(o.scenario_path);
    scenario::apply_link_options(s, o.link_spec, o.delay_compensation);
    warn_of_link_watchdog(s);
    (void)scenario::make_coordinator(s);  // every object the run builds
    if (!o.events_path.empty()) replay.applied = record::read_request_events(o.events_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "teleop_sim: %s\n", e.what());
    return 0;
  }
  for (const record::AppliedRequest& r : replay.applied) {
    auto parsed = scenario::parse_request(s, r.text);
    if (const auto* why = std::get_if<std::string>(&parsed)) {
      std::fprintf(stderr, "teleop_sim: %s: tick %llu: '%s': %s\n", o.events_path.c_str(),
                   static_cast<unsigned long long>(r.tick), r.text.c_str(), why->c_str());
      return 0;
    }
    replay.requests.emplace_back(r.tick, std::get<teleop::control::OperatorRequest>(parsed));
  }
  if (o.duration_s <= 0.0) return s.ticks();
  const auto ticks = static_cast<std::uint64_t>(std::llround(o.duration_s / s.period_s));
  if (ticks == 0) {
    std::fprintf(stderr, "teleop_sim: --duration %g is shorter than one period (%g s)\n",
                 o.duration_s, s.period_s);
  }
  return ticks;
}

// Runs the scenario, writing trace.csv and the other outputs into o.out.dir.
// summary.json's link_samples: per remote manipulator (its trace suffix)
// and direction, the sample counts and the one-way delay of every sample
// that arrived (p50, p99, max in s; docs/scenarios.md, "The link").
nlohmann::json link_samples(const scenario::Scenario& s, const process::InProcessResult& result) {
  const record::TraceLayout layout = record::make_trace_layout(s);
  const auto direction = [&](const process::InProcessResult::LinkDirectionCounts& d) {
    nlohmann::json j = {{"sent", d.sent},
                        {"lost", d.lost},
                        {"late", d.late},
                        {"superseded", d.superseded},
                        {"delivered", d.delivered}};
    std::uint64_t max = 0;
    for (std::size_t t = 0; t < d.arrivals.size(); ++t) {
      if (d.arrivals[t]) max = t;
    }
    j["one_way_delay_s"] = record::delay_figures(d.arrivals, max, s.period_s);
    return j;
  };
  nlohmann::json out = nlohmann::json::object();
  for (const auto& c : result.link) {
    out[layout.suffix[c.manipulator]] = {{"states", direction(c.states)},
                                         {"commands", direction(c.commands)}};
  }
  return out;
}

int simulate(const SimOptions& o, const scenario::Scenario& s, std::uint64_t ticks,
             const Replay& replay, const std::atomic<bool>& stop) {
  const std::filesystem::path dir(o.out.dir);
  const record::TraceLayout layout = record::make_trace_layout(s);
  record::TraceWriter trace(dir / "trace.csv", layout, record::TraceBuffering::blocks);
  record::MetricsAccumulator metrics(s, layout);
  launch::ProgressBar bar(o.out.quiet ? std::string() : s.name);
  process::InProcessOptions options;
  options.ticks = ticks;
  options.stop = &stop;
  options.requests = replay.requests;
  if (!o.out.quiet) options.progress = [&](std::uint64_t d, std::uint64_t t) { bar.update(d, t); };

  // The rows are formatted, written and measured on the queue's writer
  // thread. push() waits for room, so no tick is lost; close() (also on an
  // exception, from the destructor) writes out everything queued.
  record::RecordingQueue<record::TickRecord> records(
      kQueuedTicks,
      [&](const record::TickRecord& r) {
        trace.write(r);
        metrics.add(r);
      },
      [&] { trace.flush(); }, kWakeBatch);
  const auto start = std::chrono::steady_clock::now();
  const process::InProcessResult result =
      process::run_inprocess(s, options, [&](const record::TickRecord& r) { records.push(r); });
  records.close();
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  bar.finish();
  if (result.singular_from) {
    std::fprintf(stderr,
                 "teleop_sim: tick %llu: the function Jacobian J(q) is singular (or a map "
                 "undefined): HOLD (%llu ticks in all)\n",
                 static_cast<unsigned long long>(*result.singular_from),
                 static_cast<unsigned long long>(result.singular_ticks));
  }
  trace.close();
  if (!trace.ok()) {
    std::fprintf(stderr, "teleop_sim: writing %s failed: %s\n", (dir / "trace.csv").c_str(),
                 std::strerror(trace.error()));
    return launch::kExitFailure;
  }
  launch::RunResult run{
      s, "inprocess", metrics.result(), wall, {{"interrupted", result.interrupted}}, result.ticks,
      {}};
  if (!result.link.empty()) run.extra["link_samples"] = link_samples(s, result);
  for (const record::AppliedRequest& r : replay.applied) {
    if (r.tick < result.ticks) run.requests.push_back(r);
  }
  const launch::WrittenOutputs written =
      launch::write_run_outputs(o.out, run, [](const std::string& e) {
        std::fprintf(stderr, "teleop_sim: %s\n", e.c_str());
      });
  if (!written.summary_written || !written.plot_error.empty()) return launch::kExitFailure;
  return result.interrupted ? launch::kExitInterrupted : launch::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  SimOptions o;
  if (const int rc = parse(argc, argv, o); rc >= 0) return rc;
  scenario::Scenario s;
  Replay replay;
  const std::uint64_t ticks = load(o, s, replay);
  if (ticks == 0) return launch::kExitUsage;
  try {
    launch::prepare_output_dir(std::filesystem::path(o.out.dir), o.out.force);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "teleop_sim: %s\n", e.what());
    return launch::kExitUsage;
  }
  const std::atomic<bool>& stop = launch::install_stop_signals();
  try {
    return simulate(o, s, ticks, replay, stop);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "teleop_sim: %s\n", e.what());
    return launch::kExitFailure;
  }
}
