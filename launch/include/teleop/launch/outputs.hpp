// What the tools that run or record a scenario (teleop_sim, teleop_launch,
// teleop_record) leave in their output directory besides trace.csv:
// summary.json, plot.png and the summary they print; the options that say
// where and how; and the merge of the processes' reports into summary.json.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "teleop/record/metrics.hpp"
#include "teleop/scenario/scenario.hpp"

namespace teleop::launch {

struct OutputOptions {
  std::string dir;
  bool force = false;    // overwrite the outputs of an existing directory
  bool no_plot = false;  // no plot.png
  bool quiet = false;    // no progress bar, no printed summary
};

// Adds --out,-o DIR (required; "output directory for the <what>"), --force,
// --no-plot and --quiet,-q (described by `quiet_help`).
void add_output_options(CLI::App& app, OutputOptions& options, const std::string& what,
                        const std::string& quiet_help = "print nothing but errors");

// A finished run, as summary.json describes it.
struct RunResult {
  const scenario::Scenario& scenario;
  std::string mode;  // "inprocess", "lockstep", "realtime"
  record::Metrics metrics;
  double wall_s = 0.0;
  nlohmann::json extra = nlohmann::json::object();  // merged into summary.json
  std::uint64_t rows = 0;                           // rows in trace.csv (none: no plot)
  std::vector<record::AppliedRequest> requests;     // operator requests applied (events.jsonl)
};

struct WrittenOutputs {
  nlohmann::json summary;
  bool summary_written = false;
  std::string plot_error;  // empty: drawn, or not asked for
};

// Writes <dir>/summary.json atomically, draws <dir>/plot.png unless
// --no-plot or the trace has no row, and prints the summary on stdout unless
// --quiet. A failure is handed to `error` as one line (the summary's own
// message, or "plot failed: ...") as it happens, and the rest goes on.
WrittenOutputs write_run_outputs(const OutputOptions& options, const RunResult& run,
                                 const std::function<void(const std::string&)>& error);

// How one process of a distributed run ended ("plant_sim exited with status
// 0"), under the name of its report, <logs>/<name>.json.
struct ProcessEnd {
  std::string name;
  std::string status;
};

// What summary.json takes from the processes' reports (a missing or
// unreadable report counts as empty): rejected_samples and
// no_fresh_command_ticks summed, peak_rss_mib and the status per process
// ("processes"), plant_sim's latency and deadline figures and
// ticks_per_second, the coordinator's view of the states' ages.
nlohmann::json merge_process_reports(const std::filesystem::path& logs,
                                     const std::vector<ProcessEnd>& ends);

}  // namespace teleop::launch
