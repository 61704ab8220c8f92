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
  // Operator requests and their replies: reliable keep-all, volatile.
  transport::Topic<msg::ControlRequest> control_request;
  transport::Topic<msg::ControlReply> control_reply;
};

// Control streams: lockstep → reliable keep-all; realtime → best-effort keep-last-1.
transport::Qos control_qos(const Context& ctx);
// Acceleration commands: in realtime additionally EXCLUSIVE ownership with a
// liveliness lease of two periods (at least 1 ms), so that a hot-standby
// coordinator's commands reach the nodes as soon as the primary falls
// silent; only the strongest live coordinator's commands are delivered.
transport::Qos command_qos(const Context& ctx);
// Ownership strength of a coordinator writer.
inline constexpr std::int32_t kPrimaryStrength = 100;
inline constexpr std::int32_t kStandbyStrength = 50;
transport::Qos recording_qos();
// Recording samples go out in batches of this many ticks (one message each,
// write batching): the recorder wakes once per batch, not per sample.
inline constexpr std::size_t kRecordingBatch = 8;

}  // namespace teleop::process
