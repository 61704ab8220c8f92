// The recording queue lives in runtime/ (shared with teleop_sim); the
// processes use it under this name.
#pragma once

#include "teleop/runtime/recording_queue.hpp"

namespace teleop::process {
using runtime::RecordingQueue;
}  // namespace teleop::process
