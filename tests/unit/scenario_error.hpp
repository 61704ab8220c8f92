// The error a scenario text is rejected with, for the scenario tests.
#pragma once

#include <string>

#include "shipped_scenarios.hpp"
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

// The message after "<file>:<line>: " of an error of `source`.
inline std::string after_line(const std::string& what, const std::string& source) {
  const auto at = what.find(": ", source.size() + 1);
  return at == std::string::npos ? what : what.substr(at + 2);
}

// The error of scenarios/<name>.yaml with its first `from` replaced by `to`,
// parsed as the shipped file (its relative paths resolve), after file:line.
inline std::string shipped_error(const std::string& name, const std::string& from,
                                 const std::string& to) {
  const std::string source = std::string(TELEOP_SOURCE_DIR) + "/scenarios/" + name + ".yaml";
  return after_line(scenario_error(replaced(shipped_text(name), from, to), source), source);
}

}  // namespace teleop::test
