// The topics of the system with the QoS of the run's mode: one Topic object
// per participant and name, shared by its readers and writers (Cyclone
// rejects a second topic of the same name with another QoS).
#pragma once

#include "teleop/process/common.hpp"

namespace teleop::process {

struct Topics {
  explicit Topics(Context& ctx);
  transport::Topic<msg::SensorSample> sensor;
  transport::Topic<msg::ManipulatorState> state;
  transport::Topic<msg::AccelerationCommand> accel;
  transport::Topic<msg::ActuationCommand> actuation;
  // Recording streams: reliable keep-all, never on the control path.
  transport::Topic<msg::FunctionStatus> function_status;
  transport::Topic<msg::PlantTruth> plant_truth;
};

// Control streams: lockstep → reliable keep-all; realtime → best-effort keep-last-1.
transport::Qos control_qos(const Context& ctx);
transport::Qos recording_qos();

}  // namespace teleop::process
