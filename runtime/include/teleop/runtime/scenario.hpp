// A scenario file (DESIGN.md §4, schema v1) loaded into typed structs.
// Loading validates everything once; code downstream may trust the values.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleop/control/function_space.hpp"
#include "teleop/control/params.hpp"
#include "teleop/control/signal.hpp"

namespace teleop::runtime {

enum class Role { master, slave };

struct ManipulatorSpec {
  std::string id;
  Role role = Role::master;
  control::ManipulatorParams plant;    // the true (simulated) parameters
  control::ManipulatorParams nominal;  // what the node believes
  double current_limit_A = 0.0;
  double initial_position_m = 0.0;
  double encoder_resolution_m = 0.0;  // 0: ideal encoder
  control::ObserverCutoffs observer;
};

// The operator's hand: f_op = C_h (x_h − x) + D_h (ẋ_h − ẋ) on one manipulator.
struct OperatorSpec {
  std::size_t manipulator = 0;  // index into Scenario::manipulators
  double stiffness_N_per_m = 0.0;
  double damping_Ns_per_m = 0.0;
  control::Signal intent;  // x_h(t), m
};

// Unilateral contact with a moving surface x_e(t) on one manipulator.
struct EnvironmentSpec {
  std::size_t manipulator = 0;
  double stiffness_N_per_m = 0.0;
  double damping_Ns_per_m = 0.0;
  control::Signal obstacle;  // x_e(t), m (a wall is a constant)
};

struct Scenario {
  std::string name;
  std::string source_path;  // file it was loaded from ("" when built in code)
  double duration_s = 0.0;
  double period_s = 0.0;
  int plant_substeps = 1;
  double settle_s = 0.0;
  std::vector<ManipulatorSpec> manipulators;  // order = columns of T
  std::vector<control::FunctionConfig> functions;
  std::optional<OperatorSpec> op;
  std::optional<EnvironmentSpec> environment;
  // FNV-1a 64 of the file's bytes: peers compare it to refuse mismatched runs.
  std::uint64_t content_hash = 0;

  // Number of ticks of the run: round(duration_s / period_s).
  std::uint64_t ticks() const noexcept;
  // Index of the manipulator with this id, or nullopt.
  std::optional<std::size_t> find(const std::string& id) const noexcept;
};

// Bad scenario input. what() is one line:
//   "<file>:<line>: <key.path>: <what was expected>"   (line omitted if unknown)
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(std::string file, std::string key_path, int line, const std::string& message);
  const std::string& file() const noexcept { return file_; }
  const std::string& key_path() const noexcept { return key_path_; }
  int line() const noexcept { return line_; }  // 1-based, 0 when unknown

 private:
  std::string file_;
  std::string key_path_;
  int line_;
};

// Reads and validates a scenario file. Throws ScenarioError on any problem.
Scenario load_scenario(const std::string& path);

// Parses scenario text (source_name is used in messages). Throws ScenarioError.
Scenario parse_scenario(const std::string& yaml_text, const std::string& source_name);

// Re-checks a scenario built or modified in code (same rules as loading).
// Throws ScenarioError with file "<scenario>".
void validate(const Scenario& scenario);

}  // namespace teleop::runtime
