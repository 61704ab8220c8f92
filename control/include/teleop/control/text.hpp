// Numbers in error messages, shared by every library that names a bad value.
#pragma once

#include <string>

namespace teleop::control {

// The shortest text that reads back as the same double ("nan", "inf", "-inf"
// for those).
std::string format_number(double x);

}  // namespace teleop::control
