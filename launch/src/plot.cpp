// Run plot: trace.csv (+ summary.json) → data file + variables →
// teleop_plot.gp (gnuplot) → plot.png. See plot.hpp for the contract.
// Structure:
//   1. read the trace header, plan candidate series from the column names;
//   2. stream the trace once, keeping every stride-th row of the needed
//      columns (plus the last row);
//   3. drop series without data / without operator or environment;
//   4. write the plotted series to a temporary data file, and the panels,
//      series, labels and title as gnuplot variables;
//   5. run gnuplot on the figure script with a temporary output, verify,
//      rename into place.
#include "teleop/launch/plot.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <tuple>
#include <utility>
#include <vector>

#include "teleop/launch/spawn.hpp"

namespace teleop::launch {
namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------- text utils

std::string_view trim(std::string_view s) {
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// trace.csv has no quoting (numbers and identifiers only), so a plain split.
std::vector<std::string_view> split_csv(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos
                                                                          : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

// A trace field as a finite double, or NaN for "nan", "inf", "", garbage.
double parse_value(std::string_view field) {
  field = trim(field);
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  double v = kNaN;
  const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
  if (ec != std::errc{} || ptr != field.data() + field.size() || !std::isfinite(v)) return kNaN;
  return v;
}

// Locale-independent number for the gnuplot script; NaN for non-finite.
std::string num(double v, int precision = 9) {
  if (!std::isfinite(v)) return "NaN";
  std::array<char, 64> buf{};
  const auto res =
      std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::general, precision);
  return std::string(buf.data(), res.ptr);
}

// A time window's bound for messages: "1.5 s", or the run's start or end.
std::string bound_text(double t_s) {
  if (std::isinf(t_s)) return t_s < 0 ? "the start" : "the end";
  return num(t_s, 6) + " s";
}

// gnuplot single-quoted string literal: no escapes are processed inside, a
// quote is doubled. Control characters would break the script line.
std::string gp_quote(std::string_view s) {
  std::string out = "'";
  for (const char c : s) {
    if (c == '\'') {
      out += "''";
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += ' ';
    } else {
      out += c;
    }
  }
  out += '\'';
  return out;
}

// Literal text inside an enhanced-text string (single-quoted, so one
// backslash escapes the enhanced-text control characters).
std::string enh_escape(std::string_view s) {
  std::string out;
  for (const char c : s) {
    if (c == '_' || c == '^' || c == '@' || c == '&' || c == '~' || c == '{' || c == '}' ||
        c == '\\') {
      out += '\\';
    }
    out += c;
  }
  return out;
}

// gnuplot's stderr, condensed to one line for an exception message.
std::string one_line(std::string_view text, std::size_t max_chars = 1500) {
  std::string out;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t nl = text.find('\n', start);
    if (nl == std::string_view::npos) nl = text.size();
    const std::string_view line = trim(text.substr(start, nl - start));
    // gnuplot echoes the offending line and a caret line ("  ^"); keep both,
    // they locate the error, but drop empty lines.
    if (!line.empty()) {
      if (!out.empty()) out += " | ";
      out += line;
    }
    start = nl + 1;
  }
  if (out.size() > max_chars) out = "…" + out.substr(out.size() - max_chars);
  return out;
}

std::string fmt3(double v) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.3g", v);
  return buf.data();
}

// ---------------------------------------------------------------- the plan

enum class Axis { y1, y2 };
// Series that only make sense when the trace shows that actor.
enum class Needs { nothing, op, environment, contact };

// One curve (or, kind "contact", the shaded band). How a kind looks is the
// script's business (teleop_plot.gp, its style table).
struct Series {
  std::string key;     // key entry, enhanced text
  std::size_t column;  // trace column index
  double scale;        // plotted value = scale × trace value
  Axis axis = Axis::y1;
  std::string kind;
  std::size_t colour = 0;  // palette colour (1, 2, …) of the palette kinds
  Needs needs = Needs::nothing;

  bool band() const { return kind == "contact"; }
};

struct Panel {
  std::string ylabel;   // enhanced text
  std::string y2label;  // enhanced text; used only with y2 series
  std::vector<Series> series;
};

struct Header {
  std::vector<std::string> names;
  std::optional<std::size_t> find(std::string_view name) const {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) return i;
    }
    return std::nullopt;
  }
};

// One curve of the x–y panel: a pair of trace columns (m), drawn in mm.
struct XyPath {
  std::string key;  // key entry, enhanced text
  std::size_t x_column, y_column;
  std::string kind;        // tip, reference, hand (the script's path styles)
  std::size_t colour = 0;  // the mechanism's palette colour (1, 2, …)
  std::string mechanism;
};

struct Plan {
  bool bilateral = false;
  bool revolute = false;  // every manipulator a revolute joint (summary.json `joints`)
  std::size_t t_column = 0;
  std::optional<std::size_t> x_h, x_e, f_op, f_env, contact;  // presence detection
  std::vector<Panel> panels;
  // The x–y panel (planar mechanisms), empty without a tip_x_M / tip_y_M pair.
  std::vector<XyPath> paths;
};

// kind of function error column eps_<name>: true when force-kind.
bool is_force_function(std::string_view name, const nlohmann::json* summary) {
  if (summary != nullptr && summary->contains("functions") && (*summary)["functions"].is_object()) {
    const nlohmann::json& f = (*summary)["functions"];
    const auto it = f.find(std::string(name));
    if (it != f.end() && it->is_object() && it->contains("kind") && (*it)["kind"].is_string()) {
      return (*it)["kind"].get<std::string>() == "force";
    }
  }
  return name.find("force") != std::string_view::npos;
}

// The unit summary.json gives function `name`'s value ("m", "rad", "N",
// "N·m"), or "" when it does not say.
std::string function_unit(std::string_view name, const nlohmann::json* summary) {
  if (summary == nullptr || !summary->contains("functions") ||
      !(*summary)["functions"].is_object()) {
    return {};
  }
  const nlohmann::json& f = (*summary)["functions"];
  const auto it = f.find(std::string(name));
  if (it == f.end() || !it->is_object()) return {};
  return it->value("unit", std::string{});
}

void add(Panel& p, std::optional<std::size_t> column, Series s) {
  if (!column) return;
  s.column = *column;
  p.series.push_back(std::move(s));
}

// Calls f(column, name without the prefix) for every column <prefix><name>.
template <class F>
void for_each_prefixed(const Header& h, std::string_view prefix, F&& f) {
  for (std::size_t c = 0; c < h.names.size(); ++c) {
    const std::string_view name = h.names[c];
    if (name.starts_with(prefix) && name.size() > prefix.size()) f(c, name.substr(prefix.size()));
  }
}

Panel position_panel(const Header& h, const Plan& plan) {
  if (plan.revolute) {
    // Joint angles in rad (no operator, obstacle or load on a mechanism's joints).
    Panel angle{"joint angle [rad]", "", {}};
    std::size_t n = 0;
    for_each_prefixed(h, "x_", [&](std::size_t c, std::string_view id) {
      if (id == "h" || id == "e" || id == "load") return;
      add(angle, c, {"θ_{" + enh_escape(id) + "}", 0, 1.0, Axis::y1, "position", ++n});
    });
    return angle;
  }
  Panel pos{"position [mm]", "", {}};
  if (plan.bilateral) {
    add(pos, h.find("x_m"), {"x_m  master", 0, 1e3, Axis::y1, "master"});
    add(pos, h.find("x_s"), {"x_s  slave", 0, 1e3, Axis::y1, "slave"});
  } else {
    std::size_t n = 0;
    for_each_prefixed(h, "x_", [&](std::size_t c, std::string_view id) {
      if (id == "h" || id == "e") return;  // operator intent, obstacle
      add(pos, c, {"x_{" + enh_escape(id) + "}", 0, 1e3, Axis::y1, "position", ++n});
    });
  }
  add(pos, plan.x_e, {"x_e  obstacle", 0, 1e3, Axis::y1, "obstacle", 0, Needs::environment});
  add(pos, plan.x_h, {"x_h  operator intent", 0, 1e3, Axis::y1, "intent", 0, Needs::op});
  // A load's centre is on the world axis (the mounts' frame), in the
  // obstacle's style: a scenario with a load has no obstacle.
  add(pos, h.find("x_load"), {"x_{load}  load centre (world)", 0, 1e3, Axis::y1, "obstacle"});
  return pos;
}

Panel force_panel(const Header& h, const Plan& plan) {
  // f_op and −f_env overlap when the system is transparent.
  Panel force{plan.revolute ? "torque [N·m]" : "force [N]", "", {}};
  add(force, plan.f_op, {"f_{op}  operator", 0, 1.0, Axis::y1, "operator", 0, Needs::op});
  add(force, plan.f_env,
      {"−f_{env}  environment", 0, -1.0, Axis::y1, "environment", 0, Needs::environment});
  if (plan.bilateral) {
    add(force, h.find("fhat_m"), {"f̂_m  RFOB", 0, 1.0, Axis::y1, "rfob_master"});
    add(force, h.find("fhat_s"), {"−f̂_s  RFOB", 0, -1.0, Axis::y1, "rfob_slave"});
  } else {
    std::size_t n = 0;
    for_each_prefixed(h, "fhat_", [&](std::size_t c, std::string_view id) {
      add(force, c, {"f̂_{" + enh_escape(id) + "}  RFOB", 0, 1.0, Axis::y1, "rfob", ++n});
    });
  }
  // Contact ticks as a shaded band behind the forces (y2 scaled to [0:1]).
  add(force, plan.contact, {"contact", 0, 1.0, Axis::y2, "contact", 0, Needs::contact});
  return force;
}

// Every function's value eps_<name>: position and impedance kinds in mm on
// y1, force kinds in N on y2.
Panel function_panel(const Header& h, const Plan& plan, const nlohmann::json* summary,
                     std::string ylabel, std::string y2label) {
  Panel err{std::move(ylabel), std::move(y2label), {}};
  std::size_t n = 0;
  for_each_prefixed(h, "eps_", [&](std::size_t c, std::string_view fn) {
    if (plan.bilateral && (fn == "x" || fn == "f")) return;  // the pair's ε_x−, ε_F+
    const std::string key = "ε_{" + enh_escape(fn) + "}";
    const std::string unit = function_unit(fn, summary);
    if (is_force_function(fn, summary)) {
      const std::string shown = unit == "N·m" ? "N·m" : "N";
      add(err, c, {key + "  [" + shown + ", right]", 0, 1.0, Axis::y2, "error_force", ++n});
    } else {
      // A joint's angle (rad) in mrad, a task coordinate (m) in mm.
      const std::string shown = unit == "rad" ? "mrad" : "mm";
      add(err, c, {key + "  [" + shown + ", left]", 0, 1e3, Axis::y1, "error_position", ++n});
    }
  });
  return err;
}

// "mrad" when every position-kind function is a joint angle, else "mm".
std::string position_function_unit(const Header& h, const nlohmann::json* summary) {
  bool any = false, all_rad = true;
  for_each_prefixed(h, "eps_", [&](std::size_t, std::string_view fn) {
    if (is_force_function(fn, summary)) return;
    any = true;
    all_rad = all_rad && function_unit(fn, summary) == "rad";
  });
  return any && all_rad ? "mrad" : "mm";
}

// Function errors: position-kind in mm on y1, force-kind in N on y2.
Panel error_panel(const Header& h, const Plan& plan, const nlohmann::json* summary) {
  if (plan.bilateral) {
    Panel err{"ε_x^−  [mm]", "ε_F^+  [N]", {}};
    add(err, h.find("eps_x"), {"ε_x^− = x_m − x_s  [mm, left]", 0, 1e3, Axis::y1, "eps_x"});
    add(err, h.find("eps_f"), {"ε_F^+ = f̂_m + f̂_s  [N, right]", 0, 1.0, Axis::y2, "eps_f"});
    return err;
  }
  // Without the pair the functions' own values (each beside its reference).
  return function_panel(h, plan, summary,
                        "function value [" + position_function_unit(h, summary) + "]",
                        "function value [N]");
}

// A bilateral run whose functions are not only the default pair (phases,
// a virtual object) gets a function-space panel beside the robot-space ones.
bool wants_function_panel(const Header& h, const nlohmann::json* summary) {
  if (h.find("phase")) return true;
  if (summary == nullptr || !summary->contains("functions") ||
      !(*summary)["functions"].is_object()) {
    return false;
  }
  for (const auto& [name, f] : (*summary)["functions"].items()) {
    if (f.is_object() && f.value("kind", std::string{}) == "impedance") return true;
  }
  return false;
}

// summary.json says every manipulator is a revolute joint.
bool all_revolute(const nlohmann::json* summary) {
  if (summary == nullptr || !summary->contains("joints") || !(*summary)["joints"].is_object() ||
      (*summary)["joints"].empty()) {
    return false;
  }
  for (const auto& [id, joint] : (*summary)["joints"].items()) {
    if (!joint.is_string() || joint.get<std::string>() != "revolute") return false;
  }
  return true;
}

// ---------------------------------------------------------------- planar mechanisms

// A mechanism's name as the trace contract spells it: [A-Za-z0-9_]+.
bool is_mechanism_name(std::string_view name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  });
}

// Every M named by a column <prefix>M, in column order, each once.
void collect_names(const Header& h, std::string_view prefix, std::vector<std::string>& names) {
  for_each_prefixed(h, prefix, [&](std::size_t, std::string_view m) {
    if (is_mechanism_name(m) && std::find(names.begin(), names.end(), m) == names.end()) {
      names.emplace_back(m);
    }
  });
}

// The trace's mechanisms: first those with a tip (tip_x_M and tip_y_M, the
// x–y panel's, in column order), then those with task-space forces only.
// A mechanism's palette colour is its place here, the same in both panels.
std::vector<std::string> mechanism_names(const Header& h) {
  std::vector<std::string> names;
  collect_names(h, "tip_x_", names);
  // tip_x_M without tip_y_M is no path (M may still come back with forces).
  std::erase_if(names, [&](const std::string& m) { return !h.find("tip_y_" + m); });
  for (const char* prefix : {"fop_x_", "fop_y_", "fenv_x_", "fenv_y_"}) {
    collect_names(h, prefix, names);
  }
  return names;
}

// The x–y panel's curves: per mechanism with a tip, its tip path and, when
// both of their columns exist, its reference path and the hand target.
std::vector<XyPath> xy_paths(const Header& h, const std::vector<std::string>& mechanisms) {
  std::vector<XyPath> paths;
  for (std::size_t j = 0; j < mechanisms.size(); ++j) {
    const std::string& m = mechanisms[j];
    if (!h.find("tip_x_" + m) || !h.find("tip_y_" + m)) continue;  // forces only
    for (const auto& [prefix, kind, what] :
         {std::tuple{"tip", "tip", "  tip"}, std::tuple{"ref", "reference", "  reference"},
          std::tuple{"hand", "hand", "  hand target"}}) {
      const auto x = h.find(std::string(prefix) + "_x_" + m);
      const auto y = h.find(std::string(prefix) + "_y_" + m);
      if (x && y) paths.push_back({enh_escape(m) + what, *x, *y, kind, j + 1, m});
    }
  }
  return paths;
}

// Task-space forces on the tips: f_op (operator) and −f_env (wall) per
// component, so that under transparency the operator's force and the
// environment's reaction overlap, as f_op and −f_env do for one joint.
Panel task_force_panel(const Header& h, const Plan& plan,
                       const std::vector<std::string>& mechanisms) {
  Panel force{"task-space force [N]", "", {}};
  for (std::size_t j = 0; j < mechanisms.size(); ++j) {
    const std::string name = enh_escape(mechanisms[j]);
    for (const char* a : {"x", "y"}) {
      add(force, h.find(std::string("fop_") + a + "_" + mechanisms[j]),
          {"f_{op," + std::string(a) + "}  " + name, 0, 1.0, Axis::y1,
           std::string("task_operator_") + a, j + 1});
    }
    for (const char* a : {"x", "y"}) {
      add(force, h.find(std::string("fenv_") + a + "_" + mechanisms[j]),
          {"−f_{env," + std::string(a) + "}  " + name, 0, -1.0, Axis::y1,
           std::string("task_environment_") + a, j + 1});
    }
  }
  add(force, plan.contact, {"contact", 0, 1.0, Axis::y2, "contact", 0, Needs::contact});
  return force;
}

// With a link: each drive port's observed energy W (mJ; TDPA keeps it >= 0)
// and the network's, and how old the state the coordinator used and the
// command a remote node used were (ms).
Panel link_panel(const Header& h, const nlohmann::json* summary) {
  Panel p{"port energy [mJ]", "age [ms]", {}};
  const double period_ms =
      summary != nullptr && summary->contains("period_s") && (*summary)["period_s"].is_number()
          ? 1e3 * (*summary)["period_s"].get<double>()
          : 1.0;
  std::size_t n = 0;
  for_each_prefixed(h, "energy_", [&](std::size_t c, std::string_view id) {
    if (id == "link") return;
    add(p, c, {"W_{" + enh_escape(id) + "}", 0, 1e3, Axis::y1, "error_position", ++n});
  });
  add(p, h.find("energy_link"), {"ΣE_{in} − ΣE_{out}", 0, 1e3, Axis::y1, "eps_x"});
  n = 0;
  for_each_prefixed(h, "state_age_", [&](std::size_t c, std::string_view id) {
    const std::string sub = enh_escape(id);
    add(p, c, {"state age_{" + sub + "}", 0, period_ms, Axis::y2, "error_force", ++n});
    add(p, h.find("cmd_age_" + std::string(id)),
        {"command age_{" + sub + "}", 0, period_ms, Axis::y2, "error_force", ++n});
  });
  return p;
}

Plan make_plan(const Header& h, const nlohmann::json* summary) {
  Plan plan;
  plan.t_column = *h.find("t");
  plan.x_h = h.find("x_h");
  plan.x_e = h.find("x_e");
  plan.f_op = h.find("f_op");
  plan.f_env = h.find("f_env");
  plan.contact = h.find("contact");
  plan.bilateral = h.find("x_m") && h.find("x_s");
  plan.revolute = all_revolute(summary);
  plan.panels.push_back(position_panel(h, plan));
  plan.panels.push_back(force_panel(h, plan));
  const std::vector<std::string> mechanisms = mechanism_names(h);
  plan.panels.push_back(task_force_panel(h, plan, mechanisms));
  plan.panels.push_back(error_panel(h, plan, summary));
  if (plan.bilateral && wants_function_panel(h, summary)) {
    plan.panels.push_back(
        function_panel(h, plan, summary, "function value [mm]", "function value [N]"));
  }
  if (h.find("energy_link")) plan.panels.push_back(link_panel(h, summary));
  plan.paths = xy_paths(h, mechanisms);
  return plan;
}

// ---------------------------------------------------------------- sampling

struct Samples {
  std::vector<std::size_t> columns;  // trace column per slot
  std::vector<double> values;        // rows × columns.size(), row-major
  std::size_t rows = 0;              // sampled rows
  std::size_t total_rows = 0;        // data rows in the trace (in the window)
  std::size_t stride = 1;
  bool windowed = false;  // a time window was asked for
  double from_s = 0.0, to_s = 0.0;

  std::size_t slot(std::size_t column) const {
    return static_cast<std::size_t>(std::find(columns.begin(), columns.end(), column) -
                                    columns.begin());
  }
  double at(std::size_t row, std::size_t s) const { return values[row * columns.size() + s]; }
};

// Data rows of the trace, by counting line ends (cheap first pass; blank
// lines make it an over-estimate, which only lowers the point count).
std::size_t count_data_rows(const fs::path& trace) {
  std::ifstream in(trace, std::ios::binary);
  std::vector<char> buf(1 << 20);
  std::size_t lines = 0;
  char last = '\n';
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const auto n = static_cast<std::size_t>(in.gcount());
    if (n == 0) break;
    lines += static_cast<std::size_t>(std::count(buf.data(), buf.data() + n, '\n'));
    last = buf[n - 1];
  }
  if (last != '\n') ++lines;
  return lines > 0 ? lines - 1 : 0;
}

void sample_row(std::string_view line, Samples& s, std::size_t max_column) {
  // Walk the fields once, storing those that are wanted.
  const std::size_t base = s.values.size();
  s.values.resize(base + s.columns.size(), kNaN);
  std::size_t col = 0;
  std::size_t start = 0;
  while (col <= max_column) {
    const std::size_t comma = line.find(',', start);
    const std::string_view field = line.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    for (std::size_t k = 0; k < s.columns.size(); ++k) {
      if (s.columns[k] == col) s.values[base + k] = parse_value(field);
    }
    if (comma == std::string_view::npos) break;
    start = comma + 1;
    ++col;
  }
  ++s.rows;
}

// The value of field `column` of a data row (NaN where it has none).
double field_value(std::string_view line, std::size_t column) {
  std::size_t start = 0;
  for (std::size_t col = 0; col < column; ++col) {
    start = line.find(',', start);
    if (start == std::string_view::npos) return kNaN;
    ++start;
  }
  const std::size_t comma = line.find(',', start);
  return parse_value(
      line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
}

// Whether a row lies in the time window [from_s, to_s] (t in `t_column`).
struct Window {
  std::size_t t_column = 0;
  double from_s = -std::numeric_limits<double>::infinity();
  double to_s = std::numeric_limits<double>::infinity();
  bool whole() const noexcept { return std::isinf(from_s) && std::isinf(to_s); }
  bool holds(std::string_view line) const {
    if (whole()) return true;
    const double t = field_value(line, t_column);
    return t >= from_s && t <= to_s;
  }
};

// The data rows in the window (a pass over the file; the whole trace by
// counting line ends).
std::size_t rows_in(const fs::path& trace, const Window& w) {
  if (w.whole()) return count_data_rows(trace);
  std::ifstream in(trace, std::ios::binary);
  std::string line;
  std::getline(in, line);
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    if (!trim(line).empty() && w.holds(line)) ++rows;
  }
  return rows;
}

Samples sample_trace(const fs::path& trace, std::vector<std::size_t> columns,
                     std::size_t max_points, const Window& window) {
  Samples s;
  std::sort(columns.begin(), columns.end());
  columns.erase(std::unique(columns.begin(), columns.end()), columns.end());
  s.columns = std::move(columns);
  s.windowed = !window.whole();
  s.from_s = window.from_s;
  s.to_s = window.to_s;
  const std::size_t max_column = s.columns.empty() ? 0 : s.columns.back();

  const std::size_t estimate = rows_in(trace, window);
  s.stride = std::max<std::size_t>(1, (estimate + max_points - 1) / max_points);

  std::ifstream in(trace, std::ios::binary);
  std::string line, previous;
  std::getline(in, line);  // header, already parsed
  std::size_t index = 0;   // data row index in the window (blank lines skipped)
  bool last_sampled = false;
  while (std::getline(in, line)) {
    if (trim(line).empty() || !window.holds(line)) continue;
    last_sampled = index % s.stride == 0;
    if (last_sampled) sample_row(line, s, max_column);
    ++index;
    std::swap(line, previous);
  }
  // The final row too, so every panel reaches the end of the run.
  if (index > 0 && !last_sampled) sample_row(previous, s, max_column);
  s.total_rows = index;
  return s;
}

// ---------------------------------------------------------------- files

// A file that is removed when this goes out of scope, unless committed.
class TempFile {
 public:
  // Creates <dir>/.<stem>.XXXXXX (mode 0644) exclusively.
  TempFile(const fs::path& dir, const std::string& stem) {
    std::string tmpl = (dir / ("." + stem + ".XXXXXX")).string();
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    const int fd = ::mkstemp(buf.data());
    if (fd < 0) {
      throw PlotError("cannot create a temporary file in " + dir.string() + ": " +
                      std::strerror(errno));
    }
    ::fchmod(fd, 0644);  // mkstemp's 0600 would make the final PNG private
    ::close(fd);
    path_ = buf.data();
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile() {
    if (!path_.empty()) {
      std::error_code ec;
      fs::remove(path_, ec);
    }
  }
  const fs::path& path() const noexcept { return path_; }
  // Renames the file to dest (atomic within one filesystem); no removal after.
  void commit(const fs::path& dest) {
    std::error_code ec;
    fs::rename(path_, dest, ec);
    if (ec) {
      throw PlotError("cannot rename " + path_.string() + " to " + dest.string() + ": " +
                      ec.message());
    }
    path_.clear();
  }

 private:
  fs::path path_;
};

std::optional<fs::path> find_on_path(const std::string& exe) {
  const char* env = std::getenv("PATH");
  const std::string path_var = env != nullptr ? env : "/usr/local/bin:/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= path_var.size()) {
    std::size_t colon = path_var.find(':', start);
    if (colon == std::string::npos) colon = path_var.size();
    const std::string dir = path_var.substr(start, colon - start);
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / exe;
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0) {
      return candidate;
    }
    start = colon + 1;
  }
  return std::nullopt;
}

struct RunResult {
  int status = -1;  // exit code, or -1 if killed by a signal / timed out / stopped
  bool timed_out = false;
  bool stopped = false;
  std::string err;  // stderr
};

// Collects the child's stderr until it closes it (exits), the deadline
// passes or *stop; in the last two cases the child is killed.
void collect_stderr(pid_t pid, int fd, double timeout_s, const std::atomic<bool>* stop,
                    RunResult& result) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(timeout_s));
  std::array<char, 4096> buf{};
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    result.timed_out = left.count() <= 0;
    result.stopped = stop != nullptr && stop->load();
    if (result.timed_out || result.stopped) {
      ::kill(pid, SIGKILL);
      return;
    }
    pollfd p{fd, POLLIN, 0};
    const int pr = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 100)));
    if (pr <= 0) continue;  // timeout slice, or EINTR: look at the clock and the flag
    const ssize_t n = ::read(fd, buf.data(), buf.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // EOF: gnuplot closed stderr (exited)
    if (result.err.size() < (1u << 20)) result.err.append(buf.data(), static_cast<std::size_t>(n));
  }
}

// Runs exe with args, stdin/stdout on /dev/null, capturing stderr.
RunResult run_process(const fs::path& exe, const std::vector<std::string>& args, double timeout_s,
                      const std::atomic<bool>* stop) {
  int pipefd[2];
  if (::pipe2(pipefd, O_CLOEXEC) != 0) {
    throw PlotError(std::string("pipe failed: ") + std::strerror(errno));
  }
  const UniqueFd err_read(pipefd[0]);
  UniqueFd err_write(pipefd[1]);
  SpawnSpec spec;
  spec.executable = exe;
  spec.args = args;
  spec.stderr_fd = err_write.get();
  spec.parent_death_signal = SIGKILL;  // no gnuplot outlives a killed caller
  pid_t pid = 0;
  try {
    pid = spawn(spec);
  } catch (const std::exception& e) {
    throw PlotError(std::string("cannot start gnuplot: ") + e.what());
  }
  err_write.reset();
  RunResult result;
  collect_stderr(pid, err_read.get(), timeout_s, stop, result);
  const int wstatus = reap_child(pid);
  if (!result.timed_out && !result.stopped && wstatus >= 0 && WIFEXITED(wstatus)) {
    result.status = WEXITSTATUS(wstatus);
  }
  return result;
}

bool is_png(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::array<char, 8> magic{};
  in.read(magic.data(), magic.size());
  static constexpr std::array<unsigned char, 8> kMagic = {0x89, 'P',  'N',  'G',
                                                          '\r', '\n', 0x1a, '\n'};
  if (in.gcount() != 8) return false;
  for (std::size_t i = 0; i < 8; ++i) {
    if (static_cast<unsigned char>(magic[i]) != kMagic[i]) return false;
  }
  return true;
}

void sync_file(const fs::path& p) {
  const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

// ---------------------------------------------------------------- summary

std::optional<nlohmann::json> read_summary(const fs::path& run_dir) {
  const fs::path p = run_dir / "summary.json";
  std::error_code ec;
  if (!fs::exists(p, ec)) return std::nullopt;
  try {
    std::ifstream in(p);
    nlohmann::json j = nlohmann::json::parse(in);
    if (!j.is_object()) throw std::runtime_error("not a JSON object");
    return j;
  } catch (const std::exception& e) {
    spdlog::warn("plot: ignoring {}: {}", p.string(), e.what());
    return std::nullopt;
  }
}

std::optional<double> number(const nlohmann::json& j, const char* key) {
  if (j.contains(key) && j[key].is_number()) return j[key].get<double>();
  return std::nullopt;
}

// One title line: scenario · mode · headline metrics. Plain text.
std::string make_title(const std::optional<nlohmann::json>& summary, const fs::path& run_dir) {
  std::vector<std::string> parts;
  std::error_code ec;
  fs::path dir = fs::weakly_canonical(fs::absolute(run_dir), ec);
  if (ec) dir = run_dir;
  std::string dir_name = dir.filename().string();
  if (dir_name.empty()) dir_name = dir.parent_path().filename().string();
  if (!summary) {
    parts.push_back(dir_name.empty() ? "trace.csv" : dir_name);
    parts.emplace_back("(no summary.json)");
  } else {
    const auto& j = *summary;
    parts.push_back(j.contains("scenario") && j["scenario"].is_string()
                        ? j["scenario"].get<std::string>()
                        : dir_name);
    if (j.contains("mode") && j["mode"].is_string()) parts.push_back(j["mode"].get<std::string>());
    if (const auto v = number(j, "position_error_rms_m")) {
      parts.push_back("position error rms " + fmt3(*v * 1e3) + " mm");
    }
    if (const auto v = number(j, "force_error_rms_N")) {
      parts.push_back("force error rms " + fmt3(*v) + " N");
    }
    if (const auto v = number(j, "peak_contact_force_N")) {
      parts.push_back("peak contact " + fmt3(*v) + " N");
    }
    if (const auto v = number(j, "deadline_miss_fraction")) {
      parts.push_back("deadline misses " + fmt3(*v * 100.0) + " %");
    }
    if (j.contains("finite") && j["finite"].is_boolean() && !j["finite"].get<bool>()) {
      parts.emplace_back("NON-FINITE VALUES IN RUN");
    }
  }
  std::string title;
  for (const auto& p : parts) {
    if (!title.empty()) title += "   ·   ";
    title += p;
  }
  return title;
}

// ---------------------------------------------------------------- pruning

struct ColumnStats {
  bool any_finite = false;
  bool any_nonzero = false;
};

ColumnStats stats(const Samples& s, std::optional<std::size_t> column) {
  ColumnStats st;
  if (!column) return st;
  const std::size_t k = s.slot(*column);
  for (std::size_t r = 0; r < s.rows; ++r) {
    const double v = s.at(r, k);
    if (std::isfinite(v)) {
      st.any_finite = true;
      if (v != 0.0) st.any_nonzero = true;
    }
  }
  return st;
}

// Removes the x–y paths without a point (a row with x and y finite), and
// all of them when no tip is left: without a tip there is no x–y panel.
void prune_paths(Plan& plan, const Samples& s) {
  std::erase_if(plan.paths, [&](const XyPath& path) {
    const std::size_t x = s.slot(path.x_column), y = s.slot(path.y_column);
    for (std::size_t r = 0; r < s.rows; ++r) {
      if (std::isfinite(s.at(r, x)) && std::isfinite(s.at(r, y))) return false;
    }
    return true;
  });
  if (std::none_of(plan.paths.begin(), plan.paths.end(),
                   [](const XyPath& p) { return p.kind == "tip"; })) {
    plan.paths.clear();
  }
}

// Removes series whose data or actor is absent, then empty panels; moves a
// panel's y2 series to y1 when it has nothing on y1 (force-only error panel).
void prune(Plan& plan, const Samples& s) {
  const ColumnStats xh = stats(s, plan.x_h), fop = stats(s, plan.f_op);
  const ColumnStats xe = stats(s, plan.x_e), fenv = stats(s, plan.f_env);
  const ColumnStats contact = stats(s, plan.contact);
  const bool has_op = xh.any_nonzero || fop.any_nonzero;
  const bool has_env = xe.any_nonzero || fenv.any_nonzero || contact.any_nonzero;

  for (auto& panel : plan.panels) {
    std::erase_if(panel.series, [&](const Series& ser) {
      if (!stats(s, ser.column).any_finite) return true;
      switch (ser.needs) {
        case Needs::op: return !has_op;
        case Needs::environment: return !has_env;
        case Needs::contact: return !contact.any_nonzero;
        case Needs::nothing: break;
      }
      return false;
    });
    const bool any_y1 = std::any_of(panel.series.begin(), panel.series.end(), [](const Series& x) {
      return x.axis == Axis::y1 && !x.band();
    });
    const bool any_y2 = std::any_of(panel.series.begin(), panel.series.end(), [](const Series& x) {
      return x.axis == Axis::y2 && !x.band();
    });
    if (!any_y1 && any_y2) {
      for (auto& x : panel.series) {
        if (!x.band()) x.axis = Axis::y1;
      }
      panel.ylabel = panel.y2label;
      panel.y2label.clear();
    }
  }
  std::erase_if(plan.panels, [](const Panel& p) {
    return std::none_of(p.series.begin(), p.series.end(),
                        [](const Series& x) { return !x.band(); });
  });
  prune_paths(plan, s);
}

// "60000 rows, all plotted" / "600000 rows, every 30th plotted (and the last)".
std::string decimation_note(const Samples& s) {
  std::string note = std::to_string(s.total_rows) + (s.total_rows == 1 ? " row" : " rows");
  if (s.windowed) {
    note += " from " + bound_text(s.from_s) + " to " + bound_text(s.to_s);
  }
  if (s.stride == 1) return note + ", all plotted";
  const std::size_t n = s.stride;
  const char* suffix = (n % 100 >= 11 && n % 100 <= 13) ? "th"
                       : n % 10 == 1                    ? "st"
                       : n % 10 == 2                    ? "nd"
                       : n % 10 == 3                    ? "rd"
                                                        : "th";
  return note + ", every " + std::to_string(n) + suffix + " plotted";
}

// ---------------------------------------------------------------- data and variables

struct TimeRange {
  double min = 0.0;
  double max = 1.0;
};

TimeRange time_range(const Samples& s, std::size_t t_slot) {
  TimeRange r{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (std::size_t row = 0; row < s.rows; ++row) {
    const double t = s.at(row, t_slot);
    if (std::isfinite(t)) {
      r.min = std::min(r.min, t);
      r.max = std::max(r.max, t);
    }
  }
  if (!(r.max > r.min)) r.max = r.min + 1.0;  // one row: any non-empty range
  return r;
}

// The data file: column 1 = t, then one column per series in panel order,
// scaled to the panel's unit, then x and y of every x–y path in mm; rows
// without a finite t are left out.
std::string make_data(const Plan& plan, const Samples& s, const Header& h, const fs::path& trace) {
  std::ostringstream o;
  o.imbue(std::locale::classic());
  std::vector<std::size_t> slots;
  std::vector<double> scales;
  o << "# teleop_plot: from " << trace.string() << ", " << decimation_note(s)
    << " (and the last row)\n# columns: t [s]";
  for (const auto& panel : plan.panels) {
    for (const auto& ser : panel.series) {
      slots.push_back(s.slot(ser.column));
      scales.push_back(ser.scale);
      const std::string& name = h.names[ser.column];
      const char* unit = name.starts_with("energy_")                                      ? " [mJ]"
                         : name.starts_with("state_age_") || name.starts_with("cmd_age_") ? " [ms]"
                         : ser.band()                                                     ? ""
                         : std::abs(ser.scale) == 1e3                                     ? " [mm]"
                         : ser.kind == "position"                                         ? " [rad]"
                         : ser.kind == "rfob" ? (plan.revolute ? " [N·m]" : " [N]")
                                              : " [N]";
      o << ", " << (ser.scale < 0 ? "-" : "") << name << unit;
    }
  }
  for (const auto& path : plan.paths) {  // the x–y panel's, after the series
    slots.insert(slots.end(), {s.slot(path.x_column), s.slot(path.y_column)});
    scales.insert(scales.end(), {1e3, 1e3});
    o << ", " << h.names[path.x_column] << " [mm], " << h.names[path.y_column] << " [mm]";
  }
  o << '\n';
  const std::size_t t_slot = s.slot(plan.t_column);
  for (std::size_t r = 0; r < s.rows; ++r) {
    const double t = s.at(r, t_slot);
    if (!std::isfinite(t)) continue;
    o << num(t, 10);
    for (std::size_t k = 0; k < slots.size(); ++k) {
      const double v = s.at(r, slots[k]);
      o << ' ' << (std::isfinite(v) ? num(v * scales[k]) : std::string("NaN"));
    }
    o << '\n';
  }
  return o.str();
}

// "array name[n] = [a, b, …]" of f(element) for every series (or panel).
template <class Items, class F>
std::string gp_array(const char* name, const Items& items, F&& f) {
  std::string out = std::string("array ") + name + "[" + std::to_string(items.size()) + "] = [";
  for (std::size_t i = 0; i < items.size(); ++i) out += (i > 0 ? ", " : "") + f(*items[i]);
  return out + "]";
}

// The phases of summary.json, by start: nphases and phase_start,
// phase_end, phase_name (none when the run has no phases).
std::vector<std::string> phase_variables(const nlohmann::json* summary) {
  struct Span {
    double start, end;
    std::string name;
  };
  std::vector<Span> spans;
  if (summary != nullptr && summary->contains("phases") && (*summary)["phases"].is_object()) {
    for (const auto& [name, p] : (*summary)["phases"].items()) {
      if (!p.is_object() || !p.contains("start_s") || !p["start_s"].is_number() ||
          !p.contains("end_s") || !p["end_s"].is_number()) {
        continue;
      }
      spans.push_back({p["start_s"].get<double>(), p["end_s"].get<double>(), name});
    }
  }
  std::sort(spans.begin(), spans.end(),
            [](const Span& a, const Span& b) { return a.start < b.start; });
  if (spans.empty()) return {};
  std::vector<const Span*> items;
  for (const Span& sp : spans) items.push_back(&sp);
  return {"nphases = " + std::to_string(spans.size()),
          gp_array("phase_start", items, [](const Span& sp) { return num(sp.start, 12); }),
          gp_array("phase_end", items, [](const Span& sp) { return num(sp.end, 12); }),
          gp_array("phase_name", items, [](const Span& sp) { return gp_quote(sp.name); })};
}

// ---------------------------------------------------------------- the x–y panel

// A rectangle of the plane (a workspace, the plotted range), mm.
struct Box {
  double xmin, xmax, ymin, ymax;
};

// The wall's face: the line through (px, py) (mm) perpendicular to the unit
// normal (nx, ny), which points from the wall into free space.
struct Wall {
  double px, py, nx, ny;
};

// summary.json's `mechanisms` objects, once each: two mechanisms with the
// same workspace (or the same wall face) share one rectangle and one key.
struct XyObjects {
  std::vector<std::pair<Box, std::vector<std::string>>> workspaces;
  std::vector<std::pair<Wall, std::vector<std::string>>> walls;
};

// A JSON array of exactly N finite numbers, or nothing.
template <std::size_t N>
std::optional<std::array<double, N>> numbers(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != N) return std::nullopt;
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) {
    if (!j[i].is_number() || !std::isfinite(j[i].get<double>())) return std::nullopt;
    out[i] = j[i].get<double>();
  }
  return out;
}

// A mechanism's workspace_m [xmin, xmax, ymin, ymax] in mm; malformed or
// empty rectangles are left out.
std::optional<Box> workspace_of(const nlohmann::json& m) {
  const auto w = m.contains("workspace_m") ? numbers<4>(m["workspace_m"]) : std::nullopt;
  if (!w || !((*w)[0] < (*w)[1]) || !((*w)[2] < (*w)[3])) return std::nullopt;
  return Box{(*w)[0] * 1e3, (*w)[1] * 1e3, (*w)[2] * 1e3, (*w)[3] * 1e3};
}

// A mechanism's wall (absent or null: none); the normal is normalised, in
// case a writer rounds it.
std::optional<Wall> wall_of(const nlohmann::json& m) {
  if (!m.contains("wall") || !m["wall"].is_object()) return std::nullopt;
  const nlohmann::json& w = m["wall"];
  const auto p = w.contains("point_m") ? numbers<2>(w["point_m"]) : std::nullopt;
  const auto n = w.contains("normal") ? numbers<2>(w["normal"]) : std::nullopt;
  const double length = n ? std::hypot((*n)[0], (*n)[1]) : 0.0;
  if (!p || !(length > 0.0)) return std::nullopt;
  return Wall{(*p)[0] * 1e3, (*p)[1] * 1e3, (*n)[0] / length, (*n)[1] / length};
}

bool same_box(const Box& a, const Box& b) {
  constexpr double kTol = 1e-6;  // mm: one writer's rounding, not another rectangle
  return std::abs(a.xmin - b.xmin) < kTol && std::abs(a.xmax - b.xmax) < kTol &&
         std::abs(a.ymin - b.ymin) < kTol && std::abs(a.ymax - b.ymax) < kTol;
}

bool same_face(const Wall& a, const Wall& b) {
  constexpr double kTol = 1e-6;
  return std::abs(a.nx - b.nx) < 1e-9 && std::abs(a.ny - b.ny) < 1e-9 &&
         std::abs(a.nx * (b.px - a.px) + a.ny * (b.py - a.py)) < kTol;
}

// Adds `what` of mechanism m, or m's name to an equal one already there.
template <class T, class Same>
void add_shared(std::vector<std::pair<T, std::vector<std::string>>>& to, const T& what,
                const std::string& m, Same&& same) {
  for (auto& [t, names] : to) {
    if (same(t, what)) {
      names.push_back(m);
      return;
    }
  }
  to.push_back({what, {m}});
}

// The workspaces and walls of the x–y panel's mechanisms.
XyObjects xy_objects(const std::vector<XyPath>& paths, const nlohmann::json* summary) {
  XyObjects o;
  if (summary == nullptr || !summary->contains("mechanisms") ||
      !(*summary)["mechanisms"].is_object()) {
    return o;
  }
  const nlohmann::json& all = (*summary)["mechanisms"];
  std::vector<std::string> seen;
  for (const XyPath& path : paths) {
    const std::string& m = path.mechanism;
    if (std::find(seen.begin(), seen.end(), m) != seen.end()) continue;
    seen.push_back(m);
    if (!all.contains(m) || !all[m].is_object()) continue;
    if (const auto box = workspace_of(all[m])) add_shared(o.workspaces, *box, m, same_box);
    if (const auto wall = wall_of(all[m])) add_shared(o.walls, *wall, m, same_face);
  }
  return o;
}

// The plotted range: every path point and workspace, with a margin of 5 % of
// the larger span (a single point: ±1 mm) so nothing lies on the border.
Box xy_range(const Plan& plan, const Samples& s, const XyObjects& objects) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  Box b{kInf, -kInf, kInf, -kInf};
  const auto extend = [&b](double x, double y) {
    b = {std::min(b.xmin, x), std::max(b.xmax, x), std::min(b.ymin, y), std::max(b.ymax, y)};
  };
  for (const XyPath& path : plan.paths) {
    const std::size_t xs = s.slot(path.x_column), ys = s.slot(path.y_column);
    for (std::size_t r = 0; r < s.rows; ++r) {
      const double x = s.at(r, xs), y = s.at(r, ys);
      if (std::isfinite(x) && std::isfinite(y)) extend(x * 1e3, y * 1e3);
    }
  }
  for (const auto& [w, names] : objects.workspaces) {
    extend(w.xmin, w.ymin);
    extend(w.xmax, w.ymax);
  }
  const double span = std::max(b.xmax - b.xmin, b.ymax - b.ymin);
  const double pad = span > 0.0 ? 0.05 * span : 1.0;
  return {b.xmin - pad, b.xmax + pad, b.ymin - pad, b.ymax + pad};
}

// The wall's face clipped to the range: [x1, y1, x2, y2] (mm), or nothing
// when it misses the range (gnuplot would draw an arrow beyond the border).
std::optional<std::array<double, 4>> clip_face(const Wall& w, const Box& b) {
  const double dx = -w.ny, dy = w.nx;  // along the face
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  const auto slab = [&](double p, double d, double min, double max) {
    if (std::abs(d) < 1e-12) {  // parallel to this pair of edges
      if (p < min || p > max) hi = -std::numeric_limits<double>::infinity();
      return;
    }
    const double s1 = (min - p) / d, s2 = (max - p) / d;
    lo = std::max(lo, std::min(s1, s2));
    hi = std::min(hi, std::max(s1, s2));
  };
  slab(w.px, dx, b.xmin, b.xmax);
  slab(w.py, dy, b.ymin, b.ymax);
  if (!(hi > lo)) return std::nullopt;
  return std::array<double, 4>{w.px + lo * dx, w.py + lo * dy, w.px + hi * dx, w.py + hi * dy};
}

// "array name[n] = [a, b, …]" of gnuplot expressions.
std::string gp_list(const char* name, const std::vector<std::string>& elements) {
  std::string out = std::string("array ") + name + "[" + std::to_string(elements.size()) + "] = [";
  for (std::size_t i = 0; i < elements.size(); ++i) out += (i > 0 ? ", " : "") + elements[i];
  return out + "]";
}

std::string gp_numbers(const char* name, const std::vector<double>& v) {
  std::vector<std::string> elements;
  for (const double x : v) elements.push_back(num(x));
  return gp_list(name, elements);
}

// "name1, name2" as key text.
std::string names_key(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + enh_escape(n);
  return out;
}

using Polygon = std::vector<std::array<double, 2>>;

// The part of `poly` inside the range (Sutherland–Hodgman, one edge of the
// range at a time). gnuplot's own clipping of a filled polygon that leaves
// the graph fills the wrong region, so the script gets it clipped.
Polygon clip_polygon(Polygon poly, const Box& b) {
  const std::array<std::tuple<std::size_t, double, double>, 4> edges{
      {{0, b.xmin, 1.0}, {0, b.xmax, -1.0}, {1, b.ymin, 1.0}, {1, b.ymax, -1.0}}};
  for (const auto& [axis, bound, side] : edges) {
    const auto inside = [&](const std::array<double, 2>& p) {
      return side * (p[axis] - bound) >= 0;
    };
    const auto cut = [&](const std::array<double, 2>& p, const std::array<double, 2>& q) {
      const double t = (bound - p[axis]) / (q[axis] - p[axis]);
      return std::array<double, 2>{p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])};
    };
    Polygon out;
    const auto push = [&out](const std::array<double, 2>& p) {  // a vertex on the edge once
      if (out.empty() || out.back() != p) out.push_back(p);
    };
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const auto& prev = poly[(i + poly.size() - 1) % poly.size()];
      const auto& cur = poly[i];
      if (inside(cur) != inside(prev)) push(cut(prev, cur));
      if (inside(cur)) push(cur);
    }
    if (out.size() > 1 && out.front() == out.back()) out.pop_back();
    poly = std::move(out);
  }
  return poly;
}

// The wall's side of a clipped face: a strip 3 % of the range's larger span
// deep behind it (against the normal), clipped to the range.
Polygon hatch_strip(const std::array<double, 4>& face, const Wall& w, const Box& range) {
  const double depth = 0.03 * std::max(range.xmax - range.xmin, range.ymax - range.ymin);
  const double hx = -depth * w.nx, hy = -depth * w.ny;
  return clip_polygon({{face[0], face[1]},
                       {face[2], face[3]},
                       {face[2] + hx, face[3] + hy},
                       {face[0] + hx, face[1] + hy}},
                      range);
}

// workspace_rect, workspace_key (none without a workspace: gnuplot has no
// empty arrays).
std::vector<std::string> workspace_variables(const XyObjects& objects) {
  if (objects.workspaces.empty()) return {};
  std::vector<double> rect;
  std::vector<std::string> keys;
  for (const auto& [w, names] : objects.workspaces) {
    rect.insert(rect.end(), {w.xmin, w.xmax, w.ymin, w.ymax});
    keys.push_back(gp_quote("workspace  " + names_key(names)));
  }
  return {gp_numbers("workspace_rect", rect), gp_list("workspace_key", keys)};
}

// wall_face, wall_key, wall_hatch, wall_hatch_end of the walls whose face
// crosses the range (none without one; no hatch without a strip inside).
std::vector<std::string> wall_variables(const XyObjects& objects, const Box& range) {
  std::vector<double> face, hatch, hatch_end;
  std::vector<std::string> keys;
  for (const auto& [w, names] : objects.walls) {
    const auto f = clip_face(w, range);
    if (!f) continue;
    face.insert(face.end(), f->begin(), f->end());
    const Polygon strip = hatch_strip(*f, w, range);  // none when it lies beyond the border
    if (strip.size() >= 3) {
      for (const auto& [x, y] : strip) hatch.insert(hatch.end(), {x, y});
    }
    hatch_end.push_back(static_cast<double>(hatch.size() / 2));
    keys.push_back(gp_quote("wall  " + names_key(names)));
  }
  if (face.empty()) return {};
  std::vector<std::string> vars{gp_numbers("wall_face", face), gp_list("wall_key", keys)};
  if (!hatch.empty()) {
    vars.insert(vars.end(),
                {gp_numbers("wall_hatch", hatch), gp_numbers("wall_hatch_end", hatch_end)});
  }
  return vars;
}

// The x–y panel's variables (the script's header): none without a path.
std::vector<std::string> xy_variables(const Plan& plan, const Samples& s,
                                      const nlohmann::json* summary) {
  if (plan.paths.empty()) return {};
  const XyObjects objects = xy_objects(plan.paths, summary);
  const Box range = xy_range(plan, s, objects);
  std::vector<const XyPath*> paths;
  for (const XyPath& p : plan.paths) paths.push_back(&p);
  std::vector<std::string> vars{
      gp_numbers("xy_range", {range.xmin, range.xmax, range.ymin, range.ymax}),
      gp_array("path_kind", paths, [](const XyPath& p) { return gp_quote(p.kind); }),
      gp_array("path_colour", paths, [](const XyPath& p) { return std::to_string(p.colour); }),
      gp_array("path_key", paths, [](const XyPath& p) { return gp_quote(p.key); })};
  for (std::string& v : workspace_variables(objects)) vars.push_back(std::move(v));
  for (std::string& v : wall_variables(objects, range)) vars.push_back(std::move(v));
  return vars;
}

// The script's variables (its header), but for datafile and outfile.
std::vector<std::string> script_variables(const Plan& plan, const std::string& title,
                                          const std::string& note, TimeRange t) {
  std::vector<const Panel*> panels;
  std::vector<const Series*> series;
  std::vector<std::size_t> panel_of;
  for (const auto& panel : plan.panels) {
    panels.push_back(&panel);
    for (const auto& ser : panel.series) {
      series.push_back(&ser);
      panel_of.push_back(panels.size());
    }
  }
  std::vector<std::string> vars{"figure_title = " + gp_quote(title),
                                "figure_note = " + gp_quote(note), "tmin = " + num(t.min, 12),
                                "tmax = " + num(t.max, 12)};
  if (panels.empty()) return vars;  // an x–y panel alone (gnuplot has no empty arrays)
  std::size_t k = 0;
  const auto integer = [](std::size_t v) { return std::to_string(v); };
  vars.insert(
      vars.end(),
      {gp_array("panel_ylabel", panels, [](const Panel& p) { return gp_quote(p.ylabel); }),
       gp_array("panel_y2label", panels, [](const Panel& p) { return gp_quote(p.y2label); }),
       gp_array("series_panel", series, [&](const Series&) { return integer(panel_of[k++]); }),
       gp_array("series_kind", series, [](const Series& s) { return gp_quote(s.kind); }),
       gp_array("series_colour", series, [&](const Series& s) { return integer(s.colour); }),
       gp_array("series_axis", series,
                [](const Series& s) { return std::string(s.axis == Axis::y2 ? "2" : "1"); }),
       gp_array("series_key", series, [](const Series& s) { return gp_quote(s.key); })});
  return vars;
}

// What gnuplot was given, as a script of its own (PlotOptions::keep_script).
std::string kept_script(const std::vector<std::string>& variables, const fs::path& data,
                        const fs::path& out_png, const fs::path& script) {
  fs::path name = out_png;
  name.replace_extension(".gp");
  std::string o = "# teleop_plot: the variables of " + script.string() + " for " +
                  out_png.filename().string() + "\n# Re-render: gnuplot " +
                  name.filename().string() + "   (or: gnuplot -e \"outfile='x.png'\" " +
                  name.filename().string() + ")\n";
  o += "if (!exists(\"outfile\")) outfile = " + gp_quote(out_png.string()) + "\n";
  o += "datafile = " + gp_quote(data.string()) + "\n";
  for (const auto& v : variables) o += v + "\n";
  return o + "load " + gp_quote(script.string()) + "\n";
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  out.flush();
  if (!out) throw PlotError("cannot write " + p.string());
}

// ---------------------------------------------------------------- write_plot's steps

Header read_header(const fs::path& trace) {
  std::ifstream in(trace, std::ios::binary);
  if (!in) throw PlotError("cannot open " + trace.string());
  std::string first;
  if (!std::getline(in, first) || trim(first).empty()) {
    throw PlotError(trace.string() + " is empty (no header row)");
  }
  Header header;
  for (const auto f : split_csv(first)) header.names.emplace_back(f);
  if (std::isfinite(parse_value(header.names.front())) || !header.find("t")) {
    throw PlotError(trace.string() + " has no header row with a 't' column (first line: '" +
                    std::string(trim(first).substr(0, 60)) + "')");
  }
  return header;
}

// The trace's samples of every column the plan may draw or look at.
Samples sample_plan(const Plan& plan, const fs::path& trace, std::size_t max_points,
                    const PlotOptions& options) {
  std::vector<std::size_t> needed{plan.t_column};
  for (const auto c : {plan.x_h, plan.x_e, plan.f_op, plan.f_env, plan.contact}) {
    if (c) needed.push_back(*c);
  }
  for (const auto& panel : plan.panels) {
    for (const auto& ser : panel.series) needed.push_back(ser.column);
  }
  for (const auto& path : plan.paths) needed.insert(needed.end(), {path.x_column, path.y_column});
  const Window window{plan.t_column, options.from_s, options.to_s};
  Samples samples = sample_trace(trace, needed, max_points, window);
  if (samples.total_rows == 0 && !window.whole()) {
    throw PlotError(trace.string() + " has no row from " + bound_text(options.from_s) + " to " +
                    bound_text(options.to_s));
  }
  if (samples.total_rows == 0) throw PlotError(trace.string() + " has a header but no data rows");
  if (!stats(samples, plan.t_column).any_finite) {
    throw PlotError(trace.string() + ": column 't' has no finite value");
  }
  return samples;
}

struct Outputs {
  fs::path png;     // absolute
  fs::path dir;     // its directory
  fs::path script;  // kept <png>.gp
  fs::path data;    // kept <png>.dat
};

Outputs outputs(const fs::path& run_dir, const PlotOptions& options) {
  std::error_code ec;
  Outputs o;
  o.png = fs::absolute(options.out_png.empty() ? run_dir / "plot.png" : options.out_png, ec);
  if (ec) throw PlotError("bad output path " + options.out_png.string() + ": " + ec.message());
  o.dir = o.png.parent_path();
  if (!fs::is_directory(o.dir, ec)) {
    throw PlotError("output directory " + o.dir.string() + " does not exist");
  }
  for (auto [path, ext] : {std::pair{&o.script, ".gp"}, std::pair{&o.data, ".dat"}}) {
    *path = o.png;
    path->replace_extension(ext);
    if (*path == o.png) *path += ext;  // --out x.gp must not clobber the PNG
  }
  return o;
}

fs::path gnuplot_executable(const PlotOptions& options) {
  if (options.gnuplot.empty()) {
    const auto found = find_on_path("gnuplot");
    if (!found) {
      throw PlotError("gnuplot not found on PATH (install it, e.g. apt-get install gnuplot-nox)");
    }
    return *found;
  }
  if (::access(options.gnuplot.c_str(), X_OK) != 0) {
    throw PlotError("gnuplot executable " + options.gnuplot.string() + " is not executable");
  }
  return options.gnuplot;
}

fs::path figure_script(const PlotOptions& options) {
  if (options.script.empty()) return find_plot_script();
  std::error_code ec;
  if (!fs::is_regular_file(options.script, ec)) {
    throw PlotError("gnuplot script " + options.script.string() + " does not exist");
  }
  return fs::absolute(options.script, ec);
}

// Runs gnuplot on the script; throws unless it wrote a PNG to `png`.
void render(const fs::path& gnuplot, const fs::path& script, const std::vector<std::string>& vars,
            const fs::path& data, const fs::path& png, const PlotOptions& options,
            const std::string& kept_note) {
  std::vector<std::string> args{"-e", "datafile = " + gp_quote(data.string()), "-e",
                                "outfile = " + gp_quote(png.string())};
  for (const auto& v : vars) args.insert(args.end(), {"-e", v});
  args.push_back(script.string());
  const RunResult r = run_process(gnuplot, args, options.timeout_s, options.stop);
  const std::string err = one_line(r.err);
  const std::string said = err.empty() ? std::string() : ": " + err;
  if (r.stopped || (options.stop != nullptr && options.stop->load())) {
    throw PlotError("interrupted: gnuplot was stopped, no plot written");
  }
  if (r.timed_out)
    throw PlotError("gnuplot did not finish within " + fmt3(options.timeout_s) + " s");
  if (r.status != 0) {
    throw PlotError("gnuplot failed (" +
                    (r.status < 0 ? std::string("killed by a signal")
                                  : "exit status " + std::to_string(r.status)) +
                    ")" + said + kept_note);
  }
  if (!is_png(png)) throw PlotError("gnuplot exited successfully but wrote no PNG" + said);
  if (!err.empty()) spdlog::debug("plot: gnuplot said: {}", err);
}

}  // namespace

fs::path find_plot_script(const fs::path& executable, const fs::path& source_script) {
  std::vector<fs::path> places;
  if (!executable.empty()) {
    places.push_back((executable.parent_path() / TELEOP_PLOT_SCRIPT_FROM_BIN).lexically_normal());
  }
  if (!source_script.empty()) places.push_back(source_script);
  std::string looked;
  for (const auto& p : places) {
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return p;
    looked += (looked.empty() ? "" : " nor ") + p.string();
  }
  throw PlotError("the plot's gnuplot script teleop_plot.gp was not found (neither " +
                  (looked.empty() ? std::string("anywhere") : looked) +
                  " exists: install teleop completely, or run from its build tree)");
}

fs::path find_plot_script() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return find_plot_script(ec ? fs::path() : exe, TELEOP_PLOT_SCRIPT_IN_SOURCE);
}

void write_plot(const fs::path& run_dir, const PlotOptions& options) {
  const fs::path trace = run_dir / "trace.csv";
  std::error_code ec;
  if (!fs::is_regular_file(trace, ec)) {
    throw PlotError("no trace to plot: " + trace.string() + " does not exist");
  }
  if (options.max_points_per_series < 2) {
    throw PlotError("max_points_per_series must be >= 2, got " +
                    std::to_string(options.max_points_per_series));
  }
  const Header header = read_header(trace);
  const std::optional<nlohmann::json> summary = read_summary(run_dir);
  Plan plan = make_plan(header, summary ? &*summary : nullptr);
  if (std::isnan(options.from_s) || std::isnan(options.to_s) || !(options.from_s < options.to_s)) {
    throw PlotError("the time window needs from < to, got from " + bound_text(options.from_s) +
                    " to " + bound_text(options.to_s));
  }
  const Samples samples = sample_plan(plan, trace, options.max_points_per_series, options);
  prune(plan, samples);
  if (plan.panels.empty() && plan.paths.empty()) {
    throw PlotError(trace.string() + " has no finite position, force or error data to plot");
  }
  const Outputs out = outputs(run_dir, options);
  const fs::path gnuplot = gnuplot_executable(options);
  const fs::path script = figure_script(options);

  std::vector<std::string> vars =
      script_variables(plan, make_title(summary, run_dir), decimation_note(samples),
                       time_range(samples, samples.slot(plan.t_column)));
  for (std::string& v : phase_variables(summary ? &*summary : nullptr))
    vars.push_back(std::move(v));
  for (std::string& v : xy_variables(plan, samples, summary ? &*summary : nullptr))
    vars.push_back(std::move(v));
  TempFile tmp_data(out.dir, out.data.filename().string());
  TempFile tmp_png(out.dir, out.png.filename().string());
  write_text(tmp_data.path(), make_data(plan, samples, header, fs::absolute(trace)));
  const auto keep = [&] {
    if (!options.keep_script) return;
    TempFile tmp_script(out.dir, out.script.filename().string());
    write_text(tmp_script.path(), kept_script(vars, out.data, out.png, script));
    tmp_script.commit(out.script);
    tmp_data.commit(out.data);
  };
  try {
    render(gnuplot, script, vars, tmp_data.path(), tmp_png.path(), options,
           options.keep_script ? " [script kept: " + out.script.string() + "]" : "");
  } catch (const PlotError&) {
    keep();
    throw;
  }
  sync_file(tmp_png.path());
  tmp_png.commit(out.png);
  keep();
}

void write_plot(const fs::path& run_dir, const fs::path& out_png) {
  PlotOptions options;
  options.out_png = out_png;
  write_plot(run_dir, options);
}

}  // namespace teleop::launch
