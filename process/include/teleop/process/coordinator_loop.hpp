// The function coordinator's loop as a plain class: T, one controller per
// function and the back-transform, driven by the node states it is given
// and returning the commands and the recorded status to write. No DDS,
// clock or logging inside (coordinator_process.cpp is the adapter).
//
// Lockstep: the gathered tick, exactly as teleop_sim computes it — every
// node's state of tick k, then one step for all. Realtime: every node served
// at its own rhythm (PerNodeServer), from its own state and the newest held
// state of the others, with the state watchdog by arrival time.
//
// With a link (Scenario::link) every state reaches the coordinator through
// its end (scenario::CoordinatorLinkSide, as in process): in lockstep each
// tick's state is the one delivered for it (teleop_link re-stamps a remote
// node's; a node beside the coordinator delivers its own), and the commands
// carry the coupling and the own gains. In realtime the coordinator's site
// clocks it: tick k is computed once every node on its site has sent its
// state of tick k, with the newest state of each node across the link (a
// state that arrived since the last tick is that tick's delivery).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>

#include "teleop/control/coordinator.hpp"
#include "teleop/process/events.hpp"
#include "teleop/process/per_node_server.hpp"
#include "teleop/process/wire.hpp"
#include "teleop/scenario/link_ends.hpp"
#include "teleop/scenario/scenario.hpp"

namespace teleop::process {

class CoordinatorLoop {
 public:
  CoordinatorLoop(const scenario::Scenario& s, std::uint64_t ticks, bool lockstep,
                  std::uint32_t instance);

  // What to write after serve(): one command per node answered, and the
  // statuses to record (one per tick).
  struct Out {
    std::array<msg::AccelerationCommand, control::kMaxManipulators> commands{};
    std::size_t command_count = 0;
    std::array<msg::FunctionStatus, control::kMaxManipulators> statuses{};
    std::size_t status_count = 0;
  };

  // Takes one node state; false when it is rejected (and counted).
  bool on_state(const msg::ManipulatorState& state, std::int64_t now_ns);
  // An operator request: checked against the scenario and scheduled for
  // its tick (its at_tick, or the next one to compute); the reply to write.
  msg::ControlReply on_request(const msg::ControlRequest& request);

  // After the states at hand are taken: computes what is due.
  const Out& serve(std::int64_t now_ns);

  bool finished() const noexcept { return finished_; }
  bool started() const noexcept { return started_; }
  // Lockstep: the lowest tick not yet computed; realtime: the oldest next tick of any node.
  std::uint64_t next_tick() const noexcept { return next_tick_; }
  std::uint64_t serves() const noexcept { return serves_; }
  // Steps (serves, realtime) whose J(q) was singular.
  std::uint64_t singular_ticks() const noexcept { return singular_ticks_; }
  // Realtime without a link: the per-node service (ages, HOLD episodes);
  // throws in lockstep and with a link (per_node() false).
  const PerNodeServer& server() const { return server_.value(); }
  bool per_node() const noexcept { return server_.has_value(); }
  const RejectCounts& rejected() const noexcept { return gate_.counts(); }
  EventLog& events() noexcept { return events_; }

 private:
  void compute_gathered(std::uint64_t tick);
  // Counts a singular step and logs the first of an episode.
  void note_singular(bool singular, std::uint64_t tick) noexcept;
  void serve_each(std::int64_t now_ns);

  struct Latest {
    bool valid = false;
    std::uint64_t tick = 0;
    double x = 0, v = 0, f = 0;
    std::int64_t sensor_ns = 0;
    msg::LinkStamp link{};
    bool fresh = false;  // arrived since the last computed tick
  };
  // Realtime with a link: computes the newest tick every node on the
  // coordinator's site has reached.
  void serve_link();
  // With a link: tick k through the ends, the coordinator's step, the
  // commands and the status.
  void compute_through_link(std::uint64_t tick);

  const scenario::Scenario& scenario_;
  // Whether the system is clutched from a tick on, as the accepted
  // requests leave it (clutch on/off, and a phase request ends a clutch).
  std::map<std::uint64_t, bool> clutched_from_tick_;
  std::size_t n_;
  std::uint64_t ticks_;
  double period_s_;
  bool lockstep_;
  std::uint32_t instance_;
  double reengage_rate_;
  control::FunctionCoordinator coordinator_;
  control::CoordinatorOutput output_;
  std::optional<PerNodeServer> server_;
  std::optional<scenario::CoordinatorLinkSide> link_;
  SampleGate gate_;
  EventLog events_;
  Out out_;
  std::array<Latest, control::kMaxManipulators> latest_{};
  control::Vec x_, v_, f_;
  std::uint64_t next_tick_ = 0;
  std::uint64_t serves_ = 0;
  std::optional<std::uint64_t> last_status_tick_;
  bool started_ = false;
  bool finished_ = false;
  bool computed_any_ = false;
  bool logged_join_ = false;
  bool singular_ = false;  // the last step's J(q) was singular
  std::uint64_t singular_ticks_ = 0;
};

}  // namespace teleop::process
