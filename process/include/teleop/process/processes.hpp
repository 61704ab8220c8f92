// The loops of the distributed system's processes (DESIGN.md §3). Each runs
// until its run ends, a fatal error, or SIGINT/SIGTERM, and returns the
// process's exit code (launch::kExit*). The mains only parse and call these.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "teleop/process/common.hpp"

namespace teleop::process {

// A manipulator node: velocity estimate, DOB, RFOB and acceleration control
// of one manipulator (index into the scenario), fed by SensorSamples and
// AccelerationCommands, publishing ManipulatorState and ActuationCommand.
int run_node(Context& ctx, std::size_t manipulator);

// A node with a polled drive (its manipulators[i].drive is not `dds`): the
// node owns its site's tick clock, reads and writes the drive each period
// and records the manipulator's truth; `drive_args` are --drive-arg's
// KEY=VALUE strings for a registered drive.
int run_drive_node(Context& ctx, std::size_t manipulator,
                   const std::vector<std::string>& drive_args);

// The whole main of master_node / slave_node: the common options plus
// --manipulator (default: the scenario's only manipulator of `role`),
// --drive and --drive-arg.
int node_main(int argc, char** argv, scenario::Role role);

// Finds the manipulator a node process drives: `id` if given, else the only
// one with `role`. Throws std::invalid_argument with a clear message.
std::size_t select_manipulator(const scenario::Scenario& s, const std::string& id,
                               scenario::Role role);

// The function coordinator: T, per-function controllers, back-transform.
// A standby coordinator runs hot with a lower ownership strength: the nodes
// get its commands only while the primary is silent (realtime mode).
int run_coordinator(Context& ctx, std::uint32_t instance, bool standby = false);

// Test hooks on plant_sim's realtime tick clock (plant_sim --start-offset-s,
// --clock-skew-ppm), to run two sites whose clocks have a chosen phase and
// rate between them; for tests only.
struct PlantClock {
  // When set, tick 0 is released at the first whole multiple of the period
  // on CLOCK_MONOTONIC at least 20 ms ahead, plus this offset: on one
  // machine (one CLOCK_MONOTONIC) two plant_sims with offsets a and b tick
  // with a phase of (b − a) mod period between them. Unset: 20 ms after
  // start-up, whatever the phase.
  std::optional<double> start_offset_s;
  // The period is scaled by (1 + ppm·10⁻⁶), as a crystal that far off
  // would. Simulated time stays k·period_s.
  double skew_ppm = 0.0;
};

// The plant simulator for a subset of the manipulators (scenario indices);
// owns simulated time in lockstep and the period clock in realtime.
int run_plant(Context& ctx, const std::vector<std::size_t>& manipulators,
              const PlantClock& clock = {});

// Parses "master,slave" (ids) into scenario indices; empty means all.
std::vector<std::size_t> parse_manipulator_list(const scenario::Scenario& s,
                                                const std::string& list);

}  // namespace teleop::process
