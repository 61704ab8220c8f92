// One run of teleop_launch: its plan, the children it starts and
// supervises, the recorder, and how the run ended.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/logger.h>

#include "options.hpp"
#include "plan.hpp"
#include "teleop/launch/cli.hpp"
#include "teleop/launch/supervisor.hpp"
#include "teleop/process/recorder.hpp"

namespace teleop_launch {

class Launch {
 public:
  Launch(LaunchOptions options, Plan plan, std::shared_ptr<spdlog::logger> log);

  // Creates the output directory, writes the DDS configuration, starts the
  // recorder and the children, supervises them until the run ends, and
  // writes the outputs. Returns the exit code (teleop/launch/cli.hpp).
  int run();

 private:
  struct PendingRestart {
    std::size_t index;
    std::chrono::steady_clock::time_point at;
  };

  int prepare_output();  // -1: go on, else the exit code
  int start_recorder();  // -1: go on, else the exit code
  void add_children();
  void supervise(const std::atomic<bool>& interrupted);
  bool child_ended(std::size_t index);  // true: the run stops
  void restart_due();
  bool run_over();
  void stop_all();
  int write_outputs();

  LaunchOptions opt_;
  teleop::process::CommonOptions remote_common_;  // with a link: the other site's
  Plan plan_;                                     // child i of the supervisor is plan_.children[i]
  std::filesystem::path dir_;
  std::shared_ptr<spdlog::logger> log_;
  std::unique_ptr<teleop::process::Context> ctx_;  // the recorder's
  std::unique_ptr<teleop::process::Recorder> recorder_;
  teleop::launch::Supervisor sup_;
  teleop::launch::ProgressBar bar_;
  std::vector<std::size_t> clocks_;  // the children that release a site's ticks

  // The outcome.
  int exit_code_ = teleop::launch::kExitOk;
  std::string failure_;              // what ended the run, if a child did
  std::vector<std::string> faults_;  // children that died while the run went on
  std::vector<PendingRestart> restarts_;
  double wall_s_ = 0.0;
};

}  // namespace teleop_launch
