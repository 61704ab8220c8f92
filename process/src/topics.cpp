#include "teleop/process/topics.hpp"

#include <algorithm>

namespace teleop::process {

transport::Qos control_qos(const Context& ctx) {
  if (ctx.options.mode == Mode::lockstep) {
    return transport::qos::lockstep(std::chrono::seconds(1));
  }
  return transport::qos::realtime_stream(ctx.scenario.period_s, 50);
}

// Reliable keep-all: the recorder never loses a row, and the writer's cache
// holds only unacknowledged samples (bounded by Cyclone's WHC watermarks,
// beyond which write() blocks: back-pressure rather than loss). A keep-last
// history of N would be kept in full by the writer (N samples of memory per
// instance) and would overwrite rows the recorder has not read yet.
transport::Qos command_qos(const Context& ctx) {
  transport::Qos q = control_qos(ctx);
  if (ctx.options.mode == Mode::realtime) {
    q.exclusive_ownership(0);
    q.liveliness_manual_by_topic(
        std::chrono::nanoseconds(std::max<std::int64_t>(2 * ctx.period_ns, 1'000'000)));
  }
  return q;
}

transport::Qos recording_qos() { return transport::qos::lockstep(std::chrono::seconds(1)); }

Topics::Topics(Context& ctx)
    : sensor(ctx.participant, control_qos(ctx)),
      state(ctx.participant, control_qos(ctx)),
      accel(ctx.participant, command_qos(ctx)),
      actuation(ctx.participant, control_qos(ctx)),
      function_status(ctx.participant, recording_qos()),
      plant_truth(ctx.participant, recording_qos()),
      control_request(ctx.participant, recording_qos()),
      control_reply(ctx.participant, recording_qos()) {}

}  // namespace teleop::process
