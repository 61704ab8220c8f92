// The scenario schema's tables (schema.hpp): every key of every table is
// read into its field, every bound is enforced with the one-line
// "<file>:<line>: <key.path>: ..." error, required keys are required, and
// docs/scenarios.md shows the tables as they are.
#include "teleop/scenario/schema.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "scenario_error.hpp"
#include "teleop/scenario/scenario.hpp"

namespace teleop::scenario {
namespace {

using schema::Field;
using schema::Need;
using schema::Rule;

const std::string kSource = "test.yaml";

// Every section in block style, so that a key can be set or removed by
// line. The comments make each map's first line unique.
const std::string kBase = R"(name: base
period_s: 0.001
duration_s: 1.0
manipulators:
  - {id: master, role: master, mass_kg: 0.2, force_constant_N_per_A: 1.0, current_limit_A: 50.0}
  - id: slave
    role: slave
    current_limit_A: 40.0
    mass_kg: 0.3
    force_constant_N_per_A: 1.5
    nominal:
      mass_kg: 0.3
      force_constant_N_per_A: 1.5
    observer:
      dob_cutoff_rad_s: 500
      rfob_cutoff_rad_s: 500
functions:
  - name: position_difference
    kind: position
    coefficients: [1, -1]
    reference:
      type: constant
    controller:  # position
      type: smc
      C: 40.0
      D: 100.0
  - name: force_sum
    kind: force
    coefficients: [1, 1]
    controller:  # force
      type: force
      Kf: 5.0
operator:
  manipulator: master
  stiffness_N_per_m: 200.0
  damping_Ns_per_m: 5.0
  intent:
    type: sine
    amplitude_m: 0.05
    omega_rad_s: 1.0
environment:
  manipulator: slave
  stiffness_N_per_m: 2000.0
  damping_Ns_per_m: 10.0
  obstacle:
    type: wall
    offset_m: 0.02
safety:
  watchdog: true
  limits: true
)";

// ------------------------------------------------------------ text editing

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string text_of(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& line : lines) out += line + "\n";
  return out;
}

std::size_t indent_of(const std::string& line) {
  const auto first = line.find_first_not_of(' ');
  return first == std::string::npos ? line.size() : first;
}

// A block map of kBase: the line that opens it ("" for the top level; its
// keys are indented two more) and its key path in messages.
struct Site {
  std::string header;
  std::string path;
  std::size_t indent() const { return header.empty() ? 0 : indent_of(header) + 2; }
};

// [first, end) of the lines holding `site`'s keys.
std::pair<std::size_t, std::size_t> block_of(const std::vector<std::string>& lines,
                                             const Site& site) {
  std::size_t first = 0;
  if (!site.header.empty()) {
    while (first < lines.size() && lines[first] != site.header) ++first;
    if (first == lines.size()) ADD_FAILURE() << "no line '" << site.header << "'";
    ++first;
  }
  std::size_t end = first;
  while (end < lines.size() && indent_of(lines[end]) >= site.indent()) ++end;
  return {first, end};
}

// The line of `key` in `site` (an index into `lines`), or nullopt.
std::optional<std::size_t> find_key(const std::vector<std::string>& lines, const Site& site,
                                    std::string_view key) {
  const auto [first, end] = block_of(lines, site);
  const std::string start = std::string(site.indent(), ' ') + std::string(key) + ":";
  for (std::size_t i = first; i < end; ++i) {
    if (indent_of(lines[i]) == site.indent() && lines[i].rfind(start, 0) == 0) return i;
  }
  return std::nullopt;
}

// `text` with `key: value` in `site` (replaced, or added as its first key),
// and the 1-based line it is on.
std::pair<std::string, int> with_key(const std::string& text, const Site& site,
                                     std::string_view key, std::string_view value) {
  auto lines = lines_of(text);
  const std::string line =
      std::string(site.indent(), ' ') + std::string(key) + ": " + std::string(value);
  std::size_t at = 0;
  if (const auto found = find_key(lines, site, key)) {
    at = *found;
    lines[at] = line;
  } else {
    at = block_of(lines, site).first;
    lines.insert(lines.begin() + static_cast<long>(at), line);
  }
  return {text_of(lines), static_cast<int>(at) + 1};
}

// `text` without `key` (and the lines nested under it) in `site`.
std::string without_key(const std::string& text, const Site& site, std::string_view key) {
  auto lines = lines_of(text);
  const auto found = find_key(lines, site, key);
  if (!found) {
    ADD_FAILURE() << "no key '" << key << "' under '" << site.header << "'";
    return text;
  }
  std::size_t end = *found + 1;
  while (end < lines.size() && indent_of(lines[end]) > site.indent()) ++end;
  lines.erase(lines.begin() + static_cast<long>(*found), lines.begin() + static_cast<long>(end));
  return text_of(lines);
}

// `text` with the map under `site` holding exactly `keys` (key, value).
std::string with_map(const std::string& text, const Site& site,
                     const std::vector<std::pair<std::string, std::string>>& keys) {
  auto lines = lines_of(text);
  const auto [first, end] = block_of(lines, site);
  std::vector<std::string> block;
  for (const auto& [key, value] : keys) {
    block.push_back(std::string(site.indent(), ' ') + key + ": " + value);
  }
  lines.erase(lines.begin() + static_cast<long>(first), lines.begin() + static_cast<long>(end));
  lines.insert(lines.begin() + static_cast<long>(first), block.begin(), block.end());
  return text_of(lines);
}

// ------------------------------------------------------------ expectations

// The exact what() of the error parsing `text` ("" when it parses).
std::string error_of(const std::string& text) { return test::scenario_error(text, kSource); }

// The error is exactly "test.yaml:<line>: <path>: <message>".
testing::AssertionResult FailsWith(const std::string& text, int line, const std::string& path,
                                   const std::string& message) {
  const std::string expected = kSource + ":" + std::to_string(line) + ": " + path + ": " + message;
  const std::string what = error_of(text);
  if (what == expected) return testing::AssertionSuccess();
  return testing::AssertionFailure() << "got '" << what << "', expected '" << expected << "'";
}

// The number row `f` holds in `object` (an unset optional: nullopt).
template <typename T>
std::optional<double> number_in(const Field<T>& f, const T& object) {
  return std::visit(
      [&](auto member) -> std::optional<double> {
        using M = decltype(member);
        if constexpr (std::is_same_v<M, double T::*>) {
          return object.*member;
        } else if constexpr (std::is_same_v<M, std::optional<double> T::*>) {
          return object.*member;
        } else if constexpr (std::is_same_v<M, int T::*>) {
          return static_cast<double>(object.*member);
        } else {
          return std::nullopt;
        }
      },
      f.member);
}

template <typename T>
bool is_number(const Field<T>& f) {
  return std::visit(
      [](auto member) {
        using M = decltype(member);
        return std::is_same_v<M, double T::*> || std::is_same_v<M, std::optional<double> T::*> ||
               std::is_same_v<M, int T::*>;
      },
      f.member);
}

int line_in(const std::string& text, const std::string& line) {
  const auto lines = lines_of(text);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i] == line) return static_cast<int>(i) + 1;
  }
  ADD_FAILURE() << "no line '" << line << "'";
  return 0;
}

// Values just inside a rule, and outside it with the message's "expected ...".
struct Bound {
  std::string value;
  std::string expected;  // "" = accepted
};

std::vector<Bound> bounds_of(Rule rule) {
  switch (rule) {
    case Rule::finite: return {{"-0.5", ""}, {".inf", "expected a finite number"}};
    case Rule::positive:
    case Rule::positive_or_infinite:
      return {{"0.001", ""}, {"0", "expected a number > 0"}, {"-1", "expected a number > 0"}};
    case Rule::nonnegative:
      return {{"0", ""}, {"-1", "expected a number >= 0"}, {"-1e-9", "expected a number >= 0"}};
    case Rule::fraction:
      return {{"1", ""},
              {"0", "expected a number > 0 and <= 1"},
              {"1.5", "expected a number > 0 and <= 1"}};
    case Rule::at_least_one: return {{"1", ""}, {"0", "expected an integer >= 1"}};
    case Rule::any: return {{"0.5", ""}, {".inf", "expected a finite number"}};
    default: return {};
  }
}

// A value inside the rule that other keys' rules allow too.
std::string accepted_value(std::string_view key, const Bound& bound) {
  if (key == "safe_after_s") return "0.5";     // above hold_after_s
  if (key == "workspace_max_m") return "0.5";  // above 0, the initial positions
  return bound.value;
}

std::string path_of(const Site& site, std::string_view key) {
  return site.path.empty() ? std::string(key) : site.path + "." + std::string(key);
}

// Sets every number key of `fields` in `site` of `base` inside and outside
// its bound; `get` finds the section in the parsed scenario.
template <typename T>
void expect_bounds(const std::string& base, const Site& site, std::span<const Field<T>> fields,
                   const std::function<const T&(const Scenario&)>& get) {
  for (const Field<T>& f : fields) {
    if (!is_number(f)) continue;
    for (const Bound& b : bounds_of(f.rule)) {
      const std::string value = b.expected.empty() ? accepted_value(f.key, b) : b.value;
      SCOPED_TRACE(path_of(site, f.key) + " = " + value);
      const auto [text, line] = with_key(base, site, f.key, value);
      if (!b.expected.empty()) {
        EXPECT_TRUE(FailsWith(text, line, path_of(site, f.key), b.expected + ", got " + value));
        continue;
      }
      try {
        const Scenario s = parse_scenario(text, kSource);
        EXPECT_EQ(number_in(f, get(s)), std::stod(value));
      } catch (const ScenarioError& e) {
        ADD_FAILURE() << e.what();
      }
    }
  }
}

// Every key of `fields` that `base` writes in `site`, left out: a required
// one is reported missing on the map's line, an optional one is not missed.
template <typename T>
void expect_needs(const std::string& base, const Site& site, std::span<const Field<T>> fields,
                  bool all_optional = false) {
  const int map_line = site.header.empty() ? 1 : line_in(base, site.header);
  for (const Field<T>& f : fields) {
    if (!find_key(lines_of(base), site, f.key)) continue;
    SCOPED_TRACE(path_of(site, f.key));
    const std::string what = error_of(without_key(base, site, f.key));
    if (f.need == Need::optional || all_optional) {
      EXPECT_EQ(what, "");
      continue;
    }
    const std::string prefix = kSource + ":" + std::to_string(map_line) + ": " +
                               path_of(site, f.key) + ": missing required key (expected ";
    EXPECT_EQ(what.rfind(prefix, 0), 0u) << what;
  }
}

template <typename T, typename Get>
void expect_section(const Site& site, std::span<const Field<T>> fields, Get get) {
  expect_bounds<T>(kBase, site, fields, get);
  expect_needs<T>(kBase, site, fields);
}

TEST(SchemaBase, ParsesAsItIs) { EXPECT_EQ(error_of(kBase), ""); }

// ------------------------------------------------------------ every key, every bound

TEST(SchemaKeys, TopLevel) {
  expect_section<Scenario>({"", ""}, schema::kTopFields,
                           [](const Scenario& s) -> const Scenario& { return s; });
}

const Site kSlave{"  - id: slave", "manipulators[1]"};

TEST(SchemaKeys, Manipulator) {
  expect_section<ManipulatorSpec>(
      kSlave, schema::kManipulatorFields,
      [](const Scenario& s) -> const ManipulatorSpec& { return s.manipulators[1]; });
  expect_section<control::ManipulatorParams>(
      kSlave, schema::kPlantFields,
      [](const Scenario& s) -> const auto& { return s.manipulators[1].plant; });
}

TEST(SchemaKeys, Observer) {
  expect_section<control::ObserverCutoffs>(
      {"    observer:", "manipulators[1].observer"}, schema::kObserverFields,
      [](const Scenario& s) -> const auto& { return s.manipulators[1].observer; });
}

// `nominal` takes the plant's keys, every one optional (the plant's value).
TEST(SchemaKeys, NominalTakesThePlantKeysAllOptional) {
  const Site nominal{"    nominal:", "manipulators[1].nominal"};
  expect_bounds<control::ManipulatorParams>(
      kBase, nominal, schema::kPlantFields,
      [](const Scenario& s) -> const auto& { return s.manipulators[1].nominal; });
  expect_needs<control::ManipulatorParams>(kBase, nominal, schema::kPlantFields, true);
}

TEST(SchemaKeys, Function) {
  expect_needs<control::FunctionConfig>(kBase, {"  - name: position_difference", "functions[0]"},
                                        schema::kFunctionFields);
}

TEST(SchemaKeys, OperatorAndEnvironment) {
  expect_section<OperatorSpec>({"operator:", "operator"}, schema::kOperatorFields,
                               [](const Scenario& s) -> const OperatorSpec& { return *s.op; });
  expect_section<EnvironmentSpec>(
      {"environment:", "environment"}, schema::kEnvironmentFields,
      [](const Scenario& s) -> const EnvironmentSpec& { return *s.environment; });
}

const Site kSafety{"safety:", "safety"};

TEST(SchemaKeys, EverySafetyNumber) {
  expect_section<SafetySpec>(kSafety, schema::kSafetyFields,
                             [](const Scenario& s) -> const SafetySpec& { return s.safety; });
}

TEST(SchemaKeys, SafetySwitchesAndComment) {
  for (const std::string_view key : {"watchdog", "limits"}) {
    SCOPED_TRACE(key);
    const auto [off, line] = with_key(kBase, kSafety, key, "false");
    const Scenario s = parse_scenario(off, kSource);
    EXPECT_FALSE(key == "watchdog" ? s.safety.watchdog : s.safety.limits);
    EXPECT_TRUE(FailsWith(with_key(kBase, kSafety, key, "yes").first, line,
                          "safety." + std::string(key), "expected true or false, got 'yes'"));
  }
  const auto [noted, line] = with_key(kBase, kSafety, "comment", "a note for the reader");
  EXPECT_EQ(error_of(noted), "");
  EXPECT_TRUE(FailsWith(with_key(kBase, kSafety, "comment", "{a: 1}").first, line, "safety.comment",
                        "expected a string, got a map"));
}

// Each controller type with each of its keys, on a function of its kind.
TEST(SchemaKeys, EveryControllerTypeAndKey) {
  for (const schema::ControllerShape& shape : schema::kControllerShapes) {
    SCOPED_TRACE(shape.type_name);
    const bool force = shape.kind == control::FunctionKind::force;
    const Site site = force ? Site{"    controller:  # force", "functions[1].controller"}
                            : Site{"    controller:  # position", "functions[0].controller"};
    std::vector<std::pair<std::string, std::string>> keys = {
        {"type", std::string(shape.type_name)}};
    std::vector<Field<control::ControllerConfig>> fields;
    for (const Field<control::ControllerConfig>& f : schema::kControllerFields) {
      if (std::find(shape.keys.begin(), shape.keys.end(), f.key) == shape.keys.end()) continue;
      if (f.need == Need::required) keys.emplace_back(f.key, "1");
      fields.push_back(f);
    }
    std::string base = with_map(kBase, site, keys);
    if (shape.kind == control::FunctionKind::impedance) {
      // The position row becomes an impedance row, which takes no
      // reference (the same line count: comments in their place).
      base.replace(base.find("kind: position"), 14, "kind: impedance");
      const std::string reference = "    reference:\n      type: constant\n";
      base.replace(base.find(reference), reference.size(), "    # no reference\n    # here\n");
    }
    expect_bounds<control::ControllerConfig>(
        base, site, fields, [force](const Scenario& s) -> const control::ControllerConfig& {
          return s.functions[force ? 1 : 0].controller;
        });
    expect_needs<control::ControllerConfig>(base, site, fields);
  }
}

// The spelling of a signal key where signals are positions (the parser's
// rule, restated): the type's own, else the key's position spelling.
std::string position_spelling(const schema::ShapeKey& k) {
  if (!k.position_key.empty()) return std::string(k.position_key);
  for (const schema::SignalField& row : schema::kSignalFields) {
    if (row.field.key == k.key && !row.position_key.empty()) return std::string(row.position_key);
  }
  return std::string(k.key);
}

// Each signal type of `shapes` at `site` with each of its keys, spelled
// plainly or as a position; a type's required keys are required.
void expect_signals(std::span<const schema::SignalShape> shapes, const Site& site, bool position,
                    const std::function<const control::Signal&(const Scenario&)>& get) {
  for (const schema::SignalShape& shape : shapes) {
    SCOPED_TRACE(shape.type_name);
    std::vector<std::pair<std::string, std::string>> keys = {
        {"type", std::string(shape.type_name)}};
    std::vector<std::string> spellings;  // the keys' storage
    std::vector<Field<control::Signal>> fields;
    for (const schema::ShapeKey& k : shape.keys) {
      if (k.key.empty()) break;
      spellings.push_back(position ? position_spelling(k) : std::string(k.key));
      if (k.need == Need::required) keys.emplace_back(spellings.back(), "1");
    }
    for (std::size_t i = 0; i < spellings.size(); ++i) {
      for (const schema::SignalField& row : schema::kSignalFields) {
        if (row.field.key != shape.keys[i].key) continue;
        fields.push_back(row.field);
        fields.back().key = spellings[i];
        fields.back().need = shape.keys[i].need;
        if (shape.keys[i].rule != Rule::any) fields.back().rule = shape.keys[i].rule;
      }
    }
    const std::string base = with_map(kBase, site, keys);
    expect_bounds<control::Signal>(base, site, fields, get);
    expect_needs<control::Signal>(base, site, fields);
  }
}

TEST(SchemaKeys, EverySignalTypeAndKey) {
  expect_signals(
      schema::kSignalShapes, {"    reference:", "functions[0].reference"}, false,
      [](const Scenario& s) -> const control::Signal& { return s.functions[0].reference; });
  expect_signals(schema::kSignalShapes, {"  intent:", "operator.intent"}, true,
                 [](const Scenario& s) -> const control::Signal& { return s.op->intent; });
  expect_signals(
      schema::kObstacleShapes, {"  obstacle:", "environment.obstacle"}, true,
      [](const Scenario& s) -> const control::Signal& { return s.environment->obstacle; });
}

// ------------------------------------------------------------ the tables themselves

// The unit a key's name ends in, as the tables write it ("" when none).
std::string_view unit_of_name(std::string_view key) {
  static const std::pair<std::string_view, std::string_view> kSuffixes[] = {{"_Ns_per_m", "N·s/m"},
                                                                            {"_N_per_m", "N/m"},
                                                                            {"_N_per_A", "N/A"},
                                                                            {"_m_per_s", "m/s"},
                                                                            {"_per_s2", "1/s²"},
                                                                            {"_per_s", "1/s"},
                                                                            {"_rad_s", "rad/s"},
                                                                            {"_rad", "rad"},
                                                                            {"_kg", "kg"},
                                                                            {"_s", "s"},
                                                                            {"_m", "m"},
                                                                            {"_N", "N"},
                                                                            {"_A", "A"}};
  for (const auto& [suffix, unit] : kSuffixes) {
    if (key.size() > suffix.size() && key.substr(key.size() - suffix.size()) == suffix) return unit;
  }
  return "";
}

template <typename T>
void expect_well_formed(std::span<const Field<T>> fields) {
  std::vector<std::string_view> seen;
  for (const Field<T>& f : fields) {
    SCOPED_TRACE(f.key);
    EXPECT_EQ(std::find(seen.begin(), seen.end(), f.key), seen.end()) << "key twice";
    seen.push_back(f.key);
    EXPECT_FALSE(f.doc.empty());
    // A signal's rate is in its quantity's unit (m or N) per second.
    if (!unit_of_name(f.key).empty() && f.unit.find("m or N") == std::string_view::npos) {
      EXPECT_EQ(f.unit, unit_of_name(f.key));
    }
  }
}

TEST(SchemaTables, KeysAreUniqueDocumentedAndTheirUnitsAreTheirNames) {
  expect_well_formed<Scenario>(schema::kTopFields);
  expect_well_formed<ManipulatorSpec>(schema::kManipulatorFields);
  expect_well_formed<control::ManipulatorParams>(schema::kPlantFields);
  expect_well_formed<control::ObserverCutoffs>(schema::kObserverFields);
  expect_well_formed<control::FunctionConfig>(schema::kFunctionFields);
  expect_well_formed<control::ControllerConfig>(schema::kControllerFields);
  expect_well_formed<OperatorSpec>(schema::kOperatorFields);
  expect_well_formed<EnvironmentSpec>(schema::kEnvironmentFields);
  expect_well_formed<SafetySpec>(schema::kSafetyFields);
  std::vector<Field<control::Signal>> signal;
  for (const schema::SignalField& row : schema::kSignalFields) signal.push_back(row.field);
  expect_well_formed<control::Signal>(signal);
}

bool has_row(std::span<const Field<control::Signal>> rows, std::string_view key) {
  return std::any_of(rows.begin(), rows.end(), [&](const auto& row) { return row.key == key; });
}

TEST(SchemaTables, ShapesNameOnlyKeysWithARow) {
  std::vector<Field<control::Signal>> signal;
  for (const schema::SignalField& row : schema::kSignalFields) signal.push_back(row.field);
  for (const auto& shapes : {std::span<const schema::SignalShape>(schema::kSignalShapes),
                             std::span<const schema::SignalShape>(schema::kObstacleShapes)}) {
    for (const schema::SignalShape& shape : shapes) {
      for (const schema::ShapeKey& k : shape.keys) {
        EXPECT_TRUE(k.key.empty() || has_row(signal, k.key)) << shape.type_name << " " << k.key;
      }
    }
  }
  for (const schema::ControllerShape& shape : schema::kControllerShapes) {
    for (const std::string_view key : shape.keys) {
      const bool found =
          std::any_of(std::begin(schema::kControllerFields), std::end(schema::kControllerFields),
                      [&](const auto& row) { return row.key == key; });
      EXPECT_TRUE(key.empty() || found) << shape.type_name << " " << key;
    }
  }
}

// ------------------------------------------------------------ docs/scenarios.md

std::string number_text(double v) {
  if (!std::isfinite(v)) return "none";
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), res.ptr);
}

// The docs' words for a rule, in the order of schema::Rule.
constexpr std::string_view kRuleTexts[] = {
    "", "finite", "> 0", "≥ 0", "> 0, ≤ 1", "> 0", "≥ 1", "not empty", "letters, digits, `_`"};
static_assert(std::size(kRuleTexts) == static_cast<std::size_t>(Rule::identifier) + 1);

std::string rule_text(Rule rule) { return std::string(kRuleTexts[static_cast<std::size_t>(rule)]); }

template <typename T>
std::string type_text(const Field<T>& f) {
  return std::visit(
      [](auto member) -> std::string {
        using M = decltype(member);
        if constexpr (std::is_same_v<M, schema::Nested>) {
          return std::string(member.type);
        } else if constexpr (std::is_same_v<M, int T::*>) {
          return "integer";
        } else if constexpr (std::is_same_v<M, bool T::*>) {
          return "true or false";
        } else if constexpr (std::is_same_v<M, double T::*> ||
                             std::is_same_v<M, std::optional<double> T::*>) {
          return "number";
        } else {
          return "text";
        }
      },
      f.member);
}

// A key's default: the value a default-made struct holds.
template <typename T>
std::string default_text(const Field<T>& f) {
  if (f.need == Need::required) return "required";
  static const T defaults{};  // static: no byte of it uninitialised
  if (const auto* flag = std::get_if<bool T::*>(&f.member)) {
    return defaults.**flag ? "true" : "false";
  }
  if (const auto* count = std::get_if<int T::*>(&f.member)) {
    return std::to_string(defaults.**count);
  }
  if (const auto* number = std::get_if<double T::*>(&f.member)) {
    return number_text(defaults.**number);
  }
  if (const auto* maybe = std::get_if<std::optional<double> T::*>(&f.member)) {
    return defaults.**maybe ? number_text(*(defaults.**maybe)) : "none";
  }
  return "";
}

std::string row(std::initializer_list<std::string> cells) {
  std::string out = "|";
  for (const auto& cell : cells) out += " " + cell + " |";
  return out + "\n";
}

std::string code(std::string_view key) { return "`" + std::string(key) + "`"; }

template <typename T>
std::string key_table(std::span<const Field<T>> fields) {
  std::string out =
      "| key | type | rule | default | unit | meaning |\n"
      "| --- | --- | --- | --- | --- | --- |\n";
  for (const Field<T>& f : fields) {
    out += row({code(f.key), type_text(f), rule_text(f.rule), default_text(f), std::string(f.unit),
                std::string(f.doc)});
  }
  return out;
}

std::string signal_table() {
  std::string out =
      "| key | as a position | rule | default | unit | meaning |\n"
      "| --- | --- | --- | --- | --- | --- |\n";
  for (const schema::SignalField& row_ : schema::kSignalFields) {
    const Field<control::Signal>& f = row_.field;
    out += row({code(f.key), row_.position_key.empty() ? "" : code(row_.position_key),
                rule_text(f.rule), default_text(f), std::string(f.unit), std::string(f.doc)});
  }
  return out;
}

// "`a`, `b`; optional `c`": the required keys, then the others.
std::string key_list(const std::vector<std::pair<std::string, bool>>& keys) {
  std::string needed;
  std::string others;
  for (const auto& [key, required] : keys) {
    std::string& list = required ? needed : others;
    list += (list.empty() ? "" : ", ") + code(key);
  }
  if (others.empty()) return needed;
  return needed + (needed.empty() ? "optional " : "; optional ") + others;
}

std::string signal_types(std::span<const schema::SignalShape> shapes, bool position) {
  std::string out = "| type | keys |\n| --- | --- |\n";
  for (const schema::SignalShape& shape : shapes) {
    std::vector<std::pair<std::string, bool>> keys;
    for (const schema::ShapeKey& k : shape.keys) {
      if (k.key.empty()) break;
      keys.emplace_back(position ? position_spelling(k) : std::string(k.key),
                        k.need == Need::required);
    }
    out += row({code(shape.type_name), key_list(keys)});
  }
  return out;
}

std::string controller_types() {
  std::string out = "| type | for | keys | meaning |\n| --- | --- | --- | --- |\n";
  for (const schema::ControllerShape& shape : schema::kControllerShapes) {
    std::vector<std::pair<std::string, bool>> keys;
    for (const Field<control::ControllerConfig>& f : schema::kControllerFields) {
      if (std::find(shape.keys.begin(), shape.keys.end(), f.key) != shape.keys.end()) {
        keys.emplace_back(f.key, f.need == Need::required);
      }
    }
    out += row({code(shape.type_name), control::kind_name(shape.kind), key_list(keys),
                std::string(shape.doc)});
  }
  return out;
}

// Each generated table and the name of its place in docs/scenarios.md.
std::vector<std::pair<std::string, std::string>> doc_tables() {
  return {
      {"top level", key_table<Scenario>(schema::kTopFields)},
      {"link", key_table<LinkDirectionSpec>(schema::kLinkDirectionFields)},
      {"link keys", key_table<LinkSpec>(schema::kLinkFields)},
      {"spike", key_table<DelaySpikeSpec>(schema::kDelaySpikeFields)},
      {"manipulator", key_table<ManipulatorSpec>(schema::kManipulatorFields)},
      {"plant", key_table<control::ManipulatorParams>(schema::kPlantFields)},
      {"observer", key_table<control::ObserverCutoffs>(schema::kObserverFields)},
      {"mount", key_table<MountSpec>(schema::kMountFields)},
      {"plant engine", key_table<PlantSpec>(schema::kPlantEngineFields)},
      {"platform load", key_table<PlatformLoadSpec>(schema::kPlatformLoadFields)},
      {"mechanism", key_table<MechanismSpec>(schema::kMechanismFields)},
      {"tip operator", key_table<TipOperatorSpec>(schema::kTipOperatorFields)},
      {"wall", key_table<TipWallSpec>(schema::kTipWallFields)},
      {"workspace", key_table<WorkspaceSpec>(schema::kWorkspaceFields)},
      {"function", key_table<control::FunctionConfig>(schema::kFunctionFields)},
      {"map", key_table<MapSpec>(schema::kMapFields)},
      {"tip reference", key_table<control::PantographGeometry>(schema::kTipReferenceFields)},
      {"controller types", controller_types()},
      {"controller keys", key_table<control::ControllerConfig>(schema::kControllerFields)},
      {"phase", key_table<PhaseSpec>(schema::kPhaseFields)},
      {"when", key_table<PhaseWhen>(schema::kWhenFields)},
      {"signal types", signal_types(schema::kSignalShapes, false)},
      {"obstacle types", signal_types(schema::kObstacleShapes, true)},
      {"signal keys", signal_table()},
      {"operator", key_table<OperatorSpec>(schema::kOperatorFields)},
      {"environment", key_table<EnvironmentSpec>(schema::kEnvironmentFields)},
      {"load", key_table<LoadSpec>(schema::kLoadFields)},
      {"hand", key_table<HandSpec>(schema::kHandFields)},
      {"safety", key_table<SafetySpec>(schema::kSafetyFields)},
  };
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

// The doc's key tables sit between "<!-- schema: NAME -->" and
// "<!-- end schema -->" lines. On a difference the test writes the doc with
// the tables as the schema has them beside the build, to diff and copy.
TEST(SchemaDocs, ScenariosMdShowsTheTablesAsTheyAre) {
  const std::filesystem::path path = std::filesystem::path(TELEOP_SOURCE_DIR) / "docs/scenarios.md";
  const std::string doc = read_file(path);
  ASSERT_FALSE(doc.empty()) << path;
  std::string regenerated = doc;
  std::size_t places = 0;
  for (const auto& [name, table] : doc_tables()) {
    const std::string open = "<!-- schema: " + name + " -->\n";
    const auto begin = regenerated.find(open);
    const auto end = regenerated.find("<!-- end schema -->", begin);
    if (begin == std::string::npos || end == std::string::npos) {
      ADD_FAILURE() << path << " has no place for the table '" << name << "'";
      continue;
    }
    regenerated.replace(begin + open.size(), end - begin - open.size(), table);
    ++places;
  }
  std::size_t markers = 0;
  for (auto at = doc.find("<!-- schema: "); at != std::string::npos;
       at = doc.find("<!-- schema: ", at + 1)) {
    ++markers;
  }
  EXPECT_EQ(markers, places) << "a table place in " << path << " names no schema table";
  if (regenerated != doc) {
    const std::filesystem::path out = std::filesystem::path(TELEOP_BINARY_DIR) / "scenarios.md";
    std::ofstream(out, std::ios::binary) << regenerated;
    ADD_FAILURE() << path << ": the key tables differ from the schema's; " << out
                  << " has them as the schema is (diff it, then copy it over)";
  }
}

}  // namespace
}  // namespace teleop::scenario
