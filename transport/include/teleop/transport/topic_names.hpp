#pragma once
// Every topic name of the system, in one place. Topics are keyed by
// manipulator index (see idl/teleop.idl), so n manipulators are instances of
// these topics; a system is isolated by partition (partition_for()).

namespace teleop::transport::topic_names {

inline constexpr const char* sensor = "teleop/sensor";                    // SensorSample
inline constexpr const char* state = "teleop/state";                      // ManipulatorState
inline constexpr const char* accel_cmd = "teleop/accel_cmd";              // AccelerationCommand
inline constexpr const char* actuation = "teleop/actuation";              // ActuationCommand
inline constexpr const char* function_status = "teleop/function_status";  // FunctionStatus
inline constexpr const char* plant_truth = "teleop/plant_truth";          // PlantTruth
inline constexpr const char* heartbeat = "teleop/heartbeat";              // Heartbeat
inline constexpr const char* control_request = "teleop/control_request";  // ControlRequest
inline constexpr const char* control_reply = "teleop/control_reply";      // ControlReply

}  // namespace teleop::transport::topic_names
