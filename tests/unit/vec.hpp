// A function-space vector written out in a test: vec({1.0, -1.0}).
#pragma once

#include <initializer_list>

#include "teleop/control/function_space.hpp"

inline teleop::control::Vec vec(std::initializer_list<double> v) {
  teleop::control::Vec out(static_cast<int>(v.size()));
  int i = 0;
  for (double x : v) out(i++) = x;
  return out;
}
