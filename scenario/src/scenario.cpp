// Scenario loading (DESIGN.md §4, schema v1).
//
// The schema's tables (schema.hpp) name every key, the field it fills and
// the rule its value keeps. Loading runs in two passes over them:
//   1. Parser: YAML structure → Scenario. It checks only shape: unknown,
//      duplicate and missing keys, value types and enumerations. For every
//      key it meets it records an Origin (the key path as written and its
//      line) under the canonical key path of the struct field it filled.
//   2. check_scenario: the value rules (the tables' rules, and in code the
//      rules between keys: uniqueness, T's rank, tick count, workspace).
//      validate() runs it with no origins; loading runs it with the
//      parser's origins so that errors name the file's line and spelling.
#include "teleop/scenario/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <span>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <variant>

#include "teleop/control/text.hpp"
#include "teleop/drive/drive.hpp"
#include "teleop/scenario/builders.hpp"
#include "teleop/scenario/schema.hpp"

namespace teleop::scenario {
namespace {

using control::ControllerConfig;
using control::ControllerType;
using control::FunctionKind;
using control::Signal;
using control::SignalType;
using schema::ControllerShape;
using schema::Field;
using schema::Need;
using schema::Rule;
using schema::ShapeKey;
using schema::SignalField;
using schema::SignalShape;

constexpr const char* kCodeSource = "<scenario>";
constexpr std::string_view kTopLevel = "(top level)";
constexpr long long kMaxTicks = 2'000'000'000;
constexpr double kTickTolerance = 1e-6;
// period_s / inner_period_s: a whole number within this relative tolerance,
// at most kMaxInnerSteps (1 µs at 1 ms; a bound that keeps a run finite).
constexpr double kInnerTolerance = 1e-9;
constexpr int kMaxInnerSteps = 1000;

// ---------------------------------------------------------------- text helpers

using control::format_number;  // shortest text that reads back as the same double

// Ten significant digits: for derived values, where the last bits are noise.
std::string format_approx(double x) {
  std::array<char, 64> buf{};
  const int n = std::snprintf(buf.data(), buf.size(), "%.10g", x);
  return std::string(buf.data(), n > 0 ? static_cast<std::size_t>(n) : 0);
}

// Collapses line breaks so that a message stays on one line.
std::string one_line(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  bool pending_space = false;
  for (const char c : text) {
    if (c == '\n' || c == '\r') {
      pending_space = !out.empty();
      continue;
    }
    if (pending_space && c != ' ') out.push_back(' ');
    pending_space = false;
    out.push_back(c);
  }
  return out;
}

std::string join(std::span<const std::string_view> items) {
  std::string out;
  for (const auto item : items) {
    if (!out.empty()) out += ", ";
    out += item;
  }
  return out;
}

std::string quote(std::string_view s) { return "'" + std::string(s) + "'"; }

std::size_t edit_distance(std::string_view a, std::string_view b) {
  auto lower = [](char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; };
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      const std::size_t cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + cost});
      diag = up;
    }
  }
  return row[b.size()];
}

// The closest of `candidates` to `word` when it is close enough to be a typo.
std::optional<std::string_view> closest(std::string_view word,
                                        std::span<const std::string_view> candidates) {
  std::optional<std::string_view> best;
  std::size_t best_distance = std::max<std::size_t>(2, word.size() / 3) + 1;
  // A word that starts a candidate (a dropped unit suffix) is a typo too.
  if (word.size() >= 3) {
    for (const auto c : candidates) {
      if (c.size() > word.size() && edit_distance(word, c.substr(0, word.size())) == 0) return c;
    }
  }
  for (const auto c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_distance) {
      best = c;
      best_distance = d;
    }
  }
  return best;
}

// Parses a whole YAML plain scalar as a number (YAML 1.2 core float/int
// syntax, including .inf/.nan); nullopt when it is not one.
std::optional<double> parse_double(std::string_view text) {
  if (text.empty()) return std::nullopt;
  std::string_view body = text;
  bool negative = false;
  if (body.front() == '+' || body.front() == '-') {
    negative = body.front() == '-';
    body.remove_prefix(1);
  }
  if (body == ".inf" || body == ".Inf" || body == ".INF") {
    return negative ? -std::numeric_limits<double>::infinity()
                    : std::numeric_limits<double>::infinity();
  }
  if (body == ".nan" || body == ".NaN" || body == ".NAN") {
    return std::numeric_limits<double>::quiet_NaN();
  }
  if (body.empty() || !((body.front() >= '0' && body.front() <= '9') || body.front() == '.')) {
    return std::nullopt;  // also rejects from_chars' own "inf"/"nan" spellings
  }
  double value = 0.0;
  const auto res =
      std::from_chars(body.data(), body.data() + body.size(), value, std::chars_format::general);
  if (res.ec != std::errc{} || res.ptr != body.data() + body.size()) return std::nullopt;
  return negative ? -value : value;
}

std::optional<long long> parse_integer(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return std::nullopt;
  long long value = 0;
  const auto res = std::from_chars(text.data(), text.data() + text.size(), value);
  if (res.ec != std::errc{} || res.ptr != text.data() + text.size()) return std::nullopt;
  return value;
}

bool valid_id(std::string_view id) {
  return !id.empty() && std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  });
}

std::uint64_t fnv1a64(std::string_view bytes) noexcept {
  std::uint64_t h = 14695981039346656037ULL;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  return h;
}

std::string child_path(std::string_view parent, std::string_view key) {
  if (parent.empty()) return std::string(key);
  std::string out(parent);
  out += '.';
  out += key;
  return out;
}

std::string index_path(std::string_view parent, std::size_t i) {
  return std::string(parent) + "[" + std::to_string(i) + "]";
}

// "a.b[2].c" → "a.b[2]" → "a.b" → "a" → "".
std::string parent_of(const std::string& path) {
  const auto cut = path.find_last_of(".[");
  return cut == std::string::npos ? std::string() : path.substr(0, cut);
}

// ---------------------------------------------------------------- reporting

// Where a value came from: its key path as written, its line, its text.
struct Origin {
  std::string path;
  int line = 0;
  std::string raw;
};

// Canonical key path (file spelling of the struct field) → origin.
using Origins = std::unordered_map<std::string, Origin>;

// Throws ScenarioError for a canonical key path, translating it to the
// file's spelling and line when origins are known.
class Reporter {
 public:
  Reporter(std::string file, const Origins* origins) : file_(std::move(file)), origins_(origins) {}

  [[noreturn]] void fail(const std::string& path, const std::string& message) const {
    const Located where = locate(path);
    throw ScenarioError(file_, where.path, where.line, message);
  }

  // "expected <expected>, got <value>", the value as the file wrote it.
  // `note` follows the value (e.g. " = 1.5 periods").
  [[noreturn]] void fail_value(const std::string& path, const std::string& expected,
                               const std::string& value_text, std::string_view note = {}) const {
    const Located where = locate(path);
    const std::string got = where.raw.empty() ? value_text : where.raw;
    throw ScenarioError(file_, where.path, where.line,
                        "expected " + expected + ", got " + got + std::string(note));
  }

  [[noreturn]] void fail_value(const std::string& path, const std::string& expected, double value,
                               std::string_view note = {}) const {
    fail_value(path, expected, format_number(value), note);
  }

 private:
  struct Located {
    std::string path;
    int line = 0;
    std::string raw;
  };

  Located locate(const std::string& path) const {
    Located out{path.empty() ? std::string(kTopLevel) : path, 0, {}};
    if (origins_ == nullptr) return out;
    if (const auto it = origins_->find(path); it != origins_->end()) {
      out.path = it->second.path.empty() ? std::string(kTopLevel) : it->second.path;
      out.line = it->second.line;
      out.raw = it->second.raw;
      return out;
    }
    // Not written in the file (a default): report the enclosing map's line.
    std::string up = path;
    while (!up.empty()) {
      up = parent_of(up);
      if (const auto it = origins_->find(up); it != origins_->end()) {
        out.line = it->second.line;
        break;
      }
    }
    return out;
  }

  std::string file_;
  const Origins* origins_;
};

// ---------------------------------------------------------------- value rules

std::string_view key_of(const SignalField& row) { return row.field.key; }
template <typename T>
std::string_view key_of(const Field<T>& row) {
  return row.key;
}

// The row for `key` (signal and controller shapes name their rows by key).
template <typename Row, std::size_t N>
const Row& row_of(const Row (&rows)[N], std::string_view key) {
  for (const Row& row : rows) {
    if (key_of(row) == key) return row;
  }
  throw std::logic_error("scenario schema: no row for key " + std::string(key));
}

void check_value(const Reporter& r, const std::string& path, double v, Rule rule) {
  switch (rule) {
    case Rule::finite:
      if (!std::isfinite(v)) r.fail_value(path, "a finite number", v);
      return;
    case Rule::positive:
      if (!std::isfinite(v)) r.fail_value(path, "a finite number > 0", v);
      if (!(v > 0.0)) r.fail_value(path, "a number > 0", v);
      return;
    case Rule::nonnegative:
      if (!std::isfinite(v)) r.fail_value(path, "a finite number >= 0", v);
      if (!(v >= 0.0)) r.fail_value(path, "a number >= 0", v);
      return;
    case Rule::fraction:
      if (!(v > 0.0 && v <= 1.0)) r.fail_value(path, "a number > 0 and <= 1", v);
      return;
    case Rule::positive_or_infinite:
      if (!(v > 0.0)) r.fail_value(path, "a number > 0", v);
      return;
    default: return;
  }
}

void check_value(const Reporter& r, const std::string& path, const std::optional<double>& v,
                 Rule rule) {
  if (v) check_value(r, path, *v, rule);
}

void check_value(const Reporter& r, const std::string& path, int v, Rule rule) {
  if (rule == Rule::at_least_one && v < 1) {
    r.fail_value(path, "an integer >= 1", std::to_string(v));
  }
}

void check_value(const Reporter& r, const std::string& path, const std::string& v, Rule rule) {
  if (rule == Rule::nonempty && v.empty()) r.fail_value(path, "a non-empty name", "''");
  if (rule == Rule::identifier && !valid_id(v)) {
    r.fail_value(path, "an id of letters, digits and '_'", quote(v));
  }
}

void check_value(const Reporter&, const std::string&, bool, Rule) {}

// Checks the value of row `f` in `object`; `path` is the map's key path.
template <typename T>
void check_field(const Reporter& r, const std::string& path, const Field<T>& f, const T& object) {
  std::visit(
      [&](auto member) {
        if constexpr (std::is_member_object_pointer_v<decltype(member)>) {
          check_value(r, child_path(path, f.key), object.*member, f.rule);
        }
      },
      f.member);
}

template <typename T, std::size_t N>
void check_fields(const Reporter& r, const std::string& path, const Field<T> (&fields)[N],
                  const T& object) {
  for (const Field<T>& f : fields) check_field(r, path, f, object);
}

template <typename Shape, std::size_t N, typename Type>
const Shape* shape_of(const Shape (&shapes)[N], Type type) {
  for (const Shape& shape : shapes) {
    if (shape.type == type) return &shape;
  }
  return nullptr;
}

// Which controller types a function kind may use; nullopt when allowed,
// otherwise what was expected.
std::optional<std::string> controller_kind_mismatch(FunctionKind kind, ControllerType type) {
  const ControllerShape* shape = shape_of(schema::kControllerShapes, type);
  if (shape != nullptr && shape->kind == kind) return std::nullopt;
  std::vector<std::string_view> names;
  for (const ControllerShape& candidate : schema::kControllerShapes) {
    if (candidate.kind == kind) names.push_back(candidate.type_name);
  }
  std::string expected;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) expected += i + 1 == names.size() ? " or " : ", ";
    expected += names[i];
  }
  return std::string(kind == FunctionKind::impedance ? "an " : "a ") + control::kind_name(kind) +
         " function needs controller type " + expected + ", got " +
         std::string(shape != nullptr ? shape->type_name : "?");
}

// plant.platform_load's signals (the keys of schema::kPlatformLoadFields).
constexpr std::pair<const char*, Signal PlatformLoadSpec::*> kPlatformLoadSignals[] = {
    {"force_z_N", &PlatformLoadSpec::force_z_N},
    {"torque_x_Nm", &PlatformLoadSpec::torque_x_Nm},
    {"torque_y_Nm", &PlatformLoadSpec::torque_y_Nm}};

// A noise signal's own rules: a whole seed, and samples no
// faster than the control period can carry (bandwidth <= Nyquist).
void check_noise(const Reporter& r, const Scenario& scenario, const std::string& path,
                 const Signal& s) {
  if (!(s.seed == std::floor(s.seed) && s.seed <= 0x1.0p53)) {
    r.fail_value(child_path(path, "seed"), "a whole number from 0 to 2^53", s.seed);
  }
  const double nyquist_hz = 0.5 / scenario.period_s;
  if (s.bandwidth_hz > nyquist_hz) {
    r.fail_value(child_path(path, "bandwidth_hz"),
                 "at most the Nyquist rate 1/(2 period_s) = " + format_number(nyquist_hz) + " Hz",
                 s.bandwidth_hz);
  }
}

void check_signal(const Reporter& r, const Scenario& scenario, const std::string& path,
                  const Signal& s) {
  const SignalShape* shape = shape_of(schema::kSignalShapes, s.type);
  if (shape == nullptr) r.fail(child_path(path, "type"), "unknown signal type");
  for (const ShapeKey& k : shape->keys) {
    if (k.key.empty()) break;
    Field<Signal> field = row_of(schema::kSignalFields, k.key).field;
    if (k.rule != Rule::any) field.rule = k.rule;
    check_field(r, path, field, s);
  }
  // +inf (the default) means the ramp never stops.
  if (s.type == SignalType::ramp && !(s.until_s > s.at_s)) {
    r.fail_value(child_path(path, "until_s"), "a number > at_s (" + format_number(s.at_s) + ")",
                 s.until_s);
  }
  if (s.type == SignalType::noise) check_noise(r, scenario, path, s);
}

void check_controller(const Reporter& r, const std::string& path, FunctionKind kind,
                      const ControllerConfig& c) {
  const ControllerShape* shape = shape_of(schema::kControllerShapes, c.type);
  if (shape == nullptr) r.fail(child_path(path, "type"), "unknown controller type");
  for (const std::string_view key : shape->keys) {
    if (key.empty()) break;
    check_field(r, path, row_of(schema::kControllerFields, key), c);
  }
  if (const auto mismatch = controller_kind_mismatch(kind, c.type)) {
    r.fail(child_path(path, "type"), *mismatch);
  }
}

void check_manipulators(const Reporter& r, const Scenario& s) {
  const std::size_t n = s.manipulators.size();
  if (n < 1 || n > static_cast<std::size_t>(control::kMaxManipulators)) {
    r.fail("manipulators", "expected 1 to " + std::to_string(control::kMaxManipulators) +
                               " manipulators, got " + std::to_string(n));
  }
  for (std::size_t i = 0; i < n; ++i) {
    const ManipulatorSpec& m = s.manipulators[i];
    const std::string p = index_path("manipulators", i);
    check_fields(r, p, schema::kManipulatorFields, m);
    for (std::size_t k = 0; k < i; ++k) {
      if (s.manipulators[k].id == m.id) {
        r.fail(child_path(p, "id"),
               "duplicate id " + quote(m.id) + " (also manipulators[" + std::to_string(k) + "])");
      }
    }
    if (m.role != Role::master && m.role != Role::slave) r.fail(child_path(p, "role"), "bad role");
    check_fields(r, p, schema::kPlantFields, m.plant);
    check_fields(r, child_path(p, "nominal"), schema::kPlantFields, m.nominal);
    check_fields(r, child_path(p, "observer"), schema::kObserverFields, m.observer);
    check_fields(r, child_path(p, "mount"), schema::kMountFields, m.mount);
    if (m.mount.direction != 1.0 && m.mount.direction != -1.0) {
      r.fail_value(child_path(p, "mount.direction"), "+1 or -1", m.mount.direction);
    }
  }
}

// The world positions of the manipulators' tips at t = 0 (w = origin + direction · x).
double world_position(const ManipulatorSpec& m) {
  return m.mount.origin_m + m.mount.direction * m.initial_position_m;
}

// The load between the arms: it fits, and touches none of them at t = 0.
void check_load(const Reporter& r, const Scenario& s) {
  if (!s.load) return;
  const LoadSpec& l = *s.load;
  check_fields(r, "load", schema::kLoadFields, l);
  // The arms meeting its lower face (direction +1) and its upper face (−1).
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  for (const ManipulatorSpec& m : s.manipulators) {
    const double w = world_position(m);
    if (m.mount.direction > 0.0) lower = std::max(lower, w);
    if (m.mount.direction < 0.0) upper = std::min(upper, w);
  }
  if (!(l.width_m <= upper - lower)) {
    r.fail_value("load.width_m",
                 "a width that fits between the arms at t = 0 (" + format_number(upper - lower) +
                     " m apart)",
                 l.width_m);
  }
  const double lo = l.initial_position_m - 0.5 * l.width_m;
  const double hi = l.initial_position_m + 0.5 * l.width_m;
  if (!(lo >= lower && hi <= upper)) {
    r.fail_value("load.initial_position_m",
                 "a centre that puts the load between the arms at t = 0 (its faces in [" +
                     format_number(lower) + ", " + format_number(upper) + "])",
                 l.initial_position_m);
  }
}

void check_hands(const Reporter& r, const Scenario& s) {
  for (std::size_t k = 0; k < s.hands.size(); ++k) {
    const HandSpec& h = s.hands[k];
    const std::string p = index_path("hand", k);
    check_fields(r, p, schema::kHandFields, h);
    if (h.manipulator ? *h.manipulator >= s.manipulators.size() : !s.load) {
      r.fail(child_path(p, "on"),
             h.manipulator ? "no manipulator with index " + std::to_string(*h.manipulator)
                           : "no load in this scenario (add `load:`)");
    }
    check_signal(r, s, child_path(p, "force"), h.force);
    if (!(h.to_s > h.from_s)) {
      r.fail_value(child_path(p, "to_s"), "a time after from_s (" + format_number(h.from_s) + " s)",
                   h.to_s);
    }
  }
}

// The functions' rows of J at the start positions: T_j plus the map terms'
// c·∂ζ/∂q (the rows of T without maps). Maps undefined there add nothing
// (check_maps refuses them first).
std::vector<control::FunctionConfig> rows_at_start(const Scenario& s,
                                                   std::vector<control::FunctionConfig> set) {
  for (control::FunctionConfig& f : set) {
    const auto j = s.find_function(f.name);
    if (!j || *j >= s.function_maps.size()) continue;
    for (const MapSpec& m : s.function_maps[*j]) {
      if (m.joints.size() != 2) continue;
      std::array<double, 2> q{}, qdot{};
      for (std::size_t k = 0; k < 2; ++k) q[k] = s.manipulators.at(m.joints[k]).initial_position_m;
      control::MapEval e;
      if (!control::PantographTipMap(map_geometry(m), m.axis).evaluate(q, qdot, e)) continue;
      for (std::size_t k = 0; k < 2; ++k) {
        if (m.joints[k] < f.coefficients.size()) {
          f.coefficients[m.joints[k]] += m.coefficient * e.jacobian[k];
        }
      }
    }
  }
  return set;
}

void check_map(const Reporter& r, const Scenario& s, const control::FunctionConfig& f,
               const MapSpec& m, const std::string& p) {
  check_fields(r, p, schema::kMapFields, m);
  if (f.kind == FunctionKind::impedance) r.fail(p, "an impedance function cannot have maps");
  if (m.joints.size() != 2) {
    r.fail(child_path(p, "joints"),
           "expected 2 manipulator ids (theta1, theta5), got " + std::to_string(m.joints.size()));
  }
  std::array<double, 2> q{}, qdot{};
  for (std::size_t k = 0; k < 2; ++k) {
    if (m.joints[k] >= s.manipulators.size()) {
      r.fail(index_path(child_path(p, "joints"), k),
             "no manipulator with index " + std::to_string(m.joints[k]));
    }
    q[k] = s.manipulators[m.joints[k]].initial_position_m;
  }
  control::MapEval e;
  if (!control::PantographTipMap(map_geometry(m), m.axis).evaluate(q, qdot, e)) {
    r.fail(p, "the map is undefined at the start angles (theta1 = " + format_number(q[0]) +
                  " rad, theta5 = " + format_number(q[1]) +
                  " rad, the manipulators' initial_position_m): the loop cannot close there");
  }
}

void check_maps(const Reporter& r, const Scenario& s) {
  if (!s.function_maps.empty() && s.function_maps.size() != s.functions.size()) {
    r.fail("functions", "expected the maps of every function (" +
                            std::to_string(s.functions.size()) + "), got " +
                            std::to_string(s.function_maps.size()));
  }
  for (std::size_t j = 0; j < s.function_maps.size(); ++j) {
    const std::string p = child_path(index_path("functions", j), "maps");
    for (std::size_t k = 0; k < s.function_maps[j].size(); ++k) {
      check_map(r, s, s.functions[j], s.function_maps[j][k], index_path(p, k));
    }
  }
}

// A tip path: on a position function, its lengths positive, its signals
// good, and in the working mode at every tick of the run.
void check_tip_reference(const Reporter& r, const Scenario& s, const std::string& p,
                         const control::FunctionConfig& f) {
  const control::TipPathReference& tip = *f.tip_path;
  if (f.kind != FunctionKind::position) {
    r.fail(p, "only a position function has a tip reference, not a " +
                  std::string(control::kind_name(f.kind)) + " function");
  }
  check_fields(r, p, schema::kTipReferenceFields, tip.geometry);
  check_signal(r, s, child_path(p, "x"), tip.x);
  check_signal(r, s, child_path(p, "y"), tip.y);
  const std::uint64_t ticks = s.ticks();
  for (std::uint64_t k = 0; k <= ticks; ++k) {
    const double t = static_cast<double>(k) * s.period_s;
    if (control::evaluate(tip, t)) continue;
    std::array<char, 160> text{};
    std::snprintf(text.data(), text.size(),
                  "the path leaves the working mode at t = %.3f s (tip (%.3f, %.3f) mm: no "
                  "inverse kinematics, or J singular)",
                  t, control::evaluate(tip.x, t).value * 1e3,
                  control::evaluate(tip.y, t).value * 1e3);
    r.fail(p, text.data());
  }
}

void check_functions(const Reporter& r, const Scenario& s) {
  const std::size_t n = s.manipulators.size();
  for (std::size_t j = 0; j < s.functions.size(); ++j) {
    const control::FunctionConfig& f = s.functions[j];
    const std::string p = index_path("functions", j);
    check_fields(r, p, schema::kFunctionFields, f);
    for (std::size_t k = 0; k < j; ++k) {
      if (s.functions[k].name == f.name) {
        r.fail(child_path(p, "name"), "duplicate function name " + quote(f.name) +
                                          " (also functions[" + std::to_string(k) + "])");
      }
    }
    if (f.kind != FunctionKind::position && f.kind != FunctionKind::force &&
        f.kind != FunctionKind::impedance) {
      r.fail(child_path(p, "kind"), "bad function kind");
    }
    const std::string c = child_path(p, "coefficients");
    if (f.coefficients.size() != n) {
      r.fail(c, "expected " + std::to_string(n) + " coefficients (one per manipulator), got " +
                    std::to_string(f.coefficients.size()));
    }
    for (std::size_t i = 0; i < n; ++i) {
      check_value(r, index_path(c, i), f.coefficients[i], Rule::finite);
    }
    check_signal(r, s, child_path(p, "reference"), f.reference);
    if (f.dob_cutoff_rad_s > 0.0 && s.observer_space != ObserverSpace::function) {
      r.fail(child_path(p, "dob_cutoff_rad_s"),
             "a function's DOB needs observer_space: function (it is robot)");
    }
    if (f.tip_path) check_tip_reference(r, s, child_path(p, "tip_reference"), f);
    check_controller(r, child_path(p, "controller"), f.kind, f.controller);
  }
  if (!s.phases.empty()) {
    if (s.functions.size() > static_cast<std::size_t>(control::kMaxManipulators)) {
      r.fail("functions", "expected at most " + std::to_string(control::kMaxManipulators) +
                              " functions, got " + std::to_string(s.functions.size()));
    }
    return;  // each phase's T is checked with the phase
  }
  check_maps(r, s);
  try {
    (void)control::build_function_space(rows_at_start(s, s.functions), n);
  } catch (const control::FunctionSpaceError& e) {
    r.fail("functions", e.what());
  }
}

// A `when` signal: what it names, or a message saying what it may name.
std::optional<std::string> check_when_signal(const Scenario& s, const std::string& signal) {
  if (s.when_trigger(signal)) return std::nullopt;
  std::vector<std::string> names;
  for (const auto& m : s.manipulators) names.push_back("fhat_" + m.id);
  for (const auto& m : s.manipulators) names.push_back("x_" + m.id);
  for (const auto& f : s.functions) names.push_back("eps_" + f.name);
  const std::vector<std::string_view> views(names.begin(), names.end());
  return "no signal " + quote(signal) + " (have: " + join(views) + ")";
}

void check_phase_set(const Reporter& r, const Scenario& s, const PhaseSpec& ph,
                     const std::string& p) {
  const std::string fp = child_path(p, "functions");
  std::vector<control::FunctionConfig> set;
  for (std::size_t k = 0; k < ph.functions.size(); ++k) {
    const auto j = s.find_function(ph.functions[k]);
    if (!j) {
      std::vector<std::string_view> names;
      for (const auto& f : s.functions) names.push_back(f.name);
      r.fail(index_path(fp, k),
             "no function " + quote(ph.functions[k]) + " (have: " + join(names) + ")");
    }
    for (std::size_t e = 0; e < k; ++e) {
      if (ph.functions[e] == ph.functions[k]) {
        r.fail(index_path(fp, k), "function " + quote(ph.functions[k]) + " twice");
      }
    }
    set.push_back(s.functions[*j]);
  }
  if (set.size() != s.manipulators.size()) {
    r.fail(fp, "expected " + std::to_string(s.manipulators.size()) +
                   " functions (one per manipulator), got " + std::to_string(set.size()));
  }
  try {
    (void)control::build_function_space(rows_at_start(s, set), s.manipulators.size());
  } catch (const control::FunctionSpaceError& e) {
    r.fail(fp, e.what());
  }
}

void check_phases(const Reporter& r, const Scenario& s) {
  // The latest at_s so far (the first phase begins at 0): the times must
  // grow, a `when` phase between them or not.
  double last_at = 0.0;
  for (std::size_t k = 0; k < s.phases.size(); ++k) {
    const PhaseSpec& ph = s.phases[k];
    const std::string p = index_path("phases", k);
    check_fields(r, p, schema::kPhaseFields, ph);
    for (std::size_t e = 0; e < k; ++e) {
      if (s.phases[e].name == ph.name) {
        r.fail(child_path(p, "name"), "duplicate phase name " + quote(ph.name) + " (also phases[" +
                                          std::to_string(e) + "])");
      }
    }
    check_phase_set(r, s, ph, p);
    if (k == 0) {
      if (ph.when) r.fail(child_path(p, "when"), "the first phase is in force from t = 0");
      if (ph.at_s && *ph.at_s != 0.0) {
        r.fail_value(child_path(p, "at_s"), "0 (the first phase is in force from t = 0)", *ph.at_s);
      }
      continue;
    }
    if (ph.at_s.has_value() == ph.when.has_value()) {
      r.fail(p, "expected exactly one of at_s and when (what begins the phase)");
    }
    if (ph.when) {
      const std::string wp = child_path(p, "when");
      check_fields(r, wp, schema::kWhenFields, *ph.when);
      if (ph.when->above.has_value() == ph.when->below.has_value()) {
        r.fail(wp, "expected exactly one of above and below");
      }
      if (const auto bad = check_when_signal(s, ph.when->signal)) {
        r.fail(child_path(wp, "signal"), *bad);
      }
      continue;
    }
    const double at = *ph.at_s;
    const std::string ap = child_path(p, "at_s");
    if (!(at > last_at)) {
      r.fail_value(ap, "a time after the phases before (" + format_number(last_at) + " s)", at);
    }
    if (!(at < s.duration_s)) {
      r.fail_value(ap, "a time before duration_s (" + format_number(s.duration_s) + ")", at);
    }
    const double periods = at / s.period_s;
    if (std::abs(periods - std::round(periods)) > kTickTolerance * std::max(1.0, periods)) {
      r.fail_value(ap, "a tick boundary (period_s = " + format_number(s.period_s) + ")", at);
    }
    last_at = at;
  }
}

// The operator or the environment: its manipulator, its own keys, its signal.
template <typename Spec, std::size_t N>
void check_attachment(const Reporter& r, const Scenario& s, const std::string& path,
                      const Field<Spec> (&fields)[N], const Spec& spec, const Signal& signal,
                      std::string_view signal_key) {
  if (spec.manipulator >= s.manipulators.size()) {
    r.fail(child_path(path, "manipulator"), "no manipulator with index " +
                                                std::to_string(spec.manipulator) + " (have " +
                                                std::to_string(s.manipulators.size()) + ")");
  }
  check_fields(r, path, fields, spec);
  check_signal(r, s, child_path(path, signal_key), signal);
}

void check_safety(const Reporter& r, const Scenario& s) {
  const SafetySpec& f = s.safety;
  check_fields(r, "safety", schema::kSafetyFields, f);
  if (!(f.hold_after_s < f.safe_after_s)) {
    r.fail_value("safety.safe_after_s",
                 "a time longer than safety.hold_after_s (" + format_number(f.hold_after_s) + ")",
                 f.safe_after_s);
  }
  if (!(f.workspace_min_m < f.workspace_max_m)) {
    r.fail_value("safety.workspace_max_m",
                 "a position above safety.workspace_min_m (" + format_number(f.workspace_min_m) +
                     ")",
                 f.workspace_max_m);
  }
  for (std::size_t i = 0; i < s.manipulators.size(); ++i) {
    const ManipulatorSpec& m = s.manipulators[i];
    const std::string at = index_path("manipulators", i);
    const double lo = m.workspace_min_m.value_or(f.workspace_min_m);
    const double hi = m.workspace_max_m.value_or(f.workspace_max_m);
    if (!(lo < hi)) {
      r.fail_value(at + ".workspace_max_m",
                   "a position above the workspace minimum (" + format_number(lo) + ")", hi);
    }
    const double x0 = m.initial_position_m;
    if (f.limits && (x0 < lo || x0 > hi)) {
      r.fail_value(at + ".initial_position_m",
                   "a position inside the workspace [" + format_number(lo) + ", " +
                       format_number(hi) + "]",
                   x0);
    }
  }
}

// ---------------------------------------------------------------- link

constexpr std::string_view kCoordinatorProcess = "function_coordinator";
constexpr std::string_view kPlantProcess = "plant_sim";

std::string node_process(const ManipulatorSpec& m) { return m.id + "_node"; }

// The processes a link's `between` may name: the coordinator, plant_sim
// and each manipulator's node, in scenario order.
std::vector<std::string> link_processes(const Scenario& s) {
  std::vector<std::string> names = {std::string(kCoordinatorProcess), std::string(kPlantProcess)};
  for (const ManipulatorSpec& m : s.manipulators) names.push_back(node_process(m));
  return names;
}

// The sites when `between` is not given: the coordinator and the master
// nodes on the first, the other nodes and plant_sim on the second.
std::array<std::vector<std::string>, 2> default_between(const Scenario& s) {
  std::array<std::vector<std::string>, 2> sites;
  sites[0].emplace_back(kCoordinatorProcess);
  for (const ManipulatorSpec& m : s.manipulators) {
    sites[m.role == Role::master ? 0 : 1].push_back(node_process(m));
  }
  sites[1].emplace_back(kPlantProcess);
  return sites;
}

// The site (0 or 1) `process` is on, or nullopt.
std::optional<std::size_t> site_of(const LinkSpec& l, std::string_view process) {
  for (std::size_t k = 0; k < l.between.size(); ++k) {
    const auto& site = l.between[k];
    if (std::find(site.begin(), site.end(), process) != site.end()) return k;
  }
  return std::nullopt;
}

// remote[i]: manipulator i's node is not on the coordinator's site.
std::vector<bool> remote_nodes(const Scenario& s, const LinkSpec& l) {
  const auto coordinator = site_of(l, kCoordinatorProcess);
  std::vector<bool> remote;
  for (const ManipulatorSpec& m : s.manipulators) {
    remote.push_back(site_of(l, node_process(m)) != coordinator);
  }
  return remote;
}

// One direction's values (or the link's own, which both take by default).
void check_direction(const Reporter& r, const std::string& path, const LinkDirectionSpec& d) {
  check_fields(r, path, schema::kLinkDirectionFields, d);
  if (!(d.loss >= 0.0 && d.loss < 1.0)) {
    r.fail_value(child_path(path, "loss"), "a number >= 0 and < 1", d.loss);
  }
}

// Every name a known process, each on one site only; the coordinator and
// every manipulator's node on one of them.
void check_between(const Reporter& r, const Scenario& s, const LinkSpec& l) {
  if (l.between[0].empty() && l.between[1].empty()) {
    r.fail("link.between",
           "expected the two sites' processes, got none (a file's link gets the default: "
           "function_coordinator and the master nodes on the first site, the other nodes and "
           "plant_sim on the second)");
  }
  const std::vector<std::string> known = link_processes(s);
  const std::vector<std::string_view> known_views(known.begin(), known.end());
  for (std::size_t k = 0; k < l.between.size(); ++k) {
    const std::string site = index_path("link.between", k);
    for (std::size_t j = 0; j < l.between[k].size(); ++j) {
      const std::string& name = l.between[k][j];
      const std::string p = index_path(site, j);
      if (std::find(known.begin(), known.end(), name) == known.end()) {
        r.fail(p, "unknown process " + quote(name) + " (known: " + join(known_views) + ")");
      }
      for (std::size_t k0 = 0; k0 <= k; ++k0) {
        const auto& earlier = l.between[k0];
        const std::size_t end = k0 == k ? j : earlier.size();
        const auto at = std::find(earlier.begin(), earlier.begin() + static_cast<long>(end), name);
        if (at == earlier.begin() + static_cast<long>(end)) continue;
        const std::string also = index_path(index_path("link.between", k0),
                                            static_cast<std::size_t>(at - earlier.begin()));
        r.fail(p, k0 == k ? "process " + quote(name) + " twice (also " + also + ")"
                          : "process " + quote(name) + " on both sites (also " + also + ")");
      }
    }
  }
  if (!site_of(l, kCoordinatorProcess)) {
    r.fail("link.between", "function_coordinator is on neither site (it must be on one)");
  }
  for (std::size_t i = 0; i < s.manipulators.size(); ++i) {
    const std::string node = node_process(s.manipulators[i]);
    if (!site_of(l, node)) {
      r.fail("link.between", node + " (manipulators[" + std::to_string(i) +
                                 "]) is on neither site (every manipulator's node must be on one)");
    }
  }
}

// The link: its numbers, its sites, and `remote` as the sites make it
// (loading derives it; code that builds a link sets it).

// With a link the remote node corrects its command for its own newer state
// by each row's slope (FunctionCoordinator::own_gains): the rows must be
// linear and their controllers memoryless, the observers in robot space.
void check_link_rows(const Reporter& r, const Scenario& s) {
  const char* why =
      "with a link the node corrects its command for its own newer state by the "
      "row's slope (docs/control.md, \"Delay\")";
  for (std::size_t j = 0; j < s.functions.size(); ++j) {
    const control::ControllerType t = s.functions[j].controller.type;
    if (t == control::ControllerType::smc_discrete || t == control::ControllerType::force_pd) {
      r.fail(index_path("functions", j) + ".controller",
             std::string(t == control::ControllerType::smc_discrete ? "smc_discrete" : "force_pd") +
                 " keeps a memory of the row's past values, and " + why +
                 ", which needs a memoryless controller (smc, pd, force, impedance)");
    }
    if (j < s.function_maps.size() && !s.function_maps[j].empty()) {
      r.fail(index_path("functions", j) + ".maps",
             std::string("a nonlinear row, and ") + why + ", which needs a linear one");
    }
  }
  if (s.observer_space == ObserverSpace::function) {
    r.fail("observer_space",
           std::string("function: the row's observer adds a slope of its own, and ") + why +
               ": use robot with a link");
  }
}

void check_link(const Reporter& r, const Scenario& s) {
  if (s.delay_compensation != DelayCompensation::none &&
      s.delay_compensation != DelayCompensation::tdpa) {
    r.fail("delay_compensation", "expected none or tdpa");
  }
  if (s.delay_compensation == DelayCompensation::tdpa && !s.link) {
    r.fail("delay_compensation", "tdpa needs a link (the link: key)");
  }
  if (!s.link) return;
  const LinkSpec& l = *s.link;
  check_direction(r, "link.states", l.states);
  check_direction(r, "link.commands", l.commands);
  for (std::size_t k = 0; k < l.spikes.size(); ++k) {
    check_fields(r, index_path("link.spikes", k), schema::kDelaySpikeFields, l.spikes[k]);
  }
  check_between(r, s, l);
  const std::size_t n = s.manipulators.size();
  if (l.remote.size() != n) {
    r.fail("link.remote", "expected one entry per manipulator (" + std::to_string(n) + "), got " +
                              std::to_string(l.remote.size()));
  }
  const std::vector<bool> remote = remote_nodes(s, l);
  for (std::size_t i = 0; i < n; ++i) {
    if (l.remote[i] == remote[i]) continue;
    r.fail(index_path("link.remote", i),
           std::string("expected ") + (remote[i] ? "true" : "false") + " (" +
               node_process(s.manipulators[i]) + (remote[i] ? " is not" : " is") +
               " on function_coordinator's site), got " + (l.remote[i] ? "true" : "false"));
  }
  check_link_rows(r, s);
}

// duration_s / period_s: a whole number of ticks, at least one, at most kMaxTicks.
void check_ticks(const Reporter& r, const Scenario& s) {
  const double periods = s.duration_s / s.period_s;
  if (!(periods <= static_cast<double>(kMaxTicks) + 0.5)) {
    r.fail("duration_s", "expected at most " + std::to_string(kMaxTicks) +
                             " periods (duration_s / period_s), got " + format_approx(periods));
  }
  const long long ticks = std::llround(periods);
  if (ticks < 1) {
    r.fail_value("duration_s", "at least one period (period_s = " + format_number(s.period_s) + ")",
                 s.duration_s);
  }
  if (std::abs(periods - static_cast<double>(ticks)) >
      kTickTolerance * static_cast<double>(ticks)) {
    r.fail_value("duration_s",
                 "a whole number of periods (period_s = " + format_number(s.period_s) + ")",
                 s.duration_s, " = " + format_approx(periods) + " periods");
  }
}

// inner_period_s: period_s / N for a whole N from 1 to kMaxInnerSteps.
void check_inner_period(const Reporter& r, const Scenario& s) {
  if (!s.inner_period_s) return;
  const double inner = *s.inner_period_s;
  const double n = s.period_s / inner;
  const double whole = std::round(n);
  if (whole >= 1.0 && whole <= static_cast<double>(kMaxInnerSteps) &&
      std::abs(n - whole) <= kInnerTolerance * whole) {
    return;
  }
  r.fail_value("inner_period_s",
               "period_s (" + format_number(s.period_s) + ") divided by a whole number from 1 to " +
                   std::to_string(kMaxInnerSteps),
               inner, " = period_s / " + format_approx(n));
}

// A MuJoCo plant steps its model's timestep: an inner period of period_s / N
// is plant_substeps / N of them (period_s = plant_substeps timesteps, which
// building the plant has checked).
void check_mujoco_inner(const Reporter& r, const Scenario& s) {
  const int n = s.inner_steps();
  if (s.plant_substeps % n == 0) return;
  r.fail_value("inner_period_s",
               "a whole multiple of the model's timestep (period_s / plant_substeps = " +
                   format_number(s.period_s / s.plant_substeps) + " s)",
               *s.inner_period_s);
}

// The scenario at one inner step per period: what a MuJoCo plant is first
// built from, so that its own period check comes before check_mujoco_inner.
Scenario single_rate(const Scenario& s) {
  Scenario out = s;
  out.inner_period_s.reset();
  return out;
}

// The scenario key a MuJoCo plant's field `joints[i].<field>` (the joint
// plant) or `legs[i].<field>` (the platform) is read from; the rest is the
// armature, read from mass_kg.
std::string_view plant_field_key(std::string_view field) {
  constexpr std::pair<std::string_view, std::string_view> kKeys[] = {
      {"actuator", "actuator"},
      {"mechanism", "mechanism"},
      {"initial_angle_rad", "initial_position_m"},
      {"torque_constant_Nm_per_A", "force_constant_N_per_A"},
      {"force_constant_N_per_A", "force_constant_N_per_A"},
      {"damping_Nms_per_rad", "viscous_friction_Ns_per_m"},
      {"viscous_friction_Ns_per_m", "viscous_friction_Ns_per_m"},
      {"friction_loss_Nm", "coulomb_friction_N"},
      {"friction_loss_N", "coulomb_friction_N"},
      {"brake_damping_Nms_per_rad", "brake_damping_Ns_per_m"},
      {"brake_damping_Ns_per_m", "brake_damping_Ns_per_m"},
      {"encoder_resolution_rad", "encoder_resolution_m"},
      {"encoder_resolution_m", "encoder_resolution_m"}};
  for (const auto& [plant, key] : kKeys) {
    if (field == plant) return key;
  }
  return "mass_kg";
}

// The key path a MujocoPlantError's message begins with (the plant's own
// field names), in the scenario's spelling, and the message without it.
std::pair<std::string, std::string> mujoco_key(const Scenario& s, const std::string& what) {
  const std::size_t colon = what.find(": ");
  const std::string field = colon == std::string::npos ? "" : what.substr(0, colon);
  const std::string rest = colon == std::string::npos ? what : what.substr(colon + 2);
  const auto index_in = [&](std::string_view list) {
    return field.substr(list.size(), field.find(']') - list.size());
  };
  for (const std::string_view list : {"joints[", "legs["}) {
    if (field.rfind(list, 0) != 0) continue;
    const std::size_t dot = field.find("].");
    const std::string_view sub =
        dot == std::string::npos ? "" : std::string_view(field).substr(dot + 2);
    return {"manipulators[" + index_in(list) + "]." + std::string(plant_field_key(sub)), rest};
  }
  if (field == "legs" || field == "model_path") return {"plant.model", rest};
  if (field.rfind("hands[", 0) == 0) return {"hand[" + index_in("hands[") + "]", rest};
  if (field.rfind("mechanisms[", 0) == 0) {
    // `plant.model` alone is the one mechanism.
    if (!s.plant.model.empty()) return {"plant.model", rest};
    const std::string base = "plant.mechanisms[" + index_in("mechanisms[") + "]";
    return {field.find("model_path") != std::string::npos ? base + ".model" : base, rest};
  }
  if (field == "period_s" || field == "substeps") return {"period_s", rest};
  return {"plant", what};
}

void check_wall(const Reporter& r, const std::string& path, const TipWallSpec& w) {
  check_fields(r, path, schema::kTipWallFields, w);
  if (!(std::hypot(w.normal_x, w.normal_y) > 0.0)) {
    r.fail(child_path(path, "normal_x"), "the normal (normal_x, normal_y) must not be (0, 0)");
  }
}

void check_workspace(const Reporter& r, const std::string& path, const WorkspaceSpec& w) {
  check_fields(r, path, schema::kWorkspaceFields, w);
  if (!(w.x_min_m < w.x_max_m)) {
    r.fail_value(child_path(path, "x_max_m"), "a number above x_min_m", w.x_max_m);
  }
  if (!(w.y_min_m < w.y_max_m)) {
    r.fail_value(child_path(path, "y_max_m"), "a number above y_min_m", w.y_max_m);
  }
}

// Each mechanism: its keys' rules, a unique name, and driven by a manipulator.
void check_mechanisms(const Reporter& r, const Scenario& s) {
  const std::vector<MechanismSpec>& list = s.plant.mechanisms;
  if (list.empty()) {
    r.fail("plant.model", "missing required key (expected the MJCF file of a mujoco plant)");
  }
  for (std::size_t k = 0; k < list.size(); ++k) {
    const MechanismSpec& mech = list[k];
    const std::string p = s.plant.model.empty() ? index_path("plant.mechanisms", k) : "plant";
    if (s.plant.model.empty()) check_fields(r, p, schema::kMechanismFields, mech);
    for (std::size_t j = 0; j < k; ++j) {
      if (list[j].name == mech.name) {
        r.fail(child_path(p, "name"), "mechanism " + quote(mech.name) + " is named twice");
      }
    }
    if (mech.op) {
      const std::string op = child_path(p, "operator");
      check_fields(r, op, schema::kTipOperatorFields, *mech.op);
      check_signal(r, s, child_path(op, "intent_x"), mech.op->intent_x);
      check_signal(r, s, child_path(op, "intent_y"), mech.op->intent_y);
    }
    if (mech.wall) check_wall(r, child_path(p, "wall"), *mech.wall);
    if (mech.workspace) check_workspace(r, child_path(p, "workspace"), *mech.workspace);
  }
}

// A tip starts out of its wall: inside it, the first tick would meet a
// spring already compressed (an impulse no hand gave).
void check_wall_start(const Reporter& r, const Scenario& s,
                      const control::MujocoJointPlant& plant) {
  for (std::size_t k = 0; k < s.plant.mechanisms.size() && k < plant.mechanisms(); ++k) {
    if (!s.plant.mechanisms[k].wall) continue;
    if (plant.tip_forces_at(k, 0.0).penetration) {
      const std::optional<control::TipState> tip = plant.mechanism(k).tip_state();
      std::array<char, 96> where{};
      if (tip) {
        std::snprintf(where.data(), where.size(), " (the tip starts at (%.3f, %.3f) mm)",
                      tip->p.x_m * 1e3, tip->p.y_m * 1e3);
      }
      r.fail(
          child_path(s.plant.model.empty() ? index_path("plant.mechanisms", k) : "plant", "wall"),
          "the tip starts inside the wall" + std::string(where.data()));
    }
  }
}

// Every manipulator a joint of the plant's kind (revolute motors of
// pantographs, prismatic legs of a platform) with an actuator of its own in
// a mechanism that exists.
void check_mujoco_joint(const Reporter& r, const Scenario& s, std::size_t i) {
  const ManipulatorSpec& m = s.manipulators[i];
  const std::string p = index_path("manipulators", i);
  const bool platform = s.plant.kind == MechanismKind::platform;
  if (m.joint != (platform ? Joint::prismatic : Joint::revolute)) {
    r.fail(child_path(p, "joint"), platform
                                       ? "expected prismatic on a platform (its legs), got revolute"
                                       : "expected revolute on a mujoco plant, got prismatic");
  }
  if (m.actuator.empty()) {
    r.fail(child_path(p, "actuator"),
           "missing required key (expected the model actuator that drives it)");
  }
  const std::vector<MechanismSpec>& list = s.plant.mechanisms;
  if (m.mechanism >= list.size()) {
    std::vector<std::string_view> names;
    for (const MechanismSpec& k : list) names.push_back(k.name);
    r.fail(child_path(p, "mechanism"),
           m.mechanism_name.empty()
               ? "missing required key (the plant has " + std::to_string(list.size()) +
                     " mechanisms: " + join(names) + ")"
               : "no mechanism named " + quote(m.mechanism_name) + " (have: " + join(names) + ")");
  }
  for (std::size_t k = 0; k < i; ++k) {
    const ManipulatorSpec& other = s.manipulators[k];
    if (other.actuator == m.actuator && other.mechanism == m.mechanism) {
      r.fail(child_path(p, "actuator"), "actuator " + quote(m.actuator) + " drives manipulators[" +
                                            std::to_string(k) + "] already");
    }
  }
}

// Operator, environment and load act along a manipulator's own axis: a
// MuJoCo plant takes its forces otherwise (`why`).
void refuse_axis_attachments(const Reporter& r, const Scenario& s, const std::string& why) {
  const std::pair<const char*, bool> refused[] = {{"operator", s.op.has_value()},
                                                  {"environment", s.environment.has_value()},
                                                  {"load", s.load.has_value()}};
  for (const auto& [key, present] : refused) {
    if (present) r.fail(key, why);
  }
}

// A three-legged platform: one model, prismatic legs with an actuator each,
// the platform's load signals, hands on the legs only, and a model whose
// legs are the manipulators.
void check_platform(const Reporter& r, const Scenario& s) {
  if (s.plant.model.empty()) {
    r.fail("plant.kind", "a platform is one model: give plant.model, not plant.mechanisms");
  }
  if (s.plant.platform_load) {
    for (const auto& [key, signal] : kPlatformLoadSignals) {
      check_signal(r, s, child_path("plant.platform_load", key), (*s.plant.platform_load).*signal);
    }
  }
  for (std::size_t i = 0; i < s.manipulators.size(); ++i) {
    check_mujoco_joint(r, s, i);
    const ManipulatorSpec& m = s.manipulators[i];
    if (m.initial_position_m != 0.0) {
      r.fail_value(child_path(index_path("manipulators", i), "initial_position_m"),
                   "0 (a platform starts assembled, at its legs' zero extension)",
                   m.initial_position_m);
    }
  }
  refuse_axis_attachments(
      r, s, "not on a platform plant (plant.platform_load acts on the platform, `hand` on a leg)");
  try {
    (void)control::MujocoPlatformPlant(platform_config(single_rate(s)));
  } catch (const control::MujocoPlantError& e) {
    const auto [key, message] = mujoco_key(s, e.what());
    r.fail(key, message);
  }
  check_mujoco_inner(r, s);
}

// A mujoco plant: its mechanisms, revolute manipulators, nothing attached
// along a manipulator's own axis, and models that load.
void check_mujoco(const Reporter& r, const Scenario& s) {
  if (s.plant.kind == MechanismKind::platform) {
    check_platform(r, s);
    return;
  }
  if (s.plant.kind != MechanismKind::pantograph) r.fail("plant.kind", "bad mechanism kind");
  if (s.plant.platform_load) {
    r.fail("plant.platform_load", "only on a platform (plant.kind: platform)");
  }
  check_mechanisms(r, s);
  for (std::size_t i = 0; i < s.manipulators.size(); ++i) check_mujoco_joint(r, s, i);
  refuse_axis_attachments(r, s,
                          "not on a mujoco plant (its forces act on the tip in task space: a "
                          "mechanism's `operator` and `wall`; `hand` on a joint)");
  std::optional<control::MujocoJointPlant> plant;
  try {
    plant.emplace(mujoco_config(single_rate(s)));
  } catch (const control::MujocoPlantError& e) {
    const auto [key, message] = mujoco_key(s, e.what());
    r.fail(key, message);
  }
  check_mujoco_inner(r, s);
  check_wall_start(r, s, *plant);
}

void check_plant(const Reporter& r, const Scenario& s) {
  if (s.plant.engine == PlantEngine::mujoco) {
    check_mujoco(r, s);
    return;
  }
  if (s.plant.engine != PlantEngine::rk4) r.fail("plant.engine", "bad plant engine");
  if (s.plant.kind != MechanismKind::pantograph || s.plant.platform_load) {
    r.fail(s.plant.platform_load ? "plant.platform_load" : "plant.kind",
           "only a mujoco plant has a platform (plant.engine is rk4)");
  }
  for (std::size_t i = 0; i < s.manipulators.size(); ++i) {
    if (!s.manipulators[i].actuator.empty()) {
      r.fail(child_path(index_path("manipulators", i), "actuator"),
             "only a mujoco plant has actuators (plant.engine is rk4)");
    }
  }
}

// Each manipulator's drive: one this executable knows, and a `local` one
// only where the plant does not couple it to another site.
// Why manipulator i cannot have drive `name` here (empty: it can).
std::string drive_refusal(const Scenario& s, std::size_t i, const std::string& name) {
  const std::vector<std::string> known = known_drives();
  if (std::find(known.begin(), known.end(), name) == known.end()) {
    std::string list;
    for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
    return "unknown drive " + quote(name) + " (this executable knows: " + list + ")";
  }
  return name == "local" ? local_drive_refusal(s, i) : std::string();
}

// Each manipulator's drive: one this executable knows, and a `local` one
// only where the plant does not couple it to another site.
void check_drives(const Reporter& r, const Scenario& s) {
  for (std::size_t i = 0; i < s.manipulators.size(); ++i) {
    if (const std::string why = drive_refusal(s, i, s.manipulators[i].drive); !why.empty()) {
      r.fail(child_path(index_path("manipulators", i), "drive"), why);
    }
  }
}

void check_scenario(const Reporter& r, const Scenario& s) {
  check_fields(r, "", schema::kTopFields, s);
  if (s.observer_space != ObserverSpace::robot && s.observer_space != ObserverSpace::function) {
    r.fail("observer_space", "expected robot or function");
  }
  check_ticks(r, s);
  check_inner_period(r, s);
  if (!(s.settle_s < s.duration_s)) {
    r.fail_value("settle_s", "a number >= 0 and < duration_s (" + format_number(s.duration_s) + ")",
                 s.settle_s);
  }
  check_manipulators(r, s);
  check_functions(r, s);
  check_phases(r, s);
  if (s.op) {
    check_attachment(r, s, "operator", schema::kOperatorFields, *s.op, s.op->intent, "intent");
  }
  if (s.environment) {
    check_attachment(r, s, "environment", schema::kEnvironmentFields, *s.environment,
                     s.environment->obstacle, "obstacle");
  }
  check_load(r, s);
  check_hands(r, s);
  check_safety(r, s);
  check_link(r, s);
  check_plant(r, s);
  check_drives(r, s);
}

// ---------------------------------------------------------------- key lists

template <typename T, std::size_t N>
std::vector<std::string_view> keys_of(const Field<T> (&fields)[N]) {
  std::vector<std::string_view> keys;
  for (const Field<T>& f : fields) keys.push_back(f.key);
  return keys;
}

// How a signal spells its keys: a reference plainly, an intent with `_m` or
// plainly, an obstacle with `_m`.
enum class Spelling { plain, position_or_plain, position };

// The spellings signal key `k` accepts, the preferred first ("" = none).
std::array<std::string_view, 2> spellings(const ShapeKey& k, Spelling spelling) {
  const std::string_view position =
      !k.position_key.empty() ? k.position_key : row_of(schema::kSignalFields, k.key).position_key;
  if (position.empty() || spelling == Spelling::plain) return {k.key, {}};
  if (spelling == Spelling::position) return {position, {}};
  return {position, k.key};
}

std::vector<std::string_view> keys_of(const SignalShape& shape, Spelling spelling) {
  std::vector<std::string_view> keys = {"type"};
  for (const ShapeKey& k : shape.keys) {
    if (k.key.empty()) break;
    for (const auto name : spellings(k, spelling)) {
      if (!name.empty()) keys.push_back(name);
    }
  }
  return keys;
}

// A controller spells its keys one way only.
std::vector<std::string_view> keys_of(const ControllerShape& shape, Spelling) {
  std::vector<std::string_view> keys = {"type"};
  for (const auto key : shape.keys) {
    if (!key.empty()) keys.push_back(key);
  }
  return keys;
}

void add_unique(std::vector<std::string_view>& keys, std::span<const std::string_view> more) {
  for (const auto k : more) {
    if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
  }
}

// ---------------------------------------------------------------- parser

int line_of(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? mark.line + 1 : 0;
}

bool is_quoted(const YAML::Node& node) { return node.Tag() == "!"; }

// A short description of a node for "got ..." messages.
std::string describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Undefined: return "nothing";
    case YAML::NodeType::Null: return "an empty value";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a map";
    case YAML::NodeType::Scalar: break;
  }
  if (is_quoted(node)) {
    std::string out = "the string \"" + node.Scalar() + "\"";
    if (parse_double(node.Scalar())) out += " (write numbers without quotes)";
    return out;
  }
  return quote(node.Scalar());
}

// A value under a key of a map, with the key's line.
struct Entry {
  YAML::Node value;
  int line = 0;
};

class Parser;

// One YAML map at a key path: its keys checked for duplicates and, by
// allow(), against the schema.
class MapView {
 public:
  MapView(const Parser& parser, const YAML::Node& node, std::string path, int line);

  // Rejects any key not in `allowed`. `context` qualifies the message
  // (e.g. "for controller type smc").
  void allow(std::span<const std::string_view> allowed, std::string_view context = {}) const;

  std::optional<Entry> get(std::string_view key) const {
    for (const auto& [name, entry] : entries_) {
      if (name == key) return entry;
    }
    return std::nullopt;
  }
  bool has(std::string_view key) const { return get(key).has_value(); }
  const std::string& path() const { return path_; }
  int line() const { return line_; }
  std::string at(std::string_view key) const { return child_path(path_, key); }

 private:
  const Parser& parser_;
  std::string path_;
  int line_;
  std::vector<std::pair<std::string, Entry>> entries_;
};

class Parser {
 public:
  explicit Parser(std::string file) : file_(std::move(file)) {}

  const Origins& origins() const { return origins_; }

  [[noreturn]] void fail(const std::string& path, int line, const std::string& message) const {
    throw ScenarioError(file_, path.empty() ? std::string(kTopLevel) : path, line, message);
  }

  Scenario parse(const YAML::Node& root) {
    Scenario s;
    const MapView top(*this, root, "", line_of(root));
    top.allow(keys_of(schema::kTopFields));
    note("", "", line_of(root), {});
    read_fields(top, schema::kTopFields, s);

    const Entry manipulators = required_list(top, "manipulators");
    for (std::size_t i = 0; i < manipulators.value.size(); ++i) {
      s.manipulators.push_back(
          parse_manipulator(manipulators.value[i], index_path("manipulators", i)));
    }
    if (top.has("observer_space")) {
      s.observer_space = required_enum(
          top, "observer_space",
          std::array<std::pair<std::string_view, ObserverSpace>, 2>{
              {{"robot", ObserverSpace::robot}, {"function", ObserverSpace::function}}});
    }
    if (const auto e = top.get("plant")) s.plant = parse_plant(sub_map(top, "plant", *e));
    resolve_mechanisms(s);
    const Entry functions = required_list(top, "functions");
    for (std::size_t j = 0; j < functions.value.size(); ++j) {
      parse_function(functions.value[j], index_path("functions", j), s);
    }
    if (top.get("phases")) {
      const Entry phases = required_list(top, "phases");
      for (std::size_t k = 0; k < phases.value.size(); ++k) {
        s.phases.push_back(parse_phase(phases.value[k], index_path("phases", k)));
      }
    }
    if (const auto op = top.get("operator")) {
      const MapView m(*this, op->value, "operator", op->line);
      s.op = parse_attachment(m, s, schema::kOperatorFields, &OperatorSpec::intent, "intent",
                              schema::kSignalShapes, Spelling::position_or_plain);
    }
    if (const auto env = top.get("environment")) {
      const MapView m(*this, env->value, "environment", env->line);
      s.environment = parse_attachment(m, s, schema::kEnvironmentFields, &EnvironmentSpec::obstacle,
                                       "obstacle", schema::kObstacleShapes, Spelling::position);
    }
    if (const auto load = top.get("load")) {
      const MapView m(*this, load->value, "load", load->line);
      m.allow(keys_of(schema::kLoadFields));
      note("load", "load", load->line, {});
      s.load.emplace();
      read_fields(m, schema::kLoadFields, *s.load);
    }
    if (top.get("hand")) {
      const Entry hands = required_list(top, "hand");
      for (std::size_t k = 0; k < hands.value.size(); ++k) {
        s.hands.push_back(parse_hand(hands.value[k], index_path("hand", k), s));
      }
    }
    // Watchdog defaults are sized for 1 kHz (3 ms, 5 ms, 50 ms); slower
    // loops get at least 3, 5 and 50 periods.
    s.safety.hold_after_s = std::max(s.safety.hold_after_s, 3.0 * s.period_s);
    s.safety.brake_after_s = std::max(s.safety.brake_after_s, 5.0 * s.period_s);
    s.safety.safe_after_s = std::max(s.safety.safe_after_s, 50.0 * s.period_s);
    if (const auto safety = top.get("safety")) {
      const MapView m(*this, safety->value, "safety", safety->line);
      m.allow(keys_of(schema::kSafetyFields));
      read_fields(m, schema::kSafetyFields, s.safety);
    }
    if (top.has("delay_compensation")) {
      s.delay_compensation = required_enum(
          top, "delay_compensation",
          std::array<std::pair<std::string_view, DelayCompensation>, 2>{
              {{"none", DelayCompensation::none}, {"tdpa", DelayCompensation::tdpa}}});
    }
    if (const auto e = top.get("link")) s.link = parse_link(sub_map(top, "link", *e), s);
    return s;
  }

 private:
  // Records that canonical key path `canonical` was written as `path` on `line`.
  void note(const std::string& canonical, const std::string& path, int line, std::string raw) {
    origins_[canonical] = Origin{path, line, std::move(raw)};
  }

  [[noreturn]] void missing(const MapView& m, std::string_view key, std::string_view what) const {
    fail(m.at(key), m.line(), "missing required key (expected " + std::string(what) + ")");
  }

  // Reads every row of `fields` with a struct field from `m` into `into`; a
  // key left out keeps the field's value. `all_optional`: no key is
  // required (the fields already hold defaults of their own).
  template <typename T, std::size_t N>
  void read_fields(const MapView& m, const Field<T> (&fields)[N], T& into,
                   bool all_optional = false) {
    for (const Field<T>& f : fields) {
      const bool required = f.need == Need::required && !all_optional;
      std::visit([&](auto member) { read_field(m, f.key, required, into, member); }, f.member);
    }
  }

  template <typename T>
  void read_field(const MapView&, std::string_view, bool, T&, schema::Nested) {}

  template <typename T>
  void read_field(const MapView& m, std::string_view key, bool, T&, schema::Ignored) {
    (void)optional_string(m, key);
  }

  template <typename T>
  void read_field(const MapView& m, std::string_view key, bool, T& into,
                  std::optional<double> T::*member) {
    if (const auto v = optional_number(m, key)) (into.*member).emplace(*v);
  }

  template <typename T, typename V>
  void read_field(const MapView& m, std::string_view key, bool required, T& into, V T::*member) {
    if (auto v = optional_value<V>(m, key)) {
      into.*member = std::move(*v);
    } else if (required) {
      missing(m, key, expected_value<V>());
    }
  }

  template <typename V>
  std::optional<V> optional_value(const MapView& m, std::string_view key) {
    if constexpr (std::is_same_v<V, double>) {
      return optional_number(m, key);
    } else if constexpr (std::is_same_v<V, int>) {
      return optional_int(m, key);
    } else if constexpr (std::is_same_v<V, bool>) {
      return optional_bool(m, key);
    } else {
      return optional_string(m, key);
    }
  }

  template <typename V>
  static std::string_view expected_value() {
    if constexpr (std::is_same_v<V, double>) {
      return "a number";
    } else if constexpr (std::is_same_v<V, int>) {
      return "an integer";
    } else if constexpr (std::is_same_v<V, bool>) {
      return "true or false";
    } else {
      return "a string";
    }
  }

  double to_number(const YAML::Node& node, const std::string& path, int line) const {
    if (!node.IsScalar() || is_quoted(node))
      fail(path, line, "expected a number, got " + describe(node));
    const std::string& tag = node.Tag();
    if (tag != "?" && tag != "tag:yaml.org,2002:float" && tag != "tag:yaml.org,2002:int") {
      fail(path, line, "expected a number, got a value tagged " + tag);
    }
    const auto value = parse_double(node.Scalar());
    if (!value) fail(path, line, "expected a number, got " + describe(node));
    if (!std::isfinite(*value)) fail(path, line, "expected a finite number, got " + node.Scalar());
    return *value;
  }

  // Reads the number under `key` of `m`; its canonical path is m.at(canonical).
  std::optional<double> optional_number(const MapView& m, std::string_view key,
                                        std::string_view canonical = {}) {
    const auto e = m.get(key);
    if (!e) return std::nullopt;
    const std::string path = m.at(key);
    const double v = to_number(e->value, path, e->line);
    note(m.at(canonical.empty() ? key : canonical), path, e->line, e->value.Scalar());
    return v;
  }

  std::optional<int> optional_int(const MapView& m, std::string_view key) {
    const auto e = m.get(key);
    if (!e) return std::nullopt;
    const std::string path = m.at(key);
    const YAML::Node& node = e->value;
    if (!node.IsScalar() || is_quoted(node))
      fail(path, e->line, "expected an integer, got " + describe(node));
    const auto v = parse_integer(node.Scalar());
    if (!v) fail(path, e->line, "expected an integer, got " + describe(node));
    if (*v < std::numeric_limits<int>::min() || *v > std::numeric_limits<int>::max()) {
      fail(path, e->line, "expected an integer that fits in 32 bits, got " + node.Scalar());
    }
    note(path, path, e->line, node.Scalar());
    return static_cast<int>(*v);
  }

  std::optional<bool> optional_bool(const MapView& m, std::string_view key) {
    const auto e = m.get(key);
    if (!e) return std::nullopt;
    const std::string path = m.at(key);
    const YAML::Node& node = e->value;
    if (node.IsScalar() && !is_quoted(node)) {
      const std::string& v = node.Scalar();
      if (v == "true" || v == "True" || v == "TRUE") return true;
      if (v == "false" || v == "False" || v == "FALSE") return false;
    }
    fail(path, e->line, "expected true or false, got " + describe(node));
  }

  std::optional<std::string> optional_string(const MapView& m, std::string_view key) {
    const auto e = m.get(key);
    if (!e) return std::nullopt;
    const std::string path = m.at(key);
    if (!e->value.IsScalar()) fail(path, e->line, "expected a string, got " + describe(e->value));
    note(path, path, e->line, quote(e->value.Scalar()));
    return e->value.Scalar();
  }

  std::string required_string(const MapView& m, std::string_view key) {
    auto v = optional_string(m, key);
    if (!v) missing(m, key, "a string");
    return *v;
  }

  Entry required_list(const MapView& m, std::string_view key) {
    const auto e = m.get(key);
    if (!e) missing(m, key, "a list");
    const std::string path = m.at(key);
    if (!e->value.IsSequence()) fail(path, e->line, "expected a list, got " + describe(e->value));
    note(path, path, e->line, {});
    return *e;
  }

  // `choices[i]` names value i of the enumeration.
  template <typename Enum, std::size_t N>
  Enum required_enum(const MapView& m, std::string_view key,
                     const std::array<std::pair<std::string_view, Enum>, N>& choices) {
    const std::string text = required_string(m, key);
    for (const auto& [name, value] : choices) {
      if (text == name) return value;
    }
    std::vector<std::string_view> names;
    for (const auto& choice : choices) names.push_back(choice.first);
    const auto e = m.get(key);
    fail(m.at(key), e->line, "expected one of: " + join(names) + ", got " + quote(text));
  }

  // The map under `key` of `parent`, noted as written.
  MapView sub_map(const MapView& parent, std::string_view key, const Entry& e) {
    const MapView m(*this, e.value, parent.at(key), e.line);
    note(m.path(), m.path(), e.line, {});
    return m;
  }

  // The link map: the direction keys for both directions, each direction's
  // own, the seed, the sites (by default default_between) and the spikes;
  // remote as the sites make it (check_link checks the sites).
  LinkSpec parse_link(const MapView& m, const Scenario& s) {
    std::vector<std::string_view> keys = keys_of(schema::kLinkDirectionFields);
    add_unique(keys, keys_of(schema::kLinkFields));
    m.allow(keys);
    LinkDirectionSpec both;
    read_fields(m, schema::kLinkDirectionFields, both);
    // Checked here, as no field keeps them: a value both directions give
    // their own of is still the file's mistake.
    check_direction(Reporter(file_, &origins_), m.path(), both);
    LinkSpec l;
    for (const auto& [key, direction] :
         {std::pair{"states", &LinkSpec::states}, std::pair{"commands", &LinkSpec::commands}}) {
      l.*direction = both;
      std::optional<MapView> own;
      if (const auto e = m.get(key)) {
        own.emplace(sub_map(m, key, *e));
        own->allow(keys_of(schema::kLinkDirectionFields));
        read_fields(*own, schema::kLinkDirectionFields, l.*direction);
      }
      // A value taken from the link's own is reported where the file gives it.
      for (const Field<LinkDirectionSpec>& f : schema::kLinkDirectionFields) {
        if (own && own->has(f.key)) continue;
        if (const auto it = origins_.find(m.at(f.key)); it != origins_.end()) {
          const Origin written = it->second;  // copied: the insertion may rehash
          origins_[child_path(m.at(key), f.key)] = written;
        }
      }
    }
    if (const auto e = m.get("seed")) l.seed = to_seed(e->value, m.at("seed"), e->line);
    read_fields(m, schema::kLinkFields, l);
    l.between = m.has("between") ? parse_between(required_list(m, "between"), m.at("between"))
                                 : default_between(s);
    if (m.has("spikes")) {
      const Entry list = required_list(m, "spikes");
      for (std::size_t k = 0; k < list.value.size(); ++k) {
        const std::string kpath = index_path(m.at("spikes"), k);
        const YAML::Node item = list.value[k];
        const int kline = line_of(item) > 0 ? line_of(item) : list.line;
        const MapView spike(*this, item, kpath, kline);
        spike.allow(keys_of(schema::kDelaySpikeFields));
        note(kpath, kpath, kline, {});
        read_fields(spike, schema::kDelaySpikeFields, l.spikes.emplace_back());
      }
    }
    l.remote = remote_nodes(s, l);
    return l;
  }

  // A seed: a whole number from 0 to 2^64 - 1.
  std::uint64_t to_seed(const YAML::Node& node, const std::string& path, int line) {
    const bool plain = node.IsScalar() && !is_quoted(node) &&
                       (node.Tag() == "?" || node.Tag() == "tag:yaml.org,2002:int");
    std::string_view text = plain ? std::string_view(node.Scalar()) : std::string_view();
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    std::uint64_t value = 0;
    const auto res = std::from_chars(text.data(), text.data() + text.size(), value);
    if (res.ec == std::errc::result_out_of_range) {
      fail(path, line, "expected an integer >= 0 that fits in 64 bits, got " + node.Scalar());
    }
    if (text.empty() || res.ec != std::errc{} || res.ptr != text.data() + text.size()) {
      fail(path, line, "expected an integer >= 0, got " + describe(node));
    }
    note(path, path, line, node.Scalar());
    return value;
  }

  // `between`: two lists of process names, one per site.
  std::array<std::vector<std::string>, 2> parse_between(const Entry& list,
                                                        const std::string& path) {
    if (list.value.size() != 2) {
      fail(path, list.line,
           "expected two lists of process names (one per site), got a list of " +
               std::to_string(list.value.size()));
    }
    std::array<std::vector<std::string>, 2> sites;
    for (std::size_t k = 0; k < 2; ++k) {
      const YAML::Node site = list.value[k];
      const std::string spath = index_path(path, k);
      const int sline = line_of(site) > 0 ? line_of(site) : list.line;
      if (!site.IsSequence()) {
        fail(spath, sline, "expected a list of process names, got " + describe(site));
      }
      note(spath, spath, sline, {});
      for (std::size_t j = 0; j < site.size(); ++j) {
        const YAML::Node item = site[j];
        const std::string ipath = index_path(spath, j);
        const int iline = line_of(item) > 0 ? line_of(item) : sline;
        if (!item.IsScalar()) fail(ipath, iline, "expected a process name, got " + describe(item));
        sites[k].push_back(item.Scalar());
        note(ipath, ipath, iline, quote(item.Scalar()));
      }
    }
    return sites;
  }

  ManipulatorSpec parse_manipulator(const YAML::Node& node, const std::string& path) {
    const int line = line_of(node);
    const MapView m(*this, node, path, line);
    std::vector<std::string_view> keys = keys_of(schema::kManipulatorFields);
    add_unique(keys, keys_of(schema::kPlantFields));
    m.allow(keys);
    note(path, path, line, {});
    ManipulatorSpec spec;
    read_fields(m, schema::kManipulatorFields, spec);
    spec.role = required_enum(m, "role",
                              std::array<std::pair<std::string_view, Role>, 2>{
                                  {{"master", Role::master}, {"slave", Role::slave}}});
    if (m.has("joint")) {
      spec.joint =
          required_enum(m, "joint",
                        std::array<std::pair<std::string_view, Joint>, 2>{
                            {{"prismatic", Joint::prismatic}, {"revolute", Joint::revolute}}});
    }
    read_fields(m, schema::kPlantFields, spec.plant);
    spec.nominal = spec.plant;
    if (const auto e = m.get("nominal")) {
      const MapView n = sub_map(m, "nominal", *e);
      n.allow(keys_of(schema::kPlantFields));
      read_fields(n, schema::kPlantFields, spec.nominal, true);
    }
    if (const auto e = m.get("observer")) {
      const MapView o = sub_map(m, "observer", *e);
      o.allow(keys_of(schema::kObserverFields));
      read_fields(o, schema::kObserverFields, spec.observer);
    }
    if (const auto e = m.get("mount")) {
      const MapView o = sub_map(m, "mount", *e);
      o.allow(keys_of(schema::kMountFields));
      read_fields(o, schema::kMountFields, spec.mount);
    }
    return spec;
  }

  HandSpec parse_hand(const YAML::Node& node, const std::string& path, const Scenario& s) {
    const int line = line_of(node);
    const MapView m(*this, node, path, line);
    m.allow(keys_of(schema::kHandFields));
    note(path, path, line, {});
    HandSpec hand;
    read_fields(m, schema::kHandFields, hand);
    const std::string on = required_string(m, "on");
    if (on == "load") {
      if (!s.load) fail(m.at("on"), m.get("on")->line, "no load in this scenario (add `load:`)");
    } else if (const auto index = s.find(on)) {
      hand.manipulator = *index;
    } else {
      std::vector<std::string_view> ids;
      for (const auto& spec : s.manipulators) ids.push_back(spec.id);
      fail(m.at("on"), m.get("on")->line,
           "no manipulator with id " + quote(on) + " (have: " + join(ids) +
               (s.load ? "; or load)" : ")"));
    }
    const auto e = m.get("force");
    if (!e) missing(m, "force", "a signal map");
    hand.force = parse_signal(sub_map(m, "force", *e), schema::kSignalShapes, Spelling::plain);
    return hand;
  }

  // A model path as written, resolved against the scenario file's directory.
  std::string resolve_path(const std::string& written) const {
    const std::filesystem::path model(written);
    return model.is_absolute() ? model.string()
                               : (std::filesystem::path(file_).parent_path() / model).string();
  }

  // The plant map. `model` alone is one mechanism named after its stem.
  PlantSpec parse_plant(const MapView& m) {
    m.allow(keys_of(schema::kPlantEngineFields));
    PlantSpec p;
    read_fields(m, schema::kPlantEngineFields, p);
    if (m.has("engine")) {
      p.engine = required_enum(m, "engine",
                               std::array<std::pair<std::string_view, PlantEngine>, 2>{
                                   {{"rk4", PlantEngine::rk4}, {"mujoco", PlantEngine::mujoco}}});
    }
    if (m.has("kind")) {
      p.kind = required_enum(
          m, "kind",
          std::array<std::pair<std::string_view, MechanismKind>, 2>{
              {{"pantograph", MechanismKind::pantograph}, {"platform", MechanismKind::platform}}});
    }
    if (const auto e = m.get("platform_load")) {
      const MapView load = sub_map(m, "platform_load", *e);
      p.platform_load.emplace();
      load.allow(keys_of(schema::kPlatformLoadFields));
      for (const auto& [key, signal] : kPlatformLoadSignals) {
        if (const auto sig = load.get(key)) {
          (*p.platform_load).*signal =
              parse_signal(sub_map(load, key, *sig), schema::kSignalShapes, Spelling::plain);
        }
      }
    }
    if (p.engine == PlantEngine::mujoco && m.has("model") == m.has("mechanisms")) {
      if (m.has("model")) {
        fail(m.at("mechanisms"), m.get("mechanisms")->line,
             "give `model` (one mechanism) or `mechanisms`, not both");
      }
      missing(m, "model", "the MJCF file of a mujoco plant, or `mechanisms`");
    }
    if (!p.model.empty()) {
      p.model_path = resolve_path(p.model);
      p.mechanisms.push_back(model_mechanism(p));
    }
    if (m.has("mechanisms")) {
      const Entry list = required_list(m, "mechanisms");
      for (std::size_t k = 0; k < list.value.size(); ++k) {
        p.mechanisms.push_back(
            parse_mechanism(list.value[k], m.at("mechanisms") + "[" + std::to_string(k) + "]"));
      }
    }
    return p;
  }

  // Each manipulator's mechanism name as an index into the plant's list
  // (the list's size where it names none: check_mujoco says so).
  static void resolve_mechanisms(Scenario& s) {
    const std::vector<MechanismSpec>& list = s.plant.mechanisms;
    for (ManipulatorSpec& m : s.manipulators) {
      if (m.mechanism_name.empty()) {
        m.mechanism = list.size() == 1 ? 0 : list.size();
        continue;
      }
      m.mechanism = static_cast<std::size_t>(
          std::find_if(list.begin(), list.end(),
                       [&](const MechanismSpec& k) { return k.name == m.mechanism_name; }) -
          list.begin());
    }
  }

  MechanismSpec parse_mechanism(const YAML::Node& node, const std::string& path) {
    const MapView m(*this, node, path, line_of(node));
    m.allow(keys_of(schema::kMechanismFields));
    note(path, path, line_of(node), {});
    MechanismSpec mech;
    read_fields(m, schema::kMechanismFields, mech);
    mech.model_path = resolve_path(mech.model);
    if (const auto e = m.get("operator")) {
      const MapView op = sub_map(m, "operator", *e);
      op.allow(keys_of(schema::kTipOperatorFields));
      TipOperatorSpec spec;
      read_fields(op, schema::kTipOperatorFields, spec);
      for (auto [key, signal] : {std::pair{"intent_x", &TipOperatorSpec::intent_x},
                                 std::pair{"intent_y", &TipOperatorSpec::intent_y}}) {
        const auto intent = op.get(key);
        if (!intent) missing(op, key, "a map with a type");
        spec.*signal = parse_signal(sub_map(op, key, *intent), schema::kSignalShapes,
                                    Spelling::position_or_plain);
      }
      mech.op = spec;
    }
    if (const auto e = m.get("wall")) {
      const MapView wall = sub_map(m, "wall", *e);
      wall.allow(keys_of(schema::kTipWallFields));
      read_fields(wall, schema::kTipWallFields, mech.wall.emplace());
    }
    if (const auto e = m.get("workspace")) {
      const MapView ws = sub_map(m, "workspace", *e);
      ws.allow(keys_of(schema::kWorkspaceFields));
      read_fields(ws, schema::kWorkspaceFields, mech.workspace.emplace());
    }
    return mech;
  }

  // One `maps` entry; its joints are manipulator ids, resolved to indices.
  MapSpec parse_map(const MapView& m, const Scenario& s) {
    m.allow(keys_of(schema::kMapFields));
    MapSpec map;
    read_fields(m, schema::kMapFields, map);
    map.type = required_enum(m, "type",
                             std::array<std::pair<std::string_view, MapType>, 1>{
                                 {{"pantograph_tip", MapType::pantograph_tip}}});
    map.axis = required_enum(m, "axis",
                             std::array<std::pair<std::string_view, control::TipAxis>, 2>{
                                 {{"x", control::TipAxis::x}, {"y", control::TipAxis::y}}});
    const Entry joints = required_list(m, "joints");
    const std::string jpath = m.at("joints");
    for (std::size_t k = 0; k < joints.value.size(); ++k) {
      const YAML::Node item = joints.value[k];
      const std::string ipath = index_path(jpath, k);
      const int iline = line_of(item) > 0 ? line_of(item) : joints.line;
      if (!item.IsScalar()) fail(ipath, iline, "expected a manipulator id, got " + describe(item));
      const auto index = s.find(item.Scalar());
      if (!index) {
        std::vector<std::string_view> ids;
        for (const auto& spec : s.manipulators) ids.push_back(spec.id);
        fail(ipath, iline,
             "no manipulator with id " + quote(item.Scalar()) + " (have: " + join(ids) + ")");
      }
      map.joints.push_back(*index);
    }
    return map;
  }

  std::vector<MapSpec> parse_maps(const MapView& m, const Scenario& s) {
    std::vector<MapSpec> maps;
    if (!m.has("maps")) return maps;
    const Entry list = required_list(m, "maps");
    for (std::size_t k = 0; k < list.value.size(); ++k) {
      const std::string kpath = index_path(m.at("maps"), k);
      const YAML::Node item = list.value[k];
      const int kline = line_of(item) > 0 ? line_of(item) : list.line;
      note(kpath, kpath, kline, {});
      maps.push_back(parse_map(MapView(*this, item, kpath, kline), s));
    }
    return maps;
  }

  // Appends the function to s.functions and its maps to s.function_maps.
  void parse_function(const YAML::Node& node, const std::string& path, Scenario& s) {
    const int line = line_of(node);
    const MapView m(*this, node, path, line);
    m.allow(keys_of(schema::kFunctionFields));
    note(path, path, line, {});
    control::FunctionConfig f;
    read_fields(m, schema::kFunctionFields, f);
    f.kind = required_enum(m, "kind",
                           std::array<std::pair<std::string_view, FunctionKind>, 3>{
                               {{"position", FunctionKind::position},
                                {"force", FunctionKind::force},
                                {"impedance", FunctionKind::impedance}}});
    std::vector<MapSpec> maps = parse_maps(m, s);
    const auto coefficients = m.get("coefficients");
    if (!coefficients && !maps.empty()) {
      f.coefficients.assign(s.manipulators.size(), 0.0);
    } else {
      parse_coefficients(m, coefficients, f);
    }
    if (const auto e = m.get("reference")) {
      if (f.kind == FunctionKind::impedance) {
        fail(m.at("reference"), e->line,
             "an impedance function has no reference (its spring's rest is controller.rest)");
      }
      f.reference =
          parse_signal(sub_map(m, "reference", *e), schema::kSignalShapes, Spelling::plain);
    }
    if (const auto e = m.get("tip_reference")) {
      if (m.has("reference")) {
        fail(m.at("tip_reference"), e->line, "give `reference` or `tip_reference`, not both");
      }
      f.tip_path = parse_tip_reference(sub_map(m, "tip_reference", *e));
    }
    f.controller = parse_controller(m, f.kind);
    s.functions.push_back(std::move(f));
    s.function_maps.push_back(std::move(maps));
  }

  control::TipPathReference parse_tip_reference(const MapView& m) {
    m.allow(keys_of(schema::kTipReferenceFields));
    control::TipPathReference r;
    read_fields(m, schema::kTipReferenceFields, r.geometry);
    r.theta5 = required_enum(
        m, "motor",
        std::array<std::pair<std::string_view, bool>, 2>{{{"theta1", false}, {"theta5", true}}});
    for (auto [key, signal] : {std::pair{"x", &control::TipPathReference::x},
                               std::pair{"y", &control::TipPathReference::y}}) {
      const auto e = m.get(key);
      if (!e) missing(m, key, "a signal map");
      r.*signal = parse_signal(sub_map(m, key, *e), schema::kSignalShapes, Spelling::plain);
    }
    return r;
  }

  void parse_coefficients(const MapView& m, const std::optional<Entry>& coefficients,
                          control::FunctionConfig& f) {
    if (!coefficients) missing(m, "coefficients", "a list of numbers");
    const std::string cpath = m.at("coefficients");
    if (!coefficients->value.IsSequence()) {
      fail(cpath, coefficients->line,
           "expected a list of numbers, got " + describe(coefficients->value));
    }
    note(cpath, cpath, coefficients->line, {});
    for (std::size_t i = 0; i < coefficients->value.size(); ++i) {
      const YAML::Node item = coefficients->value[i];
      const std::string ipath = index_path(cpath, i);
      const int iline = line_of(item) > 0 ? line_of(item) : coefficients->line;
      f.coefficients.push_back(to_number(item, ipath, iline));
      note(ipath, ipath, iline, item.Scalar());
    }
  }

  PhaseSpec parse_phase(const YAML::Node& node, const std::string& path) {
    const int line = line_of(node);
    const MapView m(*this, node, path, line);
    m.allow(keys_of(schema::kPhaseFields));
    note(path, path, line, {});
    PhaseSpec ph;
    read_fields(m, schema::kPhaseFields, ph);
    const Entry list = required_list(m, "functions");
    const std::string lpath = m.at("functions");
    for (std::size_t i = 0; i < list.value.size(); ++i) {
      const YAML::Node item = list.value[i];
      const std::string ipath = index_path(lpath, i);
      const int iline = line_of(item) > 0 ? line_of(item) : list.line;
      if (!item.IsScalar()) fail(ipath, iline, "expected a function name, got " + describe(item));
      ph.functions.push_back(item.Scalar());
      note(ipath, ipath, iline, quote(item.Scalar()));
    }
    if (const auto e = m.get("when")) {
      const MapView w = sub_map(m, "when", *e);
      w.allow(keys_of(schema::kWhenFields));
      PhaseWhen when;
      read_fields(w, schema::kWhenFields, when);
      ph.when = std::move(when);
    }
    return ph;
  }

  // The operator or the environment: the manipulator it acts on (an id),
  // its own keys and its signal under `signal_key`.
  template <typename Spec, std::size_t N, std::size_t S>
  Spec parse_attachment(const MapView& m, const Scenario& s, const Field<Spec> (&fields)[N],
                        Signal Spec::*signal, std::string_view signal_key,
                        const SignalShape (&shapes)[S], Spelling spelling) {
    m.allow(keys_of(fields));
    Spec spec;
    spec.manipulator = manipulator_index(m, s);
    read_fields(m, fields, spec);
    const auto e = m.get(signal_key);
    if (!e) missing(m, signal_key, "a map with a type");
    spec.*signal = parse_signal(sub_map(m, signal_key, *e), shapes, spelling);
    return spec;
  }

  // The shape `m`'s `type` names; a map without a type has the first shape
  // unless `type_required`.
  template <typename Shape, std::size_t N>
  const Shape& shape_named(const MapView& m, const Shape (&shapes)[N], Spelling spelling,
                           bool type_required) {
    std::vector<std::string_view> type_names;
    for (const Shape& shape : shapes) type_names.push_back(shape.type_name);
    const auto type = optional_string(m, "type");
    if (!type) {
      std::vector<std::string_view> all;
      for (const Shape& shape : shapes) add_unique(all, keys_of(shape, spelling));
      m.allow(all);
      if (type_required) missing(m, "type", "one of: " + join(type_names));
      return shapes[0];
    }
    for (const Shape& shape : shapes) {
      if (shape.type_name == *type) return shape;
    }
    fail(m.at("type"), m.get("type")->line,
         "expected one of: " + join(type_names) + ", got " + quote(*type));
  }

  // A signal map, shaped by one of `shapes`; references may leave out the
  // type (a constant).
  template <std::size_t N>
  Signal parse_signal(const MapView& m, const SignalShape (&shapes)[N], Spelling spelling) {
    const SignalShape& shape = shape_named(m, shapes, spelling, spelling != Spelling::plain);
    m.allow(keys_of(shape, spelling), "for type " + std::string(shape.type_name));
    Signal s;
    s.type = shape.type;
    for (const ShapeKey& k : shape.keys) {
      if (k.key.empty()) break;
      const auto [preferred, other] = spellings(k, spelling);
      std::string_view written = preferred;
      if (!other.empty() && m.has(other)) {
        if (m.has(preferred)) {
          fail(m.at(other), m.get(other)->line,
               "give either " + std::string(preferred) + " or " + std::string(other) +
                   ", not both");
        }
        written = other;
      }
      const auto member =
          std::get<double Signal::*>(row_of(schema::kSignalFields, k.key).field.member);
      if (const auto v = optional_number(m, written, k.key)) {
        s.*member = *v;
      } else if (k.need == Need::required) {
        missing(m, preferred, "a number");
      }
    }
    return s;
  }

  ControllerConfig parse_controller(const MapView& parent, FunctionKind kind) {
    const auto e = parent.get("controller");
    if (!e) missing(parent, "controller", "a map with a type");
    const MapView m = sub_map(parent, "controller", *e);
    const ControllerShape& shape = shape_named(m, schema::kControllerShapes, Spelling::plain, true);
    if (const auto mismatch = controller_kind_mismatch(kind, shape.type)) {
      fail(m.at("type"), m.get("type")->line, *mismatch);
    }
    m.allow(keys_of(shape, Spelling::plain), "for controller type " + std::string(shape.type_name));
    ControllerConfig c;
    c.type = shape.type;
    for (const std::string_view key : shape.keys) {
      if (key.empty()) break;
      const Field<ControllerConfig>& f = row_of(schema::kControllerFields, key);
      read_field(m, f.key, f.need == Need::required, c,
                 std::get<double ControllerConfig::*>(f.member));
    }
    return c;
  }

  std::size_t manipulator_index(const MapView& m, const Scenario& s) {
    const std::string id = required_string(m, "manipulator");
    if (const auto index = s.find(id)) return *index;
    std::vector<std::string_view> ids;
    for (const auto& spec : s.manipulators) ids.push_back(spec.id);
    fail(m.at("manipulator"), m.get("manipulator")->line,
         "no manipulator with id " + quote(id) + " (have: " + join(ids) + ")");
  }

  std::string file_;
  Origins origins_;
};

MapView::MapView(const Parser& parser, const YAML::Node& node, std::string path, int line)
    : parser_(parser), path_(std::move(path)), line_(line) {
  if (!node.IsMap()) {
    parser_.fail(path_, line_, "expected a map, got " + describe(node));
  }
  for (auto it = node.begin(); it != node.end(); ++it) {
    const YAML::Node key = it->first;
    const int key_line = line_of(key) > 0 ? line_of(key) : line_;
    if (!key.IsScalar()) parser_.fail(path_, key_line, "expected a key name, got " + describe(key));
    const std::string& name = key.Scalar();
    if (const auto previous = get(name)) {
      parser_.fail(child_path(path_, name), key_line,
                   "duplicate key (first given on line " + std::to_string(previous->line) + ")");
    }
    entries_.emplace_back(name, Entry{it->second, key_line});
  }
}

void MapView::allow(std::span<const std::string_view> allowed, std::string_view context) const {
  for (const auto& [name, entry] : entries_) {
    if (std::find(allowed.begin(), allowed.end(), name) != allowed.end()) continue;
    std::string message = "unknown key";
    if (!context.empty()) message += " " + std::string(context);
    message += " (expected one of: " + join(allowed) + ")";
    if (const auto guess = closest(name, allowed))
      message += "; did you mean " + quote(*guess) + "?";
    parser_.fail(child_path(path_, name), entry.line, message);
  }
}

}  // namespace

// ---------------------------------------------------------------- public API

ScenarioError::ScenarioError(std::string file, std::string key_path, int line,
                             const std::string& message)
    : std::runtime_error(file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " +
                         (key_path.empty() ? std::string() : key_path + ": ") + one_line(message)),
      file_(std::move(file)),
      key_path_(std::move(key_path)),
      line_(line > 0 ? line : 0) {}

std::uint64_t Scenario::ticks() const noexcept {
  if (!(period_s > 0.0) || !(duration_s > 0.0)) return 0;
  const double periods = duration_s / period_s;
  if (!(periods < 9.0e18)) return 0;
  return static_cast<std::uint64_t>(std::llround(periods));
}

int Scenario::inner_steps() const noexcept {
  if (!inner_period_s) return 1;
  const double n = period_s / *inner_period_s;
  // Outside the range validation allows (1 to kMaxInnerSteps) there is no inner loop.
  if (!(n >= 0.5 && n <= static_cast<double>(kMaxInnerSteps) + 0.5)) return 1;
  return static_cast<int>(std::llround(n));
}

double Scenario::inner_period() const noexcept {
  return period_s / static_cast<double>(inner_steps());
}

std::optional<control::PhaseTrigger> Scenario::when_trigger(
    const std::string& signal) const noexcept {
  using Source = control::PhaseTrigger::Source;
  const auto named = [&](std::string_view prefix, Source source,
                         auto find) -> std::optional<control::PhaseTrigger> {
    if (signal.rfind(prefix, 0) != 0) return std::nullopt;
    const auto index = find(signal.substr(prefix.size()));
    if (!index) return std::nullopt;
    return control::PhaseTrigger{source, *index};
  };
  const auto manipulator = [&](const std::string& id) { return find(id); };
  const auto function = [&](const std::string& f) { return find_function(f); };
  if (auto t = named("fhat_", Source::fhat, manipulator)) return t;
  if (auto t = named("x_", Source::x, manipulator)) return t;
  return named("eps_", Source::eps, function);
}

std::optional<std::size_t> Scenario::find_function(const std::string& function) const noexcept {
  for (std::size_t j = 0; j < functions.size(); ++j) {
    if (functions[j].name == function) return j;
  }
  return std::nullopt;
}

std::optional<std::size_t> Scenario::find_phase(const std::string& phase) const noexcept {
  for (std::size_t k = 0; k < phases.size(); ++k) {
    if (phases[k].name == phase) return k;
  }
  return std::nullopt;
}

std::optional<std::size_t> Scenario::find(const std::string& id) const noexcept {
  for (std::size_t i = 0; i < manipulators.size(); ++i) {
    if (manipulators[i].id == id) return i;
  }
  return std::nullopt;
}

Scenario parse_scenario(const std::string& yaml_text, const std::string& source_name) {
  Scenario s;
  try {
    const std::vector<YAML::Node> documents = YAML::LoadAll(yaml_text);
    if (documents.empty()) {
      throw ScenarioError(source_name, std::string(kTopLevel), 0,
                          "the file is empty; expected a scenario map (name, duration_s, "
                          "period_s, manipulators, functions, ...)");
    }
    if (documents.size() > 1) {
      throw ScenarioError(source_name, std::string(kTopLevel), line_of(documents[1]),
                          "expected one YAML document, found " + std::to_string(documents.size()));
    }
    Parser parser(source_name);
    s = parser.parse(documents.front());
    check_scenario(Reporter(source_name, &parser.origins()), s);
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(source_name, "(syntax)", e.mark.line >= 0 ? e.mark.line + 1 : 0, e.msg);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(source_name, "(yaml)", e.mark.line >= 0 ? e.mark.line + 1 : 0, e.msg);
  }
  s.content_hash = fnv1a64(yaml_text);
  return s;
}

Scenario load_scenario(const std::string& path) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) {
    const int err = errno;
    throw ScenarioError(path, "", 0,
                        "cannot open scenario file: " + std::generic_category().message(err));
  }
  std::string text;
  std::array<char, 8192> buf{};
  for (;;) {
    const std::size_t got = std::fread(buf.data(), 1, buf.size(), file);
    text.append(buf.data(), got);
    if (got < buf.size()) break;
  }
  const bool failed = std::ferror(file) != 0;
  const int err = errno;
  std::fclose(file);
  if (failed) {
    throw ScenarioError(path, "", 0,
                        "cannot read scenario file: " + std::generic_category().message(err));
  }
  Scenario s = parse_scenario(text, path);
  s.source_path = path;
  return s;
}

void validate(const Scenario& scenario) {
  check_scenario(Reporter(kCodeSource, nullptr), scenario);
}

std::vector<std::string> known_drives() {
  std::vector<std::string> out{"dds", "local"};
  for (std::string& d : drive::registered_drives()) out.push_back(std::move(d));
  return out;
}

std::string local_drive_refusal(const Scenario& s, std::size_t i) {
  if (s.manipulators.size() == 1) return {};
  try {
    (void)make_plant(s, {i});
  } catch (const std::invalid_argument& e) {
    return "a local drive simulates " + quote(s.manipulators[i].id) + " on its own, but " +
           e.what();
  }
  return {};
}

void set_drive(Scenario& s, std::size_t i, const std::string& name) {
  if (const std::string why = drive_refusal(s, i, name); !why.empty()) {
    throw std::invalid_argument(why);
  }
  s.manipulators.at(i).drive = name;
}

void set_link(Scenario& s, const std::string& spec) {
  if (!s.link) {
    LinkSpec l;
    l.between = default_between(s);
    l.remote = remote_nodes(s, l);
    s.link = std::move(l);
  }
  LinkSpec& l = *s.link;
  std::size_t from = 0;
  while (from <= spec.size()) {
    const std::size_t to = std::min(spec.find(',', from), spec.size());
    const std::string item = spec.substr(from, to - from);
    from = to + 1;
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos) {
      throw std::invalid_argument("expected KEY=VALUE, got '" + item + "'");
    }
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    // A YAML scalar's number, as the file's (so .nan and .inf reach the
    // validation below and its message).
    const auto number = [&]() {
      const std::optional<double> v = parse_double(value);
      if (!v) throw std::invalid_argument(key + ": expected a number, got '" + value + "'");
      return *v;
    };
    if (key == "delay_s" || key == "jitter_s" || key == "loss") {
      const double v = number();
      double LinkDirectionSpec::*field = key == "delay_s"    ? &LinkDirectionSpec::delay_s
                                         : key == "jitter_s" ? &LinkDirectionSpec::jitter_s
                                                             : &LinkDirectionSpec::loss;
      l.states.*field = v;
      l.commands.*field = v;
    } else if (key == "seed") {
      std::uint64_t seed = 0;
      const auto res = std::from_chars(value.data(), value.data() + value.size(), seed);
      if (value.empty() || res.ec != std::errc{} || res.ptr != value.data() + value.size()) {
        throw std::invalid_argument("seed: expected an integer from 0 to 2^64 - 1, got '" + value +
                                    "'");
      }
      l.seed = seed;
    } else if (key == "own_state_correction") {
      if (value != "true" && value != "false") {
        throw std::invalid_argument("own_state_correction: expected true or false, got '" + value +
                                    "'");
      }
      l.own_state_correction = value == "true";
    } else {
      throw std::invalid_argument("unknown key '" + key +
                                  "' (expected one of: delay_s, jitter_s, loss, seed, "
                                  "own_state_correction)");
    }
  }
  validate(s);
}

void apply_link_options(Scenario& s, const std::string& link_spec,
                        const std::string& delay_compensation) {
  try {
    if (!link_spec.empty()) set_link(s, link_spec);
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string("--link: ") + e.what());
  }
  if (!delay_compensation.empty()) {
    if (delay_compensation != "none" && delay_compensation != "tdpa") {
      throw std::invalid_argument("--delay-compensation: expected none or tdpa, got '" +
                                  delay_compensation + "'");
    }
    s.delay_compensation =
        delay_compensation == "tdpa" ? DelayCompensation::tdpa : DelayCompensation::none;
    try {
      validate(s);
    } catch (const std::exception& e) {
      throw std::invalid_argument(std::string("--delay-compensation: ") + e.what());
    }
  }
  if (!link_spec.empty() || !delay_compensation.empty()) {
    s.content_hash ^=
        fnv1a64("--link " + link_spec + " --delay-compensation " + delay_compensation);
  }
}

void check_distributed(const Scenario& s, std::optional<std::size_t> only) {
  if (s.inner_steps() == 1) return;
  for (std::size_t i = 0; i < s.manipulators.size(); ++i) {
    if (s.manipulators[i].drive != "dds" || (only && i != *only)) continue;
    throw std::invalid_argument(
        "inner_period_s: " + format_number(s.inner_period()) + " s is " +
        std::to_string(s.inner_steps()) + " inner steps per period_s (" +
        format_number(s.period_s) + " s), but manipulators[" + std::to_string(i) +
        "] has a dds drive, and plant_sim runs one step per period: give it a local drive "
        "(drive: local, or --drive local), or run it in process (teleop_sim)");
  }
}

std::optional<BilateralPair> bilateral_pair(const Scenario& s) noexcept {
  // Two translating arms: x_m − x_s is a tracking error in m only between
  // prismatic joints (two motors of one mechanism are no master and slave).
  if (s.manipulators.size() != 2 || s.manipulators[0].role == s.manipulators[1].role ||
      s.manipulators[0].joint != Joint::prismatic || s.manipulators[1].joint != Joint::prismatic) {
    return std::nullopt;
  }
  const std::size_t master = s.manipulators[0].role == Role::master ? 0 : 1;
  return BilateralPair{master, 1 - master};
}

}  // namespace teleop::scenario
