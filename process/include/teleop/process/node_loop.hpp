// A manipulator node's loop as a plain class: velocity estimate, DOB, RFOB
// and acceleration control of one manipulator, driven by the samples it is
// given and returning what to write. No DDS, clock or logging inside: the
// adapter (node_process.cpp) passes the time, writes the outputs and logs
// the events; unit tests drive it with synthetic samples.
//
// The tick: a SensorSample of tick k is observed and answered with the
// ManipulatorState of tick k; the AccelerationCommand of tick k is then
// answered with the ActuationCommand of tick k. In realtime a command that
// does not come within 0.6 of a period (deadline_ns()) is replaced by the
// newest one held (on_deadline), and a newer sensor sample before the
// command acts on the old tick first.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

#include "teleop/control/node_controller.hpp"
#include "teleop/control/node_safety.hpp"
#include "teleop/process/events.hpp"
#include "teleop/process/wire.hpp"
#include "teleop/scenario/link_ends.hpp"
#include "teleop/scenario/scenario.hpp"

namespace teleop::process {

class NodeLoop {
 public:
  // `ticks`: the run's length; `lockstep`: wait for every command (no deadline).
  NodeLoop(const scenario::Scenario& s, std::size_t manipulator, std::uint64_t ticks,
           bool lockstep);

  // What to write after an event, in this order: the actuation, then the state.
  struct Out {
    std::optional<msg::ActuationCommand> actuation;
    std::optional<msg::ManipulatorState> state;
    bool any() const noexcept { return actuation || state; }
  };

  Out on_sensor(const msg::SensorSample& sample, std::int64_t now_ns);
  // An inner step m = 1 … N − 1 of tick k (scenario inner_period_s, a node
  // with a polled drive only): observe the drive's reading one inner period
  // after the last observation and actuate the newest command held, as
  // scenario::inner_step does in process (age: that command's tick to
  // k·Ts + m·T_inner). Tick k's own actuation must have been made.
  scenario::NodeActuation inner_step(std::uint64_t tick, int m, double position_m,
                                     double applied_current_A);
  int inner_steps() const noexcept { return steps_; }
  Out on_command(const msg::AccelerationCommand& command, std::int64_t now_ns);
  // Realtime: once deadline_ns() has passed, acts on the newest command held.
  Out on_deadline(std::int64_t now_ns);

  // Realtime: when on_deadline is due (0: no tick waits for its command).
  std::int64_t deadline_ns() const noexcept { return pending_ && !lockstep_ ? deadline_ns_ : 0; }
  // Every tick of the run actuated, none waiting.
  bool finished() const noexcept { return ticks_done_ >= ticks_ && !pending_; }
  bool started() const noexcept { return first_sensed_.has_value(); }
  bool waiting_for_command() const noexcept { return pending_.has_value(); }
  std::uint64_t ticks_done() const noexcept { return ticks_done_; }
  std::uint64_t next_sensor_tick() const noexcept { return next_sensor_tick_; }
  // Leaving abnormally: zero current in SAFE for the drive, at once.
  msg::ActuationCommand abort_actuation() const noexcept {
    return safe_actuation(me_, next_sensor_tick_);
  }

  struct Stats {
    std::uint64_t no_fresh_command = 0;  // ticks actuated without their own command
    std::int64_t sensor_age_sum_ns = 0;  // sensor published → taken here
    std::uint64_t sensor_age_count = 0;
    std::int64_t command_age_sum_ns = 0;  // sensor published → its command taken here
    std::uint64_t command_age_count = 0;
  };
  const Stats& stats() const noexcept { return stats_; }
  const RejectCounts& rejected() const noexcept { return gate_.counts(); }
  EventLog& events() noexcept { return events_; }

 private:
  msg::ActuationCommand actuate(bool fresh);
  // actuate_node with the newest command at inner step m of tick k (m = 0:
  // the tick itself), logging a mode change or the brake stage.
  scenario::NodeActuation act_on_newest(std::uint64_t tick, int m);
  bool acceptable(const msg::SensorSample& sample);
  bool acceptable(const msg::AccelerationCommand& command);
  bool acceptable_across(const msg::AccelerationCommand& command);
  // With a link: what the node's end makes at tick k of the command that
  // arrived since the last tick (arrived_; none: nothing new).
  void through_link(std::uint64_t k);

  std::size_t me_;
  std::uint64_t ticks_;
  double period_s_;
  int steps_;       // inner steps per tick (N)
  double inner_s_;  // the inner period
  bool lockstep_;
  std::int64_t command_wait_ns_;
  double max_command_accel_;
  control::NodeController node_;
  control::NodeSafety safety_;
  SampleGate gate_;
  EventLog events_;
  Stats stats_;

  std::optional<std::uint64_t> pending_;  // the tick whose command we wait for
  std::int64_t deadline_ns_ = 0;
  std::int64_t pending_sensor_ns_ = 0;
  std::uint64_t next_sensor_tick_ = 0;  // lowest tick still acceptable
  std::uint64_t ticks_done_ = 0;
  std::optional<msg::AccelerationCommand> newest_;
  control::NodeEstimate estimate_;
  std::optional<std::uint64_t> first_sensed_;
  std::optional<std::uint64_t> last_observed_;  // in inner steps: k·N + m
  control::NodeMode last_mode_ = control::NodeMode::active;
  bool braking_ = false;
  // With a link: the node's end, what it made of the newest delivery, and
  // (realtime, across the link) the command arrived since the last tick.
  std::optional<scenario::NodeEnd> end_;
  bool across_ = false;  // realtime, and the node is not on the coordinator's site
  scenario::NodeEnd::Act act_;
  std::optional<msg::AccelerationCommand> arrived_;
};

}  // namespace teleop::process
