#pragma once
// Umbrella header of teleop_transport.
#include "teleop/transport/config.hpp"
#include "teleop/transport/entity.hpp"
#include "teleop/transport/error.hpp"
#include "teleop/transport/listener.hpp"
#include "teleop/transport/log.hpp"
#include "teleop/transport/participant.hpp"
#include "teleop/transport/qos.hpp"
#include "teleop/transport/shutdown.hpp"
#include "teleop/transport/topic.hpp"
#include "teleop/transport/topic_names.hpp"
#include "teleop/transport/types.hpp"
#include "teleop/transport/waitset.hpp"
