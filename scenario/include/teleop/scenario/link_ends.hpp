// The two ends of the link for every manipulator of a scenario with one
// (Scenario::link): what the coordinator makes of the states it has, what
// it sends each node, and what a node makes of the commands it has. A node
// on the coordinator's site (LinkSpec::remote false) has both ends at once,
// as if over a link without delay. Shared by the in-process run and the
// distributed processes, so both act alike on the same deliveries
// (control/link.hpp decides those; docs/control.md, "Delay", has the
// control side).
//
// The command is the coordinator's acceleration for i split in two
// (FunctionCoordinator::own_gains): the own gains g = (∂a_i/∂x_i, ∂a_i/∂ẋ_i,
// ∂a_i/∂F̂_i) and the coupling c = a_i − g·z_used, z_used = (x, ẋ, F̂) the
// state of i the coordinator used. The node applies c' + g·z_now with its
// own newest state z_now: without delay that is a_i; with delay the node's
// own loop is closed at its site and only the coupling is delayed. c' is c
// through the node's TDPA port (control/tdpa.hpp).
//
// Real-time contract: noexcept after construction, no allocation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "teleop/control/coordinator.hpp"
#include "teleop/control/link.hpp"
#include "teleop/control/node_controller.hpp"
#include "teleop/control/tdpa.hpp"
#include "teleop/scenario/builders.hpp"
#include "teleop/scenario/scenario.hpp"

namespace teleop::scenario {

// The link's model for a scenario with one (period_s, seed, the two
// directions, the spikes).
control::LinkConfig link_config(const Scenario& scenario);

// A node's state as it crosses to the coordinator.
struct StateCrossing {
  double x_m = 0.0;
  double v_m_s = 0.0;
  double fhat_N = 0.0;
  double e_in_J = 0.0;  // the node's TDPA port's input energy so far
};

// The coordinator's command as it crosses to a node.
struct CommandCrossing {
  double coupling_m_s2 = 0.0;  // c
  control::FunctionCoordinator::OwnGains gains;
  bool hold_requested = false;
  std::uint32_t limits = 0;
  double e_in_J = 0.0;  // the other ports' input energy, this port's share
  // The state of the node the coordinator used (z_used): c + g·z_used is
  // the coordinator's acceleration, which the node checks on the wire.
  StateCrossing used;
};

// The coordinator's end for manipulator i.
class CoordinatorEnd {
 public:
  CoordinatorEnd(const Scenario& scenario, std::size_t manipulator);

  struct View {
    StateCrossing state;
    std::uint64_t age_ticks = 0;  // since the state was made
    double rx_delay_s = 0.0;      // a state delivered this tick: its delay; else NaN
  };
  // Tick k: the state delivered this tick, if any (sent at `sent_tick`).
  // Before the first one, the manipulator's initial position at rest, made
  // at tick 0.
  View receive(std::uint64_t k, const StateCrossing* delivered, std::uint64_t sent_tick) noexcept;
  // After the coordinator's step: what is sent for its acceleration and
  // own gains, with the others' input energy.
  CommandCrossing send(double accel_m_s2, const control::FunctionCoordinator::OwnGains& gains,
                       bool hold_requested, std::uint32_t limits,
                       double others_e_in_J) const noexcept;
  double e_in() const noexcept { return newest_.e_in_J; }

 private:
  bool correct_;  // LinkSpec::own_state_correction: else the command as computed, no gains
  double period_s_;
  StateCrossing newest_;
  std::uint64_t newest_tick_ = 0;
};

// A node's end.
class NodeEnd {
 public:
  NodeEnd(const Scenario& scenario, std::size_t manipulator);

  // The state the node sends at tick k (its estimate, with its port's energy).
  StateCrossing state(const control::NodeEstimate& estimate) const noexcept;

  struct Act {
    HeldCommand held;             // to act on this tick and hold until the next
    double watchdog_age_s = 0.0;  // since the newest command arrived (the graded watchdog)
    std::optional<std::uint64_t> command_age_ticks;  // since it was made (none yet: nullopt)
    double rx_delay_s = 0.0;  // a command delivered this tick: its delay; else NaN
  };
  // Tick k at t: the command delivered this tick, if any (sent at
  // `sent_tick`), and the node's estimate. The delay guard holds the node
  // while its newest command is older than max_delay_s.
  Act receive(std::uint64_t k, double t_s, const CommandCrossing* delivered,
              std::uint64_t sent_tick, const control::NodeEstimate& estimate) noexcept;

  const control::TdpaPort& port() const noexcept { return port_; }
  const control::DelayGuard& guard() const noexcept { return guard_; }

 private:
  double mass_kg_;
  double period_s_;
  std::optional<CommandCrossing> newest_;
  std::uint64_t newest_tick_ = 0;
  std::uint64_t arrived_tick_ = 0;
  control::DelayGuard guard_;
  control::TdpaPort port_;
};

// The coordinator's side of the link for every manipulator: the ends, and
// the delay guard over the remote states' ages (while it is disengaged the
// system HOLDs). Tick k: receive() each manipulator's delivery, then
// settle(), the coordinator's step, then send() each command. The
// in-process run and the distributed coordinator both go through it.
class CoordinatorLinkSide {
 public:
  explicit CoordinatorLinkSide(const Scenario& scenario);

  // Manipulator i's state delivered at tick k (nullptr: none arrived; a
  // node beside the coordinator delivers its own at once, sent at k).
  CoordinatorEnd::View receive(std::size_t i, std::uint64_t k, const StateCrossing* delivered,
                               std::uint64_t sent_tick) noexcept;
  // After every receive of tick k at t: the guard over the oldest remote
  // state; on re-engaging the coordinator blends back (begin_reengage).
  // Returns whether the system holds.
  bool settle(double t_s, control::FunctionCoordinator& coordinator) noexcept;
  // Manipulator i's command after the coordinator's step.
  CommandCrossing send(std::size_t i, const control::FunctionCoordinator& coordinator,
                       const control::CoordinatorOutput& out) const noexcept;
  bool holding() const noexcept { return holding_; }
  bool remote(std::size_t i) const noexcept { return remote_[i]; }
  std::size_t size() const noexcept { return ends_.size(); }

 private:
  std::vector<CoordinatorEnd> ends_;
  std::vector<bool> remote_;
  double period_s_;
  double reengage_rate_;
  control::DelayGuard guard_;
  double oldest_s_ = 0.0;  // this tick's oldest remote state
  bool holding_ = false;
};

}  // namespace teleop::scenario
