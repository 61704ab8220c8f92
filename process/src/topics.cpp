#include "teleop/process/topics.hpp"

namespace teleop::process {

transport::Qos control_qos(const Context& ctx) {
  if (ctx.options.mode == Mode::lockstep) {
    return transport::qos::lockstep(std::chrono::seconds(1));
  }
  return transport::qos::realtime_stream(ctx.scenario.period_s, 50);
}

transport::Qos recording_qos() { return transport::qos::command(8192); }

Topics::Topics(Context& ctx)
    : sensor(ctx.participant, control_qos(ctx)),
      state(ctx.participant, control_qos(ctx)),
      accel(ctx.participant, control_qos(ctx)),
      actuation(ctx.participant, control_qos(ctx)),
      function_status(ctx.participant, recording_qos()),
      plant_truth(ctx.participant, recording_qos()) {}

}  // namespace teleop::process
