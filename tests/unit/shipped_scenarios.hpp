// The scenarios shipped in the source tree's scenarios/, by name, for the
// tests that run them.
#pragma once

#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "teleop/scenario/scenario.hpp"

namespace teleop::test {

/// Loads <source>/scenarios/<name>.yaml ("default" -> scenarios/default.yaml);
/// throws as scenario::load_scenario does.
inline scenario::Scenario load_shipped(const std::string& name) {
  return scenario::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
}

/// The text of <source>/scenarios/<name>.yaml ("" when it cannot be read).
inline std::string shipped_text(const std::string& name) {
  std::ifstream in(std::string(TELEOP_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

/// `text` with the first `from` replaced by `to` (a test failure when absent).
inline std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

}  // namespace teleop::test
