// Scenario loading and validation (DESIGN.md §4): every value of a good file,
// the defaults, and the one-line "<file>:<line>: <key.path>: ..." error for
// each kind of bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "scenario_error.hpp"
#include "teleop/scenario/builders.hpp"
#include "teleop/scenario/scenario.hpp"

namespace teleop::scenario {
namespace {

using control::ControllerType;
using control::FunctionKind;
using control::Signal;
using control::SignalType;

const std::string kData = std::string(TELEOP_SOURCE_DIR) + "/tests/data/scenarios/";
const std::string kSource = "test.yaml";

// A valid two-manipulator scenario with only the required keys. Tests edit
// it with edit(); line numbers below refer to this text.
const std::string kBase = R"(name: base
duration_s: 1.0
period_s: 0.001
manipulators:
  - id: master
    role: master
    mass_kg: 0.2
    force_constant_N_per_A: 1.0
    current_limit_A: 50.0
  - id: slave
    role: slave
    mass_kg: 0.3
    force_constant_N_per_A: 1.5
    current_limit_A: 40.0
functions:
  - name: position_difference
    kind: position
    coefficients: [1, -1]
    controller: {type: smc, C: 40.0, D: 100.0}
  - name: force_sum
    kind: force
    coefficients: [1, 1]
    controller: {type: force, Kf: 5.0}
)";

// Appended to kBase (starts on line 24).
const std::string kAttachments = R"(operator:
  manipulator: master
  stiffness_N_per_m: 200.0
  damping_Ns_per_m: 5.0
  intent: {type: sine, offset_m: 0.0, amplitude_m: 0.05, omega_rad_s: 1.0}
environment:
  manipulator: slave
  stiffness_N_per_m: 2000.0
  damping_Ns_per_m: 10.0
  obstacle: {type: wall, offset_m: 0.02}
)";

const std::string kFull = kBase + kAttachments;

// `text` with its single occurrence of `from` replaced by `to`.
std::string edit(const std::string& text, std::string_view from, std::string_view to) {
  const auto at = text.find(from);
  if (at == std::string::npos || text.find(from, at + 1) != std::string::npos) {
    ADD_FAILURE() << "edit: '" << from << "' must occur exactly once";
    return text;
  }
  std::string out = text;
  out.replace(at, from.size(), to);
  return out;
}

// 1-based line of the single occurrence of `needle` in `text`.
int line_of(const std::string& text, std::string_view needle) {
  const auto at = text.find(needle);
  if (at == std::string::npos || text.find(needle, at + 1) != std::string::npos) {
    ADD_FAILURE() << "line_of: '" << needle << "' must occur exactly once";
    return -1;
  }
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

// Reference FNV-1a 64 (offset basis 0xcbf29ce484222325, prime 0x100000001b3).
std::uint64_t fnv1a(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

// Checks that parsing `text` throws a ScenarioError whose what() is exactly
// one line starting "test.yaml:<line>: <path>: " and containing `fragment`
// (line 0: no line part).
testing::AssertionResult FailsWith(const std::string& text, int line, const std::string& path,
                                   const std::string& fragment) {
  try {
    (void)parse_scenario(text, kSource);
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    const std::string prefix =
        kSource + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + path + ": ";
    if (what.rfind(prefix, 0) != 0) {
      return testing::AssertionFailure()
             << "message '" << what << "' does not start with '" << prefix << "'";
    }
    if (what.find(fragment) == std::string::npos) {
      return testing::AssertionFailure() << "message '" << what << "' lacks '" << fragment << "'";
    }
    if (what.find('\n') != std::string::npos) {
      return testing::AssertionFailure() << "message spans lines: '" << what << "'";
    }
    if (e.file() != kSource || e.key_path() != path || e.line() != line) {
      return testing::AssertionFailure() << "accessors: file '" << e.file() << "', key_path '"
                                         << e.key_path() << "', line " << e.line();
    }
    return testing::AssertionSuccess() << what;
  } catch (const std::exception& e) {
    return testing::AssertionFailure() << "threw a non-ScenarioError: " << e.what();
  }
  return testing::AssertionFailure() << "parsed without error";
}

// The exact what() of the error parsing `text` ("" when it parses).
std::string error_of(const std::string& text) { return test::scenario_error(text, kSource); }

// ------------------------------------------------------------ good input

// Each field of `got` equals `expected`'s.
void expect_signal(const Signal& got, const Signal& expected) {
  EXPECT_EQ(got.type, expected.type);
  for (const auto field :
       {&Signal::value, &Signal::initial, &Signal::at_s, &Signal::until_s, &Signal::rate_per_s,
        &Signal::offset, &Signal::amplitude, &Signal::omega_rad_s, &Signal::phase_rad}) {
    EXPECT_EQ(got.*field, expected.*field);
  }
}

void expect_params(const control::ManipulatorParams& got,
                   const control::ManipulatorParams& expected) {
  using P = control::ManipulatorParams;
  for (const auto field : {&P::mass_kg, &P::force_constant_N_per_A, &P::viscous_friction_Ns_per_m,
                           &P::coulomb_friction_N}) {
    EXPECT_DOUBLE_EQ(got.*field, expected.*field);
  }
}

void expect_manipulator(const ManipulatorSpec& got, const ManipulatorSpec& expected) {
  SCOPED_TRACE(expected.id);
  EXPECT_EQ(got.id, expected.id);
  EXPECT_EQ(got.role, expected.role);
  expect_params(got.plant, expected.plant);
  expect_params(got.nominal, expected.nominal);
  for (const auto field : {&ManipulatorSpec::current_limit_A, &ManipulatorSpec::initial_position_m,
                           &ManipulatorSpec::encoder_resolution_m}) {
    EXPECT_DOUBLE_EQ(got.*field, expected.*field);
  }
  using O = control::ObserverCutoffs;
  for (const auto field :
       {&O::velocity_cutoff_rad_s, &O::dob_cutoff_rad_s, &O::rfob_cutoff_rad_s}) {
    EXPECT_DOUBLE_EQ(got.observer.*field, expected.observer.*field);
  }
  EXPECT_EQ(got.workspace_min_m, expected.workspace_min_m);
  EXPECT_EQ(got.workspace_max_m, expected.workspace_max_m);
}

void expect_function(const control::FunctionConfig& got, const control::FunctionConfig& expected) {
  SCOPED_TRACE(expected.name);
  EXPECT_EQ(got.name, expected.name);
  EXPECT_EQ(got.kind, expected.kind);
  EXPECT_EQ(got.coefficients, expected.coefficients);
  expect_signal(got.reference, expected.reference);
  EXPECT_EQ(got.controller.type, expected.controller.type);
  using C = control::ControllerConfig;
  for (const auto field : {&C::C, &C::D, &C::Kp, &C::Kd, &C::Kf, &C::Ku, &C::limit}) {
    EXPECT_DOUBLE_EQ(got.controller.*field, expected.controller.*field);
  }
}

TEST(ScenarioLoad, FullFileParsesWithEveryValue) {
  const std::string path = kData + "good_full.yaml";
  const Scenario s = load_scenario(path);
  EXPECT_EQ(s.name, "full_example");
  EXPECT_EQ(s.source_path, path);
  EXPECT_DOUBLE_EQ(s.duration_s, 2.5);
  EXPECT_DOUBLE_EQ(s.period_s, 0.001);
  EXPECT_EQ(s.plant_substeps, 4);
  EXPECT_DOUBLE_EQ(s.settle_s, 0.5);
  EXPECT_EQ(s.ticks(), 2500u);

  ASSERT_EQ(s.manipulators.size(), 2u);
  expect_manipulator(s.manipulators[0], {.id = "master",
                                         .role = Role::master,
                                         .plant = {0.2, 1.0, 0.5, 0.1},
                                         .nominal = {0.25, 1.1, 0.4, 0.05},
                                         .current_limit_A = 50.0,
                                         .initial_position_m = 0.01,
                                         .encoder_resolution_m = 1.0e-6,
                                         .observer = {800.0, 600.0, 400.0},
                                         .workspace_min_m = {},
                                         .workspace_max_m = {},
                                         .mount = {},
                                         .joint = {},
                                         .actuator = {},
                                         .mechanism_name = {},
                                         .mechanism = 0});
  expect_manipulator(s.manipulators[1], {.id = "slave",
                                         .role = Role::slave,
                                         .plant = {0.3, 1.5, 0.6, 0.0},
                                         .nominal = {0.35, 1.4, 0.7, 0.01},
                                         .current_limit_A = 40.0,
                                         .initial_position_m = -0.02,
                                         .encoder_resolution_m = 0.0,
                                         .observer = {1000.0, 700.0, 300.0},
                                         .workspace_min_m = {},
                                         .workspace_max_m = {},
                                         .mount = {},
                                         .joint = {},
                                         .actuator = {},
                                         .mechanism_name = {},
                                         .mechanism = 0});

  ASSERT_EQ(s.functions.size(), 2u);
  expect_function(s.functions[0], {.name = "position_difference",
                                   .kind = FunctionKind::position,
                                   .coefficients = {1.0, -1.0},
                                   .reference = control::ramp_signal(0.001, 0.002, 0.5, 1.5),
                                   .controller = {.type = ControllerType::smc_discrete,
                                                  .C = 40.0,
                                                  .D = 100.0,
                                                  .Ku = 0.5,
                                                  .limit = 5000.0},
                                   .maps = {},
                                   .tip_path = {}});
  expect_function(s.functions[1],
                  {.name = "force_sum",
                   .kind = FunctionKind::force,
                   .coefficients = {1.0, 1.0},
                   .reference = control::step_signal(-0.5, 1.5, 1.0),
                   .controller = {.type = ControllerType::force, .Kf = 5.0, .limit = 1.0e4},
                   .maps = {},
                   .tip_path = {}});

  ASSERT_TRUE(s.op.has_value());
  EXPECT_EQ(s.op->manipulator, 0u);
  EXPECT_DOUBLE_EQ(s.op->stiffness_N_per_m, 200.0);
  EXPECT_DOUBLE_EQ(s.op->damping_Ns_per_m, 5.0);
  expect_signal(s.op->intent, control::sine_signal(0.01, 0.05, 1.0472, 0.25));

  ASSERT_TRUE(s.environment.has_value());
  EXPECT_EQ(s.environment->manipulator, 1u);
  EXPECT_DOUBLE_EQ(s.environment->stiffness_N_per_m, 2000.0);
  EXPECT_DOUBLE_EQ(s.environment->damping_Ns_per_m, 10.0);
  expect_signal(s.environment->obstacle, control::sine_signal(0.02, 0.01, 1.0, -0.5));

  EXPECT_NO_THROW(validate(s));
}

TEST(ScenarioLoad, ContentHashIsFnv1aOfTheFileBytes) {
  EXPECT_EQ(fnv1a("a"), 0xaf63dc4c8601ec8cULL);  // published FNV-1a 64 test vector
  const std::string path = kData + "good_full.yaml";
  const std::string bytes = read_file(path);
  ASSERT_FALSE(bytes.empty());
  EXPECT_EQ(load_scenario(path).content_hash, fnv1a(bytes));
  EXPECT_EQ(parse_scenario(bytes, "other-name").content_hash, fnv1a(bytes));
  // Any byte counts, even in a comment.
  EXPECT_NE(parse_scenario(bytes + "# x\n", "x").content_hash, fnv1a(bytes));
}

TEST(ScenarioParse, OmittedOptionalKeysTakeTheirDefaults) {
  const Scenario s = parse_scenario(kBase, kSource);
  EXPECT_EQ(s.source_path, "");
  EXPECT_EQ(s.plant_substeps, 10);
  EXPECT_DOUBLE_EQ(s.settle_s, 0.0);
  EXPECT_EQ(s.ticks(), 1000u);
  EXPECT_FALSE(s.op.has_value());
  EXPECT_FALSE(s.environment.has_value());
  for (const ManipulatorSpec& m : s.manipulators) {
    SCOPED_TRACE(m.id);
    EXPECT_DOUBLE_EQ(m.plant.viscous_friction_Ns_per_m, 0.0);
    EXPECT_DOUBLE_EQ(m.plant.coulomb_friction_N, 0.0);
    EXPECT_DOUBLE_EQ(m.initial_position_m, 0.0);
    EXPECT_DOUBLE_EQ(m.encoder_resolution_m, 0.0);
    // nominal defaults to the plant.
    EXPECT_DOUBLE_EQ(m.nominal.mass_kg, m.plant.mass_kg);
    EXPECT_DOUBLE_EQ(m.nominal.force_constant_N_per_A, m.plant.force_constant_N_per_A);
    EXPECT_DOUBLE_EQ(m.nominal.viscous_friction_Ns_per_m, 0.0);
    EXPECT_DOUBLE_EQ(m.nominal.coulomb_friction_N, 0.0);
    EXPECT_DOUBLE_EQ(m.observer.velocity_cutoff_rad_s, 500.0);
    EXPECT_DOUBLE_EQ(m.observer.dob_cutoff_rad_s, 500.0);
    EXPECT_DOUBLE_EQ(m.observer.rfob_cutoff_rad_s, 500.0);
  }
  EXPECT_DOUBLE_EQ(s.manipulators[1].nominal.mass_kg, 0.3);
  EXPECT_DOUBLE_EQ(s.manipulators[1].nominal.force_constant_N_per_A, 1.5);
  for (const auto& f : s.functions) {
    SCOPED_TRACE(f.name);
    EXPECT_EQ(f.reference.type, SignalType::constant);
    EXPECT_DOUBLE_EQ(f.reference.value, 0.0);
    EXPECT_DOUBLE_EQ(f.controller.limit, 1.0e4);
  }
  EXPECT_EQ(s.functions[0].controller.type, ControllerType::smc);
  EXPECT_DOUBLE_EQ(s.functions[0].controller.C, 40.0);
  EXPECT_DOUBLE_EQ(s.functions[0].controller.D, 100.0);
}

TEST(ScenarioParse, PartialNominalAndObserverMapsDefaultTheRest) {
  const Scenario s = parse_scenario(edit(kBase, "    current_limit_A: 40.0\n",
                                         "    current_limit_A: 40.0\n    nominal: {mass_kg: 0.5}\n"
                                         "    observer: {dob_cutoff_rad_s: 250}\n"),
                                    kSource);
  const ManipulatorSpec& m = s.manipulators[1];
  EXPECT_DOUBLE_EQ(m.nominal.mass_kg, 0.5);
  EXPECT_DOUBLE_EQ(m.nominal.force_constant_N_per_A, 1.5);
  EXPECT_DOUBLE_EQ(m.observer.dob_cutoff_rad_s, 250.0);
  EXPECT_DOUBLE_EQ(m.observer.velocity_cutoff_rad_s, 500.0);
  EXPECT_DOUBLE_EQ(m.observer.rfob_cutoff_rad_s, 500.0);
}

// Each YAML signal parses (by `parse`) into the signal beside it.
void expect_signals(const std::function<Signal(const std::string&)>& parse,
                    const std::vector<std::pair<std::string, Signal>>& cases) {
  for (const auto& [yaml, expected] : cases) {
    SCOPED_TRACE(yaml);
    expect_signal(parse(yaml), expected);
  }
}

TEST(ScenarioParse, ReferenceSignalsOfEveryTypeWithTheirDefaults) {
  expect_signals(
      [](const std::string& yaml) {
        const std::string text = edit(kBase, "    coefficients: [1, -1]\n",
                                      "    coefficients: [1, -1]\n    reference: " + yaml + "\n");
        return parse_scenario(text, kSource).functions[0].reference;
      },
      {{"{value: 0.5}", control::constant_signal(0.5)},
       {"{type: step, value: 2}", control::step_signal(0.0, 2.0, 0.0)},
       {"{type: ramp, rate_per_s: -0.5}", control::ramp_signal(0.0, -0.5, 0.0)},
       {"{type: sine, amplitude: 0.1, omega_rad_s: 2}", control::sine_signal(0.0, 0.1, 2.0)}});
}

TEST(ScenarioParse, IntentAcceptsMetreAndPlainSpellings) {
  const std::string sine = "{type: sine, offset_m: 0.0, amplitude_m: 0.05, omega_rad_s: 1.0}";
  expect_signals(
      [&](const std::string& yaml) {
        return parse_scenario(edit(kFull, "  intent: " + sine, "  intent: " + yaml), kSource)
            .op->intent;
      },
      {{"{type: step, value_m: 0.03, at_s: 1.5, initial_m: 0.01}",
        control::step_signal(0.01, 0.03, 1.5)},
       {"{type: step, value: 0.04, at_s: 0.5}", control::step_signal(0.0, 0.04, 0.5)},
       {"{type: ramp, offset_m: 0.1, rate_m_per_s: 0.02, until_s: 3}",
        control::ramp_signal(0.1, 0.02, 0.0, 3.0)},
       {"{type: constant, value_m: -0.01}", control::constant_signal(-0.01)}});
}

TEST(ScenarioParse, WallObstacleIsAConstantAtItsOffset) {
  const Scenario s = parse_scenario(kFull, kSource);
  ASSERT_TRUE(s.environment.has_value());
  EXPECT_EQ(s.environment->obstacle.type, SignalType::constant);
  EXPECT_DOUBLE_EQ(s.environment->obstacle.value, 0.02);
  EXPECT_EQ(s.environment->manipulator, 1u);
  ASSERT_TRUE(s.op.has_value());
  EXPECT_EQ(s.op->manipulator, 0u);
}

TEST(ScenarioParse, PdControllerFillsItsGains) {
  const Scenario s = parse_scenario(
      edit(kBase, "{type: smc, C: 40.0, D: 100.0}", "{type: pd, Kp: 0, Kd: 30, limit: 200}"),
      kSource);
  const auto& c = s.functions[0].controller;
  EXPECT_EQ(c.type, ControllerType::pd);
  EXPECT_DOUBLE_EQ(c.Kp, 0.0);
  EXPECT_DOUBLE_EQ(c.Kd, 30.0);
  EXPECT_DOUBLE_EQ(c.limit, 200.0);
}

TEST(ScenarioParse, ImpedanceFunctionFillsItsVirtualObject) {
  const Scenario s =
      parse_scenario(edit(edit(kBase, "kind: force", "kind: impedance"), "{type: force, Kf: 5.0}",
                          "{type: impedance, virtual_mass_kg: 0.1, virtual_damping_Ns_per_m: 2,\n"
                          "                 virtual_stiffness_N_per_m: 50, rest: 0.01}"),
                     kSource);
  const auto& f = s.functions[1];
  EXPECT_EQ(f.kind, FunctionKind::impedance);
  EXPECT_EQ(f.controller.type, ControllerType::impedance);
  EXPECT_DOUBLE_EQ(f.controller.virtual_mass_kg, 0.1);
  EXPECT_DOUBLE_EQ(f.controller.virtual_damping_Ns_per_m, 2.0);
  EXPECT_DOUBLE_EQ(f.controller.virtual_stiffness_N_per_m, 50.0);
  EXPECT_DOUBLE_EQ(f.controller.rest, 0.01);
  // Stiffness and rest default to 0: inertia manipulation.
  const Scenario inertia =
      parse_scenario(edit(edit(kBase, "kind: force", "kind: impedance"), "{type: force, Kf: 5.0}",
                          "{type: impedance, virtual_mass_kg: 0.5, virtual_damping_Ns_per_m: 0}"),
                     kSource);
  EXPECT_EQ(inertia.functions[1].controller.virtual_stiffness_N_per_m, 0.0);
  EXPECT_EQ(inertia.functions[1].controller.rest, 0.0);
}

TEST(ScenarioErrors, ImpedanceFunctionMistakesNameTheKey) {
  const std::string impedance = edit(kBase, "kind: force", "kind: impedance");
  // A force controller on an impedance row, an impedance controller on a force row.
  EXPECT_EQ(error_of(impedance),
            "test.yaml:23: functions[1].controller.type: an impedance function needs controller "
            "type impedance, got force");
  EXPECT_EQ(error_of(edit(kBase, "{type: force, Kf: 5.0}",
                          "{type: impedance, virtual_mass_kg: 1, virtual_damping_Ns_per_m: 0}")),
            "test.yaml:23: functions[1].controller.type: a force function needs controller type "
            "force or force_pd, got impedance");
  const std::string no_mass =
      edit(impedance, "{type: force, Kf: 5.0}", "{type: impedance, virtual_damping_Ns_per_m: 1}");
  EXPECT_NE(error_of(no_mass).find("virtual_mass_kg"), std::string::npos) << error_of(no_mass);
  const std::string zero_mass =
      edit(impedance, "{type: force, Kf: 5.0}",
           "{type: impedance, virtual_mass_kg: 0, virtual_damping_Ns_per_m: 1}");
  EXPECT_NE(error_of(zero_mass).find("functions[1].controller.virtual_mass_kg"), std::string::npos)
      << error_of(zero_mass);
  const std::string negative_spring =
      edit(impedance, "{type: force, Kf: 5.0}",
           "{type: impedance, virtual_mass_kg: 1, virtual_damping_Ns_per_m: 1,"
           " virtual_stiffness_N_per_m: -3}");
  EXPECT_NE(error_of(negative_spring).find("functions[1].controller.virtual_stiffness_N_per_m"),
            std::string::npos)
      << error_of(negative_spring);
  const std::string with_reference = edit(
      edit(impedance, "{type: force, Kf: 5.0}",
           "{type: impedance, virtual_mass_kg: 1, virtual_damping_Ns_per_m: 1}"),
      "    coefficients: [1, 1]\n", "    coefficients: [1, 1]\n    reference: {type: constant}\n");
  EXPECT_EQ(error_of(with_reference),
            "test.yaml:23: functions[1].reference: an impedance function has no reference (its "
            "spring's rest is controller.rest)");
}

TEST(ScenarioParse, IntegersAndExponentsAreNumbers) {
  const Scenario s = parse_scenario(
      edit(edit(kBase, "mass_kg: 0.2", "mass_kg: 2"), "period_s: 0.001", "period_s: 1e-3"),
      kSource);
  EXPECT_DOUBLE_EQ(s.manipulators[0].plant.mass_kg, 2.0);
  EXPECT_DOUBLE_EQ(s.period_s, 0.001);
}

TEST(Scenario, TicksIsDurationOverPeriodRounded) {
  Scenario s = parse_scenario(kBase, kSource);
  s.duration_s = 60.0;
  EXPECT_EQ(s.ticks(), 60000u);
  s.duration_s = 0.3;
  s.period_s = 0.1;  // 0.3 / 0.1 = 2.9999999999999996
  EXPECT_EQ(s.ticks(), 3u);
  EXPECT_NO_THROW(validate(s));
}

TEST(Scenario, FindReturnsTheManipulatorIndex) {
  const Scenario s = parse_scenario(kBase, kSource);
  EXPECT_EQ(s.find("master"), std::optional<std::size_t>(0));
  EXPECT_EQ(s.find("slave"), std::optional<std::size_t>(1));
  EXPECT_EQ(s.find("nobody"), std::nullopt);
}

// ------------------------------------------------------------ bad input

TEST(ScenarioErrors, SyntaxErrorNamesItsLine) {
  const std::string text = edit(kBase, "coefficients: [1, -1]", "coefficients: [1, -1");
  const std::string what = error_of(text);
  EXPECT_EQ(what.rfind("test.yaml:", 0), 0u) << what;
  EXPECT_NE(what.find(": (syntax): "), std::string::npos) << what;
  // yaml-cpp notices the unclosed list at or just after the line it opens on.
  try {
    (void)parse_scenario(text, kSource);
  } catch (const ScenarioError& e) {
    EXPECT_GE(e.line(), line_of(text, "coefficients: [1, -1\n"));
    EXPECT_LE(e.line(), line_of(text, "coefficients: [1, -1\n") + 1);
    EXPECT_EQ(e.key_path(), "(syntax)");
  }
  EXPECT_TRUE(FailsWith("name: a\n bad: indent\n", 2, "(syntax)", "illegal map value"));
}

// The error loading the file at `path` (a failure when it loads).
ScenarioError load_error(const std::string& path) {
  try {
    (void)load_scenario(path);
  } catch (const ScenarioError& e) {
    return e;
  }
  ADD_FAILURE() << "loaded " << path;
  return ScenarioError(path, "", 0, "loaded");
}

TEST(ScenarioErrors, SyntaxErrorInAFileNamesFileAndLine) {
  const std::string path = kData + "bad_syntax.yaml";
  const ScenarioError e = load_error(path);
  const std::string what = e.what();
  EXPECT_EQ(e.file(), path);
  EXPECT_EQ(e.key_path(), "(syntax)");
  EXPECT_GE(e.line(), 8);
  EXPECT_LE(e.line(), 9);
  EXPECT_EQ(what.rfind(path + ":" + std::to_string(e.line()) + ": (syntax): ", 0), 0u) << what;
}

struct BadCase {
  const char* what;
  std::string text;
  std::string needle;  // locates the expected line in `text`
  std::string path;
  std::string fragment;
};

void expect_cases(const std::vector<BadCase>& cases) {
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.what);
    EXPECT_TRUE(FailsWith(c.text, line_of(c.text, c.needle), c.path, c.fragment));
  }
}

TEST(ScenarioErrors, UnknownKeyAtEachLevelNamesKeyLineAndChoices) {
  const std::string intent = "amplitude_m: 0.05, omega_rad_s: 1.0}";
  expect_cases({
      {"top level", kBase + "colour: red\n", "colour", "colour",
       "unknown key (expected one of: name, duration_s, period_s, inner_period_s, plant_substeps, "
       "settle_s, "
       "manipulators, functions, phases, operator, environment, load, hand, safety, plant, "
       "observer_space, link, delay_compensation)"},
      {"safety", kBase + "safety:\n  max_delay: 0.1\n", "max_delay", "safety.max_delay",
       "unknown key (expected one of: watchdog, hold_after_s, safe_after_s, hold_stiffness_per_s2, "
       "hold_damping_per_s, ramp_s, brake_after_s, brake_rate_rad_s, reengage_rate_m_per_s, "
       "limits, workspace_min_m, workspace_max_m, velocity_max_m_per_s, wall_stiffness_per_s2, "
       "wall_damping_per_s, force_limit_N, max_delay_s, reengage_after_s, comment); did you "
       "mean 'max_delay_s'?"},
      {"link", kBase + "link:\n  dealy_s: 0.1\n", "dealy_s", "link.dealy_s",
       "unknown key (expected one of: delay_s, jitter_s, loss, seed, states, commands, between, "
       "spikes, own_state_correction); did you mean 'delay_s'?"},
      {"link direction", kBase + "link:\n  commands: {delay_s: 0.1, lost: 0.1}\n", "commands",
       "link.commands.lost", "unknown key (expected one of: delay_s, jitter_s, loss)"},
      {"link spike", kBase + "link:\n  spikes:\n    - {at_s: 1, for_s: 1, delay_s: 1, to_s: 2}\n",
       "to_s", "link.spikes[0].to_s", "unknown key (expected one of: at_s, for_s, delay_s)"},
      {"manipulator", edit(kBase, "mass_kg: 0.2", "mas_kg: 0.2"), "mas_kg",
       "manipulators[0].mas_kg",
       "unknown key (expected one of: id, role, current_limit_A, initial_position_m, "
       "encoder_resolution_m, brake_damping_Ns_per_m, nominal, observer, workspace_min_m, workspace_max_m, mount, joint, actuator, mechanism, drive, mass_kg, "
       "force_constant_N_per_A, viscous_friction_Ns_per_m, coulomb_friction_N); did you mean "
       "'mass_kg'?"},
      {"nominal",
       edit(kBase, "    current_limit_A: 40.0\n",
            "    current_limit_A: 40.0\n    nominal: {mass_kg: 0.3, inertia: 1}\n"),
       "inertia", "manipulators[1].nominal.inertia", "unknown key (expected one of: mass_kg,"},
      {"observer",
       edit(kBase, "    current_limit_A: 40.0\n",
            "    current_limit_A: 40.0\n    observer:\n      dob_cutoff: 100\n"),
       "dob_cutoff", "manipulators[1].observer.dob_cutoff", "did you mean 'dob_cutoff_rad_s'?"},
      {"function", edit(kBase, "    kind: force\n", "    kind: force\n    gain: 3\n"), "gain",
       "functions[1].gain",
       "unknown key (expected one of: name, kind, coefficients, reference, controller, maps, tip_reference, dob_cutoff_rad_s)"},
      {"controller", edit(kBase, "D: 100.0}", "D: 100.0, Kf: 2}"), "Kf: 2",
       "functions[0].controller.Kf",
       "unknown key for controller type smc (expected one of: type, C, D, limit)"},
      {"reference",
       edit(kBase, "    kind: force\n",
            "    kind: force\n    reference: {type: constant, value: 0, rate_per_s: 1}\n"),
       "rate_per_s", "functions[1].reference.rate_per_s",
       "unknown key for type constant (expected one of: type, value)"},
      {"operator", edit(kFull, "  stiffness_N_per_m: 200.0", "  stifness_N_per_m: 200.0"),
       "stifness", "operator.stifness_N_per_m", "did you mean 'stiffness_N_per_m'?"},
      {"intent", edit(kFull, intent, "amplitude_m: 0.05, omega_rad_s: 1.0, freq: 2}"), "freq",
       "operator.intent.freq",
       "unknown key for type sine (expected one of: type, offset_m, offset, amplitude_m, "
       "amplitude, omega_rad_s, phase_rad)"},
      {"environment", kFull + "  friction: 1\n", "friction", "environment.friction",
       "unknown key (expected one of: manipulator, stiffness_N_per_m, damping_Ns_per_m, "
       "obstacle)"},
      {"obstacle", edit(kFull, "offset_m: 0.02}", "offset: 0.02}"), "offset: 0.02",
       "environment.obstacle.offset",
       "unknown key for type wall (expected one of: type, offset_m)"},
  });
}

TEST(ScenarioErrors, WrongTypesNameWhatWasFound) {
  expect_cases({
      {"quoted number", edit(kBase, "mass_kg: 0.3", "mass_kg: \"0.3\""), "\"0.3\"",
       "manipulators[1].mass_kg",
       "expected a number, got the string \"0.3\" (write numbers without quotes)"},
      {"list for a number", edit(kBase, "duration_s: 1.0", "duration_s: [1.0]"), "duration_s",
       "duration_s", "expected a number, got a list"},
      {"word for a number", edit(kBase, "period_s: 0.001", "period_s: fast"), "period_s",
       "period_s", "expected a number, got 'fast'"},
      {"empty value for a number", edit(kBase, "mass_kg: 0.3", "mass_kg:"), "mass_kg:\n",
       "manipulators[1].mass_kg", "expected a number, got an empty value"},
      {"number for a list", edit(kBase, "coefficients: [1, 1]", "coefficients: 1"),
       "coefficients: 1", "functions[1].coefficients", "expected a list of numbers, got '1'"},
      {"string in a list", edit(kBase, "coefficients: [1, 1]", "coefficients: [1, \"x\"]"), "\"x\"",
       "functions[1].coefficients[1]", "expected a number, got the string \"x\""},
      {"map for a list",
       kBase.substr(0, kBase.find("manipulators:")) + "manipulators: {a: 1}\n" +
           kBase.substr(kBase.find("functions:")),
       "manipulators", "manipulators", "expected a list, got a map"},
      {"map for a string", edit(kBase, "name: base", "name: {first: a}"), "name: {", "name",
       "expected a string, got a map"},
      {"fractional substeps", kBase + "plant_substeps: 2.5\n", "plant_substeps", "plant_substeps",
       "expected an integer, got '2.5'"},
      {"map for a manipulator",
       edit(kBase, "  - id: slave\n    role: slave\n", "  - slave\n  - x: 1\n    role: slave\n"),
       "  - slave", "manipulators[1]", "expected a map, got 'slave'"},
      {"infinite number", edit(kBase, "current_limit_A: 50.0", "current_limit_A: .inf"), ".inf",
       "manipulators[0].current_limit_A", "expected a finite number, got .inf"},
  });
}

TEST(ScenarioErrors, MissingRequiredKeyNamesTheEnclosingMap) {
  expect_cases({
      {"name", edit(kBase, "name: base\n", ""), "duration_s", "name",
       "missing required key (expected a string)"},
      {"period_s", edit(kBase, "period_s: 0.001\n", ""), "name: base", "period_s",
       "missing required key (expected a number)"},
      {"manipulators", kBase.substr(0, kBase.find("manipulators:")) + "functions: []\n",
       "name: base", "manipulators", "missing required key (expected a list)"},
      {"mass", edit(kBase, "    mass_kg: 0.3\n", ""), "- id: slave", "manipulators[1].mass_kg",
       "missing required key (expected a number)"},
      {"role", edit(kBase, "    role: master\n", ""), "- id: master", "manipulators[0].role",
       "missing required key"},
      {"controller", edit(kBase, "    controller: {type: force, Kf: 5.0}\n", ""),
       "- name: force_sum", "functions[1].controller", "missing required key"},
      {"controller gain", edit(kBase, "C: 40.0, ", ""), "{type: smc", "functions[0].controller.C",
       "missing required key (expected a number)"},
      {"controller type", edit(kBase, "{type: force, Kf: 5.0}", "{Kf: 5.0}"), "{Kf: 5.0}",
       "functions[1].controller.type",
       "missing required key (expected one of: smc, pd, force, force_pd, smc_discrete, impedance)"},
      {"intent",
       edit(kFull, "  intent: {type: sine, offset_m: 0.0, amplitude_m: 0.05, omega_rad_s: 1.0}\n",
            ""),
       "operator:", "operator.intent", "missing required key"},
      {"intent type", edit(kFull, "{type: sine, offset_m", "{offset_m"), "{offset_m",
       "operator.intent.type",
       "missing required key (expected one of: constant, step, ramp, sine, noise)"},
      {"step value",
       edit(kBase, "    kind: force\n", "    kind: force\n    reference: {type: step, at_s: 1}\n"),
       "type: step", "functions[1].reference.value", "missing required key (expected a number)"},
      {"wall offset", edit(kFull, "{type: wall, offset_m: 0.02}", "{type: wall}"), "type: wall",
       "environment.obstacle.offset_m", "missing required key"},
      {"operator manipulator", edit(kFull, "  manipulator: master\n", ""),
       "operator:", "operator.manipulator", "missing required key (expected a string)"},
  });
}

TEST(ScenarioErrors, NonPositiveValuesShowTheRuleAndTheValue) {
  EXPECT_EQ(error_of(edit(kBase, "mass_kg: 0.3", "mass_kg: -0.2")),
            "test.yaml:12: manipulators[1].mass_kg: expected a number > 0, got -0.2");
  EXPECT_EQ(error_of(edit(kBase, "period_s: 0.001", "period_s: 0")),
            "test.yaml:3: period_s: expected a number > 0, got 0");
  const std::string with_observer =
      "    current_limit_A: 40.0\n    observer: {velocity_cutoff_rad_s: 0}\n";
  expect_cases({
      {"duration", edit(kBase, "duration_s: 1.0", "duration_s: -1"), "duration_s", "duration_s",
       "expected a number > 0, got -1"},
      {"cutoff", edit(kBase, "    current_limit_A: 40.0\n", with_observer), "velocity_cutoff",
       "manipulators[1].observer.velocity_cutoff_rad_s", "expected a number > 0, got 0"},
      {"current limit", edit(kBase, "current_limit_A: 40.0", "current_limit_A: 0.0"),
       "current_limit_A: 0.0", "manipulators[1].current_limit_A", "expected a number > 0, got 0.0"},
      {"force constant", edit(kBase, "force_constant_N_per_A: 1.5", "force_constant_N_per_A: -1.5"),
       "-1.5", "manipulators[1].force_constant_N_per_A", "expected a number > 0, got -1.5"},
      {"friction",
       edit(kBase, "    current_limit_A: 40.0\n",
            "    current_limit_A: 40.0\n    coulomb_friction_N: -0.1\n"),
       "coulomb", "manipulators[1].coulomb_friction_N", "expected a number >= 0, got -0.1"},
      {"encoder",
       edit(kBase, "    current_limit_A: 40.0\n",
            "    current_limit_A: 40.0\n    encoder_resolution_m: -1e-6\n"),
       "encoder", "manipulators[1].encoder_resolution_m", "expected a number >= 0, got -1e-6"},
      {"nominal mass",
       edit(kBase, "    current_limit_A: 40.0\n",
            "    current_limit_A: 40.0\n    nominal: {mass_kg: 0}\n"),
       "nominal", "manipulators[1].nominal.mass_kg", "expected a number > 0, got 0"},
      {"smc gain", edit(kBase, "D: 100.0", "D: 0"), "D: 0", "functions[0].controller.D",
       "expected a number > 0, got 0"},
      {"force gain", edit(kBase, "Kf: 5.0", "Kf: -5"), "Kf", "functions[1].controller.Kf",
       "expected a number > 0, got -5"},
      {"controller limit", edit(kBase, "Kf: 5.0}", "Kf: 5.0, limit: 0}"), "Kf",
       "functions[1].controller.limit", "expected a number > 0, got 0"},
      {"discrete gain",
       edit(kBase, "{type: smc, C: 40.0, D: 100.0}",
            "{type: smc_discrete, C: 40.0, D: 100.0, Ku: 1.5}"),
       "Ku", "functions[0].controller.Ku", "expected a number > 0 and <= 1, got 1.5"},
      {"pd gain", edit(kBase, "{type: smc, C: 40.0, D: 100.0}", "{type: pd, Kp: -1, Kd: 1}"), "Kp",
       "functions[0].controller.Kp", "expected a number >= 0, got -1"},
      {"stiffness", edit(kFull, "stiffness_N_per_m: 2000.0", "stiffness_N_per_m: -1"),
       "stiffness_N_per_m: -1", "environment.stiffness_N_per_m", "expected a number >= 0, got -1"},
      {"intent omega", edit(kFull, "omega_rad_s: 1.0}", "omega_rad_s: -1.0}"), "omega_rad_s",
       "operator.intent.omega_rad_s", "expected a number >= 0, got -1.0"},
      {"step time",
       edit(kBase, "    kind: force\n",
            "    kind: force\n    reference: {type: step, value: 1, at_s: -2}\n"),
       "at_s", "functions[1].reference.at_s", "expected a number >= 0, got -2"},
      {"ramp end",
       edit(kFull, "  intent: {type: sine, offset_m: 0.0, amplitude_m: 0.05, omega_rad_s: 1.0}",
            "  intent: {type: ramp, rate_m_per_s: 1, at_s: 2, until_s: 1}"),
       "until_s", "operator.intent.until_s", "expected a number > at_s (2), got 1"},
      {"substeps", kBase + "plant_substeps: 0\n", "plant_substeps", "plant_substeps",
       "expected an integer >= 1, got 0"},
  });
}

TEST(ScenarioErrors, RankDeficientFunctionMatrixNamesTheRows) {
  const std::string text = edit(kBase, "coefficients: [1, 1]", "coefficients: [-2, 2]");
  EXPECT_TRUE(FailsWith(text, line_of(text, "functions:"), "functions",
                        "row 2 'force_sum' is a linear combination of row 1 "
                        "'position_difference'"));
}

TEST(ScenarioErrors, NonSquareFunctionMatrixIsRejected) {
  const std::string text = kBase +
                           "  - name: extra\n    kind: position\n    coefficients: [0, 1]\n"
                           "    controller: {type: pd, Kp: 1, Kd: 1}\n";
  EXPECT_TRUE(FailsWith(text, line_of(text, "functions:"), "functions", "square"));
  EXPECT_NE(error_of(text).find("3"), std::string::npos);
}

TEST(ScenarioErrors, CoefficientCountMustMatchManipulators) {
  const std::string text = edit(kBase, "coefficients: [1, -1]", "coefficients: [1, -1, 0]");
  EXPECT_EQ(error_of(text),
            "test.yaml:18: functions[0].coefficients: expected 2 coefficients (one per "
            "manipulator), got 3");
}

TEST(ScenarioErrors, OperatorOrEnvironmentNamingAMissingManipulator) {
  EXPECT_EQ(error_of(edit(kFull, "manipulator: master", "manipulator: mastr")),
            "test.yaml:25: operator.manipulator: no manipulator with id 'mastr' (have: master, "
            "slave)");
  EXPECT_EQ(error_of(edit(kFull, "manipulator: slave", "manipulator: slav")),
            "test.yaml:30: environment.manipulator: no manipulator with id 'slav' (have: master, "
            "slave)");
}

TEST(ScenarioErrors, DuplicatesAreRejected) {
  expect_cases({
      {"manipulator id", edit(kBase, "- id: slave", "- id: master\n#"), "master\n#",
       "manipulators[1].id", "duplicate id 'master' (also manipulators[0])"},
      {"function name", edit(kBase, "name: force_sum", "name: position_difference\n#"),
       "position_difference\n#", "functions[1].name",
       "duplicate function name 'position_difference' (also functions[0])"},
      {"yaml key", edit(kBase, "    mass_kg: 0.3\n", "    mass_kg: 0.3\n    mass_kg: 0.4\n"),
       "mass_kg: 0.4", "manipulators[1].mass_kg", "duplicate key (first given on line 12)"},
  });
}

TEST(ScenarioErrors, BadIdsAndEnumerationValues) {
  expect_cases({
      {"id characters", edit(kBase, "- id: slave", "- id: 'sla ve'"), "sla ve",
       "manipulators[1].id", "expected an id of letters, digits and '_', got 'sla ve'"},
      {"role", edit(kBase, "role: slave", "role: boss"), "boss", "manipulators[1].role",
       "expected one of: master, slave, got 'boss'"},
      {"kind", edit(kBase, "kind: force", "kind: velocity"), "velocity", "functions[1].kind",
       "expected one of: position, force, impedance, got 'velocity'"},
      {"controller type", edit(kBase, "type: smc,", "type: pid,"), "pid",
       "functions[0].controller.type",
       "expected one of: smc, pd, force, force_pd, smc_discrete, impedance, got 'pid'"},
      {"reference type",
       edit(kBase, "    kind: force\n", "    kind: force\n    reference: {type: square}\n"),
       "square", "functions[1].reference.type",
       "expected one of: constant, step, ramp, sine, noise, got 'square'"},
      {"obstacle type", edit(kFull, "type: wall", "type: ramp"), "type: ramp",
       "environment.obstacle.type", "expected one of: wall, sine, got 'ramp'"},
  });
}

TEST(ScenarioErrors, ObserverSpaceAndNoiseMistakesNameTheKey) {
  const std::string noise_ref =
      "    kind: force\n    reference: {type: noise, amplitude: 0.1, bandwidth_hz: 100}\n";
  expect_cases({
      {"observer space",
       edit(kBase, "period_s: 0.001\n", "period_s: 0.001\nobserver_space: task\n"), "task",
       "observer_space", "expected one of: robot, function, got 'task'"},
      {"function dob in robot space",
       edit(kBase, "    kind: force\n", "    kind: force\n    dob_cutoff_rad_s: 300\n"),
       "dob_cutoff_rad_s", "functions[1].dob_cutoff_rad_s",
       "a function's DOB needs observer_space: function (it is robot)"},
      {"negative dob cutoff",
       edit(edit(kBase, "period_s: 0.001\n", "period_s: 0.001\nobserver_space: function\n"),
            "    kind: force\n", "    kind: force\n    dob_cutoff_rad_s: -3\n"),
       "dob_cutoff_rad_s", "functions[1].dob_cutoff_rad_s", "expected a number >= 0, got -3"},
      {"noise above nyquist",
       edit(kBase, "    kind: force\n", edit(noise_ref, "bandwidth_hz: 100", "bandwidth_hz: 600")),
       "type: noise", "functions[1].reference.bandwidth_hz",
       "expected at most the Nyquist rate 1/(2 period_s) = 500 Hz, got 600"},
      {"noise negative amplitude",
       edit(kBase, "    kind: force\n", edit(noise_ref, "amplitude: 0.1", "amplitude: -0.1")),
       "type: noise", "functions[1].reference.amplitude", "expected a number >= 0, got -0.1"},
      {"noise fractional seed",
       edit(kBase, "    kind: force\n",
            edit(noise_ref, "bandwidth_hz: 100", "bandwidth_hz: 100, seed: 1.5")),
       "type: noise", "functions[1].reference.seed",
       "expected a whole number from 0 to 2^53, got 1.5"},
      {"noise needs a bandwidth",
       edit(kBase, "    kind: force\n", edit(noise_ref, ", bandwidth_hz: 100", "")), "type: noise",
       "functions[1].reference.bandwidth_hz", "missing required key (expected a number)"},
  });
}

TEST(Scenario, FunctionDobCutoffDefaultsToTheSmallestOfItsManipulators) {
  const std::string text =
      edit(edit(edit(kBase, "period_s: 0.001\n", "period_s: 0.001\nobserver_space: function\n"),
                "    current_limit_A: 40.0\n",
                "    current_limit_A: 40.0\n    observer: {dob_cutoff_rad_s: 300}\n"),
           "    kind: force\n", "    kind: force\n    dob_cutoff_rad_s: 800\n");
  const Scenario s = parse_scenario(text, kSource);
  EXPECT_EQ(s.observer_space, ObserverSpace::function);
  const auto f = function_configs(s);
  EXPECT_EQ(f[0].dob_cutoff_rad_s, 300.0);  // min(500 master default, 300 slave)
  EXPECT_EQ(f[1].dob_cutoff_rad_s, 800.0);  // its own
  EXPECT_TRUE(node_config(s, 0).coordinator_compensates);
  EXPECT_FALSE(node_config(parse_scenario(kBase, kSource), 0).coordinator_compensates);
  EXPECT_EQ(function_configs(parse_scenario(kBase, kSource))[0].dob_cutoff_rad_s, 0.0);
}

TEST(ScenarioErrors, ControllerMustSuitTheFunctionKind) {
  const std::string force_smc =
      edit(kBase, "{type: force, Kf: 5.0}", "{type: smc, C: 40.0, D: 100.0}");
  EXPECT_EQ(error_of(force_smc),
            "test.yaml:23: functions[1].controller.type: a force function needs controller type "
            "force or force_pd, got smc");
  const std::string position_force =
      edit(kBase, "{type: smc, C: 40.0, D: 100.0}", "{type: force, Kf: 1}");
  EXPECT_EQ(error_of(position_force),
            "test.yaml:19: functions[0].controller.type: a position function needs controller "
            "type smc, pd or smc_discrete, got force");
}

TEST(ScenarioErrors, DurationMustBeAWholeNumberOfPeriods) {
  EXPECT_EQ(error_of(edit(kBase, "duration_s: 1.0", "duration_s: 1.0005")),
            "test.yaml:2: duration_s: expected a whole number of periods (period_s = 0.001), got "
            "1.0005 = 1000.5 periods");
  EXPECT_TRUE(FailsWith(edit(kBase, "duration_s: 1.0", "duration_s: 0.0004"), 2, "duration_s",
                        "expected at least one period (period_s = 0.001), got 0.0004"));
  EXPECT_TRUE(FailsWith(edit(kBase, "period_s: 0.001", "period_s: 1e-10"), 2, "duration_s",
                        "expected at most 2000000000 periods"));
}

TEST(ScenarioParse, InnerPeriodDefaultsToThePeriod) {
  const Scenario s = parse_scenario(kBase, kSource);
  EXPECT_FALSE(s.inner_period_s.has_value());
  EXPECT_EQ(s.inner_steps(), 1);
  EXPECT_EQ(s.inner_period(), 0.001);
  for (const auto& [text, steps] : {std::pair{"0.0001", 10}, std::pair{"0.001", 1},
                                    std::pair{"2.5e-4", 4}, std::pair{"1.0e-6", 1000}}) {
    const Scenario t = parse_scenario(kBase + "inner_period_s: " + text + "\n", kSource);
    EXPECT_EQ(t.inner_steps(), steps) << text;
    EXPECT_EQ(t.inner_period(), 0.001 / steps) << text;
  }
  // Within 1e-9 relative of a whole number.
  EXPECT_EQ(parse_scenario(kBase + "inner_period_s: 0.00010000000001\n", kSource).inner_steps(),
            10);
}

TEST(ScenarioErrors, InnerPeriodMustDivideThePeriod) {
  const auto inner = [](const std::string& value) {
    return error_of(kBase + "inner_period_s: " + value + "\n");
  };
  EXPECT_EQ(inner("0.0003"),
            "test.yaml:24: inner_period_s: expected period_s (0.001) divided by a whole number "
            "from 1 to 1000, got 0.0003 = period_s / 3.333333333");
  EXPECT_EQ(inner("0.002"),
            "test.yaml:24: inner_period_s: expected period_s (0.001) divided by a whole number "
            "from 1 to 1000, got 0.002 = period_s / 0.5");
  EXPECT_EQ(inner("0.0001001"),
            "test.yaml:24: inner_period_s: expected period_s (0.001) divided by a whole number "
            "from 1 to 1000, got 0.0001001 = period_s / 9.99000999");
  EXPECT_EQ(inner("1.0e-7"),
            "test.yaml:24: inner_period_s: expected period_s (0.001) divided by a whole number "
            "from 1 to 1000, got 1.0e-7 = period_s / 10000");
  EXPECT_EQ(inner("0"), "test.yaml:24: inner_period_s: expected a number > 0, got 0");
  EXPECT_EQ(inner("-0.0001"), "test.yaml:24: inner_period_s: expected a number > 0, got -0.0001");
  EXPECT_EQ(inner(".inf"), "test.yaml:24: inner_period_s: expected a finite number, got .inf");
  EXPECT_EQ(inner(".nan"), "test.yaml:24: inner_period_s: expected a finite number, got .nan");
  EXPECT_EQ(inner("fast"), "test.yaml:24: inner_period_s: expected a number, got 'fast'");
}

TEST(ScenarioErrors, SettleMustEndBeforeTheRun) {
  EXPECT_EQ(error_of(kBase + "settle_s: 1.0\n"),
            "test.yaml:24: settle_s: expected a number >= 0 and < duration_s (1), got 1.0");
  EXPECT_TRUE(
      FailsWith(kBase + "settle_s: -0.5\n", 24, "settle_s", "expected a number >= 0, got -0.5"));
}

TEST(ScenarioErrors, BothSpellingsOfAnIntentKeyAreRejected) {
  const std::string text = edit(kFull, "offset_m: 0.0,", "offset_m: 0.0, offset: 0.0,");
  EXPECT_TRUE(FailsWith(text, line_of(text, "intent:"), "operator.intent.offset",
                        "give either offset_m or offset, not both"));
}

TEST(ScenarioErrors, ManipulatorCountMustBeOneToEight) {
  const std::string none =
      kBase.substr(0, kBase.find("manipulators:")) + "manipulators: []\nfunctions: []\n";
  EXPECT_TRUE(FailsWith(none, line_of(none, "manipulators"), "manipulators",
                        "expected 1 to 8 manipulators, got 0"));
  std::string nine = kBase.substr(0, kBase.find("manipulators:")) + "manipulators:\n";
  for (int i = 0; i < 9; ++i) {
    nine += "  - {id: m" + std::to_string(i) +
            ", role: slave, mass_kg: 1, force_constant_N_per_A: 1, current_limit_A: 1}\n";
  }
  nine += "functions: []\n";
  EXPECT_TRUE(FailsWith(nine, line_of(nine, "manipulators"), "manipulators", "got 9"));
}

TEST(ScenarioErrors, EmptyOrNonMapDocuments) {
  EXPECT_TRUE(FailsWith("", 0, "(top level)", "the file is empty"));
  EXPECT_TRUE(FailsWith("# only a comment\n", 0, "(top level)", "the file is empty"));
  EXPECT_TRUE(FailsWith("- a\n- b\n", 1, "(top level)", "expected a map, got a list"));
  EXPECT_TRUE(FailsWith("just words\n", 1, "(top level)", "expected a map, got 'just words'"));
  EXPECT_TRUE(FailsWith(kBase + "---\nname: second\n",
                        line_of(kBase + "---\nname: second\n", "second"), "(top level)",
                        "expected one YAML document, found 2"));
}

TEST(ScenarioLoad, EmptyFileIsReported) {
  const std::string path = kData + "empty.yaml";
  const std::string what = load_error(path).what();
  EXPECT_EQ(what.rfind(path + ": (top level): the file is empty", 0), 0u) << what;
}

TEST(ScenarioLoad, UnreadableFileNamesFileAndReason) {
  const std::string path = kData + "does_not_exist.yaml";
  const ScenarioError e = load_error(path);
  EXPECT_EQ(std::string(e.what()), path + ": cannot open scenario file: No such file or directory");
  EXPECT_EQ(e.file(), path);
  EXPECT_EQ(e.line(), 0);
}

TEST(ScenarioLoad, ValueErrorsNameTheFileAndLine) {
  const std::string path = kData + "bad_mass.yaml";
  EXPECT_EQ(std::string(load_error(path).what()),
            path + ":14: manipulators[1].mass_kg: expected a number > 0, got -0.2");
}

// ------------------------------------------------------------ validate()

TEST(ScenarioValidate, AcceptsWhatLoadingAccepts) {
  EXPECT_NO_THROW(validate(parse_scenario(kFull, kSource)));
  EXPECT_NO_THROW(validate(parse_scenario(kBase, kSource)));
}

// A change to a good scenario made in code, and the error validate() gives
// ("<scenario>: " and then `message`; a message ending in "..." is a prefix).
struct CodeCase {
  std::function<void(Scenario&)> change;
  std::string message;  // after "<scenario>: "; ending in "...": a prefix of it
};

// Each case's change of `good` fails validate() with its message, from
// "<scenario>" at no line.
void expect_code_cases(const Scenario& good, const std::vector<CodeCase>& cases) {
  for (const CodeCase& c : cases) {
    SCOPED_TRACE(c.message);
    Scenario s = good;
    c.change(s);
    try {
      validate(s);
      ADD_FAILURE() << "validated";
    } catch (const ScenarioError& e) {
      EXPECT_EQ(e.file(), "<scenario>");
      EXPECT_EQ(e.line(), 0);
      const std::string expected = "<scenario>: " + c.message;
      const bool prefix = expected.ends_with("...");
      const std::string what = e.what();
      EXPECT_EQ(prefix ? what.substr(0, expected.size() - 3) : what,
                prefix ? expected.substr(0, expected.size() - 3) : expected);
    }
  }
}

TEST(ScenarioValidate, RejectsBadValuesInCodeBuiltScenarios) {
  const Scenario good = parse_scenario(kFull, kSource);
  const std::vector<CodeCase> cases = {
      {[](Scenario& s) { s.manipulators[1].plant.mass_kg = -0.2; },
       "manipulators[1].mass_kg: expected a number > 0, got -0.2"},
      {[](Scenario& s) { s.period_s = std::nan(""); },
       "period_s: expected a finite number > 0, got nan"},
      {[](Scenario& s) { s.name.clear(); }, "name: expected a non-empty name, got ''"},
      {[](Scenario& s) { s.manipulators[0].nominal.coulomb_friction_N = -1.0; },
       "manipulators[0].nominal.coulomb_friction_N: expected a number >= 0, got -1"},
      {[](Scenario& s) { s.op->manipulator = 5; },
       "operator.manipulator: no manipulator with index 5 (have 2)"},
      {[](Scenario& s) { s.op->intent = control::ramp_signal(0.0, 1.0, 1.0, 0.5); },
       "operator.intent.until_s: expected a number > at_s (1), got 0.5"},
      {[](Scenario& s) { s.environment->obstacle.value = std::numeric_limits<double>::infinity(); },
       "environment.obstacle.value: expected a finite number, got inf"},
      {[](Scenario& s) { s.functions[1].controller = {.type = ControllerType::pd, .Kp = 1.0}; },
       "functions[1].controller.type: a force function needs controller type force or force_pd, got pd"},
      {[](Scenario& s) {
         s.functions[1].coefficients = {-2.0, 2.0};
       },
       "functions: row 2 'force_sum'..."},
      {[](Scenario& s) { s.manipulators[1].id = "master"; },
       "manipulators[1].id: duplicate id 'master' (also manipulators[0])"},
      {[](Scenario& s) { s.manipulators[1].brake_damping_Ns_per_m = -5.0; },
       "manipulators[1].brake_damping_Ns_per_m: expected a number >= 0, got -5"},
      {[](Scenario& s) { s.manipulators[1].drive = "canbus"; },
       "manipulators[1].drive: unknown drive 'canbus' (this executable knows: dds, local)"},
      {[](Scenario& s) { s.manipulators[0].drive = "local-1"; },
       "manipulators[0].drive: expected an id of lett..."},
      {[](Scenario& s) { s.duration_s = 1.0005; },
       "duration_s: expected a whole number of periods..."},
      {[](Scenario& s) { s.plant_substeps = 0; },
       "plant_substeps: expected an integer >= 1, got 0"},
      {[](Scenario& s) { s.inner_period_s = std::nan(""); },
       "inner_period_s: expected a finite number > 0, got nan"},
      {[](Scenario& s) { s.inner_period_s = 0.0; }, "inner_period_s: expected a number > 0, got 0"},
      {[](Scenario& s) { s.inner_period_s = 0.0004; },
       "inner_period_s: expected period_s (0.001) divided by a whole number from 1 to 1000, got "
       "4e-04 = period_s / 2.5"},
  };
  expect_code_cases(good, cases);
}

// ------------------------------------------------------------ the link

// kBase with a link whose every key is given (the link starts on line 24).
const std::string kLinkFull = kBase + R"(link:
  delay_s: 0.025
  jitter_s: 0.0025
  loss: 0.01
  seed: 7
  states: {delay_s: 0.04}
  commands: {jitter_s: 0.001, loss: 0.02}
  between: [[function_coordinator, master_node], [slave_node, plant_sim]]
  spikes: [{at_s: 0.5, for_s: 0.25, delay_s: 0.3}, {at_s: 0.8, for_s: 0.1, delay_s: 0}]
delay_compensation: tdpa
safety:
  max_delay_s: 0.1
  reengage_after_s: 0.5
)";

using Sites = std::array<std::vector<std::string>, 2>;

void expect_direction(const LinkDirectionSpec& got, const LinkDirectionSpec& expected) {
  SCOPED_TRACE(testing::Message() << "delay_s " << expected.delay_s << ", jitter_s "
                                  << expected.jitter_s << ", loss " << expected.loss);
  EXPECT_EQ(got.delay_s, expected.delay_s);
  EXPECT_EQ(got.jitter_s, expected.jitter_s);
  EXPECT_EQ(got.loss, expected.loss);
}

TEST(ScenarioLink, EveryKeyParsesAndEachDirectionOverridesTheLinksValues) {
  const Scenario s = parse_scenario(kLinkFull, kSource);
  ASSERT_TRUE(s.link.has_value());
  const LinkSpec& l = *s.link;
  expect_direction(l.states, {.delay_s = 0.04, .jitter_s = 0.0025, .loss = 0.01});
  expect_direction(l.commands, {.delay_s = 0.025, .jitter_s = 0.001, .loss = 0.02});
  EXPECT_EQ(l.seed, 7u);
  EXPECT_EQ(l.between,
            (Sites{{{"function_coordinator", "master_node"}, {"slave_node", "plant_sim"}}}));
  ASSERT_EQ(l.spikes.size(), 2u);
  EXPECT_EQ(l.spikes[0].at_s, 0.5);
  EXPECT_EQ(l.spikes[0].for_s, 0.25);
  EXPECT_EQ(l.spikes[0].delay_s, 0.3);
  EXPECT_EQ(l.spikes[1].at_s, 0.8);
  EXPECT_EQ(l.spikes[1].for_s, 0.1);
  EXPECT_EQ(l.spikes[1].delay_s, 0.0);
  EXPECT_EQ(l.remote, (std::vector<bool>{false, true}));
  EXPECT_EQ(s.delay_compensation, DelayCompensation::tdpa);
  EXPECT_EQ(s.safety.max_delay_s, 0.1);
  EXPECT_EQ(s.safety.reengage_after_s, 0.5);
  EXPECT_NO_THROW(validate(s));
}

TEST(ScenarioLink, OmittedKeysTakeTheirDefaults) {
  const Scenario none = parse_scenario(kBase, kSource);
  EXPECT_FALSE(none.link.has_value());
  EXPECT_EQ(none.delay_compensation, DelayCompensation::none);
  EXPECT_EQ(none.safety.max_delay_s, std::numeric_limits<double>::infinity());
  EXPECT_EQ(none.safety.reengage_after_s, 0.2);

  const Scenario s = parse_scenario(kFull + "link: {}\n", kSource);
  ASSERT_TRUE(s.link.has_value());
  expect_direction(s.link->states, {});
  expect_direction(s.link->commands, {});
  EXPECT_EQ(s.link->seed, 1u);
  EXPECT_TRUE(s.link->spikes.empty());
  EXPECT_EQ(s.delay_compensation, DelayCompensation::none);
  EXPECT_EQ(s.safety.max_delay_s, std::numeric_limits<double>::infinity());
  EXPECT_EQ(s.safety.reengage_after_s, 0.2);

  // The link's own values fill both directions.
  const Scenario both = parse_scenario(
      kBase + "link: {delay_s: 0.02, jitter_s: 0.001, loss: 0.05, seed: 0}\n", kSource);
  expect_direction(both.link->states, {.delay_s = 0.02, .jitter_s = 0.001, .loss = 0.05});
  expect_direction(both.link->commands, {.delay_s = 0.02, .jitter_s = 0.001, .loss = 0.05});
  EXPECT_EQ(both.link->seed, 0u);
  EXPECT_EQ(parse_scenario(kBase + "link: {seed: 18446744073709551615}\n", kSource).link->seed,
            std::numeric_limits<std::uint64_t>::max());
}

TEST(ScenarioLink, DefaultSitesAreTheMastersWithTheCoordinator) {
  const Scenario s = parse_scenario(kFull + "link: {delay_s: 0.025}\n", kSource);
  EXPECT_EQ(s.link->between,
            (Sites{{{"function_coordinator", "master_node"}, {"slave_node", "plant_sim"}}}));
  EXPECT_EQ(s.link->remote, (std::vector<bool>{false, true}));
  EXPECT_NO_THROW(validate(s));
  // By role, in scenario order: here the first manipulator is the slave.
  const std::string swapped =
      edit(edit(edit(kBase, "role: master", "role: @"), "role: slave", "role: master"), "role: @",
           "role: slave");
  const Scenario t = parse_scenario(swapped + "link: {}\n", kSource);
  EXPECT_EQ(t.link->between,
            (Sites{{{"function_coordinator", "slave_node"}, {"master_node", "plant_sim"}}}));
  EXPECT_EQ(t.link->remote, (std::vector<bool>{true, false}));
}

TEST(ScenarioLink, ExplicitSitesSetWhichNodesAreRemote) {
  const auto remote = [](const std::string& between) {
    return parse_scenario(kBase + "link:\n  between: " + between + "\n", kSource).link->remote;
  };
  EXPECT_EQ(remote("[[function_coordinator, master_node, slave_node], [plant_sim]]"),
            (std::vector<bool>{false, false}));
  EXPECT_EQ(remote("[[master_node], [function_coordinator, slave_node, plant_sim]]"),
            (std::vector<bool>{true, false}));
  // plant_sim may be left out.
  EXPECT_EQ(remote("[[function_coordinator, master_node], [slave_node]]"),
            (std::vector<bool>{false, true}));
}

// The exact what() of each bad link text (`text` is appended to kBase,
// whose last line is 23).
struct ExactCase {
  const char* what;
  std::string text;
  std::string message;
};

void expect_exact(const std::vector<ExactCase>& cases) {
  for (const ExactCase& c : cases) {
    SCOPED_TRACE(c.what);
    EXPECT_EQ(error_of(kBase + c.text), c.message);
  }
}

TEST(ScenarioLink, BadNumbersNameTheKey) {
  expect_exact({
      {"negative delay", "link:\n  delay_s: -0.01\n",
       "test.yaml:25: link.delay_s: expected a number >= 0, got -0.01"},
      {"nan jitter", "link:\n  jitter_s: .nan\n",
       "test.yaml:25: link.jitter_s: expected a finite number, got .nan"},
      {"infinite jitter", "link:\n  jitter_s: .inf\n",
       "test.yaml:25: link.jitter_s: expected a finite number, got .inf"},
      {"negative jitter", "link:\n  jitter_s: -1e-3\n",
       "test.yaml:25: link.jitter_s: expected a number >= 0, got -1e-3"},
      {"loss 1", "link:\n  loss: 1.0\n",
       "test.yaml:25: link.loss: expected a number >= 0 and < 1, got 1.0"},
      {"negative loss", "link:\n  loss: -0.1\n",
       "test.yaml:25: link.loss: expected a number >= 0 and < 1, got -0.1"},
      // The link's value is its own key's mistake, also where a direction
      // gives its own (and in the direction that takes it).
      {"loss overridden in both",
       "link:\n  loss: 1.5\n  states: {loss: 0}\n  commands: {loss: 0}\n",
       "test.yaml:25: link.loss: expected a number >= 0 and < 1, got 1.5"},
      {"states delay", "link:\n  delay_s: 0.01\n  states: {delay_s: -1}\n",
       "test.yaml:26: link.states.delay_s: expected a number >= 0, got -1"},
      {"commands loss", "link:\n  commands:\n    loss: 1\n",
       "test.yaml:26: link.commands.loss: expected a number >= 0 and < 1, got 1"},
      {"commands jitter", "link:\n  commands: {jitter_s: .inf}\n",
       "test.yaml:25: link.commands.jitter_s: expected a finite number, got .inf"},
      {"spike start", "link:\n  spikes: [{at_s: -1, for_s: 0.1, delay_s: 0.2}]\n",
       "test.yaml:25: link.spikes[0].at_s: expected a number >= 0, got -1"},
      {"spike length",
       "link:\n  spikes:\n    - {at_s: 0.1, for_s: 0.1, delay_s: 0.2}\n"
       "    - {at_s: 0.5, for_s: 0, delay_s: 0.2}\n",
       "test.yaml:27: link.spikes[1].for_s: expected a number > 0, got 0"},
      {"spike delay", "link:\n  spikes: [{at_s: 0, for_s: 0.1, delay_s: -0.2}]\n",
       "test.yaml:25: link.spikes[0].delay_s: expected a number >= 0, got -0.2"},
      {"spike without delay", "link:\n  spikes: [{at_s: 0, for_s: 0.1}]\n",
       "test.yaml:25: link.spikes[0].delay_s: missing required key (expected a number)"},
      {"spikes not a list", "link:\n  spikes: {at_s: 0}\n",
       "test.yaml:25: link.spikes: expected a list, got a map"},
      {"negative seed", "link:\n  seed: -1\n",
       "test.yaml:25: link.seed: expected an integer >= 0, got '-1'"},
      {"fractional seed", "link:\n  seed: 1.5\n",
       "test.yaml:25: link.seed: expected an integer >= 0, got '1.5'"},
      {"quoted seed", "link:\n  seed: \"7\"\n",
       "test.yaml:25: link.seed: expected an integer >= 0, got the string \"7\" (write numbers "
       "without quotes)"},
      {"seed over 64 bits", "link:\n  seed: 18446744073709551616\n",
       "test.yaml:25: link.seed: expected an integer >= 0 that fits in 64 bits, got "
       "18446744073709551616"},
      {"link not a map", "link: 0.1\n", "test.yaml:24: link: expected a map, got '0.1'"},
      {"direction not a map", "link:\n  states: 0.1\n",
       "test.yaml:25: link.states: expected a map, got '0.1'"},
  });
}

TEST(ScenarioLink, BadSitesNameTheProcess) {
  const auto between = [](const std::string& sites) { return "link:\n  between: " + sites + "\n"; };
  expect_exact({
      {"unknown process", between("[[function_coordinator, master_node], [foo_node, slave_node]]"),
       "test.yaml:25: link.between[1][0]: unknown process 'foo_node' (known: "
       "function_coordinator, plant_sim, master_node, slave_node)"},
      {"on both sites", between("[[function_coordinator, master_node], [master_node, slave_node]]"),
       "test.yaml:25: link.between[1][0]: process 'master_node' on both sites (also "
       "link.between[0][1])"},
      {"twice on a site",
       between("[[function_coordinator, master_node, master_node], [slave_node]]"),
       "test.yaml:25: link.between[0][2]: process 'master_node' twice (also link.between[0][1])"},
      {"missing node", between("[[function_coordinator, master_node], [plant_sim]]"),
       "test.yaml:25: link.between: slave_node (manipulators[1]) is on neither site (every "
       "manipulator's node must be on one)"},
      {"coordinator missing", between("[[master_node], [slave_node, plant_sim]]"),
       "test.yaml:25: link.between: function_coordinator is on neither site (it must be on one)"},
      {"one site", between("[[function_coordinator, master_node, slave_node]]"),
       "test.yaml:25: link.between: expected two lists of process names (one per site), got a "
       "list of 1"},
      {"a name for a site", between("[function_coordinator, [master_node, slave_node]]"),
       "test.yaml:25: link.between[0]: expected a list of process names, got "
       "'function_coordinator'"},
      {"a list for a name", between("[[function_coordinator, [master_node]], [slave_node]]"),
       "test.yaml:25: link.between[0][1]: expected a process name, got a list"},
      {"block lists",
       "link:\n  between:\n    - [function_coordinator, master_node]\n"
       "    - [slave_node, plant_sim, slave]\n",
       "test.yaml:27: link.between[1][2]: unknown process 'slave' (known: function_coordinator, "
       "plant_sim, master_node, slave_node)"},
  });
}

TEST(ScenarioLink, DelayCompensationAndDelaySafety) {
  expect_exact({
      {"tdpa without link", "delay_compensation: tdpa\n",
       "test.yaml:24: delay_compensation: tdpa needs a link (the link: key)"},
      {"unknown compensation", "link: {}\ndelay_compensation: smith\n",
       "test.yaml:25: delay_compensation: expected one of: none, tdpa, got 'smith'"},
      {"max delay 0", "safety:\n  max_delay_s: 0\n",
       "test.yaml:25: safety.max_delay_s: expected a number > 0, got 0"},
      {"infinite max delay", "safety:\n  max_delay_s: .inf\n",
       "test.yaml:25: safety.max_delay_s: expected a finite number, got .inf"},
      {"negative reengage", "safety:\n  reengage_after_s: -0.1\n",
       "test.yaml:25: safety.reengage_after_s: expected a number >= 0, got -0.1"},
  });
  // Accepted without a link (where they do nothing), and none without tdpa.
  const Scenario s = parse_scenario(
      kBase + "delay_compensation: none\nsafety:\n  max_delay_s: 0.1\n  reengage_after_s: 0\n",
      kSource);
  EXPECT_FALSE(s.link.has_value());
  EXPECT_EQ(s.delay_compensation, DelayCompensation::none);
  EXPECT_EQ(s.safety.max_delay_s, 0.1);
  EXPECT_EQ(s.safety.reengage_after_s, 0.0);
}

// The remote node corrects its command for its own newer state by each
// row's slope: rows without one are refused, naming the key.
TEST(ScenarioLink, RowsWithoutASlopeAreRefused) {
  const auto message = [](const Scenario& s) -> std::string {
    try {
      validate(s);
    } catch (const ScenarioError& e) {
      return e.what();
    }
    return "";
  };
  Scenario s = parse_scenario(kLinkFull, kSource);
  ASSERT_EQ(message(s), "");
  Scenario discrete = s;
  discrete.functions[0].controller.type = control::ControllerType::smc_discrete;
  discrete.functions[0].controller.Ku = 0.5;
  EXPECT_NE(message(discrete).find("functions[0].controller: smc_discrete keeps a memory of the "
                                   "row's past values, and with a link the node corrects its "
                                   "command for its own newer state by the row's slope"),
            std::string::npos)
      << message(discrete);
  Scenario function_dob = s;
  function_dob.observer_space = ObserverSpace::function;
  EXPECT_NE(message(function_dob).find("observer_space: function: the row's observer adds a slope"),
            std::string::npos)
      << message(function_dob);
  // The distributed processes carry the link (teleop_link between the sites).
  EXPECT_NO_THROW(check_distributed(s));
}

TEST(ScenarioLink, ValidateChecksCodeBuiltLinks) {
  const Scenario good = parse_scenario(kFull + "link: {delay_s: 0.02}\n", kSource);
  ASSERT_NO_THROW(validate(good));
  const std::vector<CodeCase> cases = {
      {[](Scenario& s) { s.link->states.delay_s = -1.0; },
       "link.states.delay_s: expected a number >= 0, got -1"},
      {[](Scenario& s) { s.link->commands.jitter_s = std::numeric_limits<double>::infinity(); },
       "link.commands.jitter_s: expected a finite number >= 0, got inf"},
      {[](Scenario& s) { s.link->states.loss = 1.0; },
       "link.states.loss: expected a number >= 0 and < 1, got 1"},
      {[](Scenario& s) { s.link->commands.loss = std::nan(""); },
       "link.commands.loss: expected a number >= 0 and < 1, got nan"},
      {[](Scenario& s) { s.link->spikes.push_back({.at_s = 0.5, .for_s = 0.0, .delay_s = 0.1}); },
       "link.spikes[0].for_s: expected a number > 0, got 0"},
      {[](Scenario& s) { s.link->spikes.push_back({.at_s = -1.0, .for_s = 1.0, .delay_s = 0.1}); },
       "link.spikes[0].at_s: expected a number >= 0, got -1"},
      {[](Scenario& s) { s.link->between = {}; },
       "link.between: expected the two sites' processes, got none (a file's link gets the "
       "default: function_coordinator and the master nodes on the first site, the other nodes "
       "and plant_sim on the second)"},
      {[](Scenario& s) { s.link->between[1].push_back("extra_node"); },
       "link.between[1][2]: unknown process 'extra_node' (known: function_coordinator, "
       "plant_sim, master_node, slave_node)"},
      {[](Scenario& s) { s.link->remote.clear(); },
       "link.remote: expected one entry per manipulator (2), got 0"},
      {[](Scenario& s) { s.link->remote[1] = false; },
       "link.remote[1]: expected true (slave_node is not on function_coordinator's site), got "
       "false"},
      {[](Scenario& s) { s.link->between[0].push_back("slave_node"); },
       "link.between[1][0]: process 'slave_node' on both sites (also link.between[0][2])"},
      {[](Scenario& s) { s.safety.max_delay_s = 0.0; },
       "safety.max_delay_s: expected a number > 0, got 0"},
      {[](Scenario& s) { s.safety.max_delay_s = std::nan(""); },
       "safety.max_delay_s: expected a number > 0, got nan"},
      {[](Scenario& s) { s.safety.reengage_after_s = std::numeric_limits<double>::infinity(); },
       "safety.reengage_after_s: expected a finite number >= 0, got inf"},
      {[](Scenario& s) {
         s.link.reset();
         s.delay_compensation = DelayCompensation::tdpa;
       },
       "delay_compensation: tdpa needs a link (the link: key)"},
  };
  expect_code_cases(good, cases);

  // A link made in code with its sites and remote set is good, and so is
  // the default max_delay_s (+inf: never).
  Scenario s = parse_scenario(kFull, kSource);
  s.link.emplace();
  s.link->between = {{{"function_coordinator", "master_node", "slave_node"}, {"plant_sim"}}};
  s.link->remote = {false, false};
  s.delay_compensation = DelayCompensation::tdpa;
  EXPECT_NO_THROW(validate(s));
}

// ------------------------------------------------------------ shipped files

TEST(ScenarioFiles, EveryShippedScenarioLoads) {
  const std::filesystem::path dir = std::filesystem::path(TELEOP_SOURCE_DIR) / "scenarios";
  std::vector<std::filesystem::path> files;
  if (std::filesystem::is_directory(dir)) {
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      if (entry.is_regular_file() && entry.path().extension() == ".yaml") {
        files.push_back(entry.path());
      }
    }
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) GTEST_SKIP() << "no scenarios/*.yaml yet";
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    try {
      const Scenario s = load_scenario(file.string());
      EXPECT_GE(s.ticks(), 1u);
      EXPECT_NO_THROW(validate(s));
    } catch (const ScenarioError& e) {
      ADD_FAILURE() << e.what();
    }
  }
}

}  // namespace
}  // namespace teleop::scenario
