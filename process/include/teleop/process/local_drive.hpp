// The `local` drive: a node simulates its own manipulator in process, with
// the plant plant_sim would run for it alone (scenario::make_plant with that
// one manipulator: its operator or environment, its hands). A period is one
// write(): the truth of the period is taken at its start, then the plant
// integrates over it with the written current held, exactly as plant_sim's
// PlantLoop::finish does, so a run with local drives records the same
// trace as teleop_sim. With an inner loop a write is one inner period, at
// t = k·period_s + m·inner_period, the time teleop_sim gives it.
//
// Real-time contract: read(), write() and stop() allocate nothing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "teleop/control/plant.hpp"
#include "teleop/drive/drive.hpp"
#include "teleop/scenario/scenario.hpp"

namespace teleop::process {

class LocalDrive final : public drive::Drive {
 public:
  // Throws std::invalid_argument when the plant couples the manipulator to
  // another site (scenario::local_drive_refusal says why).
  LocalDrive(const scenario::Scenario& s, std::size_t manipulator);

  void start() override {}
  // The encoder and the current held over the last period.
  drive::Reading read() noexcept override;
  // Holds the command over the next period: the period's truth, then the
  // integration (brake: zero current, windings shorted; off: zero current).
  void write(const drive::Command& command) noexcept override;
  void stop() noexcept override;

  // The truth at the start of the period last written, and its current.
  const control::PlantTruthSample& truth() const noexcept { return truth_; }
  double current_A() const noexcept { return current_; }
  bool braking() const noexcept { return braking_; }
  std::uint64_t periods() const noexcept { return periods_; }

 private:
  std::unique_ptr<control::Plant> plant_;
  double period_s_;
  int steps_;                  // inner periods per period_s (inner_period_s)
  double inner_s_;             // one write's period: the inner period
  std::uint64_t periods_ = 0;  // inner periods written
  double current_ = 0.0;
  bool braking_ = false;
  control::PlantTruthSample truth_{};
};

}  // namespace teleop::process
