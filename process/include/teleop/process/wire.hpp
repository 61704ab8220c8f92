// The wire samples (idl/teleop.idl) the loops read and write: one gate that
// validates incoming samples and counts what it rejects, and the one place
// that fills each outgoing sample from the control library's values.
#pragma once

#include <cstddef>
#include <cstdint>

#include <nlohmann/json.hpp>

#include "teleop/control/coordinator.hpp"
#include "teleop/control/node_controller.hpp"
#include "teleop/control/plant.hpp"
#include "teleop/scenario/builders.hpp"
#include "teleop/scenario/link_ends.hpp"
#include "teleop/transport/types.hpp"

namespace teleop::process {

// Why incoming samples were dropped instead of applied.
struct RejectCounts {
  std::uint64_t non_finite = 0;
  std::uint64_t unknown_manipulator = 0;
  std::uint64_t stale_or_duplicate = 0;
  std::uint64_t foreign_writer = 0;
  std::uint64_t implausible = 0;  // finite but beyond what a peer can legitimately send
  std::uint64_t total() const noexcept {
    return non_finite + unknown_manipulator + stale_or_duplicate + foreign_writer + implausible;
  }
  nlohmann::json to_json() const;
};

// Every number a loop acts on is finite.
bool finite(const msg::SensorSample& s) noexcept;
bool finite(const msg::ManipulatorState& s) noexcept;
bool finite(const msg::AccelerationCommand& c) noexcept;
bool finite(const msg::ActuationCommand& a) noexcept;

// The checks every incoming control sample passes before a loop looks at
// it: a manipulator of the scenario (else rejected: unknown_manipulator),
// one this process handles (else skipped, not counted: it is another
// process's), finite (else rejected: non_finite). The loops add their own
// rules (tick order, plausibility) through stale() and implausible().
class SampleGate {
 public:
  // `mine`: bit i set for each manipulator index this process handles.
  SampleGate(std::size_t manipulators, std::uint32_t mine) noexcept
      : n_(manipulators), mine_(mine) {}

  template <typename Sample>
  bool admit(const Sample& s) noexcept {
    if (s.manipulator >= n_) {
      ++counts_.unknown_manipulator;
      return false;
    }
    if (((mine_ >> s.manipulator) & 1u) == 0) return false;
    if (!finite(s)) {
      ++counts_.non_finite;
      return false;
    }
    return true;
  }
  // Count a sample the loop refused; both return false for `return gate.stale();`.
  bool stale() noexcept {
    ++counts_.stale_or_duplicate;
    return false;
  }
  bool implausible() noexcept {
    ++counts_.implausible;
    return false;
  }
  const RejectCounts& counts() const noexcept { return counts_; }

 private:
  std::size_t n_;
  std::uint32_t mine_;
  RejectCounts counts_;
};

// Outgoing samples.
msg::SensorSample sensor_sample(std::size_t manipulator, std::uint64_t tick, double position_m,
                                double applied_current_A, std::int64_t publish_ns) noexcept;
msg::ManipulatorState state_sample(std::size_t manipulator, std::uint64_t tick,
                                   const control::NodeEstimate& estimate, control::NodeMode mode,
                                   std::int64_t sensor_publish_ns) noexcept;
msg::AccelerationCommand command_sample(std::size_t manipulator, std::uint64_t tick,
                                        double accel_m_s2, bool hold, std::uint32_t limit_flags,
                                        std::uint32_t coordinator_id,
                                        std::int64_t sensor_publish_ns) noexcept;
// The node's actuation of `tick`; `command` is the command it acted on
// (nullptr: none yet).
msg::ActuationCommand actuation_sample(std::size_t manipulator, std::uint64_t tick,
                                       const scenario::NodeActuation& act,
                                       const control::NodeEstimate& estimate, bool fresh,
                                       const msg::AccelerationCommand* command,
                                       std::int64_t sensor_publish_ns) noexcept;
// With a link (scenario/link_ends.hpp): what a state or a command carries
// across it, and a command sample made of the coordinator's crossing (the
// coupling in accel_m_s2, the own gains, sent at `tick`).
scenario::StateCrossing crossing_of(const msg::ManipulatorState& state) noexcept;
scenario::CommandCrossing crossing_of(const msg::AccelerationCommand& command) noexcept;
msg::AccelerationCommand command_sample(std::size_t manipulator, std::uint64_t tick,
                                        const scenario::CommandCrossing& crossing,
                                        std::uint32_t coordinator_id,
                                        std::int64_t sensor_publish_ns) noexcept;
// A node's figures of the link at a tick: what its end made of the command
// and its TDPA port.
msg::NodeLinkFigures node_link_figures(const scenario::NodeEnd::Act& act,
                                       const control::TdpaPort& port) noexcept;
// Zero current in SAFE: what a node sends its drive when it leaves abnormally.
msg::ActuationCommand safe_actuation(std::size_t manipulator, std::uint64_t tick) noexcept;
// One entry of eps, eps_rate and v per function (of every phase).
msg::FunctionStatus status_sample(std::uint32_t coordinator_id, std::uint64_t tick,
                                  const control::CoordinatorOutput& out) noexcept;
// The plant's truth of `tick` with the current it applied; `applied` is the
// actuation in force (nullptr: none yet), `latency_us` < 0 when none came
// on time this tick; `safe` when the drive holds zero current.
msg::PlantTruth truth_sample(std::size_t manipulator, std::uint64_t tick,
                             const control::PlantTruthSample& truth, double current_A,
                             const msg::ActuationCommand* applied, double latency_us,
                             bool safe) noexcept;
// The plant-side truth a PlantTruth sample carries, back as the plant's own.
control::PlantTruthSample truth_of(const msg::PlantTruth& sample) noexcept;

}  // namespace teleop::process
