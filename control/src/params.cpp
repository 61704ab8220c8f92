#include "teleop/control/params.hpp"

#include <cmath>

namespace teleop::control {

double filter_alpha(double cutoff_rad_s, double period_s) noexcept {
  return -std::expm1(-cutoff_rad_s * period_s);
}

}  // namespace teleop::control
