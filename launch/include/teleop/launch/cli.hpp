// Small pieces shared by the executables' mains: a terminal progress bar,
// output-directory preparation, CPU pinning and the exit-code convention
// (0 success, 1 run failure, 2 bad input / usage, 3 completed with faults,
// 130 interrupted). The stop signals (install_stop_signals(), stop_signal())
// are in stop_signals.hpp, included here for the mains.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "teleop/launch/stop_signals.hpp"

namespace teleop::launch {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;
// The run completed, but a process died on the way (--keep-going / --restart).
inline constexpr int kExitFaults = 3;
inline constexpr int kExitInterrupted = 130;

// --link KEY=VALUE,... and --delay-compensation none|tdpa, which
// scenario::apply_link_options applies: teleop_sim's and every process's.
void add_link_options(CLI::App& app, std::string& link_spec, std::string& delay_compensation);

// Progress on stderr, drawn only when stderr is a terminal.
class ProgressBar {
 public:
  explicit ProgressBar(std::string label);
  void update(std::uint64_t done, std::uint64_t total);
  void finish();

 private:
  std::string label_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_{};
};

// Creates `dir` for a run's outputs. If it exists: fails unless `force`, in
// which case the known output files inside are removed. Throws
// std::runtime_error with a message that names the directory.
void prepare_output_dir(const std::filesystem::path& dir, bool force);

// Parses a CPU list as taskset and cpuset write it ("0", "0,1", "0-3,6"):
// sorted, without duplicates. Throws std::invalid_argument naming the bad
// item (empty items, reversed ranges, numbers above 1023).
std::vector<int> parse_cpu_list(const std::string& list);

// Restricts this process, and so every process and thread it starts from
// now on, to `cpus`. Throws std::runtime_error naming the CPUs this process
// may use when the kernel refuses (a CPU that is offline or not ours).
void pin_to_cpus(const std::vector<int>& cpus);

}  // namespace teleop::launch
