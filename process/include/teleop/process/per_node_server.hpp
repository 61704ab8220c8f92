// The function coordinator in realtime mode: each node is served at its
// own rhythm.
//
// When node i's state for its tick k_i arrives, node i's command is
// computed at once from that state and the newest state held from every
// other node, and only node i is answered; nothing waits for another site.
// Two sites whose plants tick on their own clocks (a phase between them, a
// drift of tens of ppm) so never delay each other: what one site's command
// sees of the other is a state of some age, below a period in a steady run,
// and that age is measured and reported per node.
//
// Each node has its own chain of coordinator memory (the discrete SMC's
// v_{k−1}, σ_{k−1}, the re-engagement ramp), stepped once per state of
// that node with t = k_i·Ts, so every chain is the controller of
// DESIGN.md §2 sampled at the period. When all states are of the same tick
// (one plant clock, states taken together) every chain computes exactly
// what the gathered lockstep coordinator computes.
//
// The state watchdog is by arrival time, per node: when node i is served,
// another node's state older than hold_after_s makes that node suspect;
// if it is still suspect (no newer state came) a period later, the whole
// system goes to HOLD. When every node is fresh again every chain
// re-engages without a step. The confirmation keeps a stall of the
// machine (after which the plants release the missed ticks at once and
// the nodes' states come in a burst, in any order) from being taken for a
// lost node; a lost node is detected within hold_after_s plus two periods.
//
// Pure: no DDS, no clock of its own (times are passed in), no logging.
// accept() and serve() are noexcept and allocate nothing.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "teleop/control/coordinator.hpp"
#include "teleop/process/histogram.hpp"

namespace teleop::process {

class PerNodeServer {
 public:
  struct Config {
    std::size_t n = 0;  // manipulators (nodes)
    double period_s = 0.0;
    bool watchdog = true;       // HOLD on a stale state
    double hold_after_s = 0.0;  // a state older than this is stale
    double reengage_rate_m_per_s = 0.0;
  };

  // What serve() changed in the system's mode, for the caller to log.
  enum class Event { none, hold_began, reengaged };

  struct Served {
    std::uint64_t tick = 0;              // node i's tick: the command is for it
    double accel_m_s2 = 0.0;             // a_i = (T⁻¹ v)_i
    bool hold = false;                   // the system is in HOLD
    std::uint32_t limit_flags = 0;       // the coordinator's limit functions (LimitFlag bits)
    std::int64_t sensor_publish_ns = 0;  // of node i's state, echoed back
    std::int64_t other_age_ns = 0;       // the oldest other node's state, at serve time
    bool joined = false;                 // node i's first state was of tick > 0: it was running
                          // before this coordinator (a restart); its chain re-engages
    Event event = Event::none;
    std::size_t stale_node = 0;     // hold_began: whose state was stale
    std::int64_t stale_age_ns = 0;  //             and how old
  };

  // `prototype` gives T, the controllers and the force limit; each node's
  // chain is a copy of it.
  PerNodeServer(const control::FunctionCoordinator& prototype, const Config& config);

  // Holds node i's state, arrived at now_ns. False (nothing changes) when
  // it is not newer than the state held for i, or i is out of range.
  bool accept(std::size_t i, std::uint64_t tick, double x_m, double v_m_s, double fhat_N,
              std::int64_t sensor_publish_ns, std::int64_t now_ns) noexcept;

  // Every node has sent a state (nothing is served before).
  bool ready() const noexcept;
  // Node i has a state not served yet.
  bool pending(std::size_t i) const noexcept { return i < config_.n && states_[i].pending; }
  // The newest tick held for node i (0 before any).
  std::uint64_t tick(std::size_t i) const noexcept { return i < config_.n ? states_[i].tick : 0; }

  // An operator request for every node's chain, applied by each at its
  // first step at or after `tick`; false when a chain has no room.
  bool schedule(const control::OperatorRequest& request, std::uint64_t tick) noexcept;

  // Node i's command from its pending state. Requires ready() && pending(i).
  Served serve(std::size_t i, std::int64_t now_ns) noexcept;

  // The function-space view of node i's last serve (ε, ε̇, v), for the
  // recording stream.
  const control::CoordinatorOutput& output(std::size_t i) const noexcept { return out_[i]; }

  // Per node: the age of the oldest other node's state its commands used,
  // in µs (empty for n = 1).
  const Histogram& other_age_us(std::size_t i) const noexcept { return age_us_[i]; }
  // Serves whose oldest other state was older than a period.
  std::uint64_t stale_serves() const noexcept { return stale_serves_; }
  std::uint64_t hold_episodes() const noexcept { return hold_episodes_; }
  bool holding() const noexcept { return holding_; }

 private:
  struct State {
    bool valid = false;
    bool pending = false;
    bool joining = false;  // the first state held was of tick > 0
    std::uint64_t tick = 0;
    double x = 0.0, v = 0.0, f = 0.0;
    std::int64_t sensor_ns = 0;
    std::int64_t arrived_ns = 0;
  };

  Config config_;
  std::int64_t period_ns_ = 0;
  std::int64_t hold_after_ns_ = 0;
  std::vector<control::FunctionCoordinator> chains_;
  std::vector<control::CoordinatorOutput> out_;
  std::vector<Histogram> age_us_;
  std::array<State, control::kMaxManipulators> states_{};
  std::array<bool, control::kMaxManipulators> chain_started_{};
  // When node j's state was first found older than hold_after_s (0: not
  // suspect); cleared by its next state.
  std::array<std::int64_t, control::kMaxManipulators> suspect_since_{};
  control::Vec x_, v_, f_;
  bool holding_ = false;
  std::uint64_t hold_episodes_ = 0;
  std::uint64_t stale_serves_ = 0;
};

}  // namespace teleop::process
