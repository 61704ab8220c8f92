#include "teleop/process/local_drive.hpp"

#include <stdexcept>

#include "teleop/scenario/builders.hpp"

namespace teleop::process {

namespace {
std::unique_ptr<control::Plant> own_plant(const scenario::Scenario& s, std::size_t i) {
  if (const std::string why = scenario::local_drive_refusal(s, i); !why.empty()) {
    throw std::invalid_argument(why);
  }
  return scenario::make_plant(s, {i});
}
}  // namespace

LocalDrive::LocalDrive(const scenario::Scenario& s, std::size_t manipulator)
    : plant_(own_plant(s, manipulator)),
      period_s_(s.period_s),
      steps_(s.inner_steps()),
      inner_s_(s.inner_period()) {}

drive::Reading LocalDrive::read() noexcept {
  return {.position_m = plant_->measured_position(0), .applied_current_A = current_, .faults = 0};
}

void LocalDrive::write(const drive::Command& c) noexcept {
  const auto n = static_cast<std::uint64_t>(steps_);
  const double t =
      static_cast<double>(periods_ / n) * period_s_ + static_cast<double>(periods_ % n) * inner_s_;
  current_ = c.mode == drive::Mode::active ? c.current_A : 0.0;
  braking_ = c.mode == drive::Mode::brake;
  truth_ = plant_->truth(0, t);
  plant_->set_braking(0, braking_);
  plant_->advance(t, &current_);
  ++periods_;
}

void LocalDrive::stop() noexcept {
  current_ = 0.0;
  braking_ = true;
  plant_->set_braking(0, true);
}

}  // namespace teleop::process
