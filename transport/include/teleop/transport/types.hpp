#pragma once
// The idlc-generated wire types (idl/teleop.idl -> teleop.h), C++ aliases for
// them, and the traits mapping each type to its topic descriptor and its
// topic name. Adding a type to the IDL means adding one specialisation here.

#include <concepts>

#include <teleop.h>  // generated; C struct teleop_msg_X and teleop_msg_X_desc

#include "teleop/transport/topic_names.hpp"

namespace teleop::msg {

using SensorSample = ::teleop_msg_SensorSample;
using ManipulatorState = ::teleop_msg_ManipulatorState;
using AccelerationCommand = ::teleop_msg_AccelerationCommand;
using ActuationCommand = ::teleop_msg_ActuationCommand;
using FunctionStatus = ::teleop_msg_FunctionStatus;
using PlantTruth = ::teleop_msg_PlantTruth;
using Heartbeat = ::teleop_msg_Heartbeat;
using HeartbeatEcho = ::teleop_msg_HeartbeatEcho;
using LinkStamp = ::teleop_msg_LinkStamp;
using NodeLinkFigures = ::teleop_msg_NodeLinkFigures;
using ControlRequest = ::teleop_msg_ControlRequest;
using ControlReply = ::teleop_msg_ControlReply;

inline constexpr unsigned max_manipulators = teleop_msg_MAX_MANIPULATORS;
inline constexpr unsigned max_heartbeat_echoes = teleop_msg_MAX_HEARTBEAT_ECHOES;

}  // namespace teleop::msg

namespace teleop::transport {

/// Primary template is empty: Topic<T> of a non-wire type fails the WireType
/// concept at compile time.
template <class T>
struct TopicTraits {};

#define TELEOP_TRANSPORT_TOPIC_TRAITS(Type, topic_name)             \
  template <>                                                       \
  struct TopicTraits<::teleop_msg_##Type> {                         \
    static const dds_topic_descriptor_t* descriptor() noexcept {    \
      return &::teleop_msg_##Type##_desc;                           \
    }                                                               \
    static constexpr const char* default_name = topic_name;         \
    static constexpr const char* type_name = "teleop::msg::" #Type; \
  }

TELEOP_TRANSPORT_TOPIC_TRAITS(SensorSample, topic_names::sensor);
TELEOP_TRANSPORT_TOPIC_TRAITS(ManipulatorState, topic_names::state);
TELEOP_TRANSPORT_TOPIC_TRAITS(AccelerationCommand, topic_names::accel_cmd);
TELEOP_TRANSPORT_TOPIC_TRAITS(ActuationCommand, topic_names::actuation);
TELEOP_TRANSPORT_TOPIC_TRAITS(FunctionStatus, topic_names::function_status);
TELEOP_TRANSPORT_TOPIC_TRAITS(PlantTruth, topic_names::plant_truth);
TELEOP_TRANSPORT_TOPIC_TRAITS(Heartbeat, topic_names::heartbeat);
TELEOP_TRANSPORT_TOPIC_TRAITS(ControlRequest, topic_names::control_request);
TELEOP_TRANSPORT_TOPIC_TRAITS(ControlReply, topic_names::control_reply);

#undef TELEOP_TRANSPORT_TOPIC_TRAITS

/// True for the generated wire types.
template <class T>
concept WireType = requires {
  { TopicTraits<T>::descriptor() } -> std::same_as<const dds_topic_descriptor_t*>;
};

}  // namespace teleop::transport
