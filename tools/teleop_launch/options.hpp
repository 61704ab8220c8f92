// teleop_launch's command line: the options it shares with the processes
// (and hands on to them), where the run goes, and its own.
#pragma once

#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "teleop/launch/outputs.hpp"
#include "teleop/process/common.hpp"

namespace teleop_launch {

struct LaunchOptions {
  teleop::process::CommonOptions common;  // handed on to every process
  teleop::launch::OutputOptions out;
  std::string bin_dir;      // where the process executables are (empty: found)
  std::string start_order;  // comma-separated names, or "shuffle" (empty: plan order)
  int start_delay_ms = 0;
  bool keep_going = false;
  bool restart = false;
  int restart_delay_ms = 500;
  bool standby = false;  // a hot-standby function_coordinator too
  int xmit_lossiness = 0;
  std::string cpus;
  std::string drive;  // every node's drive instead of the scenario's (empty: the scenario's)
  // With a link: the other site's DDS domain (default: --domain + 1).
  std::uint32_t remote_domain = 0;
  bool remote_domain_given = false;
};

// Bad input (exit 2); what() is the one-line message.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

void add_launch_options(CLI::App& app, LaunchOptions& options);

}  // namespace teleop_launch
