// The example drive in the registry: register_example_drive() makes
// `drive: example` (teleop::drive::make_drive("example", spec)) known to a
// node executable. Call it in main before teleop::process::node_main.
//
// The node's --drive-arg values, key=value, each key at most once:
//   device=sim              (default) a SimulatedDevice in real-time mode on
//                           the other end of a socketpair: no hardware needed
//   device=/dev/ttyUSB0     a tty, configured raw 8N1
//   baud=1000000            the tty's rate (tty only)
//   counts_per_m=1000000    encoder counts per metre (per rad for a joint)
//   timeout_s=…             the reply timeout (default 20 % of the period)
//   start_timeout_s=1       start()'s wait for the device's first reply
// The simulated device's plant (device=sim only; K_t and the current limit
// are the spec's kt_N_per_A and current_limit_A):
//   mass_kg=1  viscous_Ns_per_m=0  brake_damping_Ns_per_m=20
//   watchdog_s=0.05  position_m=0 (initial position)
// The simulated device answers from its own thread, which inherits the
// scheduling of the thread that makes the drive. Without realtime priority
// on a loaded machine a reply can miss the default timeout (a communication
// fault, and the node brakes): 2 of 3000 periods at 1 kHz on a 2-core
// machine at load 3.4. Raise timeout_s (< the period) or run at SCHED_FIFO.
#pragma once

#include <memory>

#include "example_serial_drive.hpp"
#include "simulated_device.hpp"
#include "teleop/drive/drive.hpp"

namespace teleop::drive::example {

// What a spec's args mean.
struct ExampleDriveArgs {
  bool simulated = true;  // device=sim
  ExampleSerialConfig serial;
  SimulatedDeviceParams device;  // device=sim only
};

// Throws std::invalid_argument naming the arg when one is unknown, not
// key=value, given twice, has a value that does not parse or is out of
// range, or applies to the other kind of device.
ExampleDriveArgs parse_example_drive_args(const DriveSpec& spec);

// The drive the spec's args describe (not yet started); the factory registered as "example".
std::unique_ptr<Drive> make_example_drive(const DriveSpec& spec);

// Registers "example"; throws std::invalid_argument when it already is.
void register_example_drive();

}  // namespace teleop::drive::example
