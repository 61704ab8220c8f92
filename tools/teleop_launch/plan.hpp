// What teleop_launch will run, checked before anything touches the disk: the
// scenario, the processes in the order they start, their executables and
// command lines.
#pragma once

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "options.hpp"
#include "teleop/launch/supervisor.hpp"
#include "teleop/scenario/scenario.hpp"

namespace teleop_launch {

// One child of the run: its name (log and report file names), the program,
// its executable and the arguments only it gets.
struct Planned {
  std::string name;
  std::string program;
  std::vector<std::string> args;
  std::filesystem::path executable;
  // It releases its site's ticks (plant_sim, or a node with a local
  // drive): the run is over when every one of them has ended.
  bool clock = false;
  // With a link: 0 on the coordinator's site (--domain), 1 on the other
  // (--remote-domain), teleop_link between them.
  int site = 0;
};

struct Plan {
  teleop::scenario::Scenario scenario;
  std::vector<Planned> children;  // in start order
};

// plant_sim for the manipulators with a `dds` drive (none: no plant_sim;
// some: `--manipulators` those), one node per manipulator (master_node /
// slave_node by role, named <program>.<id> when the role is not unique; a
// node with a local drive owns its site's clock), function_coordinator, and
// with `standby` function_coordinator.standby. `drive`: given, every node
// gets --drive with it (the scenario's drives were set to it).
// With a link (Scenario::link) each process goes on its site: the nodes
// and the coordinator where `between` puts them, a plant_sim on each site
// for the dds manipulators whose nodes are there ("plant_sim" on the
// coordinator's, "plant_sim.remote" on the other), and teleop_link, the
// link, first (it forwards what crosses between the sites' domains).
std::vector<Planned> plan_processes(const teleop::scenario::Scenario& s, bool standby,
                                    const std::string& drive = {});

// The plan in --start-order: "shuffle", or every name once, comma-separated
// (empty: as planned). Throws UsageError naming an unknown or missing name.
std::vector<Planned> order_processes(std::vector<Planned> plan, const std::string& order);

// Loads and checks the scenario and the options the way the processes will
// (UsageError), pins the launcher to --cpus (UsageError), plans and orders
// the processes (UsageError) and finds their executables (std::runtime_error).
Plan make_plan(const LaunchOptions& options);

// How `child` is started: the shared options as given (the DDS
// configuration the launcher wrote in <dir>/logs), its report and log in
// <dir>/logs, its own arguments.
teleop::launch::ChildSpec child_spec(const Planned& child,
                                     const teleop::process::CommonOptions& options,
                                     const std::filesystem::path& dir,
                                     std::chrono::milliseconds start_delay);

// The launcher's Cyclone configuration: loopback on `domain`, and with
// `xmit_lossiness` > 0 that many outgoing packets per thousand dropped.
std::string dds_config_xml(std::uint32_t domain, int xmit_lossiness);

}  // namespace teleop_launch
