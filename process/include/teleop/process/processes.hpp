// The loops of the distributed system's processes (DESIGN.md §3). Each runs
// until its run ends, a fatal error, or SIGINT/SIGTERM, and returns the
// process's exit code (runtime::kExit*). The mains only parse and call these.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "teleop/process/common.hpp"

namespace teleop::process {

// A manipulator node: velocity estimate, DOB, RFOB and acceleration control
// of one manipulator (index into the scenario), fed by SensorSamples and
// AccelerationCommands, publishing ManipulatorState and ActuationCommand.
int run_node(Context& ctx, std::size_t manipulator);

// Finds the manipulator a node process drives: `id` if given, else the only
// one with `role`. Throws std::invalid_argument with a clear message.
std::size_t select_manipulator(const runtime::Scenario& s, const std::string& id,
                               runtime::Role role);

// The function coordinator: T, per-function controllers, back-transform.
// A standby coordinator runs hot with a lower ownership strength: the nodes
// get its commands only while the primary is silent (realtime mode).
int run_coordinator(Context& ctx, std::uint32_t instance, bool standby = false);

// The plant simulator for a subset of the manipulators (scenario indices);
// owns simulated time in lockstep and the period clock in realtime.
int run_plant(Context& ctx, const std::vector<std::size_t>& manipulators);

// Parses "master,slave" (ids) into scenario indices; empty means all.
std::vector<std::size_t> parse_manipulator_list(const runtime::Scenario& s,
                                                const std::string& list);

}  // namespace teleop::process
