// The error a scenario text is rejected with, for the scenario tests.
#pragma once

#include <string>

#include "teleop/scenario/scenario.hpp"

namespace teleop::test {

// The exact what() of the error parsing `text` as `source` ("" when it parses).
inline std::string scenario_error(const std::string& text, const std::string& source) {
  try {
    (void)scenario::parse_scenario(text, source);
  } catch (const scenario::ScenarioError& e) {
    return e.what();
  }
  return "";
}

}  // namespace teleop::test
