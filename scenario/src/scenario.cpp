// Scenario loading (DESIGN.md §4, schema v1).
//
// Loading runs in two passes over one set of rules:
//   1. Parser: YAML structure → Scenario. It checks only shape: unknown,
//      duplicate and missing keys, value types and enumerations. For every
//      key it meets it records an Origin (the key path as written and its
//      line) under the canonical key path of the struct field it filled.
//   2. check_scenario: the value rules (ranges, uniqueness, T's rank, tick
//      count). validate() runs it with no origins; loading runs it with the
//      parser's origins so that errors name the file's line and spelling.
#include "teleop/scenario/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <span>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <utility>

namespace teleop::scenario {
namespace {

using control::ControllerConfig;
using control::ControllerType;
using control::FunctionKind;
using control::Signal;
using control::SignalType;

constexpr const char* kCodeSource = "<scenario>";
constexpr std::string_view kTopLevel = "(top level)";
constexpr int kDefaultPlantSubsteps = 10;
constexpr double kDefaultControllerLimit = 1.0e4;
constexpr long long kMaxTicks = 2'000'000'000;
constexpr double kTickTolerance = 1e-6;

// ---------------------------------------------------------------- text helpers

// Shortest text that reads back as the same double.
std::string format_number(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  std::array<char, 64> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), x);
  return std::string(buf.data(), res.ptr);
}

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

std::string quoted(std::string_view s) { return "'" + std::string(s) + "'"; }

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

enum class Bound { finite, positive, nonnegative };

void check_number(const Reporter& r, const std::string& path, double v, Bound bound) {
  const char* rule = bound == Bound::positive ? " > 0" : bound == Bound::nonnegative ? " >= 0" : "";
  if (!std::isfinite(v)) r.fail_value(path, std::string("a finite number") + rule, v);
  if (bound == Bound::positive && !(v > 0.0)) r.fail_value(path, "a number > 0", v);
  if (bound == Bound::nonnegative && !(v >= 0.0)) r.fail_value(path, "a number >= 0", v);
}

std::string_view controller_name(ControllerType t) {
  switch (t) {
    case ControllerType::smc:
      return "smc";
    case ControllerType::pd:
      return "pd";
    case ControllerType::force:
      return "force";
    case ControllerType::smc_discrete:
      return "smc_discrete";
  }
  return "?";
}

// Which controller types a function kind may use; nullopt when allowed,
// otherwise what was expected.
std::optional<std::string> controller_kind_mismatch(FunctionKind kind, ControllerType type) {
  const bool position_type = type == ControllerType::smc || type == ControllerType::pd ||
                             type == ControllerType::smc_discrete;
  if (kind == FunctionKind::position && !position_type) {
    return "a position function needs controller type smc, pd or smc_discrete, got " +
           std::string(controller_name(type));
  }
  if (kind == FunctionKind::force && type != ControllerType::force) {
    return "a force function needs controller type force, got " +
           std::string(controller_name(type));
  }
  return std::nullopt;
}

void check_signal(const Reporter& r, const std::string& path, const Signal& s) {
  auto at = [&](std::string_view key) { return child_path(path, key); };
  switch (s.type) {
    case SignalType::constant:
      check_number(r, at("value"), s.value, Bound::finite);
      return;
    case SignalType::step:
      check_number(r, at("value"), s.value, Bound::finite);
      check_number(r, at("at_s"), s.at_s, Bound::nonnegative);
      check_number(r, at("initial"), s.initial, Bound::finite);
      return;
    case SignalType::ramp:
      check_number(r, at("offset"), s.offset, Bound::finite);
      check_number(r, at("rate_per_s"), s.rate_per_s, Bound::finite);
      check_number(r, at("at_s"), s.at_s, Bound::nonnegative);
      // +inf (the default) means the ramp never stops.
      if (!(s.until_s > s.at_s)) {
        r.fail_value(at("until_s"), "a number > at_s (" + format_number(s.at_s) + ")", s.until_s);
      }
      return;
    case SignalType::sine:
      check_number(r, at("offset"), s.offset, Bound::finite);
      check_number(r, at("amplitude"), s.amplitude, Bound::finite);
      check_number(r, at("omega_rad_s"), s.omega_rad_s, Bound::nonnegative);
      check_number(r, at("phase_rad"), s.phase_rad, Bound::finite);
      return;
  }
  r.fail(at("type"), "unknown signal type");
}

void check_controller(const Reporter& r, const std::string& path, FunctionKind kind,
                      const ControllerConfig& c) {
  auto at = [&](std::string_view key) { return child_path(path, key); };
  switch (c.type) {
    case ControllerType::smc:
      check_number(r, at("C"), c.C, Bound::positive);
      check_number(r, at("D"), c.D, Bound::positive);
      break;
    case ControllerType::pd:
      check_number(r, at("Kp"), c.Kp, Bound::nonnegative);
      check_number(r, at("Kd"), c.Kd, Bound::nonnegative);
      break;
    case ControllerType::force:
      check_number(r, at("Kf"), c.Kf, Bound::positive);
      break;
    case ControllerType::smc_discrete:
      check_number(r, at("C"), c.C, Bound::positive);
      check_number(r, at("D"), c.D, Bound::positive);
      if (!(c.Ku > 0.0 && c.Ku <= 1.0)) r.fail_value(at("Ku"), "a number > 0 and <= 1", c.Ku);
      break;
    default:
      r.fail(at("type"), "unknown controller type");
  }
  check_number(r, at("limit"), c.limit, Bound::positive);
  if (const auto mismatch = controller_kind_mismatch(kind, c.type)) r.fail(at("type"), *mismatch);
}

void check_manipulator_params(const Reporter& r, const std::string& path,
                              const control::ManipulatorParams& p) {
  check_number(r, child_path(path, "mass_kg"), p.mass_kg, Bound::positive);
  check_number(r, child_path(path, "force_constant_N_per_A"), p.force_constant_N_per_A,
               Bound::positive);
  check_number(r, child_path(path, "viscous_friction_Ns_per_m"), p.viscous_friction_Ns_per_m,
               Bound::nonnegative);
  check_number(r, child_path(path, "coulomb_friction_N"), p.coulomb_friction_N, Bound::nonnegative);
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
    if (!valid_id(m.id)) {
      r.fail_value(child_path(p, "id"), "an id of letters, digits and '_'", quoted(m.id));
    }
    for (std::size_t k = 0; k < i; ++k) {
      if (s.manipulators[k].id == m.id) {
        r.fail(child_path(p, "id"),
               "duplicate id " + quoted(m.id) + " (also manipulators[" + std::to_string(k) + "])");
      }
    }
    if (m.role != Role::master && m.role != Role::slave) r.fail(child_path(p, "role"), "bad role");
    check_manipulator_params(r, p, m.plant);
    check_number(r, child_path(p, "current_limit_A"), m.current_limit_A, Bound::positive);
    check_number(r, child_path(p, "initial_position_m"), m.initial_position_m, Bound::finite);
    check_number(r, child_path(p, "encoder_resolution_m"), m.encoder_resolution_m,
                 Bound::nonnegative);
    check_manipulator_params(r, child_path(p, "nominal"), m.nominal);
    const std::string o = child_path(p, "observer");
    check_number(r, child_path(o, "velocity_cutoff_rad_s"), m.observer.velocity_cutoff_rad_s,
                 Bound::positive);
    check_number(r, child_path(o, "dob_cutoff_rad_s"), m.observer.dob_cutoff_rad_s,
                 Bound::positive);
    check_number(r, child_path(o, "rfob_cutoff_rad_s"), m.observer.rfob_cutoff_rad_s,
                 Bound::positive);
  }
}

void check_functions(const Reporter& r, const Scenario& s) {
  const std::size_t n = s.manipulators.size();
  for (std::size_t j = 0; j < s.functions.size(); ++j) {
    const control::FunctionConfig& f = s.functions[j];
    const std::string p = index_path("functions", j);
    if (f.name.empty()) r.fail_value(child_path(p, "name"), "a non-empty name", "''");
    for (std::size_t k = 0; k < j; ++k) {
      if (s.functions[k].name == f.name) {
        r.fail(child_path(p, "name"), "duplicate function name " + quoted(f.name) +
                                          " (also functions[" + std::to_string(k) + "])");
      }
    }
    if (f.kind != FunctionKind::position && f.kind != FunctionKind::force) {
      r.fail(child_path(p, "kind"), "bad function kind");
    }
    const std::string c = child_path(p, "coefficients");
    if (f.coefficients.size() != n) {
      r.fail(c, "expected " + std::to_string(n) + " coefficients (one per manipulator), got " +
                    std::to_string(f.coefficients.size()));
    }
    for (std::size_t i = 0; i < n; ++i) {
      check_number(r, index_path(c, i), f.coefficients[i], Bound::finite);
    }
    check_signal(r, child_path(p, "reference"), f.reference);
    check_controller(r, child_path(p, "controller"), f.kind, f.controller);
  }
  try {
    (void)control::build_function_space(s.functions, n);
  } catch (const control::FunctionSpaceError& e) {
    r.fail("functions", e.what());
  }
}

void check_attachment(const Reporter& r, const Scenario& s, const std::string& path,
                      std::size_t manipulator, double stiffness, double damping) {
  if (manipulator >= s.manipulators.size()) {
    r.fail(child_path(path, "manipulator"), "no manipulator with index " +
                                                std::to_string(manipulator) + " (have " +
                                                std::to_string(s.manipulators.size()) + ")");
  }
  check_number(r, child_path(path, "stiffness_N_per_m"), stiffness, Bound::nonnegative);
  check_number(r, child_path(path, "damping_Ns_per_m"), damping, Bound::nonnegative);
}

// duration_s and period_s: positive, and a whole number of periods within kMaxTicks.
void check_timing(const Reporter& r, const Scenario& s) {
  check_number(r, "duration_s", s.duration_s, Bound::positive);
  check_number(r, "period_s", s.period_s, Bound::positive);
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

void check_scenario(const Reporter& r, const Scenario& s) {
  if (s.name.empty()) r.fail_value("name", "a non-empty name", "''");
  check_timing(r, s);
  if (s.plant_substeps < 1) {
    r.fail_value("plant_substeps", "an integer >= 1", std::to_string(s.plant_substeps));
  }
  check_number(r, "settle_s", s.settle_s, Bound::nonnegative);
  if (!(s.settle_s < s.duration_s)) {
    r.fail_value("settle_s", "a number >= 0 and < duration_s (" + format_number(s.duration_s) + ")",
                 s.settle_s);
  }
  check_manipulators(r, s);
  check_functions(r, s);
  if (s.op) {
    check_attachment(r, s, "operator", s.op->manipulator, s.op->stiffness_N_per_m,
                     s.op->damping_Ns_per_m);
    check_signal(r, "operator.intent", s.op->intent);
  }
  if (s.environment) {
    check_attachment(r, s, "environment", s.environment->manipulator,
                     s.environment->stiffness_N_per_m, s.environment->damping_Ns_per_m);
    check_signal(r, "environment.obstacle", s.environment->obstacle);
  }
  const SafetySpec& f = s.safety;
  check_number(r, "safety.hold_after_s", f.hold_after_s, Bound::positive);
  check_number(r, "safety.safe_after_s", f.safe_after_s, Bound::positive);
  if (!(f.hold_after_s < f.safe_after_s)) {
    r.fail_value("safety.safe_after_s",
                 "a time longer than safety.hold_after_s (" + format_number(f.hold_after_s) + ")",
                 f.safe_after_s);
  }
  check_number(r, "safety.hold_stiffness_per_s2", f.hold_stiffness_per_s2, Bound::positive);
  check_number(r, "safety.hold_damping_per_s", f.hold_damping_per_s, Bound::positive);
  check_number(r, "safety.ramp_s", f.ramp_s, Bound::positive);
  check_number(r, "safety.reengage_rate_m_per_s", f.reengage_rate_m_per_s, Bound::positive);
  check_number(r, "safety.workspace_min_m", f.workspace_min_m, Bound::finite);
  check_number(r, "safety.workspace_max_m", f.workspace_max_m, Bound::finite);
  if (!(f.workspace_min_m < f.workspace_max_m)) {
    r.fail_value("safety.workspace_max_m",
                 "a position above safety.workspace_min_m (" + format_number(f.workspace_min_m) + ")",
                 f.workspace_max_m);
  }
  check_number(r, "safety.velocity_max_m_per_s", f.velocity_max_m_per_s, Bound::positive);
  check_number(r, "safety.wall_stiffness_per_s2", f.wall_stiffness_per_s2, Bound::positive);
  check_number(r, "safety.wall_damping_per_s", f.wall_damping_per_s, Bound::positive);
  if (!(f.force_limit_N > 0.0)) r.fail_value("safety.force_limit_N", "a number > 0", f.force_limit_N);
  for (std::size_t i = 0; i < s.manipulators.size(); ++i) {
    const ManipulatorSpec& m = s.manipulators[i];
    const std::string at = index_path("manipulators", i);
    if (m.workspace_min_m) check_number(r, at + ".workspace_min_m", *m.workspace_min_m, Bound::finite);
    if (m.workspace_max_m) check_number(r, at + ".workspace_max_m", *m.workspace_max_m, Bound::finite);
    const double lo = m.workspace_min_m.value_or(f.workspace_min_m);
    const double hi = m.workspace_max_m.value_or(f.workspace_max_m);
    if (!(lo < hi)) {
      r.fail_value(at + ".workspace_max_m", "a position above the workspace minimum (" + format_number(lo) + ")", hi);
    }
    const double x0 = m.initial_position_m;
    if (f.limits && (x0 < lo || x0 > hi)) {
      r.fail_value(at + ".initial_position_m",
                   "a position inside the workspace [" + format_number(lo) + ", " + format_number(hi) + "]",
                   x0);
    }
  }
}

// ---------------------------------------------------------------- key tables

constexpr std::array<std::string_view, 10> kTopKeys = {
    "name",         "duration_s", "period_s", "plant_substeps", "settle_s",
    "manipulators", "functions",  "operator", "environment",    "safety"};
constexpr std::array<std::string_view, 15> kSafetyKeys = {
    "watchdog",        "hold_after_s",         "safe_after_s",          "hold_stiffness_per_s2",
    "hold_damping_per_s", "ramp_s",            "reengage_rate_m_per_s", "limits",
    "workspace_min_m", "workspace_max_m",      "velocity_max_m_per_s",  "wall_stiffness_per_s2",
    "wall_damping_per_s", "force_limit_N",     "comment"};
constexpr std::array<std::string_view, 13> kManipulatorKeys = {"id",
                                                               "role",
                                                               "mass_kg",
                                                               "force_constant_N_per_A",
                                                               "viscous_friction_Ns_per_m",
                                                               "coulomb_friction_N",
                                                               "current_limit_A",
                                                               "initial_position_m",
                                                               "encoder_resolution_m",
                                                               "nominal",
                                                               "observer",
                                                               "workspace_min_m",
                                                               "workspace_max_m"};
constexpr std::array<std::string_view, 4> kNominalKeys = {
    "mass_kg", "force_constant_N_per_A", "viscous_friction_Ns_per_m", "coulomb_friction_N"};
constexpr std::array<std::string_view, 3> kObserverKeys = {"velocity_cutoff_rad_s",
                                                           "dob_cutoff_rad_s", "rfob_cutoff_rad_s"};
constexpr std::array<std::string_view, 5> kFunctionKeys = {"name", "kind", "coefficients",
                                                           "reference", "controller"};
constexpr std::array<std::string_view, 4> kOperatorKeys = {"manipulator", "stiffness_N_per_m",
                                                           "damping_Ns_per_m", "intent"};
constexpr std::array<std::string_view, 4> kEnvironmentKeys = {"manipulator", "stiffness_N_per_m",
                                                              "damping_Ns_per_m", "obstacle"};

// One number of a typed map: the struct field it fills (`canonical`, also
// its name in the canonical key path) and the spellings accepted for it.
struct SignalKey {
  std::string_view canonical;
  std::array<std::string_view, 2> spellings;  // second may be empty
  bool required;
  double Signal::*member;
};

struct SignalShape {
  std::string_view type_name;
  SignalType type;
  std::vector<SignalKey> keys;
};

// Function references: plain keys.
const std::vector<SignalShape>& reference_shapes() {
  static const std::vector<SignalShape> shapes = {
      {"constant", SignalType::constant, {{"value", {"value", ""}, false, &Signal::value}}},
      {"step",
       SignalType::step,
       {{"value", {"value", ""}, true, &Signal::value},
        {"at_s", {"at_s", ""}, false, &Signal::at_s},
        {"initial", {"initial", ""}, false, &Signal::initial}}},
      {"ramp",
       SignalType::ramp,
       {{"offset", {"offset", ""}, false, &Signal::offset},
        {"rate_per_s", {"rate_per_s", ""}, true, &Signal::rate_per_s},
        {"at_s", {"at_s", ""}, false, &Signal::at_s},
        {"until_s", {"until_s", ""}, false, &Signal::until_s}}},
      {"sine",
       SignalType::sine,
       {{"offset", {"offset", ""}, false, &Signal::offset},
        {"amplitude", {"amplitude", ""}, true, &Signal::amplitude},
        {"omega_rad_s", {"omega_rad_s", ""}, true, &Signal::omega_rad_s},
        {"phase_rad", {"phase_rad", ""}, false, &Signal::phase_rad}}},
  };
  return shapes;
}

// Operator intents (positions): the `_m` spellings, or the plain ones.
const std::vector<SignalShape>& intent_shapes() {
  static const std::vector<SignalShape> shapes = {
      {"constant", SignalType::constant, {{"value", {"value_m", "value"}, false, &Signal::value}}},
      {"step",
       SignalType::step,
       {{"value", {"value_m", "value"}, true, &Signal::value},
        {"at_s", {"at_s", ""}, false, &Signal::at_s},
        {"initial", {"initial_m", "initial"}, false, &Signal::initial}}},
      {"ramp",
       SignalType::ramp,
       {{"offset", {"offset_m", "offset"}, false, &Signal::offset},
        {"rate_per_s", {"rate_m_per_s", "rate_per_s"}, true, &Signal::rate_per_s},
        {"at_s", {"at_s", ""}, false, &Signal::at_s},
        {"until_s", {"until_s", ""}, false, &Signal::until_s}}},
      {"sine",
       SignalType::sine,
       {{"offset", {"offset_m", "offset"}, false, &Signal::offset},
        {"amplitude", {"amplitude_m", "amplitude"}, true, &Signal::amplitude},
        {"omega_rad_s", {"omega_rad_s", ""}, true, &Signal::omega_rad_s},
        {"phase_rad", {"phase_rad", ""}, false, &Signal::phase_rad}}},
  };
  return shapes;
}

// Environment obstacles x_e(t): a wall is a constant at offset_m.
const std::vector<SignalShape>& obstacle_shapes() {
  static const std::vector<SignalShape> shapes = {
      {"wall", SignalType::constant, {{"value", {"offset_m", ""}, true, &Signal::value}}},
      {"sine",
       SignalType::sine,
       {{"offset", {"offset_m", ""}, true, &Signal::offset},
        {"amplitude", {"amplitude_m", ""}, true, &Signal::amplitude},
        {"omega_rad_s", {"omega_rad_s", ""}, true, &Signal::omega_rad_s},
        {"phase_rad", {"phase_rad", ""}, false, &Signal::phase_rad}}},
  };
  return shapes;
}

struct ControllerKey {
  std::string_view name;
  double ControllerConfig::*member;
};

struct ControllerShape {
  std::string_view type_name;
  ControllerType type;
  std::vector<ControllerKey> required;
};

const std::vector<ControllerShape>& controller_shapes() {
  static const std::vector<ControllerShape> shapes = {
      {"smc", ControllerType::smc, {{"C", &ControllerConfig::C}, {"D", &ControllerConfig::D}}},
      {"pd", ControllerType::pd, {{"Kp", &ControllerConfig::Kp}, {"Kd", &ControllerConfig::Kd}}},
      {"force", ControllerType::force, {{"Kf", &ControllerConfig::Kf}}},
      {"smc_discrete",
       ControllerType::smc_discrete,
       {{"C", &ControllerConfig::C}, {"D", &ControllerConfig::D}, {"Ku", &ControllerConfig::Ku}}},
  };
  return shapes;
}

std::vector<std::string_view> signal_keys(const SignalShape& shape) {
  std::vector<std::string_view> keys = {"type"};
  for (const auto& k : shape.keys) {
    for (const auto spelling : k.spellings) {
      if (!spelling.empty()) keys.push_back(spelling);
    }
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
    case YAML::NodeType::Undefined:
      return "nothing";
    case YAML::NodeType::Null:
      return "an empty value";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Scalar:
      break;
  }
  if (is_quoted(node)) {
    std::string out = "the string \"" + node.Scalar() + "\"";
    if (parse_double(node.Scalar())) out += " (write numbers without quotes)";
    return out;
  }
  return quoted(node.Scalar());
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
    top.allow(kTopKeys);
    note("", "", line_of(root), {});

    s.name = required_string(top, "name");
    s.duration_s = required_number(top, "duration_s");
    s.period_s = required_number(top, "period_s");
    s.plant_substeps = optional_int(top, "plant_substeps").value_or(kDefaultPlantSubsteps);
    s.settle_s = optional_number(top, "settle_s").value_or(0.0);

    const Entry manipulators = required_list(top, "manipulators");
    for (std::size_t i = 0; i < manipulators.value.size(); ++i) {
      s.manipulators.push_back(
          parse_manipulator(manipulators.value[i], index_path("manipulators", i)));
    }
    const Entry functions = required_list(top, "functions");
    for (std::size_t j = 0; j < functions.value.size(); ++j) {
      s.functions.push_back(parse_function(functions.value[j], index_path("functions", j)));
    }
    if (const auto op = top.get("operator")) {
      const MapView m(*this, op->value, "operator", op->line);
      m.allow(kOperatorKeys);
      OperatorSpec spec;
      spec.manipulator = manipulator_index(m, s);
      spec.stiffness_N_per_m = required_number(m, "stiffness_N_per_m");
      spec.damping_Ns_per_m = required_number(m, "damping_Ns_per_m");
      spec.intent = parse_signal(m, "intent", intent_shapes(), true);
      s.op = spec;
    }
    if (const auto env = top.get("environment")) {
      const MapView m(*this, env->value, "environment", env->line);
      m.allow(kEnvironmentKeys);
      EnvironmentSpec spec;
      spec.manipulator = manipulator_index(m, s);
      spec.stiffness_N_per_m = required_number(m, "stiffness_N_per_m");
      spec.damping_Ns_per_m = required_number(m, "damping_Ns_per_m");
      spec.obstacle = parse_signal(m, "obstacle", obstacle_shapes(), true);
      s.environment = spec;
    }
    // Watchdog defaults are sized for 1 kHz (3 ms, 50 ms); slower loops get
    // at least 3 and 50 periods.
    s.safety.hold_after_s = std::max(s.safety.hold_after_s, 3.0 * s.period_s);
    s.safety.safe_after_s = std::max(s.safety.safe_after_s, 50.0 * s.period_s);
    if (const auto safety = top.get("safety")) {
      const MapView m(*this, safety->value, "safety", safety->line);
      m.allow(kSafetyKeys);
      SafetySpec& f = s.safety;
      f.watchdog = optional_bool(m, "watchdog").value_or(f.watchdog);
      f.hold_after_s = optional_number(m, "hold_after_s").value_or(f.hold_after_s);
      f.safe_after_s = optional_number(m, "safe_after_s").value_or(f.safe_after_s);
      f.hold_stiffness_per_s2 =
          optional_number(m, "hold_stiffness_per_s2").value_or(f.hold_stiffness_per_s2);
      f.hold_damping_per_s = optional_number(m, "hold_damping_per_s").value_or(f.hold_damping_per_s);
      f.ramp_s = optional_number(m, "ramp_s").value_or(f.ramp_s);
      f.reengage_rate_m_per_s =
          optional_number(m, "reengage_rate_m_per_s").value_or(f.reengage_rate_m_per_s);
      f.limits = optional_bool(m, "limits").value_or(f.limits);
      f.workspace_min_m = optional_number(m, "workspace_min_m").value_or(f.workspace_min_m);
      f.workspace_max_m = optional_number(m, "workspace_max_m").value_or(f.workspace_max_m);
      f.velocity_max_m_per_s =
          optional_number(m, "velocity_max_m_per_s").value_or(f.velocity_max_m_per_s);
      f.wall_stiffness_per_s2 =
          optional_number(m, "wall_stiffness_per_s2").value_or(f.wall_stiffness_per_s2);
      f.wall_damping_per_s = optional_number(m, "wall_damping_per_s").value_or(f.wall_damping_per_s);
      f.force_limit_N = optional_number(m, "force_limit_N").value_or(f.force_limit_N);
      (void)optional_string(m, "comment");
    }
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

  double required_number(const MapView& m, std::string_view key) {
    const auto v = optional_number(m, key);
    if (!v) missing(m, key, "a number");
    return *v;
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
    note(path, path, e->line, quoted(e->value.Scalar()));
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
    fail(m.at(key), e->line, "expected one of: " + join(names) + ", got " + quoted(text));
  }

  ManipulatorSpec parse_manipulator(const YAML::Node& node, const std::string& path) {
    const int line = line_of(node);
    const MapView m(*this, node, path, line);
    m.allow(kManipulatorKeys);
    note(path, path, line, {});
    ManipulatorSpec spec;
    spec.id = required_string(m, "id");
    spec.role = required_enum(m, "role",
                              std::array<std::pair<std::string_view, Role>, 2>{
                                  {{"master", Role::master}, {"slave", Role::slave}}});
    spec.plant.mass_kg = required_number(m, "mass_kg");
    spec.plant.force_constant_N_per_A = required_number(m, "force_constant_N_per_A");
    spec.plant.viscous_friction_Ns_per_m =
        optional_number(m, "viscous_friction_Ns_per_m").value_or(0.0);
    spec.plant.coulomb_friction_N = optional_number(m, "coulomb_friction_N").value_or(0.0);
    spec.current_limit_A = required_number(m, "current_limit_A");
    spec.initial_position_m = optional_number(m, "initial_position_m").value_or(0.0);
    spec.encoder_resolution_m = optional_number(m, "encoder_resolution_m").value_or(0.0);
    spec.workspace_min_m = optional_number(m, "workspace_min_m");
    spec.workspace_max_m = optional_number(m, "workspace_max_m");

    spec.nominal = spec.plant;
    if (const auto e = m.get("nominal")) {
      const MapView n(*this, e->value, m.at("nominal"), e->line);
      n.allow(kNominalKeys);
      note(n.path(), n.path(), e->line, {});
      auto& p = spec.nominal;
      p.mass_kg = optional_number(n, "mass_kg").value_or(p.mass_kg);
      p.force_constant_N_per_A =
          optional_number(n, "force_constant_N_per_A").value_or(p.force_constant_N_per_A);
      p.viscous_friction_Ns_per_m =
          optional_number(n, "viscous_friction_Ns_per_m").value_or(p.viscous_friction_Ns_per_m);
      p.coulomb_friction_N =
          optional_number(n, "coulomb_friction_N").value_or(p.coulomb_friction_N);
    }
    if (const auto e = m.get("observer")) {
      const MapView o(*this, e->value, m.at("observer"), e->line);
      o.allow(kObserverKeys);
      note(o.path(), o.path(), e->line, {});
      auto& c = spec.observer;
      c.velocity_cutoff_rad_s =
          optional_number(o, "velocity_cutoff_rad_s").value_or(c.velocity_cutoff_rad_s);
      c.dob_cutoff_rad_s = optional_number(o, "dob_cutoff_rad_s").value_or(c.dob_cutoff_rad_s);
      c.rfob_cutoff_rad_s = optional_number(o, "rfob_cutoff_rad_s").value_or(c.rfob_cutoff_rad_s);
    }
    return spec;
  }

  control::FunctionConfig parse_function(const YAML::Node& node, const std::string& path) {
    const int line = line_of(node);
    const MapView m(*this, node, path, line);
    m.allow(kFunctionKeys);
    note(path, path, line, {});
    control::FunctionConfig f;
    f.name = required_string(m, "name");
    f.kind =
        required_enum(m, "kind",
                      std::array<std::pair<std::string_view, FunctionKind>, 2>{
                          {{"position", FunctionKind::position}, {"force", FunctionKind::force}}});
    const auto coefficients = m.get("coefficients");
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
    if (m.has("reference")) f.reference = parse_signal(m, "reference", reference_shapes(), false);
    f.controller = parse_controller(m, f.kind);
    return f;
  }

  // The signal under `key` of `parent`, shaped by one of `shapes`.
  Signal parse_signal(const MapView& parent, std::string_view key,
                      const std::vector<SignalShape>& shapes, bool type_required) {
    const auto e = parent.get(key);
    if (!e) missing(parent, key, "a map with a type");
    const MapView m(*this, e->value, parent.at(key), e->line);
    note(m.path(), m.path(), e->line, {});

    std::vector<std::string_view> type_names;
    for (const auto& shape : shapes) type_names.push_back(shape.type_name);
    const SignalShape* shape = nullptr;
    if (const auto type = optional_string(m, "type")) {
      for (const auto& candidate : shapes) {
        if (candidate.type_name == *type) shape = &candidate;
      }
      if (shape == nullptr) {
        fail(m.at("type"), m.get("type")->line,
             "expected one of: " + join(type_names) + ", got " + quoted(*type));
      }
    } else {
      std::vector<std::string_view> all;
      for (const auto& candidate : shapes) add_unique(all, signal_keys(candidate));
      m.allow(all);
      if (type_required) missing(m, "type", "one of: " + join(type_names));
      shape = &shapes.front();
    }
    m.allow(signal_keys(*shape), "for type " + std::string(shape->type_name));

    Signal s;
    s.type = shape->type;
    for (const auto& k : shape->keys) {
      std::string_view spelling = k.spellings[0];
      if (!k.spellings[1].empty() && m.has(k.spellings[1])) {
        if (m.has(k.spellings[0])) {
          fail(m.at(k.spellings[1]), m.get(k.spellings[1])->line,
               "give either " + std::string(k.spellings[0]) + " or " + std::string(k.spellings[1]) +
                   ", not both");
        }
        spelling = k.spellings[1];
      }
      if (const auto v = optional_number(m, spelling, k.canonical)) {
        s.*k.member = *v;
      } else if (k.required) {
        missing(m, k.spellings[0], "a number");
      }
    }
    return s;
  }

  ControllerConfig parse_controller(const MapView& parent, FunctionKind kind) {
    const auto e = parent.get("controller");
    if (!e) missing(parent, "controller", "a map with a type");
    const MapView m(*this, e->value, parent.at("controller"), e->line);
    note(m.path(), m.path(), e->line, {});

    const auto& shapes = controller_shapes();
    auto keys_of = [](const ControllerShape& shape) {
      std::vector<std::string_view> keys = {"type"};
      for (const auto& k : shape.required) keys.push_back(k.name);
      keys.push_back("limit");
      return keys;
    };
    const auto type = optional_string(m, "type");
    std::vector<std::string_view> type_names;
    for (const auto& shape : shapes) type_names.push_back(shape.type_name);
    if (!type) {
      std::vector<std::string_view> all;
      for (const auto& shape : shapes) add_unique(all, keys_of(shape));
      m.allow(all);
      missing(m, "type", "one of: " + join(type_names));
    }
    const ControllerShape* shape = nullptr;
    for (const auto& candidate : shapes) {
      if (candidate.type_name == *type) shape = &candidate;
    }
    const int type_line = m.get("type")->line;
    if (shape == nullptr) {
      fail(m.at("type"), type_line,
           "expected one of: " + join(type_names) + ", got " + quoted(*type));
    }
    if (const auto mismatch = controller_kind_mismatch(kind, shape->type)) {
      fail(m.at("type"), type_line, *mismatch);
    }
    m.allow(keys_of(*shape), "for controller type " + std::string(shape->type_name));

    ControllerConfig c;
    c.type = shape->type;
    for (const auto& k : shape->required) c.*k.member = required_number(m, k.name);
    c.limit = optional_number(m, "limit").value_or(kDefaultControllerLimit);
    return c;
  }

  std::size_t manipulator_index(const MapView& m, const Scenario& s) {
    const std::string id = required_string(m, "manipulator");
    if (const auto index = s.find(id)) return *index;
    std::vector<std::string_view> ids;
    for (const auto& spec : s.manipulators) ids.push_back(spec.id);
    fail(m.at("manipulator"), m.get("manipulator")->line,
         "no manipulator with id " + quoted(id) + " (have: " + join(ids) + ")");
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
      message += "; did you mean " + quoted(*guess) + "?";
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

std::optional<BilateralPair> bilateral_pair(const Scenario& s) noexcept {
  if (s.manipulators.size() != 2 || s.manipulators[0].role == s.manipulators[1].role) return std::nullopt;
  const std::size_t master = s.manipulators[0].role == Role::master ? 0 : 1;
  return BilateralPair{master, 1 - master};
}

}  // namespace teleop::scenario
