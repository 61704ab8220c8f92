// Run plot: trace.csv (+ summary.json) → gnuplot script → plot.png.
// See plot.hpp for the contract. Structure:
//   1. read the trace header, plan candidate series from the column names;
//   2. stream the trace once, keeping every stride-th row of the needed
//      columns (plus the last row);
//   3. drop series without data / without operator or environment;
//   4. emit a self-contained gnuplot script (data as a datablock);
//   5. run gnuplot on a temporary output, verify, rename into place.
#include "teleop/launch/plot.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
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
#include <utility>
#include <vector>

extern char** environ;  // POSIX: the process environment, passed to gnuplot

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
    out.push_back(trim(line.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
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
enum class Style { line, band };
// Series that only make sense when the trace shows that actor.
enum class Needs { nothing, op, environment, contact };

struct Series {
  std::string title;   // enhanced text
  std::size_t column;  // trace column index
  double scale;        // plotted value = scale × trace value
  Axis axis = Axis::y1;
  Style style = Style::line;
  std::string spec;  // gnuplot line / fill properties
  Needs needs = Needs::nothing;
  // Drawing order (low first = underneath); the key keeps declaration order.
  int layer = 2;
};

struct Panel {
  std::string ylabel;   // enhanced text
  std::string y2label;  // enhanced text; used only with y2 series
  std::vector<Series> series;
};

struct Plan {
  bool bilateral = false;
  std::size_t t_column = 0;
  std::optional<std::size_t> x_h, x_e, f_op, f_env, contact;  // presence detection
  std::vector<Panel> panels;
};

constexpr std::array<const char*, 8> kPalette = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                                 "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};

struct Header {
  std::vector<std::string> names;
  std::optional<std::size_t> find(std::string_view name) const {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) return i;
    }
    return std::nullopt;
  }
};

// kind of function error column eps_<name>: true when force-kind.
bool is_force_function(std::string_view name, const nlohmann::json* summary) {
  if (summary != nullptr && summary->contains("functions") && (*summary)["functions"].is_array()) {
    for (const auto& f : (*summary)["functions"]) {
      if (f.is_object() && f.value("name", std::string{}) == name && f.contains("kind") &&
          f["kind"].is_string()) {
        return f["kind"].get<std::string>() == "force";
      }
    }
  }
  return name.find("force") != std::string_view::npos;
}

Plan make_plan(const Header& h, const nlohmann::json* summary) {
  Plan plan;
  plan.t_column = *h.find("t");
  plan.x_h = h.find("x_h");
  plan.x_e = h.find("x_e");
  plan.f_op = h.find("f_op");
  plan.f_env = h.find("f_env");
  plan.contact = h.find("contact");
  const auto x_m = h.find("x_m");
  const auto x_s = h.find("x_s");
  plan.bilateral = x_m && x_s;

  Panel pos{"position [mm]", "", {}};
  Panel force{"force [N]", "", {}};
  Panel err;

  // Layers: 0 shading, 1 references / estimates / noisy force errors, 2 the
  // measured trajectories, drawn last so they stay visible.
  const auto add = [](Panel& p, std::optional<std::size_t> col, std::string title, double scale,
                      Axis axis, std::string spec, Needs needs, int layer) {
    if (!col) return;
    p.series.push_back(
        {std::move(title), *col, scale, axis, Style::line, std::move(spec), needs, layer});
  };
  const auto color = [](std::size_t i) {
    return std::string("lc rgb '") + kPalette[i % kPalette.size()] + "'";
  };

  if (plan.bilateral) {
    add(pos, x_m, "x_m  master", 1e3, Axis::y1, "lc rgb '#1f77b4' lw 2.5", Needs::nothing, 2);
    add(pos, x_s, "x_s  slave", 1e3, Axis::y1, "lc rgb '#d62728' lw 1.5", Needs::nothing, 2);
  } else {
    std::size_t xi = 0;
    for (std::size_t c = 0; c < h.names.size(); ++c) {
      const std::string_view name = h.names[c];
      if (name.starts_with("x_") && name.size() > 2 && name != "x_h" && name != "x_e") {
        add(pos, c, "x_{" + enh_escape(name.substr(2)) + "}", 1e3, Axis::y1, color(xi++) + " lw 2",
            Needs::nothing, 2);
      }
    }
  }
  add(pos, plan.x_e, "x_e  obstacle", 1e3, Axis::y1, "lc rgb '#000000' lw 1.5 dt (9,5)",
      Needs::environment, 1);
  add(pos, plan.x_h, "x_h  operator intent", 1e3, Axis::y1, "lc rgb '#8c8c8c' lw 1", Needs::op, 1);

  // Forces: f_op and −f_env overlap when the system is transparent.
  add(force, plan.f_op, "f_{op}  operator", 1.0, Axis::y1, "lc rgb '#1f77b4' lw 2.5", Needs::op, 2);
  add(force, plan.f_env, "−f_{env}  environment", -1.0, Axis::y1, "lc rgb '#d62728' lw 1.5",
      Needs::environment, 2);
  if (plan.bilateral) {
    add(force, h.find("fhat_m"), "f̂_m  RFOB", 1.0, Axis::y1, "lc rgb '#6baed6' lw 1 dt (5,3)",
        Needs::nothing, 1);
    add(force, h.find("fhat_s"), "−f̂_s  RFOB", -1.0, Axis::y1, "lc rgb '#fb9a60' lw 1 dt (5,3)",
        Needs::nothing, 1);
  } else {
    std::size_t fi = 0;
    for (std::size_t c = 0; c < h.names.size(); ++c) {
      const std::string_view name = h.names[c];
      if (name.starts_with("fhat_") && name.size() > 5) {
        add(force, c, "f̂_{" + enh_escape(name.substr(5)) + "}  RFOB", 1.0, Axis::y1,
            color(fi++) + " lw 1 dt (5,3)", Needs::nothing, 1);
      }
    }
  }
  // Contact ticks as a shaded band behind the forces (y2 scaled to [0:1]).
  if (plan.contact) {
    force.series.push_back({"contact", *plan.contact, 1.0, Axis::y2, Style::band,
                            "fs transparent solid 0.14 noborder lc rgb '#f0a030'", Needs::contact,
                            0});
  }

  // Function errors: position-kind in mm on y1, force-kind in N on y2.
  if (plan.bilateral) {
    err.ylabel = "ε_x^−  [mm]";
    err.y2label = "ε_F^+  [N]";
    add(err, h.find("eps_x"), "ε_x^− = x_m − x_s  [mm, left]", 1e3, Axis::y1,
        "lc rgb '#6a3d9a' lw 1.5", Needs::nothing, 2);
    add(err, h.find("eps_f"), "ε_F^+ = f̂_m + f̂_s  [N, right]", 1.0, Axis::y2,
        "lc rgb '#33a02c' lw 1", Needs::nothing, 1);
  } else {
    err.ylabel = "position error [mm]";
    err.y2label = "force error [N]";
    std::size_t ei = 0;
    for (std::size_t c = 0; c < h.names.size(); ++c) {
      const std::string_view name = h.names[c];
      if (name.starts_with("eps_") && name.size() > 4) {
        const std::string_view fn = name.substr(4);
        const bool is_force = is_force_function(fn, summary);
        add(err, c, "ε_{" + enh_escape(fn) + "}" + (is_force ? "  [N, right]" : "  [mm, left]"),
            is_force ? 1.0 : 1e3, is_force ? Axis::y2 : Axis::y1,
            color(ei++) + (is_force ? " lw 1" : " lw 1.5"), Needs::nothing, is_force ? 1 : 2);
      }
    }
  }

  plan.panels.push_back(std::move(pos));
  plan.panels.push_back(std::move(force));
  plan.panels.push_back(std::move(err));
  return plan;
}

// ---------------------------------------------------------------- sampling

struct Samples {
  std::vector<std::size_t> columns;  // trace column per slot
  std::vector<double> values;        // rows × columns.size(), row-major
  std::size_t rows = 0;              // sampled rows
  std::size_t total_rows = 0;        // data rows in the trace
  std::size_t stride = 1;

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

Samples sample_trace(const fs::path& trace, std::vector<std::size_t> columns,
                     std::size_t max_points) {
  Samples s;
  std::sort(columns.begin(), columns.end());
  columns.erase(std::unique(columns.begin(), columns.end()), columns.end());
  s.columns = std::move(columns);
  const std::size_t max_column = s.columns.empty() ? 0 : s.columns.back();

  const std::size_t estimate = count_data_rows(trace);
  s.stride = std::max<std::size_t>(1, (estimate + max_points - 1) / max_points);

  std::ifstream in(trace, std::ios::binary);
  std::string line, previous;
  std::getline(in, line);  // header, already parsed
  std::size_t index = 0;   // data row index (blank lines skipped)
  bool last_sampled = false;
  while (std::getline(in, line)) {
    if (trim(line).empty()) continue;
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
  int status = -1;  // exit code, or -1 if killed by a signal / timed out
  bool timed_out = false;
  std::string err;  // stderr
};

// Runs exe with args, stdin/stdout on /dev/null, capturing stderr.
RunResult run_process(const fs::path& exe, const std::vector<std::string>& args, double timeout_s) {
  int pipefd[2];
  if (::pipe2(pipefd, O_CLOEXEC) != 0) {
    throw PlotError(std::string("pipe failed: ") + std::strerror(errno));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, pipefd[1], 2);

  std::vector<std::string> argv_storage;
  argv_storage.push_back(exe.string());
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_storage) argv.push_back(a.data());
  argv.push_back(nullptr);

  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipefd[1]);
  if (rc != 0) {
    ::close(pipefd[0]);
    throw PlotError("cannot start " + exe.string() + ": " + std::strerror(rc));
  }

  RunResult result;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(timeout_s));
  std::array<char, 4096> buf{};
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      result.timed_out = true;
      ::kill(pid, SIGKILL);
      break;
    }
    pollfd p{pipefd[0], POLLIN, 0};
    const int pr = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (pr < 0 && errno == EINTR) continue;
    if (pr <= 0) continue;
    const ssize_t n = ::read(pipefd[0], buf.data(), buf.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // EOF: gnuplot closed stderr (exited)
    if (result.err.size() < (1u << 20)) result.err.append(buf.data(), static_cast<std::size_t>(n));
  }
  ::close(pipefd[0]);
  int wstatus = 0;
  while (::waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
  }
  if (!result.timed_out && WIFEXITED(wstatus)) result.status = WEXITSTATUS(wstatus);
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

// ---------------------------------------------------------------- script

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
        case Needs::op:
          return !has_op;
        case Needs::environment:
          return !has_env;
        case Needs::contact:
          return !contact.any_nonzero;
        case Needs::nothing:
          break;
      }
      return false;
    });
    const bool any_y1 = std::any_of(panel.series.begin(), panel.series.end(), [](const Series& x) {
      return x.axis == Axis::y1 && x.style == Style::line;
    });
    const bool any_y2 = std::any_of(panel.series.begin(), panel.series.end(), [](const Series& x) {
      return x.axis == Axis::y2 && x.style == Style::line;
    });
    if (!any_y1 && any_y2) {
      for (auto& x : panel.series) {
        if (x.style == Style::line) x.axis = Axis::y1;
      }
      panel.ylabel = panel.y2label;
      panel.y2label.clear();
    }
  }
  std::erase_if(plan.panels, [](const Panel& p) {
    return std::none_of(p.series.begin(), p.series.end(),
                        [](const Series& x) { return x.style == Style::line; });
  });
}

// "60000 rows, all plotted" / "600000 rows, every 30th plotted (and the last)".
std::string decimation_note(const Samples& s) {
  std::string note = std::to_string(s.total_rows) + (s.total_rows == 1 ? " row" : " rows");
  if (s.stride == 1) return note + ", all plotted";
  const std::size_t n = s.stride;
  const char* suffix = (n % 100 >= 11 && n % 100 <= 13) ? "th"
                       : n % 10 == 1                    ? "st"
                       : n % 10 == 2                    ? "nd"
                       : n % 10 == 3                    ? "rd"
                                                        : "th";
  return note + ", every " + std::to_string(n) + suffix + " plotted";
}

std::string make_script(const Plan& plan, const Samples& s, const std::string& title,
                        const fs::path& trace, const fs::path& default_out) {
  std::ostringstream o;
  o.imbue(std::locale::classic());

  // Datablock columns: 1 = t, then one per series in panel order.
  double t_min = std::numeric_limits<double>::infinity();
  double t_max = -std::numeric_limits<double>::infinity();
  const std::size_t t_slot = s.slot(plan.t_column);
  for (std::size_t r = 0; r < s.rows; ++r) {
    const double t = s.at(r, t_slot);
    if (std::isfinite(t)) {
      t_min = std::min(t_min, t);
      t_max = std::max(t_max, t);
    }
  }
  if (!(t_max > t_min)) t_max = t_min + 1.0;  // one row: any non-empty range

  o << "# teleop_plot: generated from " << trace.string() << "\n"
    << "# " << decimation_note(s) << " (and the last row).\n"
    << "# Re-render: gnuplot " << default_out.stem().string()
    << ".gp   (or: gnuplot -e \"outfile='x.png'\" " << default_out.stem().string() << ".gp)\n"
    << "if (!exists(\"outfile\")) outfile = " << gp_quote(default_out.string()) << "\n"
    << "set encoding utf8\n"
    << "set terminal pngcairo enhanced size 1400,1100 font 'Sans,11' linewidth 1.0\n"
    << "set output outfile\n";

  o << "$data << EOD\n";
  std::vector<std::size_t> slots;
  for (const auto& panel : plan.panels) {
    for (const auto& ser : panel.series) slots.push_back(s.slot(ser.column));
  }
  std::vector<double> scales;
  for (const auto& panel : plan.panels) {
    for (const auto& ser : panel.series) scales.push_back(ser.scale);
  }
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
  o << "EOD\n\n";

  o << "set xrange [" << num(t_min, 12) << ":" << num(t_max, 12) << "]\n"
    << "set grid xtics ytics lc rgb '#d9d9d9' lw 1 dt 1\n"
    << "set border lw 1.2\n"
    << "set tics out nomirror\n"
    // Key in one row just above each panel's top-right corner, off the data.
    << "set key at graph 1, graph 1.005 bottom right horizontal maxrows 1 nobox noopaque "
       "samplen 2.5 width 1.5 font ',10.5'\n"
    << "set multiplot layout " << plan.panels.size() << ",1 title " << gp_quote(title)
    << " noenhanced font ',14' margins 0.075,0.925,0.065,0.935 spacing 0,0.045\n";

  std::size_t data_col = 2;
  for (std::size_t p = 0; p < plan.panels.size(); ++p) {
    const Panel& panel = plan.panels[p];
    const bool last = p + 1 == plan.panels.size();
    const bool lines_on_y2 =
        std::any_of(panel.series.begin(), panel.series.end(),
                    [](const auto& x) { return x.axis == Axis::y2 && x.style == Style::line; });
    const bool band = std::any_of(panel.series.begin(), panel.series.end(),
                                  [](const auto& x) { return x.style == Style::band; });
    o << "\n# panel " << p + 1 << "\n"
      << "set ylabel " << gp_quote(panel.ylabel) << " offset 1,0\n"
      << "set ytics nomirror\n"
      << "set autoscale y\n";
    if (lines_on_y2) {
      o << "set y2label " << gp_quote(panel.y2label) << " offset -1,0\n"
        << "set y2tics\nset autoscale y2\n";
    } else {
      o << "unset y2label\nunset y2tics\n";
      if (band) o << "set y2range [0:1]\n";
    }
    if (last) {
      o << "set format x '%g'\nset xlabel 'time t [s]'\n"
        << "set label 99 " << gp_quote(decimation_note(s))
        << " at screen 0.995,0.008 right noenhanced font ',8' tc rgb '#888888'\n";
    } else {
      o << "set format x ''\nunset xlabel\n";
    }
    o << "set xzeroaxis lt 1 lc rgb '#999999' lw 1\n";
    // Curves in layer order without titles, then the key as keyentry items
    // in declaration order (so the key reads f_op, −f_env, … whatever the
    // drawing order).
    std::vector<std::size_t> order(panel.series.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return panel.series[a].layer < panel.series[b].layer;
    });
    const auto with = [](const Series& ser) {
      return ser.style == Style::band ? std::string(" with fillsteps ")
                                      : std::string(" with lines ");
    };
    o << "plot ";
    bool first = true;
    const auto sep = [&] {
      if (!first) o << ", \\\n     ";
      first = false;
    };
    for (const std::size_t i : order) {
      const Series& ser = panel.series[i];
      sep();
      o << "$data using 1:" << data_col + i << (ser.axis == Axis::y2 ? " axes x1y2" : " axes x1y1")
        << with(ser) << ser.spec << " notitle";
    }
    for (const Series& ser : panel.series) {
      sep();
      o << "keyentry" << with(ser) << ser.spec << " title " << gp_quote(ser.title);
    }
    o << "\n";
    data_col += panel.series.size();
    if (last) o << "unset label 99\n";
  }
  o << "unset multiplot\nset output\n";
  return o.str();
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  out.flush();
  if (!out) throw PlotError("cannot write " + p.string());
}

}  // namespace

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

  // Header.
  Header header;
  {
    std::ifstream in(trace, std::ios::binary);
    if (!in) throw PlotError("cannot open " + trace.string());
    std::string first;
    if (!std::getline(in, first) || trim(first).empty()) {
      throw PlotError(trace.string() + " is empty (no header row)");
    }
    for (const auto f : split_csv(first)) header.names.emplace_back(f);
    if (std::isfinite(parse_value(header.names.front())) || !header.find("t")) {
      throw PlotError(trace.string() + " has no header row with a 't' column (first line: '" +
                      std::string(trim(first).substr(0, 60)) + "')");
    }
  }

  const std::optional<nlohmann::json> summary = read_summary(run_dir);
  Plan plan = make_plan(header, summary ? &*summary : nullptr);

  std::vector<std::size_t> needed{plan.t_column};
  for (const auto c : {plan.x_h, plan.x_e, plan.f_op, plan.f_env, plan.contact}) {
    if (c) needed.push_back(*c);
  }
  for (const auto& panel : plan.panels) {
    for (const auto& ser : panel.series) needed.push_back(ser.column);
  }
  const Samples samples = sample_trace(trace, needed, options.max_points_per_series);
  if (samples.total_rows == 0) {
    throw PlotError(trace.string() + " has a header but no data rows");
  }
  if (!stats(samples, plan.t_column).any_finite) {
    throw PlotError(trace.string() + ": column 't' has no finite value");
  }
  prune(plan, samples);
  if (plan.panels.empty()) {
    throw PlotError(trace.string() + " has no finite position, force or error data to plot");
  }

  // Paths.
  fs::path out_png = options.out_png.empty() ? run_dir / "plot.png" : options.out_png;
  out_png = fs::absolute(out_png, ec);
  if (ec) throw PlotError("bad output path " + options.out_png.string() + ": " + ec.message());
  const fs::path out_dir = out_png.parent_path();
  if (!fs::is_directory(out_dir, ec)) {
    throw PlotError("output directory " + out_dir.string() + " does not exist");
  }
  fs::path script_path = out_png;
  script_path.replace_extension(".gp");
  if (script_path == out_png) script_path += ".gp";  // --out x.gp must not clobber the PNG

  fs::path gnuplot = options.gnuplot;
  if (gnuplot.empty()) {
    const auto found = find_on_path("gnuplot");
    if (!found) {
      throw PlotError("gnuplot not found on PATH (install it, e.g. apt-get install gnuplot-nox)");
    }
    gnuplot = *found;
  } else if (::access(gnuplot.c_str(), X_OK) != 0) {
    throw PlotError("gnuplot executable " + gnuplot.string() + " is not executable");
  }

  const std::string title = make_title(summary, run_dir);
  const std::string script = make_script(plan, samples, title, fs::absolute(trace), out_png);

  TempFile tmp_script(out_dir, script_path.filename().string());
  TempFile tmp_png(out_dir, out_png.filename().string());
  write_text(tmp_script.path(), script);

  const RunResult r = run_process(
      gnuplot, {"-e", "outfile=" + gp_quote(tmp_png.path().string()), tmp_script.path().string()},
      options.timeout_s);
  const auto keep = [&] {
    if (options.keep_script) tmp_script.commit(script_path);
  };

  if (r.timed_out) {
    keep();
    throw PlotError("gnuplot did not finish within " + fmt3(options.timeout_s) + " s");
  }
  if (r.status != 0) {
    keep();
    const std::string err = one_line(r.err);
    throw PlotError("gnuplot failed (" +
                    (r.status < 0 ? std::string("killed by a signal")
                                  : "exit status " + std::to_string(r.status)) +
                    ")" + (err.empty() ? std::string() : ": " + err) +
                    (options.keep_script ? " [script kept: " + script_path.string() + "]" : ""));
  }
  if (!is_png(tmp_png.path())) {
    keep();
    const std::string err = one_line(r.err);
    throw PlotError("gnuplot exited successfully but wrote no PNG" +
                    (err.empty() ? std::string() : ": " + err));
  }
  if (!r.err.empty()) spdlog::debug("plot: gnuplot said: {}", one_line(r.err));
  sync_file(tmp_png.path());
  tmp_png.commit(out_png);
  keep();
}

void write_plot(const fs::path& run_dir, const fs::path& out_png) {
  PlotOptions options;
  options.out_png = out_png;
  write_plot(run_dir, options);
}

}  // namespace teleop::launch
