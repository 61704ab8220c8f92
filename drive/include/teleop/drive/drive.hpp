// The drive interface of a manipulator node (the hardware-interface pattern
// of ros2_control): what a node needs of a motor drive, and nothing of how
// the drive is reached. No DDS, scenario or logging in this library.
//
// A node with a polled drive owns its period clock: at each release it reads
// the drive (the encoder position and the current the drive held over the
// last period), runs its observers and control, and writes the current to
// hold until the next write. The node's math is the same whatever the drive.
//
// Realtime contract of an implementation:
// - read() and write() are called once per period from the node's realtime
//   thread. They must not block beyond a bound the implementation documents
//   (a bus transfer with a timeout well under the period), allocate, log or
//   take a lock another thread may hold for long. A transfer that fails or
//   times out is reported as a fault bit in the next reading, never thrown.
// - start() and stop() run off the realtime path: start() opens the bus and
//   checks the device (it may throw std::runtime_error with a message for the
//   user); stop() leaves the drive with zero current and braking, and may be
//   called more than once.
// - A drive that sees no write() for longer than its own watchdog (a real
//   drive's, configured on the device) must cut the current by itself: the
//   node cannot when its own process is gone.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace teleop::drive {

// What the drive does with the current it is given.
enum class Mode : std::uint8_t {
  active = 0,  // hold current_A
  brake = 1,   // zero current, windings shorted (dynamic braking) or brake closed
  off = 2,     // zero current, power stage disabled: the manipulator coasts
};
const char* to_string(Mode mode) noexcept;

// Fault bits a reading carries (0: none). A node that reads any fault stops
// using the reading's position for control and commands Mode::brake.
enum Fault : std::uint32_t {
  fault_communication = 1u << 0,  // no valid reply within the transfer's timeout
  fault_encoder = 1u << 1,        // encoder error reported by the device
  fault_overcurrent = 1u << 2,
  fault_overtemperature = 1u << 3,
  fault_undervoltage = 1u << 4,
  fault_device = 1u << 31,  // any other fault the device reports
};
// "communication, encoder" …, "none" for 0.
std::string describe_faults(std::uint32_t faults);

struct Reading {
  double position_m = 0.0;         // the manipulator's coordinate (m, or rad for a joint)
  double applied_current_A = 0.0;  // the current held over the last period
  std::uint32_t faults = 0;
};

struct Command {
  double current_A = 0.0;  // used in Mode::active only
  Mode mode = Mode::off;
};

class Drive {
 public:
  Drive() = default;
  Drive(const Drive&) = delete;
  Drive& operator=(const Drive&) = delete;
  virtual ~Drive() = default;

  virtual void start() = 0;
  virtual Reading read() noexcept = 0;
  virtual void write(const Command& command) noexcept = 0;
  virtual void stop() noexcept = 0;
};

// What a drive factory is told about the manipulator it drives.
struct DriveSpec {
  std::string manipulator_id;
  double period_s = 0.001;  // the period read/write are called at
  double kt_N_per_A = 1.0;  // the scenario's force constant (for a drive's own checks)
  double current_limit_A = 0.0;
  std::vector<std::string> args;  // the node's --drive-arg values, as given
};
using Factory = std::function<std::unique_ptr<Drive>(const DriveSpec&)>;

// The drives a node executable knows besides the stock ones (`dds`, `local`).
// A user's node main registers its drive before calling node_main:
//     teleop::drive::register_drive("mycan", [](const DriveSpec& s) { … });
// A scenario that names a drive the executable does not know is refused at
// load (`manipulators[i].drive`).
void register_drive(const std::string& name, Factory factory);
bool has_drive(const std::string& name);
std::unique_ptr<Drive> make_drive(const std::string& name, const DriveSpec& spec);
std::vector<std::string> registered_drives();

}  // namespace teleop::drive
