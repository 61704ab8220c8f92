#include "teleop/launch/outputs.hpp"

#include <exception>
#include <fstream>
#include <initializer_list>
#include <iostream>

#include "teleop/launch/plot.hpp"
#include "teleop/record/report.hpp"

namespace teleop::launch {

void add_output_options(CLI::App& app, OutputOptions& o, const std::string& what,
                        const std::string& quiet_help) {
  app.add_option("--out,-o", o.dir, "output directory for the " + what)->required();
  app.add_flag("--force", o.force, "overwrite the outputs in an existing output directory");
  app.add_flag("--no-plot", o.no_plot, "do not render plot.png");
  app.add_flag("--quiet,-q", o.quiet, quiet_help);
}

WrittenOutputs write_run_outputs(const OutputOptions& o, const RunResult& run,
                                 const std::function<void(const std::string&)>& error) {
  const std::filesystem::path dir(o.dir);
  WrittenOutputs out;
  out.summary = record::make_summary(run.scenario, run.mode, run.metrics, run.wall_s, run.extra);
  try {
    record::write_json_atomic(dir / "summary.json", out.summary);
    out.summary_written = true;
  } catch (const std::exception& e) {
    error(e.what());
  }
  if (!run.scenario.phases.empty() || !run.requests.empty()) {
    try {
      record::write_text_atomic(dir / "events.jsonl",
                                record::phase_events(run.scenario, run.metrics, run.requests));
    } catch (const std::exception& e) {
      error(e.what());
    }
  }
  if (!o.no_plot && run.rows > 0) {
    try {
      write_plot(dir);
    } catch (const std::exception& e) {
      out.plot_error = e.what();
      error("plot failed: " + out.plot_error);
    }
  }
  if (!o.quiet) {
    record::print_summary(std::cout, out.summary, dir, o.no_plot ? "" : "plot.png", out.plot_error);
  }
  return out;
}

namespace {

// The largest of each key's values seen so far.
void worst_keys(const nlohmann::json& from, std::initializer_list<const char*> keys,
                nlohmann::json& to) {
  for (const char* key : keys) {
    if (from.contains(key) && (!to.contains(key) || from[key] > to[key])) to[key] = from[key];
  }
}

nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception&) {
    return nullptr;
  }
}

void copy_keys(const nlohmann::json& from, std::initializer_list<const char*> keys,
               nlohmann::json& to) {
  for (const char* key : keys) {
    if (from.contains(key)) to[key] = from[key];
  }
}

}  // namespace

nlohmann::json merge_process_reports(const std::filesystem::path& logs,
                                     const std::vector<ProcessEnd>& ends) {
  nlohmann::json extra;
  nlohmann::json processes = nlohmann::json::object();
  nlohmann::json rss = nlohmann::json::object();
  nlohmann::json clock_offsets = nlohmann::json::object();
  std::uint64_t rejected = 0;
  std::uint64_t no_fresh = 0;
  for (const ProcessEnd& end : ends) {
    const nlohmann::json rep = read_json(logs / (end.name + ".json"));
    processes[end.name] = {{"status", end.status}};
    if (!rep.is_object()) continue;
    rejected += rep.value("rejected_samples", std::uint64_t{0});
    no_fresh += rep.value("no_fresh_command_ticks", std::uint64_t{0});
    rss[end.name] = static_cast<double>(rep.value("peak_rss_kib", 0L)) / 1024.0;
    // Each process's estimate of each peer's clock offset (heartbeat round trips).
    if (rep.contains("clock_offsets")) clock_offsets[end.name] = rep["clock_offsets"];
    if (end.name == "plant_sim" || rep.contains("drive")) {
      // The sites' clocks (plant_sim, the nodes with a local drive): the
      // worst site's figure.
      worst_keys(rep,
                 {"deadline_miss_fraction", "deadline_miss_on_time_fraction", "latency_p50_us",
                  "latency_p99_us", "latency_max_us", "late_actuations", "plant_overruns"},
                 extra);
      if (rep.contains("ticks_per_second") &&
          (!extra.contains("ticks_per_second") ||
           rep["ticks_per_second"] < extra["ticks_per_second"])) {
        extra["ticks_per_second"] = rep["ticks_per_second"];
      }
    }
    if (end.name == "function_coordinator") {
      // Realtime: what each node's commands saw of the other nodes' states.
      copy_keys(rep, {"other_state_age_us", "hold_episodes", "stale_state_ticks"}, extra);
    }
  }
  extra["rejected_samples"] = rejected;
  extra["no_fresh_command_ticks"] = no_fresh;
  extra["peak_rss_mib"] = rss;
  extra["clock_offsets"] = clock_offsets;
  extra["processes"] = processes;
  return extra;
}

}  // namespace teleop::launch
