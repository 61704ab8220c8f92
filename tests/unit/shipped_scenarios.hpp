// The scenarios shipped in the source tree's scenarios/, by name, for the
// tests that run them.
#pragma once

#include <string>

#include "teleop/scenario/scenario.hpp"

namespace teleop::test {

/// Loads <source>/scenarios/<name>.yaml ("default" -> scenarios/default.yaml);
/// throws as scenario::load_scenario does.
inline scenario::Scenario load_shipped(const std::string& name) {
  return scenario::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
}

}  // namespace teleop::test
